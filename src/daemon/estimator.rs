//! Online estimation: frame pairs through the front end (its background
//! models running on the live stream, started from the model's background
//! frames), the PCA basis, the reducer and the GP, to joint angles with
//! their σ. [`Estimator`] does one pair; [`run`] is the estimator thread,
//! which pairs the two cameras' frames and hands every estimate to the
//! control plane and the IPC thread, and with it each change of a camera's
//! view health ([`ViewReports`]).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::SyncSender;

use tokio::sync::mpsc;
use visroad_camera::clock::monotonic_ns;
use visroad_camera::pairing::{Pair, PairedSources};
use visroad_camera::{FrameSource, GrayImage};
use visroad_ipc::{EstimateMsg, MAX_JOINTS};

use super::health::Heartbeat;
use super::ipc_server::ToIpc;
use super::taps::Taps;
use crate::config::Config;
use crate::learn::Model;
use crate::learn::gating::{Reason, Rule};
use crate::plan::PackedMask;
use crate::plan::live::foreground_cells;
use crate::vision::{DisturbanceReason, Frontend, ViewHealth};

/// One estimate of the learned joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Counts estimates from 0.
    pub seq: u64,
    pub mean: Vec<f64>,
    pub sigma: Vec<f64>,
    /// Capture times of the pair's frames (monotonic ns).
    pub t_cam_ns: [u64; 2],
    /// From the later frame's capture to the estimate being ready.
    pub latency_ns: u64,
    /// Why the goal acceptance rule would not act on this estimate
    /// (`None`: it would). Supervision takes a refused estimate as no
    /// evidence either way, as it takes an uncertain one.
    pub refused: Option<Reason>,
    /// Both views' foreground cells on the model's silhouette grid, for the
    /// live obstacle test (`None` when `daemon.live_obstacles` is off or
    /// the model stores no silhouettes).
    pub foreground: Option<Arc<[PackedMask; 2]>>,
}

impl Estimate {
    /// The pair's time: the later frame's capture.
    pub fn t_ns(&self) -> u64 {
        self.t_cam_ns[0].max(self.t_cam_ns[1])
    }

    pub fn to_msg(&self) -> EstimateMsg {
        let mut m = EstimateMsg {
            seq: self.seq,
            n_joints: self.mean.len().min(MAX_JOINTS) as u32,
            t_cam0_ns: self.t_cam_ns[0],
            t_cam1_ns: self.t_cam_ns[1],
            latency_ns: self.latency_ns,
            ..Default::default()
        };
        let n = m.n_joints as usize;
        m.angles_deg[..n].copy_from_slice(&self.mean[..n]);
        m.sigma_deg[..n].copy_from_slice(&self.sigma[..n]);
        m
    }
}

/// The model's pipeline with a front end of its own.
pub struct Estimator {
    model: Arc<Model>,
    frontend: Frontend,
    /// The daemon's goal acceptance rule, judged on every estimate.
    rule: Rule,
    /// The silhouette grid and fill threshold of the model's node
    /// silhouettes, when live obstacles are on and the model stores them.
    cells: Option<(u32, u32, f32)>,
    seq: u64,
}

impl Estimator {
    /// A front end with the vision settings the model was trained with,
    /// its background models started from the model's background frames
    /// when it has them; whether its cameras run in parallel is `cfg`'s
    /// (this run's) choice, which changes no result.
    pub fn new(model: Arc<Model>, model_cfg: &Config, cfg: &Config) -> anyhow::Result<Self> {
        let mut fe_cfg = model_cfg.clone();
        fe_cfg.vision.parallel_cameras = cfg.vision.parallel_cameras;
        let frontend = front_end(&model, &fe_cfg)?;
        let sil = &model.silhouettes;
        let cells = (cfg.daemon.live_obstacles && !sil.is_empty()).then_some((
            sil.width,
            sil.height,
            model_cfg.learn.silhouette_min_fill,
        ));
        Ok(Self {
            model,
            frontend,
            rule: Rule::from_config(cfg),
            cells,
            seq: 0,
        })
    }

    /// The background models' update from the last estimated pair (see
    /// [`Frontend::learn`]; the next `estimate` does it if this does not).
    pub fn learn(&mut self) -> anyhow::Result<()> {
        Ok(self.frontend.learn()?)
    }

    /// Each camera's view health after the last estimated pair.
    pub fn view_health(&self) -> [ViewHealth; 2] {
        self.frontend.view_health()
    }

    /// The silhouettes of the last estimated pair.
    pub fn last_masks(&self) -> [&GrayImage; 2] {
        self.frontend.last_masks()
    }

    /// Angles of one frame pair (the front end's background models learn
    /// from it at [`learn`](Self::learn) or the next call).
    pub fn estimate(&mut self, pair: &Pair) -> anyhow::Result<Estimate> {
        let started = monotonic_ns();
        let y = self
            .frontend
            .features_of_frames([&pair.frames[0], &pair.frames[1]])?;
        let featured = monotonic_ns();
        let judged = self.model.judge(&y, &self.rule)?;
        let p = judged.prediction;
        let t_cam_ns = [pair.frames[0].t_ns, pair.frames[1].t_ns];
        tracing::trace!(
            waited_us = started.saturating_sub(t_cam_ns[0].max(t_cam_ns[1])) / 1000,
            front_end_us = (featured - started) / 1000,
            front_end_cpu_us = self.frontend.last_times().total().as_micros() as u64,
            model_us = (monotonic_ns() - featured) / 1000,
            total_us = (monotonic_ns() - started) / 1000,
            "pair estimated"
        );
        let foreground = self.cells.and_then(|(w, h, min_fill)| {
            let [f0, f1] = self.frontend.last_downscaled();
            // A front end on another grid than the silhouettes' cannot be compared.
            (f0.len() == (w * h) as usize && f1.len() == f0.len())
                .then(|| Arc::new(foreground_cells([f0, f1], w, h, min_fill)))
        });
        let e = Estimate {
            foreground,
            seq: self.seq,
            mean: p.mean,
            sigma: p.sigma,
            t_cam_ns,
            latency_ns: monotonic_ns().saturating_sub(t_cam_ns[0].max(t_cam_ns[1])),
            refused: judged.refusal.map(|r| r.reason),
        };
        self.seq += 1;
        Ok(e)
    }
}

/// A front end for `model`, started from its background frames when stored.
pub fn front_end(model: &Model, model_cfg: &Config) -> anyhow::Result<Frontend> {
    let bg = model.backgrounds.as_ref().map(|b| [&b[0], &b[1]]);
    Ok(Frontend::new(model_cfg, bg)?)
}

/// Each camera's last reported view verdict, so that the control plane
/// hears of changes only (a disturbed verdict's foreground share changes
/// every frame; its reason is what counts).
#[derive(Debug, Clone, Default)]
pub struct ViewReports {
    last: [Option<DisturbanceReason>; 2],
}

impl ViewReports {
    /// The cameras whose verdict changed with `health`: `(camera, Some(why))`
    /// when it became (or is now otherwise) disturbed, `(camera, None)` when
    /// healthy again.
    pub fn changes(&mut self, health: [ViewHealth; 2]) -> Vec<(usize, Option<String>)> {
        let mut out = Vec::new();
        for (camera, (h, last)) in health.iter().zip(&mut self.last).enumerate() {
            let now = match h {
                ViewHealth::Healthy => None,
                ViewHealth::Disturbed { reason, .. } => Some(*reason),
            };
            if now != *last {
                *last = now;
                out.push((camera, now.map(|_| h.to_string())));
            }
        }
        out
    }
}

/// What the estimator thread tells the control plane.
#[derive(Debug, Clone, PartialEq)]
pub enum EstimatorEvent {
    Estimate(Estimate),
    /// Camera `camera`'s view became disturbed (`Some(why)`) or healthy again.
    View {
        camera: usize,
        disturbed: Option<String>,
    },
    /// The cameras stopped delivering pairs; the thread has ended.
    CamerasLost(String),
}

/// Where the estimator thread's results go.
pub struct Outputs {
    pub to_control: mpsc::Sender<EstimatorEvent>,
    pub to_ipc: SyncSender<ToIpc>,
    /// Frames, silhouettes and estimates, for the recording and the live view.
    pub taps: Taps,
}

/// Runs until `stop` is set or the cameras stop.
pub fn run(
    mut estimator: Estimator,
    mut cams: [Box<dyn FrameSource + Send>; 2],
    tolerance_ns: u64,
    out: Outputs,
    stop: Arc<AtomicBool>,
    heartbeat: Heartbeat,
) {
    let Outputs {
        to_control,
        to_ipc,
        taps,
    } = out;
    let [c0, c1] = &mut cams;
    let mut pairs = PairedSources::new(c0.as_mut(), c1.as_mut(), tolerance_ns);
    let mut views = ViewReports::default();
    let lost = |why: String| {
        tracing::error!(%why, "cameras lost");
        let _ = to_control.blocking_send(EstimatorEvent::CamerasLost(why));
    };
    while !stop.load(Ordering::Relaxed) {
        heartbeat.beat();
        let pair = match pairs.next_pair() {
            Ok(Some(p)) => p,
            Ok(None) => return lost("a camera ended its stream".into()),
            Err(e) => return lost(e.to_string()),
        };
        let estimated = estimator.estimate(&pair);
        taps.pair(pair, estimator.last_masks());
        if let Ok(e) = &estimated {
            taps.estimate(e);
        }
        // A verdict goes before the estimate it may discredit, and is never
        // dropped (the estimates may be: the newest counts).
        for (camera, disturbed) in views.changes(estimator.view_health()) {
            if to_control
                .blocking_send(EstimatorEvent::View { camera, disturbed })
                .is_err()
            {
                return;
            }
        }
        match estimated {
            Ok(e) => {
                let _ = to_ipc.try_send(ToIpc::Estimate(e.to_msg()));
                // The control plane wants the newest; a full queue drops this one.
                let _ = to_control.try_send(EstimatorEvent::Estimate(e));
            }
            Err(e) => tracing::warn!(error = %format!("{e:#}"), "frame pair not estimated"),
        }
        // The estimate is out: now the background models learn from the pair.
        if let Err(e) = estimator.learn() {
            tracing::warn!(error = %format!("{e:#}"), "background models did not learn from a pair");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disturbed(reason: DisturbanceReason, foreground: f64) -> ViewHealth {
        ViewHealth::Disturbed {
            reason,
            foreground,
            since_ns: 0,
        }
    }

    #[test]
    fn only_changes_of_a_verdict_are_reported() {
        let mut r = ViewReports::default();
        let ok = ViewHealth::Healthy;
        assert!(r.changes([ok, ok]).is_empty());
        let flooded = disturbed(DisturbanceReason::Flooded, 0.9);
        let got = r.changes([ok, flooded]);
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].0, 1);
        assert!(got[0].1.as_deref().unwrap().contains("90%"), "{got:?}");
        // Another share, the same reason: nothing new.
        assert!(
            r.changes([ok, disturbed(DisturbanceReason::Flooded, 0.8)])
                .is_empty()
        );
        let odd = disturbed(DisturbanceReason::ImplausibleSilhouette, 0.2);
        let got = r.changes([odd, ok]);
        assert_eq!(got.len(), 2);
        assert!(got[0].1.as_deref().unwrap().contains("hold_s"), "{got:?}");
        assert_eq!(got[1], (1, None));
    }
}
