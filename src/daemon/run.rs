//! Starting and stopping the daemon: the threads (IPC, serial, estimator,
//! and the control plane's tokio runtime), the bounded channels between
//! them, and an orderly end: the control plane halts the arm and answers
//! the goal in flight, then every thread is stopped and joined.

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, sync_channel};
use std::thread::JoinHandle;
use std::time::Duration;

use anyhow::Context as _;
use tokio::sync::{mpsc, oneshot};
use visroad_crs::sim::SimHandle;
use visroad_ipc::GoalLimits;

use super::control::{Control, Links};
use super::control_core::{ControlSettings, ExitReason};
use super::estimator::{self, Estimator};
use super::goal_input::RoadmapPlanner;
use super::goal_worker::GoalWorker;
use super::halt_gate::{HaltGate, HaltRecord};
use super::health::Health;
use super::ipc_server::{self, IpcSettings};
use super::live::LiveView;
use super::notify::Notifier;
use super::recorder::Recording;
use super::ros2::Ros2Bridge;
use super::serial::{self, SerialSettings};
use super::taps::Taps;
use crate::bundle::{Planning, load};
use crate::config::Config;
use crate::learn::gating::Rule;
use crate::rig::Rig;
use crate::rig::crs::execution_model;

/// Largest MJPEG goal image accepted.
const MAX_COMPRESSED_GOAL: usize = 8 << 20;
/// Queue lengths of the channels.
const QUEUE: usize = 64;

/// What ends the control plane besides [`Daemon::shutdown`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signals {
    /// SIGTERM and SIGINT stop the daemon (the command line).
    Handle,
    /// Leave signals alone (a daemon inside a test process).
    Ignore,
}

/// A running daemon.
pub struct Daemon {
    stop: Arc<AtomicBool>,
    shutdown: Option<oneshot::Sender<()>>,
    control: Option<JoinHandle<Result<(), ExitReason>>>,
    gate: HaltGate,
    health: Health,
    heartbeat_max_age: Duration,
    threads: Vec<JoinHandle<()>>,
    sim: Option<SimHandle>,
    /// Kept alive as long as the daemon: the simulated controller's thread.
    _rig_sim: Option<visroad_crs::sim::SimController>,
    recorder: Option<JoinHandle<()>>,
    /// Dropped after every thread that feeds it.
    live: Option<LiveView>,
    /// The same.
    ros2: Option<Ros2Bridge>,
}

/// A model file loaded for the daemon: model, stored configuration, roadmap.
pub fn load_model(path: &Path) -> anyhow::Result<Planning> {
    load(path).with_context(|| format!("loading model {}", path.display()))
}

impl Daemon {
    /// Starts every thread; returns once clients can connect. The IPC
    /// ports come first and `open_rig` runs only once they exist, so a
    /// daemon that cannot serve (another one holds this IPC domain) fails
    /// before it touches the arm or the cameras.
    pub fn start(
        cfg: &Config,
        planning: Planning,
        open_rig: impl FnOnce() -> anyhow::Result<Rig>,
        notifier: Notifier,
        signals: Signals,
        recording: Option<Recording>,
    ) -> anyhow::Result<Self> {
        let planning = Arc::new(planning);
        let model_cfg = &planning.model_cfg;
        if model_cfg.arm.learned != cfg.arm.learned {
            anyhow::bail!(
                "the model learns joints {:?} but the configuration {:?}",
                model_cfg.arm.learned,
                cfg.arm.learned
            );
        }
        let cam = &model_cfg.cameras[0];
        let limits = GoalLimits {
            n_joints: cfg.n_learned(),
            width: cam.width,
            height: cam.height,
            max_compressed_len: MAX_COMPRESSED_GOAL,
        };
        // Before anything else: a port in use fails the start at once.
        let (live, live_feed) = if cfg.live.enabled() {
            let (view, feed) = LiveView::start(cfg, &planning.roadmap).context(
                "starting the live view on `live.address` (under the systemd unit it needs \
                 the drop-in live-view.conf: docs/live-view.md)",
            )?;
            (Some(view), Some(feed))
        } else {
            (None, None)
        };
        let stop = Arc::new(AtomicBool::new(false));
        let mut health = Health::new();
        let mut threads = Vec::new();

        let (to_control, from_ipc_std) = sync_channel(QUEUE);
        let (to_ipc, from_control) = sync_channel(QUEUE);
        let (ready_tx, ready_rx) = sync_channel(1);
        let settings = IpcSettings {
            prefix: cfg.daemon.ipc_prefix.clone(),
            limits,
        };
        let hb = health.register("ipc");
        let s = stop.clone();
        threads.push(spawn("ipc", move || {
            ipc_server::run(settings, to_control, from_control, s, hb, ready_tx)
        })?);
        ready_rx
            .recv_timeout(Duration::from_secs(10))
            .context("the IPC thread did not start")??;
        // The bridge sends its goals over IPC, so it comes after the ports;
        // like them, before any device is opened.
        let bridge_and_rig = if cfg.ros2.enabled {
            Ros2Bridge::start(cfg)
                .context(
                    "starting the ROS 2 bridge (`ros2.enabled`; under the systemd unit it \
                     needs the drop-in ros2.conf: docs/ros2.md)",
                )
                .map(|(b, f)| (Some(b), Some(f)))
        } else {
            Ok((None, None))
        }
        .and_then(|ros2| Ok((ros2, open_rig()?)));
        let ((ros2, ros2_feed), rig) = match bridge_and_rig {
            Ok(v) => v,
            Err(e) => {
                stop.store(true, Ordering::SeqCst);
                for t in threads {
                    let _ = t.join();
                }
                return Err(e);
            }
        };
        let from_ipc = bridge(from_ipc_std, stop.clone(), &mut threads)?;
        let taps = Taps {
            recorder: recording.as_ref().map(Recording::recorder),
            live: live_feed,
            ros2: ros2_feed,
        };

        let Rig {
            mode,
            arm,
            cameras,
            fps,
            sim,
        } = rig;
        let gate = HaltGate::new(arm.halt_signal());
        let (arm_tx, arm_rx) = sync_channel(QUEUE);
        let (arm_events_tx, arm_events) = mpsc::channel(QUEUE);
        let hb = health.register("serial");
        let s = stop.clone();
        let d = &cfg.daemon;
        let serial_settings = SerialSettings {
            idle_poll: crate::config::seconds::from_validated(d.position_poll_s),
            backoff: (
                crate::config::seconds::from_validated(d.reconnect_backoff_s),
                crate::config::seconds::from_validated(d.reconnect_backoff_max_s),
            ),
            taps: taps.clone(),
        };
        let g = gate.clone();
        threads.push(spawn("serial", move || {
            serial::run(arm, serial_settings, arm_rx, arm_events_tx, g, s, hb)
        })?);

        let worker = GoalWorker {
            model: planning.model.clone(),
            model_cfg: model_cfg.clone(),
            cfg: cfg.clone(),
            limits,
            rule: Rule::from_config(cfg),
        };
        let (goals_tx, goals_rx) = sync_channel(QUEUE);
        let (resolved_tx, resolved) = mpsc::channel(QUEUE);
        let hb = health.register("goals");
        let s = stop.clone();
        threads.push(spawn("goals", move || {
            worker.run(goals_rx, resolved_tx, s, hb)
        })?);

        let est = Estimator::new(planning.model.clone(), model_cfg, cfg)?;
        let (est_tx, estimates) = mpsc::channel(4);
        let hb = health.register("estimator");
        let s = stop.clone();
        let tolerance = cfg.capture.pair_tolerance_ns(fps);
        let outputs = estimator::Outputs {
            to_control: est_tx,
            to_ipc: to_ipc.clone(),
            taps: taps.clone(),
        };
        threads.push(spawn("estimator", move || {
            estimator::run(est, cameras, tolerance, outputs, s, hb)
        })?);
        // Joined last: the file is finished once every recording thread has ended.
        let recorder_thread = recording
            .map(|r| {
                spawn("recorder", move || match r.run() {
                    Ok(c) => tracing::info!(
                        frames = ?c.frames,
                        messages = c.json,
                        "recording finished"
                    ),
                    Err(e) => tracing::error!(error = %e, "recording failed"),
                })
            })
            .transpose()?;

        let links = Links {
            from_ipc,
            goals: goals_tx,
            resolved,
            estimates,
            arm_events,
            to_ipc,
            arm: arm_tx,
            gate: gate.clone(),
            taps,
        };
        let planner = RoadmapPlanner {
            cfg: cfg.clone(),
            planning: planning.clone(),
            exec: execution_model(cfg)?,
        };
        let watched = health.clone();
        let control = Control::new(
            ControlSettings::from_config(cfg, mode),
            cfg.arm.clone(),
            planner,
            links,
            health,
            notifier,
        );
        let (shutdown_tx, shutdown_rx) = oneshot::channel::<()>();
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_time()
            .enable_io()
            .build()
            .context("starting the control plane's runtime")?;
        let control = spawn("control", move || {
            runtime.block_on(control.run(async move {
                match signals {
                    Signals::Ignore => {
                        let _ = shutdown_rx.await;
                    }
                    Signals::Handle => tokio::select! {
                        _ = shutdown_rx => {}
                        _ = terminated() => tracing::info!("signal received: stopping"),
                    },
                }
            }))
        })?;
        let sim_handle = sim.as_ref().map(|s| s.handle());
        tracing::info!(mode = mode.name(), prefix = %cfg.daemon.ipc_prefix, "daemon running");
        Ok(Self {
            stop,
            shutdown: Some(shutdown_tx),
            control: Some(control),
            gate,
            health: watched,
            heartbeat_max_age: crate::config::seconds::from_validated(
                cfg.daemon.heartbeat_max_age_s,
            ),
            threads,
            sim: sim_handle,
            _rig_sim: sim,
            recorder: recorder_thread,
            live,
            ros2,
        })
    }

    /// The simulated controller (sim mode), e.g. to read the true joint state.
    pub fn sim(&self) -> Option<&SimHandle> {
        self.sim.as_ref()
    }

    /// Where the live view listens, when `live.address` is set.
    pub fn live_addr(&self) -> Option<std::net::SocketAddr> {
        self.live.as_ref().map(LiveView::local_addr)
    }

    /// Every halt decided so far and when its `HALT` went out (bounded).
    pub fn halts(&self) -> Vec<HaltRecord> {
        self.gate.history()
    }

    /// The first thread whose heartbeat is too old to feed the watchdog.
    pub fn stale_thread(&self) -> Option<&'static str> {
        self.health.stale(self.heartbeat_max_age)
    }

    /// Whether the control plane has ended (a signal, or it gave up).
    pub fn ended(&self) -> bool {
        self.control.as_ref().is_none_or(JoinHandle::is_finished)
    }

    /// Blocks until the control plane ends (a signal), then stops the
    /// rest; `Err` when it gave up on a fault that did not clear.
    pub fn wait(mut self) -> Result<(), ExitReason> {
        match self.control.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(ExitReason("the control plane panicked".into())),
            None => Ok(()),
        }
    }

    /// Halts the arm, answers the goal in flight, stops every thread.
    pub fn shutdown(self) {
        drop(self);
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        if let Some(c) = self.control.take() {
            let _ = c.join();
        }
        self.stop.store(true, Ordering::SeqCst);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
        if let Some(r) = self.recorder.take() {
            let _ = r.join();
        }
        drop(self.live.take());
        drop(self.ros2.take());
    }
}

async fn terminated() {
    use tokio::signal::unix::{SignalKind, signal};
    let (Ok(mut term), Ok(mut int)) = (
        signal(SignalKind::terminate()),
        signal(SignalKind::interrupt()),
    ) else {
        tracing::error!("cannot install the SIGTERM/SIGINT handlers");
        return std::future::pending().await;
    };
    tokio::select! {
        _ = term.recv() => {}
        _ = int.recv() => {}
    }
}

/// Starts thread `name` at a nice value ahead of ordinary work (the serial
/// thread then asks for real time itself).
fn spawn<T: Send + 'static>(
    name: &str,
    f: impl FnOnce() -> T + Send + 'static,
) -> anyhow::Result<JoinHandle<T>> {
    let thread = name.to_string();
    std::thread::Builder::new()
        .name(name.to_string())
        .spawn(move || {
            if let Err(error) = visroad_crs::priority::nice_this_thread() {
                tracing::debug!(thread, error, "default priority kept");
            }
            f()
        })
        .with_context(|| format!("starting the {name} thread"))
}

/// Forwards a std channel (filled by a thread that cannot await) into a
/// tokio one the control plane selects on.
fn bridge<T: Send + 'static>(
    rx: Receiver<T>,
    stop: Arc<AtomicBool>,
    threads: &mut Vec<JoinHandle<()>>,
) -> anyhow::Result<mpsc::Receiver<T>> {
    let (tx, out) = mpsc::channel(QUEUE);
    threads.push(spawn("ipc-bridge", move || {
        while !stop.load(Ordering::Relaxed) {
            match rx.recv_timeout(Duration::from_millis(50)) {
                Ok(v) => {
                    if tx.blocking_send(v).is_err() {
                        return;
                    }
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return,
            }
        }
    })?);
    Ok(out)
}
