//! The `visroad daemon --sim` binary on the shared model, configured by a
//! three-key file over the embedded default (its own IPC domain, slack for
//! a busy build machine, a start where the model has seen the arm), for the
//! tests whose client is another program.

use std::path::Path;
use std::process::{Child, Command, ExitStatus};
use std::sync::MutexGuard;

use visroad::config::{Config, ConfigSource, Layer, layers};

use super::sim_daemon::{model, one_at_a_time, start_line, unique_prefix, wait_streaming};

pub struct BinDaemon {
    pub cfg: Config,
    child: Child,
    _tmp: tempfile::TempDir,
    _one: MutexGuard<'static, ()>,
}

impl BinDaemon {
    /// Starts it; returns once its cameras stream.
    pub fn start(tag: &str) -> Self {
        Self::start_with(tag, &model().1, &[])
    }

    /// Starts it on `model` with `extra` arguments after `daemon --sim`.
    pub fn start_with(tag: &str, model: &Path, extra: &[&str]) -> Self {
        let one = one_at_a_time();
        let prefix = unique_prefix("vrbin", tag);
        let text = format!(
            "[daemon]\nipc_prefix = \"{prefix}\"\nestimate_stale_s = 2.0\n\n[crs.sim]\n{}\n",
            start_line()
        );
        let layer = Layer {
            source: ConfigSource::Embedded,
            text: text.clone(),
        };
        let cfg = layers::merge(&[layer]).unwrap().config;
        let tmp = tempfile::tempdir().unwrap();
        let file = tmp.path().join("partial.toml");
        std::fs::write(&file, &text).unwrap();
        let child = Command::new(env!("CARGO_BIN_EXE_visroad"))
            .env(layers::SYSTEM_CONFIG_ENV, "")
            .env("XDG_CONFIG_HOME", tmp.path().join("none"))
            .args(["-q", "--config", file.to_str().unwrap(), "daemon", "--sim"])
            .args(["--model", model.to_str().unwrap()])
            .args(extra)
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        wait_streaming(&cfg);
        Self {
            cfg,
            child,
            _tmp: tmp,
            _one: one,
        }
    }

    /// The learned joints it starts the simulated arm at.
    pub fn start_deg(&self) -> Vec<f64> {
        let q = &self.cfg.crs.sim.start_deg;
        self.cfg.arm.learned.iter().map(|&i| q[i]).collect()
    }

    /// SIGTERM, then its exit status.
    pub fn stop(mut self) -> ExitStatus {
        // SAFETY: signalling the child this test started.
        assert_eq!(
            unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) },
            0
        );
        self.child.wait().unwrap()
    }
}

impl Drop for BinDaemon {
    fn drop(&mut self) {
        // A failed test must not leave a daemon behind.
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
