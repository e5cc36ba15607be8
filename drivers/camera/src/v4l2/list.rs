//! `visroad cameras list`: every V4L2 node, its stable by-id names, what it
//! is, and the formats, sizes and frame rates it offers.

use std::path::{Path, PathBuf};

use v4l::capability::Flags;
use v4l::frameinterval::FrameIntervalEnum;
use v4l::framesize::FrameSizeEnum;
use v4l::prelude::*;
use v4l::video::Capture;

/// One `/dev/videoN` node.
#[derive(Debug, Clone)]
pub struct DeviceInfo {
    pub path: PathBuf,
    /// `/dev/v4l/by-id/...` links that point at this node.
    pub by_id: Vec<PathBuf>,
    pub card: String,
    pub driver: String,
    pub bus: String,
    /// Whether the node captures video (UVC cameras also expose metadata nodes).
    pub capture: bool,
    pub formats: Vec<FormatInfo>,
    /// Why the node could not be queried, if it could not.
    pub error: Option<String>,
}

/// One pixel format a device offers.
#[derive(Debug, Clone)]
pub struct FormatInfo {
    pub fourcc: String,
    pub description: String,
    /// `640x480 (30, 15 fps)` per frame size.
    pub sizes: Vec<String>,
}

/// Lists the V4L2 devices of this machine.
pub fn list_devices() -> Vec<DeviceInfo> {
    list_devices_in(Path::new("/dev"), Path::new("/dev/v4l/by-id"))
}

/// Lists `video<N>` nodes in `dev_dir`, naming them by the links in `by_id_dir`.
pub fn list_devices_in(dev_dir: &Path, by_id_dir: &Path) -> Vec<DeviceInfo> {
    let mut nodes: Vec<(u32, PathBuf)> = std::fs::read_dir(dev_dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name();
            let n = name.to_str()?.strip_prefix("video")?.parse().ok()?;
            Some((n, e.path()))
        })
        .collect();
    nodes.sort();
    let links: Vec<(PathBuf, PathBuf)> = std::fs::read_dir(by_id_dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| Some((std::fs::canonicalize(e.path()).ok()?, e.path())))
        .collect();
    nodes
        .into_iter()
        .map(|(_, path)| {
            let canonical = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
            let mut by_id: Vec<PathBuf> = links
                .iter()
                .filter(|(target, _)| *target == canonical)
                .map(|(_, link)| link.clone())
                .collect();
            by_id.sort();
            describe(path, by_id)
        })
        .collect()
}

fn describe(path: PathBuf, by_id: Vec<PathBuf>) -> DeviceInfo {
    let mut info = DeviceInfo {
        path,
        by_id,
        card: String::new(),
        driver: String::new(),
        bus: String::new(),
        capture: false,
        formats: Vec::new(),
        error: None,
    };
    let dev = match Device::with_path(&info.path) {
        Ok(d) => d,
        Err(e) => {
            info.error = Some(format!("cannot open: {e}"));
            return info;
        }
    };
    match dev.query_caps() {
        Ok(caps) => {
            info.card = caps.card;
            info.driver = caps.driver;
            info.bus = caps.bus;
            info.capture = caps.capabilities.contains(Flags::VIDEO_CAPTURE)
                && caps.capabilities.contains(Flags::STREAMING);
        }
        Err(e) => {
            info.error = Some(format!("VIDIOC_QUERYCAP: {e}"));
            return info;
        }
    }
    if !info.capture {
        return info;
    }
    match dev.enum_formats() {
        Ok(formats) => {
            info.formats = formats
                .into_iter()
                .map(|f| FormatInfo {
                    fourcc: f.fourcc.str().unwrap_or("????").to_string(),
                    description: f.description,
                    sizes: sizes(&dev, f.fourcc),
                })
                .collect();
        }
        Err(e) => info.error = Some(format!("VIDIOC_ENUM_FMT: {e}")),
    }
    info
}

fn sizes(dev: &Device, fourcc: v4l::FourCC) -> Vec<String> {
    let Ok(sizes) = dev.enum_framesizes(fourcc) else {
        return Vec::new();
    };
    sizes
        .into_iter()
        .map(|s| match s.size {
            FrameSizeEnum::Discrete(d) => {
                format!(
                    "{}x{}{}",
                    d.width,
                    d.height,
                    rates(dev, fourcc, d.width, d.height)
                )
            }
            FrameSizeEnum::Stepwise(s) => format!(
                "{}x{} to {}x{} in steps of {}x{}",
                s.min_width, s.min_height, s.max_width, s.max_height, s.step_width, s.step_height
            ),
        })
        .collect()
}

fn rates(dev: &Device, fourcc: v4l::FourCC, width: u32, height: u32) -> String {
    let Ok(intervals) = dev.enum_frameintervals(fourcc, width, height) else {
        return String::new();
    };
    let fps = |f: v4l::Fraction| {
        if f.numerator == 0 {
            "?".to_string()
        } else {
            let v = f64::from(f.denominator) / f64::from(f.numerator);
            format!("{v:.4}")
                .trim_end_matches('0')
                .trim_end_matches('.')
                .to_string()
        }
    };
    let list: Vec<String> = intervals
        .into_iter()
        .map(|i| match i.interval {
            FrameIntervalEnum::Discrete(f) => fps(f),
            FrameIntervalEnum::Stepwise(s) => format!("{}..{}", fps(s.max), fps(s.min)),
        })
        .collect();
    if list.is_empty() {
        String::new()
    } else {
        format!(" ({} fps)", list.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_empty_dev_folder_lists_nothing() {
        let tmp = std::env::temp_dir().join(format!("visroad-list-{}", std::process::id()));
        std::fs::create_dir_all(&tmp).unwrap();
        assert!(list_devices_in(&tmp, &tmp.join("by-id")).is_empty());
        // A node that is no device is listed with the reason, not a panic.
        std::fs::write(tmp.join("video3"), b"").unwrap();
        std::fs::write(tmp.join("videodev"), b"").unwrap();
        let found = list_devices_in(&tmp, &tmp.join("by-id"));
        assert_eq!(found.len(), 1);
        assert!(found[0].error.is_some() && !found[0].capture);
        std::fs::remove_dir_all(&tmp).unwrap();
    }
}
