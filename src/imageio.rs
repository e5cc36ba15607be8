//! PNG reading and writing of 8-bit images. Colour PNGs are read as gray
//! (ITU-R BT.601 luma), the way the vision front end consumes every camera.

use std::fs::File;
use std::io::{BufReader, BufWriter};
use std::path::{Path, PathBuf};

use visroad_camera::GrayImage;

/// A PNG that could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a readable PNG: {message}")]
    Decode { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Unsupported { path: PathBuf, message: String },
    #[error("{path}: cannot encode PNG: {message}")]
    Encode { path: PathBuf, message: String },
}

fn open(path: &Path) -> Result<png::Reader<BufReader<File>>, ImageError> {
    let file = File::open(path).map_err(|source| ImageError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut decoder = png::Decoder::new(BufReader::new(file));
    decoder.set_transformations(png::Transformations::EXPAND);
    decoder.read_info().map_err(|e| ImageError::Decode {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// Width and height from the PNG header, without decoding pixels.
pub fn png_size(path: &Path) -> Result<(u32, u32), ImageError> {
    let reader = open(path)?;
    let info = reader.info();
    Ok((info.width, info.height))
}

/// Reads an 8-bit gray, gray+alpha, RGB or RGBA PNG as gray.
pub fn read_gray(path: &Path) -> Result<GrayImage, ImageError> {
    let mut reader = open(path)?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| ImageError::Decode {
            path: path.to_path_buf(),
            message: "image too large".into(),
        })?;
    let mut buf = vec![0; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| ImageError::Decode {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    if info.bit_depth != png::BitDepth::Eight {
        return Err(ImageError::Unsupported {
            path: path.to_path_buf(),
            message: format!("{:?}-bit PNG; expected 8-bit gray or RGB", info.bit_depth),
        });
    }
    buf.truncate(info.buffer_size());
    let gray: Vec<u8> = match info.color_type {
        png::ColorType::Grayscale => buf,
        png::ColorType::GrayscaleAlpha => buf.chunks_exact(2).map(|p| p[0]).collect(),
        png::ColorType::Rgb => buf
            .chunks_exact(3)
            .map(|p| luma(p[0], p[1], p[2]))
            .collect(),
        png::ColorType::Rgba => buf
            .chunks_exact(4)
            .map(|p| luma(p[0], p[1], p[2]))
            .collect(),
        png::ColorType::Indexed => {
            return Err(ImageError::Unsupported {
                path: path.to_path_buf(),
                message: "indexed PNG was not expanded".into(),
            });
        }
    };
    GrayImage::from_vec(info.width, info.height, gray).map_err(|e| ImageError::Decode {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// BT.601 luma in integer arithmetic (weights 77/150/29 of 256).
pub fn luma(r: u8, g: u8, b: u8) -> u8 {
    ((77 * r as u32 + 150 * g as u32 + 29 * b as u32 + 128) >> 8) as u8
}

/// Writes an 8-bit gray PNG (fast compression: datasets are large).
pub fn write_gray(path: &Path, img: &GrayImage) -> Result<(), ImageError> {
    let io_err = |source| ImageError::Io {
        path: path.to_path_buf(),
        source,
    };
    let enc_err = |e: png::EncodingError| ImageError::Encode {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let file = File::create(path).map_err(io_err)?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), img.width(), img.height());
    encoder.set_color(png::ColorType::Grayscale);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    let mut writer = encoder.write_header().map_err(enc_err)?;
    writer.write_image_data(img.pixels()).map_err(enc_err)?;
    writer.finish().map_err(enc_err)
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
        assert_eq!(png_size(&path).unwrap(), (5, 3));
        assert_eq!(read_gray(&path).unwrap(), img);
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
    fn luma_of_pure_colours() {
        assert_eq!(luma(255, 255, 255), 255);
        assert_eq!(luma(0, 0, 0), 0);
        assert_eq!(luma(255, 0, 0), 77);
    }
}
