//! `--cam0`, `--cam1` and `--port`: the devices a command opens, from the
//! config unless given, overridden the same way by every command that
//! opens hardware (`arm` takes the port alone, `record` and `collect` all three).

use std::path::PathBuf;

use clap::Args;

use visroad::config::Config;

/// Device overrides, flattened into each command that opens cameras.
#[derive(Debug, Clone, Default, Args)]
pub struct DeviceArgs {
    /// V4L2 device of camera 0 [default: cameras[0].device from the config].
    #[arg(long, value_name = "PATH")]
    pub cam0: Option<PathBuf>,
    /// V4L2 device of camera 1 [default: cameras[1].device from the config].
    #[arg(long, value_name = "PATH")]
    pub cam1: Option<PathBuf>,
    #[command(flatten)]
    pub port: PortArg,
}

/// The serial port override, flattened into each command that opens the controller.
#[derive(Debug, Clone, Default, Args)]
pub struct PortArg {
    /// Serial port of the CRS controller, e.g. /dev/serial/by-id/... or a
    /// /dev/pts/N from `visroad sim controller` [default: serial.port from the config].
    #[arg(long, global = true, value_name = "PATH")]
    pub port: Option<PathBuf>,
}

impl DeviceArgs {
    /// `cfg` with the given devices in place of the configured ones.
    pub fn apply(&self, cfg: &Config) -> Config {
        let mut cfg = self.port.apply(cfg);
        for (cam, path) in [&self.cam0, &self.cam1].into_iter().enumerate() {
            if let Some(p) = path {
                cfg.cameras[cam].device = p.display().to_string();
            }
        }
        cfg
    }
}

impl PortArg {
    /// `cfg` with the given port in place of the configured one.
    pub fn apply(&self, cfg: &Config) -> Config {
        let mut cfg = cfg.clone();
        if let Some(p) = &self.port {
            cfg.serial.port = p.display().to_string();
        }
        cfg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn given_devices_replace_the_configured_ones_and_only_those() {
        let cfg = Config::embedded().unwrap();
        let args = DeviceArgs {
            cam1: Some("/dev/video7".into()),
            port: PortArg {
                port: Some("/dev/ttyUSB3".into()),
            },
            ..Default::default()
        };
        let out = args.apply(&cfg);
        assert_eq!(out.cameras[0].device, cfg.cameras[0].device);
        assert_eq!(out.cameras[1].device, "/dev/video7");
        assert_eq!(out.serial.port, "/dev/ttyUSB3");
        assert_eq!(
            DeviceArgs::default().apply(&cfg).serial.port,
            cfg.serial.port
        );
        assert_eq!(
            args.port.apply(&cfg).cameras[1].device,
            cfg.cameras[1].device
        );
    }
}
