//! `visroad cameras list`: the V4L2 devices of this machine, their stable
//! names and formats, and which configured camera uses which.

use std::path::Path;

use clap::Subcommand;
use visroad_camera::v4l2::{DeviceInfo, list_devices};

use super::Context;

#[derive(Debug, Subcommand)]
pub enum CamerasCommand {
    /// List V4L2 devices with their /dev/v4l/by-id names, formats, sizes and frame rates.
    List,
}

pub fn run(ctx: &Context, cmd: CamerasCommand) -> anyhow::Result<()> {
    match cmd {
        CamerasCommand::List => {
            print!("{}", listing(&list_devices(), &ctx.config));
            Ok(())
        }
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

fn listing(devices: &[DeviceInfo], cfg: &visroad::config::Config) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    if devices.is_empty() {
        out.push_str("no V4L2 devices (nothing matches /dev/video*)\n");
    }
    for d in devices {
        let used: Vec<String> = cfg
            .cameras
            .iter()
            .enumerate()
            .filter(|(_, c)| same_file(Path::new(&c.device), &d.path))
            .map(|(i, c)| format!("cameras[{i}] ({})", c.name))
            .collect();
        write!(out, "{}", d.path.display()).unwrap();
        if !d.card.is_empty() {
            write!(out, "  {} ({}, {})", d.card, d.driver, d.bus).unwrap();
        }
        if !used.is_empty() {
            write!(out, "  <- {}", used.join(", ")).unwrap();
        }
        out.push('\n');
        for link in &d.by_id {
            writeln!(out, "    by-id: {}", link.display()).unwrap();
        }
        if let Some(e) = &d.error {
            writeln!(out, "    {e}").unwrap();
        } else if !d.capture {
            writeln!(out, "    no video capture (a metadata or output node)").unwrap();
        }
        for f in &d.formats {
            writeln!(
                out,
                "    {:<4}  {}: {}",
                f.fourcc,
                f.description,
                f.sizes.join(", ")
            )
            .unwrap();
        }
    }
    for (i, c) in cfg.cameras.iter().enumerate() {
        if !Path::new(&c.device).exists() {
            writeln!(
                out,
                "cameras[{i}] ({}): {} is not present",
                c.name, c.device
            )
            .unwrap();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use visroad_camera::v4l2::FormatInfo;

    use super::*;

    #[test]
    fn lists_devices_formats_and_absent_configured_cameras() {
        let cfg = visroad::config::Config::embedded().unwrap();
        assert!(listing(&[], &cfg).contains("no V4L2 devices"));
        let d = DeviceInfo {
            path: PathBuf::from("/dev/video0"),
            by_id: vec![PathBuf::from("/dev/v4l/by-id/usb-cam-video-index0")],
            card: "HD Webcam".into(),
            driver: "uvcvideo".into(),
            bus: "usb-1".into(),
            capture: true,
            formats: vec![FormatInfo {
                fourcc: "YUYV".into(),
                description: "YUYV 4:2:2".into(),
                sizes: vec!["640x480 (30, 15 fps)".into()],
            }],
            error: None,
        };
        let text = listing(&[d], &cfg);
        assert!(
            text.contains("/dev/video0  HD Webcam (uvcvideo, usb-1)"),
            "{text}"
        );
        assert!(
            text.contains("by-id: /dev/v4l/by-id/usb-cam-video-index0"),
            "{text}"
        );
        assert!(
            text.contains("YUYV  YUYV 4:2:2: 640x480 (30, 15 fps)"),
            "{text}"
        );
        assert!(
            text.contains(&format!(
                "cameras[0] (front): {} is not present",
                cfg.cameras[0].device
            )),
            "{text}"
        );
    }
}
