//! MJPEG frames to gray or RGB. UVC cameras may leave the Huffman tables (DHT) out
//! of every frame: the UVC payload format says the standard tables of JPEG
//! Annex K.3 apply then, but strict decoders refuse such frames
//! (zune-image#136, jpeg-decoder#76), and zune-jpeg fills them in only for
//! AVI1-tagged frames. So a frame without a DHT segment before its first
//! scan gets the standard one inserted; the decode itself is zune-jpeg in
//! strict mode (a truncated frame is an error, not a half-grey image).

use std::borrow::Cow;

use visroad_camera::{GrayImage, RgbImage};
use zune_jpeg::JpegDecoder;
use zune_jpeg::zune_core::bytestream::ZCursor;
use zune_jpeg::zune_core::colorspace::ColorSpace;
use zune_jpeg::zune_core::options::DecoderOptions;

use super::VisionError;

const SOI: u8 = 0xD8;
const DHT: u8 = 0xC4;
const SOS: u8 = 0xDA;

/// Decodes one MJPEG frame to its luma plane, which must be `width x height`.
pub fn decode_gray(data: &[u8], width: u32, height: u32) -> Result<GrayImage, VisionError> {
    let pixels = decode(data, width, height, ColorSpace::Luma, 1)?;
    Ok(GrayImage::from_vec(width, height, pixels)?)
}

/// Decodes one MJPEG frame to RGB (the decoder converts JFIF's YCbCr),
/// which must be `width x height`.
pub fn decode_rgb(data: &[u8], width: u32, height: u32) -> Result<RgbImage, VisionError> {
    let pixels = decode(data, width, height, ColorSpace::RGB, 3)?;
    Ok(RgbImage::from_vec(width, height, pixels)?)
}

/// The decoded pixels in `space` (`channels` bytes each).
fn decode(
    data: &[u8],
    width: u32,
    height: u32,
    space: ColorSpace,
    channels: usize,
) -> Result<Vec<u8>, VisionError> {
    let jpeg = with_huffman_tables(data)?;
    let options = DecoderOptions::default()
        .jpeg_set_out_colorspace(space)
        .set_strict_mode(true);
    let mut decoder = JpegDecoder::new_with_options(ZCursor::new(jpeg.as_ref()), options);
    let err = |e: zune_jpeg::errors::DecodeErrors| VisionError::Mjpeg(e.to_string());
    decoder.decode_headers().map_err(err)?;
    let (w, h) = decoder
        .dimensions()
        .ok_or_else(|| VisionError::Mjpeg("no frame header".into()))?;
    if (w, h) != (width as usize, height as usize) {
        return Err(VisionError::size(
            "MJPEG frame",
            (width, height),
            (w as u32, h as u32),
        ));
    }
    let mut pixels = vec![0; w * h * channels];
    decoder.decode_into(&mut pixels).map_err(err)?;
    Ok(pixels)
}

/// The frame itself when it defines Huffman tables before its first scan,
/// else a copy with the standard tables inserted after SOI.
pub fn with_huffman_tables(data: &[u8]) -> Result<Cow<'_, [u8]>, VisionError> {
    if data.len() < 4 || data[0] != 0xFF || data[1] != SOI {
        return Err(VisionError::Mjpeg(format!(
            "does not start with a JPEG SOI marker ({} bytes)",
            data.len()
        )));
    }
    let mut pos = 2;
    loop {
        // Markers may be preceded by any number of 0xFF fill bytes.
        if data.get(pos) != Some(&0xFF) {
            return Err(VisionError::Mjpeg(format!(
                "expected a marker at byte {pos} of {}",
                data.len()
            )));
        }
        while data.get(pos) == Some(&0xFF) {
            pos += 1;
        }
        let Some(&marker) = data.get(pos) else {
            return Err(VisionError::Mjpeg("ends inside a marker".into()));
        };
        pos += 1;
        match marker {
            DHT => return Ok(Cow::Borrowed(data)),
            SOS => break,
            // Stand-alone markers carry no length.
            0x01 | 0xD0..=0xD7 => continue,
            _ => {
                let len = data
                    .get(pos..pos + 2)
                    .map(|b| u16::from_be_bytes([b[0], b[1]]) as usize)
                    .filter(|&l| l >= 2)
                    .ok_or_else(|| {
                        VisionError::Mjpeg(format!("bad segment length at byte {pos}"))
                    })?;
                pos += len;
            }
        }
    }
    let mut out = Vec::with_capacity(data.len() + STANDARD_DHT.len());
    out.extend_from_slice(&data[..2]);
    out.extend_from_slice(&STANDARD_DHT);
    out.extend_from_slice(&data[2..]);
    Ok(Cow::Owned(out))
}

/// Bits (code counts per length 1..16) and values of JPEG Annex K.3 tables
/// K.3 to K.6, each with its table class/id byte.
const TABLES: [(u8, [u8; 16], &[u8]); 4] = [
    (
        0x00,
        [0, 1, 5, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0],
        &DC_VALUES,
    ),
    (
        0x01,
        [0, 3, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0],
        &DC_VALUES,
    ),
    (
        0x10,
        [0, 2, 1, 3, 3, 2, 4, 3, 5, 5, 4, 4, 0, 0, 1, 0x7D],
        &AC_LUMA,
    ),
    (
        0x11,
        [0, 2, 1, 2, 4, 4, 3, 4, 7, 5, 4, 4, 0, 1, 2, 0x77],
        &AC_CHROMA,
    ),
];

const DC_VALUES: [u8; 12] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11];

const AC_LUMA: [u8; 162] = [
    0x01, 0x02, 0x03, 0x00, 0x04, 0x11, 0x05, 0x12, 0x21, 0x31, 0x41, 0x06, 0x13, 0x51, 0x61, 0x07,
    0x22, 0x71, 0x14, 0x32, 0x81, 0x91, 0xA1, 0x08, 0x23, 0x42, 0xB1, 0xC1, 0x15, 0x52, 0xD1, 0xF0,
    0x24, 0x33, 0x62, 0x72, 0x82, 0x09, 0x0A, 0x16, 0x17, 0x18, 0x19, 0x1A, 0x25, 0x26, 0x27, 0x28,
    0x29, 0x2A, 0x34, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3A, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48, 0x49,
    0x4A, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5A, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68, 0x69,
    0x6A, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7A, 0x83, 0x84, 0x85, 0x86, 0x87, 0x88, 0x89,
    0x8A, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9A, 0xA2, 0xA3, 0xA4, 0xA5, 0xA6, 0xA7,
    0xA8, 0xA9, 0xAA, 0xB2, 0xB3, 0xB4, 0xB5, 0xB6, 0xB7, 0xB8, 0xB9, 0xBA, 0xC2, 0xC3, 0xC4, 0xC5,
    0xC6, 0xC7, 0xC8, 0xC9, 0xCA, 0xD2, 0xD3, 0xD4, 0xD5, 0xD6, 0xD7, 0xD8, 0xD9, 0xDA, 0xE1, 0xE2,
    0xE3, 0xE4, 0xE5, 0xE6, 0xE7, 0xE8, 0xE9, 0xEA, 0xF1, 0xF2, 0xF3, 0xF4, 0xF5, 0xF6, 0xF7, 0xF8,
    0xF9, 0xFA,
];

const AC_CHROMA: [u8; 162] = [
    0x00, 0x01, 0x02, 0x03, 0x11, 0x04, 0x05, 0x21, 0x31, 0x06, 0x12, 0x41, 0x51, 0x07, 0x61, 0x71,
    0x13, 0x22, 0x32, 0x81, 0x08, 0x14, 0x42, 0x91, 0xA1, 0xB1, 0xC1, 0x09, 0x23, 0x33, 0x52, 0xF0,
    0x15, 0x62, 0x72, 0xD1, 0x0A, 0x16, 0x24, 0x34, 0xE1, 0x25, 0xF1, 0x17, 0x18, 0x19, 0x1A, 0x26,
    0x27, 0x28, 0x29, 0x2A, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3A, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48,
    0x49, 0x4A, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5A, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68,
    0x69, 0x6A, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7A, 0x82, 0x83, 0x84, 0x85, 0x86, 0x87,
    0x88, 0x89, 0x8A, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9A, 0xA2, 0xA3, 0xA4, 0xA5,
    0xA6, 0xA7, 0xA8, 0xA9, 0xAA, 0xB2, 0xB3, 0xB4, 0xB5, 0xB6, 0xB7, 0xB8, 0xB9, 0xBA, 0xC2, 0xC3,
    0xC4, 0xC5, 0xC6, 0xC7, 0xC8, 0xC9, 0xCA, 0xD2, 0xD3, 0xD4, 0xD5, 0xD6, 0xD7, 0xD8, 0xD9, 0xDA,
    0xE2, 0xE3, 0xE4, 0xE5, 0xE6, 0xE7, 0xE8, 0xE9, 0xEA, 0xF2, 0xF3, 0xF4, 0xF5, 0xF6, 0xF7, 0xF8,
    0xF9, 0xFA,
];

/// Length of the DHT segment's payload plus its length field.
const DHT_LEN: usize = 2 + 4 * 17 + 2 * DC_VALUES.len() + AC_LUMA.len() + AC_CHROMA.len();

/// The complete DHT segment (marker, length, four tables).
const STANDARD_DHT: [u8; 2 + DHT_LEN] = standard_dht();

const fn standard_dht() -> [u8; 2 + DHT_LEN] {
    let mut out = [0u8; 2 + DHT_LEN];
    out[0] = 0xFF;
    out[1] = DHT;
    out[2] = (DHT_LEN >> 8) as u8;
    out[3] = (DHT_LEN & 0xFF) as u8;
    let mut pos = 4;
    let mut t = 0;
    while t < TABLES.len() {
        let (class_id, bits, values) = TABLES[t];
        out[pos] = class_id;
        pos += 1;
        let mut i = 0;
        while i < 16 {
            out[pos] = bits[i];
            pos += 1;
            i += 1;
        }
        let mut v = 0;
        while v < values.len() {
            out[pos] = values[v];
            pos += 1;
            v += 1;
        }
        t += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A baseline JPEG of a gradient from jpeg-encoder, which writes the Annex K tables.
    fn encoded(w: u16, h: u16) -> (Vec<u8>, Vec<u8>) {
        let gray: Vec<u8> = (0..w as usize * h as usize)
            .map(|i| ((i % w as usize) * 255 / w as usize) as u8)
            .collect();
        let mut out = Vec::new();
        let enc = jpeg_encoder::Encoder::new(&mut out, 95);
        enc.encode(&gray, w, h, jpeg_encoder::ColorType::Luma)
            .unwrap();
        (out, gray)
    }

    /// The same stream with every DHT segment cut out, as UVC cameras send it.
    fn strip_dht(jpeg: &[u8]) -> Vec<u8> {
        let mut out = jpeg[..2].to_vec();
        let mut pos = 2;
        while jpeg[pos + 1] != SOS {
            let len = u16::from_be_bytes([jpeg[pos + 2], jpeg[pos + 3]]) as usize;
            if jpeg[pos + 1] != DHT {
                out.extend_from_slice(&jpeg[pos..pos + 2 + len]);
            }
            pos += 2 + len;
        }
        out.extend_from_slice(&jpeg[pos..]);
        out
    }

    #[test]
    fn the_standard_segment_has_the_annex_k_sizes() {
        assert_eq!(DHT_LEN, 418);
        for (_, bits, values) in TABLES {
            assert_eq!(
                bits.iter().map(|&b| b as usize).sum::<usize>(),
                values.len()
            );
        }
    }

    #[test]
    fn frames_without_huffman_tables_decode_like_complete_ones() {
        let (jpeg, gray) = encoded(64, 48);
        let full = decode_gray(&jpeg, 64, 48).unwrap();
        let bare = strip_dht(&jpeg);
        assert!(bare.len() < jpeg.len() && !bare.windows(2).any(|w| w == [0xFF, DHT]));
        let decoded = decode_gray(&bare, 64, 48).unwrap();
        assert_eq!(decoded, full);
        let worst = gray
            .iter()
            .zip(decoded.pixels())
            .map(|(&a, &b)| a.abs_diff(b))
            .max()
            .unwrap();
        assert!(worst <= 8, "decoded gradient off by {worst}");
        assert!(matches!(
            with_huffman_tables(&jpeg).unwrap(),
            Cow::Borrowed(_)
        ));
    }

    #[test]
    fn colour_frames_decode_to_their_colours() {
        let (w, h) = (32u16, 16u16);
        let rgb: Vec<u8> = (0..w as usize * h as usize)
            .flat_map(|i| {
                if i % 32 < 16 {
                    [200, 40, 40]
                } else {
                    [40, 60, 210]
                }
            })
            .collect();
        let mut out = Vec::new();
        jpeg_encoder::Encoder::new(&mut out, 95)
            .encode(&rgb, w, h, jpeg_encoder::ColorType::Rgb)
            .unwrap();
        let decoded = decode_rgb(&strip_dht(&out), 32, 16).unwrap();
        // Away from the edge between the halves (chroma is subsampled).
        for (x, want) in [(4, [200, 40, 40]), (27, [40, 60, 210])] {
            let p = &decoded.pixels()[3 * (8 * 32 + x)..][..3];
            for c in 0..3 {
                assert!(p[c].abs_diff(want[c]) <= 12, "x {x}: {p:?} vs {want:?}");
            }
        }
        assert!(decode_rgb(&out[..out.len() / 2], 32, 16).is_err());
    }

    #[test]
    fn corrupt_truncated_and_mis_sized_frames_are_errors() {
        let (jpeg, _) = encoded(64, 48);
        let garbage = decode_gray(b"not a jpeg at all", 64, 48).unwrap_err();
        assert!(garbage.to_string().contains("SOI"), "{garbage}");
        let truncated = decode_gray(&jpeg[..jpeg.len() / 2], 64, 48).unwrap_err();
        assert!(matches!(truncated, VisionError::Mjpeg(_)), "{truncated}");
        let header_only = decode_gray(&jpeg[..40], 64, 48).unwrap_err();
        assert!(
            matches!(header_only, VisionError::Mjpeg(_)),
            "{header_only}"
        );
        let size = decode_gray(&jpeg, 640, 480).unwrap_err();
        assert!(size.to_string().contains("expected 640x480"), "{size}");
    }

    #[test]
    fn flipped_bytes_never_panic() {
        let (jpeg, _) = encoded(32, 16);
        let bare = strip_dht(&jpeg);
        for src in [&jpeg, &bare] {
            for i in 0..src.len() {
                let mut bad = src.clone();
                bad[i] ^= 0x5A;
                // Either outcome is fine; what matters is that nothing panics.
                let _ = decode_gray(&bad, 32, 16);
                let _ = decode_gray(&src[..i], 32, 16);
            }
        }
    }
}
