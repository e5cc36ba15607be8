//! Motion-JPEG frames as UVC cameras send them. UVC lets a camera leave out
//! the Huffman tables (DHT) and rely on the standard ones (ITU-T T.81
//! Annex K.3); strict decoders, browsers among them, reject such frames. So
//! frames get the standard tables inserted before they are stored as JPEG
//! or decoded.

use std::borrow::Cow;

use zune_jpeg::JpegDecoder;
use zune_jpeg::zune_core::bytestream::ZCursor;
use zune_jpeg::zune_core::colorspace::ColorSpace;
use zune_jpeg::zune_core::options::DecoderOptions;

use crate::frame::FrameError;
use crate::gray::GrayImage;

const SOI: u8 = 0xD8;
const SOS: u8 = 0xDA;
const DHT: u8 = 0xC4;

/// Annex K.3 tables: (class << 4 | id, 16 code-length counts, symbols).
const STANDARD_TABLES: [(u8, [u8; 16], &[u8]); 4] = [
    (
        0x00,
        [0, 1, 5, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0],
        &[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11],
    ),
    (
        0x10,
        [0, 2, 1, 3, 3, 2, 4, 3, 5, 5, 4, 4, 0, 0, 1, 0x7d],
        &AC_LUMA,
    ),
    (
        0x01,
        [0, 3, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0],
        &[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11],
    ),
    (
        0x11,
        [0, 2, 1, 2, 4, 4, 3, 4, 7, 5, 4, 4, 0, 1, 2, 0x77],
        &AC_CHROMA,
    ),
];

#[rustfmt::skip]
const AC_LUMA: [u8; 162] = [
    0x01, 0x02, 0x03, 0x00, 0x04, 0x11, 0x05, 0x12, 0x21, 0x31, 0x41, 0x06, 0x13, 0x51, 0x61, 0x07,
    0x22, 0x71, 0x14, 0x32, 0x81, 0x91, 0xa1, 0x08, 0x23, 0x42, 0xb1, 0xc1, 0x15, 0x52, 0xd1, 0xf0,
    0x24, 0x33, 0x62, 0x72, 0x82, 0x09, 0x0a, 0x16, 0x17, 0x18, 0x19, 0x1a, 0x25, 0x26, 0x27, 0x28,
    0x29, 0x2a, 0x34, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3a, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48, 0x49,
    0x4a, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5a, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68, 0x69,
    0x6a, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7a, 0x83, 0x84, 0x85, 0x86, 0x87, 0x88, 0x89,
    0x8a, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9a, 0xa2, 0xa3, 0xa4, 0xa5, 0xa6, 0xa7,
    0xa8, 0xa9, 0xaa, 0xb2, 0xb3, 0xb4, 0xb5, 0xb6, 0xb7, 0xb8, 0xb9, 0xba, 0xc2, 0xc3, 0xc4, 0xc5,
    0xc6, 0xc7, 0xc8, 0xc9, 0xca, 0xd2, 0xd3, 0xd4, 0xd5, 0xd6, 0xd7, 0xd8, 0xd9, 0xda, 0xe1, 0xe2,
    0xe3, 0xe4, 0xe5, 0xe6, 0xe7, 0xe8, 0xe9, 0xea, 0xf1, 0xf2, 0xf3, 0xf4, 0xf5, 0xf6, 0xf7, 0xf8,
    0xf9, 0xfa,
];

#[rustfmt::skip]
const AC_CHROMA: [u8; 162] = [
    0x00, 0x01, 0x02, 0x03, 0x11, 0x04, 0x05, 0x21, 0x31, 0x06, 0x12, 0x41, 0x51, 0x07, 0x61, 0x71,
    0x13, 0x22, 0x32, 0x81, 0x08, 0x14, 0x42, 0x91, 0xa1, 0xb1, 0xc1, 0x09, 0x23, 0x33, 0x52, 0xf0,
    0x15, 0x62, 0x72, 0xd1, 0x0a, 0x16, 0x24, 0x34, 0xe1, 0x25, 0xf1, 0x17, 0x18, 0x19, 0x1a, 0x26,
    0x27, 0x28, 0x29, 0x2a, 0x35, 0x36, 0x37, 0x38, 0x39, 0x3a, 0x43, 0x44, 0x45, 0x46, 0x47, 0x48,
    0x49, 0x4a, 0x53, 0x54, 0x55, 0x56, 0x57, 0x58, 0x59, 0x5a, 0x63, 0x64, 0x65, 0x66, 0x67, 0x68,
    0x69, 0x6a, 0x73, 0x74, 0x75, 0x76, 0x77, 0x78, 0x79, 0x7a, 0x82, 0x83, 0x84, 0x85, 0x86, 0x87,
    0x88, 0x89, 0x8a, 0x92, 0x93, 0x94, 0x95, 0x96, 0x97, 0x98, 0x99, 0x9a, 0xa2, 0xa3, 0xa4, 0xa5,
    0xa6, 0xa7, 0xa8, 0xa9, 0xaa, 0xb2, 0xb3, 0xb4, 0xb5, 0xb6, 0xb7, 0xb8, 0xb9, 0xba, 0xc2, 0xc3,
    0xc4, 0xc5, 0xc6, 0xc7, 0xc8, 0xc9, 0xca, 0xd2, 0xd3, 0xd4, 0xd5, 0xd6, 0xd7, 0xd8, 0xd9, 0xda,
    0xe2, 0xe3, 0xe4, 0xe5, 0xe6, 0xe7, 0xe8, 0xe9, 0xea, 0xf2, 0xf3, 0xf4, 0xf5, 0xf6, 0xf7, 0xf8,
    0xf9, 0xfa,
];

fn malformed(message: String) -> FrameError {
    FrameError::Decode {
        what: "MJPEG frame",
        message,
    }
}

/// The standard DHT segment, marker included.
fn standard_dht() -> Vec<u8> {
    let body: usize = STANDARD_TABLES.iter().map(|(_, _, v)| 17 + v.len()).sum();
    let mut seg = Vec::with_capacity(body + 4);
    seg.extend_from_slice(&[0xFF, DHT]);
    seg.extend_from_slice(&((body + 2) as u16).to_be_bytes());
    for (class_id, counts, symbols) in STANDARD_TABLES {
        seg.push(class_id);
        seg.extend_from_slice(&counts);
        seg.extend_from_slice(symbols);
    }
    seg
}

/// Walks the header segments of `jpeg` up to the scan, calling `visit`
/// with each marker and the segment's byte offset until it returns a value.
fn walk<T>(jpeg: &[u8], mut visit: impl FnMut(u8, usize) -> Option<T>) -> Result<T, FrameError> {
    if jpeg.len() < 4 || jpeg[0] != 0xFF || jpeg[1] != SOI {
        return Err(malformed("does not start with a JPEG SOI marker".into()));
    }
    let mut pos = 2;
    loop {
        // Markers may be preceded by any number of 0xFF fill bytes.
        while jpeg.get(pos) == Some(&0xFF) && jpeg.get(pos + 1) == Some(&0xFF) {
            pos += 1;
        }
        let (Some(&0xFF), Some(&marker)) = (jpeg.get(pos), jpeg.get(pos + 1)) else {
            return Err(malformed(format!(
                "no marker at byte {pos} before the scan"
            )));
        };
        if let Some(found) = visit(marker, pos) {
            return Ok(found);
        }
        if marker == SOS {
            return Err(malformed(
                "the scan starts before the expected header".into(),
            ));
        }
        let Some(len) = jpeg.get(pos + 2..pos + 4) else {
            return Err(malformed(format!("segment at byte {pos} is cut off")));
        };
        let len = u16::from_be_bytes([len[0], len[1]]) as usize;
        if len < 2 {
            return Err(malformed(format!("segment at byte {pos} has length {len}")));
        }
        pos += 2 + len;
    }
}

/// `jpeg` with the standard Huffman tables inserted before the scan when it
/// has none of its own; unchanged (borrowed) when it has them.
pub fn with_huffman_tables(jpeg: &[u8]) -> Result<Cow<'_, [u8]>, FrameError> {
    walk(jpeg, |marker, pos| match marker {
        DHT => Some(Cow::Borrowed(jpeg)),
        SOS => {
            let mut out = Vec::with_capacity(jpeg.len() + 432);
            out.extend_from_slice(&jpeg[..pos]);
            out.extend_from_slice(&standard_dht());
            out.extend_from_slice(&jpeg[pos..]);
            Some(Cow::Owned(out))
        }
        _ => None,
    })
}

/// Width and height from the frame header (SOF) of `jpeg`.
pub fn dimensions(jpeg: &[u8]) -> Result<(u32, u32), FrameError> {
    let sof = walk(jpeg, |marker, pos| {
        // SOF0..SOF15, except DHT (C4), JPG (C8) and DAC (CC).
        ((0xC0..=0xCF).contains(&marker) && ![0xC4, 0xC8, 0xCC].contains(&marker)).then_some(pos)
    })?;
    match jpeg.get(sof + 5..sof + 9) {
        Some(b) => Ok((
            u32::from(u16::from_be_bytes([b[2], b[3]])),
            u32::from(u16::from_be_bytes([b[0], b[1]])),
        )),
        None => Err(malformed(format!("frame header at byte {sof} is cut off"))),
    }
}

/// Decodes a (possibly table-less) JPEG to gray, checking its size.
pub fn decode_gray(jpeg: &[u8], width: u32, height: u32) -> Result<GrayImage, FrameError> {
    let jpeg = with_huffman_tables(jpeg)?;
    let options = DecoderOptions::default().jpeg_set_out_colorspace(ColorSpace::Luma);
    let mut decoder = JpegDecoder::new_with_options(ZCursor::new(jpeg.as_ref()), options);
    let pixels = decoder.decode().map_err(|e| malformed(e.to_string()))?;
    let info = decoder
        .info()
        .ok_or_else(|| malformed("no image header".into()))?;
    let (w, h) = (u32::from(info.width), u32::from(info.height));
    if (w, h) != (width, height) {
        return Err(FrameError::Size {
            expected_w: width,
            expected_h: height,
            actual_w: w,
            actual_h: h,
        });
    }
    GrayImage::from_vec(w, h, pixels)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A colour test image: gradients in all three channels, so both the
    /// luma and the chroma tables carry many symbols.
    fn encoded(width: u16, height: u16) -> Vec<u8> {
        let mut rgb = Vec::with_capacity(width as usize * height as usize * 3);
        for y in 0..height {
            for x in 0..width {
                rgb.extend_from_slice(&[
                    (x * 255 / width) as u8,
                    (y * 255 / height) as u8,
                    ((x ^ y) & 0xFF) as u8,
                ]);
            }
        }
        let mut out = Vec::new();
        jpeg_encoder::Encoder::new(&mut out, 90)
            .encode(&rgb, width, height, jpeg_encoder::ColorType::Rgb)
            .unwrap();
        out
    }

    /// Removes every DHT segment, as a UVC camera sends its frames.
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
    fn standard_ac_tables_hold_every_run_size_symbol_once() {
        for table in [&AC_LUMA, &AC_CHROMA] {
            let mut expected: Vec<u8> = (0..16u8)
                .flat_map(|run| (1..=10u8).map(move |size| run << 4 | size))
                .chain([0x00, 0xF0])
                .collect();
            let mut got = table.to_vec();
            expected.sort_unstable();
            got.sort_unstable();
            assert_eq!(got, expected);
        }
        for (_, counts, symbols) in STANDARD_TABLES {
            assert_eq!(
                counts.iter().map(|&c| c as usize).sum::<usize>(),
                symbols.len()
            );
        }
    }

    #[test]
    fn a_frame_without_tables_decodes_like_the_original() {
        let full = encoded(64, 48);
        let bare = strip_dht(&full);
        assert!(bare.len() < full.len());
        assert!(decode_gray(&bare, 64, 48).is_ok());
        let repaired = with_huffman_tables(&bare).unwrap();
        assert!(matches!(repaired, Cow::Owned(_)));
        assert_eq!(
            decode_gray(&repaired, 64, 48).unwrap(),
            decode_gray(&full, 64, 48).unwrap()
        );
        assert!(matches!(
            with_huffman_tables(&full).unwrap(),
            Cow::Borrowed(_)
        ));
    }

    #[test]
    fn bad_frames_are_errors_not_panics() {
        let full = encoded(32, 16);
        assert!(with_huffman_tables(b"\xFF\xD8").is_err());
        assert!(with_huffman_tables(b"not a jpeg").is_err());
        assert!(with_huffman_tables(&full[..20]).is_err());
        assert!(dimensions(&full[..30]).is_err());
        let e = decode_gray(&full, 64, 48).unwrap_err().to_string();
        assert!(e.contains("32x16") && e.contains("64x48"), "{e}");
    }
}
