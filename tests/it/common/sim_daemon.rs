//! A daemon in sim mode inside the test process, for the tests that drive
//! it over IPC: a unique iceoryx2 prefix per test, a configuration with
//! the test's edits, a model trained once and shared, one daemon at a time
//! (the machine renders, estimates and paces the serial line for it in
//! real time), and helpers to send goals and follow their responses.

use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard, OnceLock};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad::config::{Config, ConfigSource, DEFAULT_TOML};
use visroad::daemon::client::{GoalStream, IpcClient, joint_goal};
use visroad::daemon::notify::Notifier;
use visroad::daemon::run::{Daemon, Signals, load_model};
use visroad::dataset::Dataset;
use visroad::rig::Rig;
use visroad_crs::sim::SimHandle;
use visroad_ipc::{GoalEvent, GoalResponse, StatusMsg};

use super::{remove_at_exit, trained_model};

/// An iceoryx2 prefix no other test or process uses.
pub fn unique_prefix(kind: &str, tag: &str) -> String {
    format!("{kind}_{tag}_{}_", std::process::id())
}

/// Where [`model`] is, for a copy of this test binary that runs a test in
/// another process (the ROS 2 test's, inside a network namespace): it uses
/// this one's model instead of training its own, which took 90 s.
pub const SHARED_MODEL_ENV: &str = "VISROAD_TEST_SHARED_MODEL";

/// A model trained on a simulated sequence, shared by the tests: its folder
/// (the data set in `ds`) and the model file.
pub fn model() -> &'static (PathBuf, PathBuf) {
    static MODEL: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    MODEL.get_or_init(|| {
        if let Some(dir) = std::env::var_os(SHARED_MODEL_ENV) {
            let dir = PathBuf::from(dir);
            let m = dir.join("m.vrm");
            return (dir, m);
        }
        let (tmp, m, _) = trained_model(1500, &[]);
        (remove_at_exit(tmp), m)
    })
}

/// The learned joints of every pair of the shared model's dataset, read
/// once: opening the dataset checks each of its frames, which under a
/// loaded machine takes seconds, too long between goals meant to come in
/// a burst.
pub fn training_angles() -> &'static [Vec<f64>] {
    static ANGLES: OnceLock<Vec<Vec<f64>>> = OnceLock::new();
    ANGLES.get_or_init(|| {
        let cfg = Config::embedded().unwrap();
        let ds = Dataset::open(&model().0.join("ds"), &cfg).unwrap();
        (0..ds.len()).map(|k| ds.angles(k).to_vec()).collect()
    })
}

/// `crs.sim.start_deg` at the first pose of the shared model's dataset.
///
/// A synthetic tour starts at a random configuration, and a few hundred pairs cover
/// the neighbourhood of the READY pose too thinly for the lab scene: there
/// the model is off by several degrees with a small σ, and supervision
/// rightly halts the first move as `Diverged`. A real dataset is collected
/// from the arm's home position, so the tests start the arm where the
/// model has seen it.
pub fn start_line() -> &'static str {
    static LINE: OnceLock<String> = OnceLock::new();
    LINE.get_or_init(|| {
        let cfg = Config::embedded().unwrap();
        let q = cfg.arm.full_joints(&training_angles()[0]);
        let list: Vec<String> = q.iter().map(|v| format!("{v:?}")).collect();
        format!("start_deg = [{}]", list.join(", "))
    })
}

/// One daemon at a time.
pub fn one_at_a_time() -> MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

/// The embedded configuration with a prefix of its own and `edits`
/// (`(old line, new line)`, each must be found), as a `Config` and as text.
pub fn config(tag: &str, edits: &[(&str, &str)]) -> (Config, String) {
    let prefix = unique_prefix("vrsim", tag);
    // The build machine is shared, so the estimator may be starved for a
    // moment; staleness is not what these tests check, so it gets slack.
    let mut all = vec![
        (
            "ipc_prefix = \"visroad_\"",
            format!("ipc_prefix = \"{prefix}\""),
        ),
        (
            "estimate_stale_s = 0.5",
            "estimate_stale_s = 2.0".to_string(),
        ),
        (
            "start_deg = [0.0, 0.0, 0.0, 0.0, 30.0, 0.0]",
            start_line().to_string(),
        ),
    ];
    all.extend(edits.iter().map(|(a, b)| (*a, b.to_string())));
    let mut text = DEFAULT_TOML.to_string();
    for (old, new) in &all {
        assert!(text.contains(old), "the embedded config has `{old}`");
        text = text.replace(old, new);
    }
    (
        Config::from_toml(&text, ConfigSource::Embedded).unwrap(),
        text,
    )
}

/// `text` as a config file the binary's `--config` can read.
pub fn config_file(text: &str) -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("visroad.toml");
    std::fs::write(&path, text).unwrap();
    (tmp, path)
}

/// A running daemon in sim mode and a client in its domain.
pub struct SimDaemon {
    pub cfg: Config,
    pub text: String,
    pub daemon: Daemon,
    pub client: IpcClient,
    _one: MutexGuard<'static, ()>,
}

impl SimDaemon {
    /// Starts a daemon with `edits` to the configuration; returns once its
    /// cameras stream (it refuses goals before that).
    pub fn start(tag: &str, edits: &[(&str, &str)]) -> Self {
        Self::start_timed(tag, edits).0
    }

    /// [`SimDaemon::start`], and the instant just before the daemon was
    /// started (after the wait for the one-daemon lock and the model's
    /// load): its simulated cameras' frame clock starts after it.
    pub fn start_timed(tag: &str, edits: &[(&str, &str)]) -> (Self, Instant) {
        let one = one_at_a_time();
        let (cfg, text) = config(tag, edits);
        let planning = load_model(&model().1).unwrap();
        let started = Instant::now();
        let daemon = Daemon::start(
            &cfg,
            planning,
            || Rig::sim(&cfg, None),
            Notifier::from_env(),
            Signals::Ignore,
            None,
        )
        .unwrap();
        wait_streaming(&cfg);
        let client = IpcClient::connect(&cfg.daemon.ipc_prefix).unwrap();
        let d = Self {
            cfg,
            text,
            daemon,
            client,
            _one: one,
        };
        (d, started)
    }

    pub fn sim(&self) -> SimHandle {
        self.daemon.sim().unwrap().clone()
    }

    /// Sends joint goal `id` (learned joints).
    pub fn goal(&self, id: u64, q: &[f64]) -> GoalStream {
        self.client
            .send_goal(joint_goal(id, q), &[])
            .unwrap()
            .expect("a daemon")
    }

    /// The learned joints of the simulated arm now.
    pub fn at(&self) -> Vec<f64> {
        learned(&self.cfg, &self.sim().joints_deg())
    }

    /// A configuration of the training sequence far from where the arm is.
    pub fn far_goal(&self) -> Vec<f64> {
        let at = self.at();
        training_angles()
            .iter()
            .cloned()
            .max_by(|a, b| {
                let d = |q: &[f64]| q.iter().zip(&at).map(|(x, y)| (x - y).abs()).sum::<f64>();
                d(a).total_cmp(&d(b))
            })
            .unwrap()
    }

    /// A configuration between two samples of the training sequence.
    pub fn unseen(&self, seed: u64) -> Vec<f64> {
        unseen_configuration(&self.cfg, seed)
    }

    /// The first status message within `timeout` that `pred` accepts
    /// (panics naming `what` otherwise).
    pub fn wait_status(
        &self,
        what: &str,
        timeout: Duration,
        pred: impl Fn(&StatusMsg) -> bool,
    ) -> StatusMsg {
        let status = self.client.status().unwrap();
        let deadline = Instant::now() + timeout;
        loop {
            while let Some(s) = status.receive().unwrap() {
                if pred(&s) {
                    return *s;
                }
            }
            assert!(
                Instant::now() < deadline,
                "no status within {timeout:?} with {what}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

/// Returns once the daemon in `cfg`'s domain reports its cameras streaming.
pub fn wait_streaming(cfg: &Config) {
    let client = IpcClient::connect(&cfg.daemon.ipc_prefix).unwrap();
    let status = client.status().unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        while let Some(s) = status.receive().unwrap() {
            if s.camera_state == visroad_ipc::CameraState::Streaming as u32 {
                return;
            }
        }
        assert!(Instant::now() < deadline, "the cameras never streamed");
        std::thread::sleep(Duration::from_millis(20));
    }
}

pub fn learned(cfg: &Config, q: &[f64]) -> Vec<f64> {
    cfg.arm.learned.iter().map(|&i| q[i]).collect()
}

/// Whether `r` ends its goal's stream.
pub fn is_last(r: &GoalResponse) -> bool {
    matches!(
        GoalEvent::try_from(r.event),
        Ok(GoalEvent::Rejected | GoalEvent::Done | GoalEvent::Aborted)
    )
}

/// Every response until the goal's last (Rejected, Done or Aborted).
pub fn follow(stream: &GoalStream) -> Vec<GoalResponse> {
    let mut out = Vec::new();
    loop {
        let r = stream
            .next(Duration::from_secs(60))
            .unwrap()
            .expect("a response within 60 s");
        out.push(r);
        if is_last(&r) {
            return out;
        }
    }
}

pub fn events(rs: &[GoalResponse]) -> Vec<GoalEvent> {
    rs.iter()
        .map(|r| GoalEvent::try_from(r.event).unwrap())
        .collect()
}

/// A configuration on the training sequence between two of its samples:
/// not a training configuration, inside what the model has seen.
pub fn unseen_configuration(cfg: &Config, seed: u64) -> Vec<f64> {
    let angles = training_angles();
    assert_eq!(
        angles[0].len(),
        cfg.n_learned(),
        "the shared model's joints"
    );
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let k = rng.random_range(50..angles.len() - 1);
    let f: f64 = rng.random_range(0.25..0.75);
    let (a, b) = (&angles[k], &angles[k + 1]);
    a.iter().zip(b).map(|(x, y)| x + f * (y - x)).collect()
}

/// Returns once the simulated arm has left where it stands.
pub fn wait_until_moving(sim: &SimHandle) {
    let start = sim.joints_deg();
    let deadline = Instant::now() + Duration::from_secs(20);
    while sim.joints_deg() == start {
        assert!(Instant::now() < deadline, "the arm never moved");
        std::thread::sleep(Duration::from_millis(2));
    }
}
