//! Frames and pictures as they arrive (gray, RGB8, YUYV, MJPEG; gray or RGB
//! images) to the front end's working [`Planes`] in the configured colour
//! space. Lengths are checked before any pixel is read, and a gray input
//! where the configuration compares colour is an error naming the input,
//! not a silent loss of the chroma the colour models rely on.

use visroad_camera::{Frame, GrayImage, Picture, PixelFormat, RgbImage, luma};

use super::planes::Planes;
use super::{VisionError, mjpeg};
use crate::config::ColorSpace;

/// Anything the front end accepts as one camera's image.
pub trait FrameInput: Sync {
    /// Width and height in pixels.
    fn size(&self) -> (u32, u32);
    /// Capture time in nanoseconds, where the input has one.
    fn t_ns(&self) -> Option<u64> {
        None
    }
    /// Converts into `out` (already of the input's size) in `space`;
    /// `what` names the input in errors ("camera 1 frame").
    fn load(&self, space: ColorSpace, out: &mut Planes, what: &str) -> Result<(), VisionError>;
}

impl FrameInput for GrayImage {
    fn size(&self) -> (u32, u32) {
        (self.width(), self.height())
    }

    fn load(&self, space: ColorSpace, out: &mut Planes, what: &str) -> Result<(), VisionError> {
        if space != ColorSpace::Gray {
            return Err(VisionError::gray_in_colour(what));
        }
        out.reshape(1);
        out.data_mut().copy_from_slice(self.pixels());
        Ok(())
    }
}

impl FrameInput for RgbImage {
    fn size(&self) -> (u32, u32) {
        (self.width(), self.height())
    }

    fn load(&self, space: ColorSpace, out: &mut Planes, _what: &str) -> Result<(), VisionError> {
        load_interleaved(self.pixels(), space, out);
        Ok(())
    }
}

impl FrameInput for Picture {
    fn size(&self) -> (u32, u32) {
        (self.width(), self.height())
    }

    fn load(&self, space: ColorSpace, out: &mut Planes, what: &str) -> Result<(), VisionError> {
        match self {
            Picture::Gray(g) => g.load(space, out, what),
            Picture::Rgb(c) => c.load(space, out, what),
        }
    }
}

impl FrameInput for Frame {
    fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    fn t_ns(&self) -> Option<u64> {
        Some(self.t_ns)
    }

    fn load(&self, space: ColorSpace, out: &mut Planes, what: &str) -> Result<(), VisionError> {
        self.validate().map_err(|source| VisionError::Input {
            what: what.into(),
            source: Box::new(source),
        })?;
        let data = &self.data;
        match self.format {
            PixelFormat::Gray8 => {
                if space != ColorSpace::Gray {
                    return Err(VisionError::gray_in_colour(what));
                }
                out.reshape(1);
                out.data_mut().copy_from_slice(data);
            }
            PixelFormat::Rgb8 => load_interleaved(data, space, out),
            PixelFormat::Yuyv => load_yuyv(data, space, out),
            PixelFormat::Mjpeg => {
                let rgb = mjpeg::decode_rgb(data, self.width, self.height)?;
                load_interleaved(rgb.pixels(), space, out);
            }
        }
        Ok(())
    }
}

/// R, G, B interleaved into planes (or their luma).
fn load_interleaved(rgb: &[u8], space: ColorSpace, out: &mut Planes) {
    out.reshape(space.channels());
    let n = out.len();
    let data = out.data_mut();
    match space {
        ColorSpace::Gray => {
            for (o, p) in data.iter_mut().zip(rgb.chunks_exact(3)) {
                *o = luma(p[0], p[1], p[2]);
            }
        }
        ColorSpace::Rgb => {
            let (r, rest) = data.split_at_mut(n);
            let (g, b) = rest.split_at_mut(n);
            deinterleave(rgb, [r, g, b]);
        }
    }
}

/// Splits interleaved R, G, B into three planes. Compiled a second time
/// for AVX2 and chosen at run time where the CPU has it: the baseline's
/// SSE2 has no byte shuffle, so its stride-3 loads stay scalar.
fn deinterleave(rgb: &[u8], planes: [&mut [u8]; 3]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        unsafe { deinterleave_avx2(rgb, planes) };
        return;
    }
    deinterleave_any(rgb, planes);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn deinterleave_avx2(rgb: &[u8], planes: [&mut [u8]; 3]) {
    deinterleave_any(rgb, planes);
}

#[inline(always)]
fn deinterleave_any(rgb: &[u8], [r, g, b]: [&mut [u8]; 3]) {
    for (((p, r), g), b) in rgb.chunks_exact(3).zip(r).zip(g).zip(b) {
        (*r, *g, *b) = (p[0], p[1], p[2]);
    }
}

/// YUYV 4:2:2 (Y0 U Y1 V, BT.601 studio range, as V4L2 cameras send it)
/// to planes: each pair of pixels shares its U and V.
fn load_yuyv(yuyv: &[u8], space: ColorSpace, out: &mut Planes) {
    out.reshape(space.channels());
    let n = out.len();
    let data = out.data_mut();
    if space == ColorSpace::Gray {
        // The luma plane as it is (no range expansion: gray frames as before).
        for (o, &y) in data.iter_mut().zip(yuyv.iter().step_by(2)) {
            *o = y;
        }
        return;
    }
    let (r, rest) = data.split_at_mut(n);
    let (g, b) = rest.split_at_mut(n);
    for (i, q) in yuyv.chunks_exact(4).enumerate() {
        let (d, e) = (q[1] as i32 - 128, q[3] as i32 - 128);
        for (k, y) in [q[0], q[2]].into_iter().enumerate() {
            let [pr, pg, pb] = ycbcr_studio_to_rgb(y, d, e);
            let j = 2 * i + k;
            (r[j], g[j], b[j]) = (pr, pg, pb);
        }
    }
}

/// BT.601 studio-range Y'CbCr (Cb, Cr already centred) to full-range R'G'B'.
#[inline]
fn ycbcr_studio_to_rgb(y: u8, cb: i32, cr: i32) -> [u8; 3] {
    let c = 298 * (y as i32 - 16) + 128;
    let clip = |v: i32| (v >> 8).clamp(0, 255) as u8;
    [
        clip(c + 409 * cr),
        clip(c - 100 * cb - 208 * cr),
        clip(c + 516 * cb),
    ]
}

/// The frame as gray: the luma plane of YUYV, BT.601 luma of RGB, decoded
/// MJPEG (with the standard Huffman tables when the frame omits them).
pub fn to_gray(frame: &Frame) -> Result<GrayImage, VisionError> {
    frame.validate()?;
    if frame.format == PixelFormat::Mjpeg {
        // Sized by the decoder, which checks the stream against the header.
        return mjpeg::decode_gray(&frame.data, frame.width, frame.height);
    }
    let mut planes = Planes::new(frame.width, frame.height, 1);
    frame.load(ColorSpace::Gray, &mut planes, "frame")?;
    Ok(GrayImage::from_vec(
        frame.width,
        frame.height,
        planes.data().to_vec(),
    )?)
}

/// The frame as a picture in its own colour: gray stays gray; RGB8 as it
/// is, YUYV with its chroma, MJPEG decoded in colour. What a recording
/// exports, so a dataset keeps what the camera saw.
pub fn to_picture(frame: &Frame) -> Result<Picture, VisionError> {
    frame.validate()?;
    let (w, h) = (frame.width, frame.height);
    match frame.format {
        PixelFormat::Gray8 => Ok(Picture::Gray(GrayImage::from_vec(
            w,
            h,
            frame.data.clone(),
        )?)),
        PixelFormat::Rgb8 => Ok(Picture::Rgb(RgbImage::from_vec(w, h, frame.data.clone())?)),
        PixelFormat::Mjpeg => Ok(Picture::Rgb(mjpeg::decode_rgb(&frame.data, w, h)?)),
        PixelFormat::Yuyv => {
            let mut planes = Planes::new(w, h, 3);
            load_yuyv(&frame.data, ColorSpace::Rgb, &mut planes);
            let [r, g, b] = [0, 1, 2].map(|c| planes.plane(c));
            let rgb = r
                .iter()
                .zip(g)
                .zip(b)
                .flat_map(|((&r, &g), &b)| [r, g, b])
                .collect();
            Ok(Picture::Rgb(RgbImage::from_vec(w, h, rgb)?))
        }
    }
}

/// `input` as new planes in `space`.
pub fn to_planes(
    input: &(impl FrameInput + ?Sized),
    space: ColorSpace,
) -> Result<Planes, VisionError> {
    let (w, h) = input.size();
    let mut out = Planes::new(w, h, space.channels());
    input.load(space, &mut out, "image")?;
    Ok(out)
}

/// Checks `input` against the configured size, then loads it.
pub fn load_checked(
    input: &(impl FrameInput + ?Sized),
    space: ColorSpace,
    out: &mut Planes,
    what: &str,
) -> Result<(), VisionError> {
    let (w, h) = input.size();
    if (w, h) != (out.width(), out.height()) {
        return Err(VisionError::size(what, (out.width(), out.height()), (w, h)));
    }
    input.load(space, out, what)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(format: PixelFormat, w: u32, h: u32, data: Vec<u8>) -> Frame {
        Frame {
            seq: 0,
            t_ns: 0,
            format,
            width: w,
            height: h,
            data,
        }
    }

    fn planes_of(f: &Frame, space: ColorSpace) -> Result<Planes, VisionError> {
        let mut p = Planes::new(f.width, f.height, space.channels());
        f.load(space, &mut p, "camera 0 frame").map(|_| p)
    }

    #[test]
    fn gray_rgb_and_yuyv_give_the_luma() {
        let g = to_gray(&frame(PixelFormat::Gray8, 2, 1, vec![7, 9])).unwrap();
        assert_eq!(g.pixels(), &[7, 9]);
        let rgb = to_gray(&frame(
            PixelFormat::Rgb8,
            2,
            1,
            vec![255, 0, 0, 255, 255, 255],
        ))
        .unwrap();
        assert_eq!(rgb.pixels(), &[77, 255]);
        let yuyv = to_gray(&frame(PixelFormat::Yuyv, 2, 1, vec![10, 128, 20, 128])).unwrap();
        assert_eq!(yuyv.pixels(), &[10, 20]);
    }

    #[test]
    fn pictures_keep_the_frames_colour() {
        let g = to_picture(&frame(PixelFormat::Gray8, 2, 1, vec![7, 9])).unwrap();
        assert!(
            matches!(&g, Picture::Gray(i) if i.pixels() == [7, 9]),
            "{g:?}"
        );
        let rgb = vec![255, 0, 0, 1, 2, 3];
        let c = to_picture(&frame(PixelFormat::Rgb8, 2, 1, rgb.clone())).unwrap();
        assert!(
            matches!(&c, Picture::Rgb(i) if i.pixels() == rgb.as_slice()),
            "{c:?}"
        );
        // Studio-range white and a saturated red keep their colour.
        let y = to_picture(&frame(
            PixelFormat::Yuyv,
            4,
            1,
            vec![235, 128, 235, 128, 81, 90, 81, 240],
        ))
        .unwrap();
        let Picture::Rgb(y) = y else {
            panic!("YUYV became gray: {y:?}");
        };
        assert_eq!(&y.pixels()[..6], &[255; 6]);
        let red = &y.pixels()[6..9];
        assert!(red[0] > 240 && red[1] < 10 && red[2] < 10, "{red:?}");
        let short = to_picture(&frame(PixelFormat::Yuyv, 4, 1, vec![0; 7]));
        assert!(short.unwrap_err().to_string().contains("expected 8"));
    }

    #[test]
    fn rgb_frames_keep_their_channels_as_planes() {
        let f = frame(PixelFormat::Rgb8, 2, 1, vec![1, 2, 3, 4, 5, 6]);
        let p = planes_of(&f, ColorSpace::Rgb).unwrap();
        assert_eq!(p.data(), &[1, 4, 2, 5, 3, 6]);
    }

    #[test]
    fn yuyv_keeps_its_chroma() {
        // Studio-range white, black, and a saturated red (Y 81, Cb 90, Cr 240).
        let f = frame(
            PixelFormat::Yuyv,
            4,
            1,
            vec![235, 128, 16, 128, 81, 90, 81, 240],
        );
        let p = planes_of(&f, ColorSpace::Rgb).unwrap();
        let px = |i: usize| [p.plane(0)[i], p.plane(1)[i], p.plane(2)[i]];
        assert_eq!(px(0), [255, 255, 255]);
        assert_eq!(px(1), [0, 0, 0]);
        let red = px(2);
        assert!(red[0] > 240 && red[1] < 10 && red[2] < 10, "{red:?}");
        assert_eq!(px(3), red);
    }

    #[test]
    fn gray_input_to_a_colour_configuration_is_an_error_naming_it() {
        let f = frame(PixelFormat::Gray8, 2, 1, vec![7, 9]);
        let err = planes_of(&f, ColorSpace::Rgb).unwrap_err().to_string();
        assert!(
            err.contains("camera 0 frame") && err.contains("vision.color"),
            "{err}"
        );
        let img = GrayImage::new(2, 1);
        let mut p = Planes::new(2, 1, 3);
        let err = img.load(ColorSpace::Rgb, &mut p, "background frame of camera 1");
        assert!(err.unwrap_err().to_string().contains("camera 1"));
    }

    #[test]
    fn truncated_buffers_name_expected_and_actual_length() {
        for (format, len, expected) in [
            (PixelFormat::Gray8, 11, 12),
            (PixelFormat::Rgb8, 35, 36),
            (PixelFormat::Yuyv, 23, 24),
        ] {
            let f = frame(format, 4, 3, vec![0; len]);
            for space in [ColorSpace::Gray, ColorSpace::Rgb] {
                let msg = planes_of(&f, space).unwrap_err().to_string();
                assert!(
                    msg.contains("camera 0 frame")
                        && msg.contains(&format!("{len} bytes"))
                        && msg.contains(&format!("expected {expected}")),
                    "{format:?}: {msg}"
                );
            }
        }
    }
}
