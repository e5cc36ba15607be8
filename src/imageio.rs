//! Reading and writing of 8-bit images: gray or colour PNG and JPEG.
//! [`read_picture`] keeps colour; [`read_gray`] gives the BT.601 luma of a
//! colour file.

use std::fs::File;
use std::io::{BufReader, BufWriter};
use std::path::{Path, PathBuf};

pub use visroad_camera::luma;
use visroad_camera::{FrameError, GrayImage, Picture, RgbImage};
use zune_jpeg::JpegDecoder;
use zune_jpeg::zune_core::bytestream::ZCursor;
use zune_jpeg::zune_core::colorspace::ColorSpace;
use zune_jpeg::zune_core::options::DecoderOptions;

/// An image file that could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a readable image: {message}")]
    Decode { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Unsupported { path: PathBuf, message: String },
    #[error("{path}: cannot encode the image: {message}")]
    Encode { path: PathBuf, message: String },
}

fn decode_error(path: &Path, message: impl ToString) -> ImageError {
    ImageError::Decode {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// The largest decoded PNG read, 256 MiB (an 8K RGBA frame is 127 MiB): the
/// header's size is the file's word, and a crafted one asked for 32 GiB.
const MAX_DECODED_BYTES: usize = 256 << 20;

fn open(path: &Path) -> Result<png::Reader<BufReader<File>>, ImageError> {
    let file = crate::input_file::open(path).map_err(|source| ImageError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut decoder = png::Decoder::new(BufReader::new(file));
    decoder.set_transformations(png::Transformations::EXPAND);
    decoder.read_info().map_err(|e| decode_error(path, e))
}

/// Whether `path` names a JPEG file (by its extension).
pub fn is_jpeg(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("jpg") || e.eq_ignore_ascii_case("jpeg"))
}

/// Width and height from a PNG or JPEG header, without decoding pixels.
pub fn image_size(path: &Path) -> Result<(u32, u32), ImageError> {
    if is_jpeg(path) {
        let bytes = read_bytes(path)?;
        let mut d = JpegDecoder::new(ZCursor::new(&bytes));
        d.decode_headers().map_err(|e| jpeg_error(path, e))?;
        let (w, h) = d
            .dimensions()
            .ok_or_else(|| decode_error(path, "JPEG without a frame header"))?;
        return Ok((w as u32, h as u32));
    }
    let reader = open(path)?;
    let info = reader.info();
    Ok((info.width, info.height))
}

fn read_bytes(path: &Path) -> Result<Vec<u8>, ImageError> {
    crate::input_file::read(path).map_err(|source| ImageError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn jpeg_error(path: &Path, e: zune_jpeg::errors::DecodeErrors) -> ImageError {
    decode_error(path, format!("corrupt JPEG: {e}"))
}

/// Reads an 8-bit PNG (gray, gray+alpha, RGB, RGBA) or a JPEG, keeping
/// colour; alpha is dropped.
pub fn read_picture(path: &Path) -> Result<Picture, ImageError> {
    if is_jpeg(path) {
        return read_jpeg(path);
    }
    let mut reader = open(path)?;
    let size = reader
        .output_buffer_size()
        .filter(|&n| n <= MAX_DECODED_BYTES)
        .ok_or_else(|| {
            let i = reader.info();
            ImageError::Unsupported {
                path: path.to_path_buf(),
                message: format!(
                    "{}x{} pixels is larger than any camera frame this program reads \
                     (at most {} MiB decoded)",
                    i.width,
                    i.height,
                    MAX_DECODED_BYTES >> 20
                ),
            }
        })?;
    let mut buf = vec![0; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| decode_error(path, e))?;
    if info.bit_depth != png::BitDepth::Eight {
        return Err(ImageError::Unsupported {
            path: path.to_path_buf(),
            message: format!("{:?}-bit PNG; expected 8-bit gray or RGB", info.bit_depth),
        });
    }
    buf.truncate(info.buffer_size());
    let (w, h) = (info.width, info.height);
    let err = |e: FrameError| decode_error(path, e);
    Ok(match info.color_type {
        png::ColorType::Grayscale => Picture::Gray(GrayImage::from_vec(w, h, buf).map_err(err)?),
        png::ColorType::GrayscaleAlpha => {
            let px = buf.chunks_exact(2).map(|p| p[0]).collect();
            Picture::Gray(GrayImage::from_vec(w, h, px).map_err(err)?)
        }
        png::ColorType::Rgb => Picture::Rgb(RgbImage::from_vec(w, h, buf).map_err(err)?),
        png::ColorType::Rgba => {
            let px = buf
                .chunks_exact(4)
                .flat_map(|p| [p[0], p[1], p[2]])
                .collect();
            Picture::Rgb(RgbImage::from_vec(w, h, px).map_err(err)?)
        }
        png::ColorType::Indexed => {
            return Err(ImageError::Unsupported {
                path: path.to_path_buf(),
                message: "indexed PNG was not expanded".into(),
            });
        }
    })
}

/// A JPEG file as gray (one component) or RGB; strict, so a truncated or
/// corrupt file is an error rather than a half-grey image.
fn read_jpeg(path: &Path) -> Result<Picture, ImageError> {
    let bytes = read_bytes(path)?;
    let mut probe = JpegDecoder::new(ZCursor::new(&bytes));
    probe.decode_headers().map_err(|e| jpeg_error(path, e))?;
    let gray = probe.input_colorspace() == Some(ColorSpace::Luma);
    let out = if gray {
        ColorSpace::Luma
    } else {
        ColorSpace::RGB
    };
    let options = DecoderOptions::default()
        .jpeg_set_out_colorspace(out)
        .set_strict_mode(true);
    let mut decoder = JpegDecoder::new_with_options(ZCursor::new(&bytes), options);
    let px = decoder.decode().map_err(|e| jpeg_error(path, e))?;
    let (w, h) = decoder
        .dimensions()
        .ok_or_else(|| decode_error(path, "JPEG without a frame header"))?;
    let (w, h) = (w as u32, h as u32);
    let err = |e: FrameError| decode_error(path, e);
    Ok(if gray {
        Picture::Gray(GrayImage::from_vec(w, h, px).map_err(err)?)
    } else {
        Picture::Rgb(RgbImage::from_vec(w, h, px).map_err(err)?)
    })
}

/// Reads an image as gray (the BT.601 luma of a colour one).
pub fn read_gray(path: &Path) -> Result<GrayImage, ImageError> {
    Ok(read_picture(path)?.to_gray())
}

/// Writes an 8-bit gray PNG (fast compression: datasets are large).
pub fn write_gray(path: &Path, img: &GrayImage) -> Result<(), ImageError> {
    img.write_png(path)
}

/// Writes a picture as an 8-bit gray or RGB PNG.
pub fn write_picture(path: &Path, pic: &Picture) -> Result<(), ImageError> {
    pic.write_png(path)
}

/// The file format an image is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileFormat {
    Png,
    /// Baseline JPEG at this quality (1–100).
    Jpeg(u8),
}

impl FileFormat {
    /// The file name extension the format is written with.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Png => "png",
            Self::Jpeg(_) => "jpg",
        }
    }
}

/// An image that can be written as a PNG or JPEG file.
pub trait ImageFile {
    /// Width, height, whether the bytes are RGB (gray otherwise), and the bytes.
    fn layout(&self) -> ((u32, u32), bool, &[u8]);

    fn write_png(&self, path: &Path) -> Result<(), ImageError> {
        let (size, rgb, data) = self.layout();
        let color = if rgb {
            png::ColorType::Rgb
        } else {
            png::ColorType::Grayscale
        };
        write_png(path, size, color, data)
    }

    fn write_as(&self, path: &Path, format: FileFormat) -> Result<(), ImageError> {
        match format {
            FileFormat::Png => self.write_png(path),
            FileFormat::Jpeg(quality) => {
                let (size, rgb, data) = self.layout();
                write_jpeg(path, size, rgb, data, quality)
            }
        }
    }
}

impl ImageFile for GrayImage {
    fn layout(&self) -> ((u32, u32), bool, &[u8]) {
        ((self.width(), self.height()), false, self.pixels())
    }
}

impl ImageFile for RgbImage {
    fn layout(&self) -> ((u32, u32), bool, &[u8]) {
        ((self.width(), self.height()), true, self.pixels())
    }
}

impl ImageFile for Picture {
    fn layout(&self) -> ((u32, u32), bool, &[u8]) {
        let rgb = matches!(self, Picture::Rgb(_));
        ((self.width(), self.height()), rgb, self.bytes())
    }
}

fn write_jpeg(
    path: &Path,
    size: (u32, u32),
    rgb: bool,
    data: &[u8],
    quality: u8,
) -> Result<(), ImageError> {
    // Encoded in memory: the encoder takes its writer by value, so a
    // buffered file's last flush (where a full disk shows) would go unseen.
    let bytes = encode_jpeg(size, rgb, data, quality).map_err(|message| ImageError::Encode {
        path: path.to_path_buf(),
        message,
    })?;
    std::fs::write(path, &bytes).map_err(|source| ImageError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// `data` (gray, or RGB when `rgb`) as a baseline JPEG at `quality` (1..=100).
pub fn encode_jpeg(
    (width, height): (u32, u32),
    rgb: bool,
    data: &[u8],
    quality: u8,
) -> Result<Vec<u8>, String> {
    let (Ok(w), Ok(h)) = (u16::try_from(width), u16::try_from(height)) else {
        return Err(format!(
            "{width}x{height} is larger than JPEG's 65535x65535"
        ));
    };
    let color = if rgb {
        jpeg_encoder::ColorType::Rgb
    } else {
        jpeg_encoder::ColorType::Luma
    };
    let mut bytes = Vec::with_capacity(data.len() / 8);
    jpeg_encoder::Encoder::new(&mut bytes, quality)
        .encode(data, w, h, color)
        .map_err(|e| e.to_string())?;
    Ok(bytes)
}

fn write_png(
    path: &Path,
    (width, height): (u32, u32),
    color: png::ColorType,
    data: &[u8],
) -> Result<(), ImageError> {
    let io_err = |source| ImageError::Io {
        path: path.to_path_buf(),
        source,
    };
    let enc_err = |e: png::EncodingError| ImageError::Encode {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let file = File::create(path).map_err(io_err)?;
    png_to(BufWriter::new(file), (width, height), color, data).map_err(enc_err)
}

/// `data` (gray, or RGB when `rgb`) as a PNG in memory.
pub fn encode_png((width, height): (u32, u32), rgb: bool, data: &[u8]) -> Result<Vec<u8>, String> {
    let color = if rgb {
        png::ColorType::Rgb
    } else {
        png::ColorType::Grayscale
    };
    let mut bytes = Vec::new();
    png_to(&mut bytes, (width, height), color, data).map_err(|e| e.to_string())?;
    Ok(bytes)
}

/// Fast compression: frames and masks are written in bulk.
fn png_to<W: std::io::Write>(
    out: W,
    (width, height): (u32, u32),
    color: png::ColorType,
    data: &[u8],
) -> Result<(), png::EncodingError> {
    let mut encoder = png::Encoder::new(out, width, height);
    encoder.set_color(color);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(data)?;
    writer.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_header_size() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.png");
        let img = GrayImage::from_vec(5, 3, (0..15).map(|v| v * 17).collect()).unwrap();
        write_gray(&path, &img).unwrap();
        assert_eq!(image_size(&path).unwrap(), (5, 3));
        assert_eq!(read_gray(&path).unwrap(), img);
    }

    #[test]
    fn a_header_claiming_a_huge_image_is_refused_before_anything_is_allocated() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("huge.png");
        // A real 1x1 PNG, then its IHDR rewritten to 65536 x 65536 RGBA
        // (16 GiB decoded) with the chunk's CRC fixed.
        write_gray(&path, &GrayImage::from_vec(1, 1, vec![0]).unwrap()).unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[16..24].copy_from_slice(&[0, 1, 0, 0, 0, 1, 0, 0]);
        bytes[25] = 6;
        let crc = crc32fast::hash(&bytes[12..29]);
        bytes[29..33].copy_from_slice(&crc.to_be_bytes());
        std::fs::write(&path, &bytes).unwrap();
        assert_eq!(image_size(&path).unwrap(), (65536, 65536));
        let e = read_picture(&path).unwrap_err().to_string();
        assert!(e.contains("65536x65536") && e.contains("huge.png"), "{e}");
    }

    #[test]
    fn garbage_is_a_decode_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.png");
        std::fs::write(&path, b"not a png").unwrap();
        let err = read_gray(&path).unwrap_err();
        assert!(err.to_string().contains("bad.png"), "{err}");
    }

    #[test]
    fn colour_pngs_keep_colour_and_gray_ones_stay_gray() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.png");
        let rgb = RgbImage::from_vec(2, 1, vec![255, 0, 0, 10, 20, 30]).unwrap();
        write_picture(&path, &Picture::Rgb(rgb.clone())).unwrap();
        assert_eq!(read_picture(&path).unwrap(), Picture::Rgb(rgb.clone()));
        assert_eq!(read_gray(&path).unwrap(), rgb.to_gray());
        let gray = GrayImage::from_vec(2, 1, vec![3, 4]).unwrap();
        write_gray(&path, &gray).unwrap();
        assert_eq!(read_picture(&path).unwrap(), Picture::Gray(gray));
    }

    #[test]
    fn jpegs_read_in_colour_and_corrupt_ones_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.jpg");
        let rgb: Vec<u8> = (0..16 * 8).flat_map(|_| [200u8, 40, 40]).collect();
        let mut bytes = Vec::new();
        jpeg_encoder::Encoder::new(&mut bytes, 95)
            .encode(&rgb, 16, 8, jpeg_encoder::ColorType::Rgb)
            .unwrap();
        std::fs::write(&path, &bytes).unwrap();
        assert_eq!(image_size(&path).unwrap(), (16, 8));
        let Picture::Rgb(img) = read_picture(&path).unwrap() else {
            panic!("a colour JPEG reads as colour");
        };
        assert!(img.pixels()[0].abs_diff(200) < 8 && img.pixels()[1] < 50);
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        let err = read_picture(&path).unwrap_err().to_string();
        assert!(err.contains("f.jpg") && err.contains("JPEG"), "{err}");
        std::fs::write(&path, b"not a jpeg").unwrap();
        assert!(
            read_picture(&path)
                .unwrap_err()
                .to_string()
                .contains("f.jpg")
        );
    }

    #[test]
    fn luma_of_pure_colours() {
        assert_eq!(luma(255, 255, 255), 255);
        assert_eq!(luma(0, 0, 0), 0);
        assert_eq!(luma(255, 0, 0), 77);
    }
}
