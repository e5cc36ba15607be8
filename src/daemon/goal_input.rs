//! A validated goal request to goal angles: a joint goal as given, an image
//! goal through a front end of its own (started from the model's background
//! frames, so one pair segments on its own) and the model. The σ gate and
//! the limits decide whether the daemon takes the goal, and the roadmap
//! whether there is a way to it.

use visroad_camera::{Frame, PixelFormat};
use visroad_ipc::{PixelCode, RejectReason, ValidGoal};

use super::estimator::front_end;
use crate::bundle::Planning;
use crate::config::Config;
use crate::learn::Model;
use crate::learn::gating::{Reason, Rule};
use crate::plan::live::{LiveSettings, arm_silhouette, path_blocked};
use crate::plan::{
    ExecutionModel, Obstacles, PackedMask, Plan, PlanError, Planner, Sampling, VisualInput,
    VisualObstacle,
};

/// The goal the daemon will plan to.
#[derive(Debug, Clone, PartialEq)]
pub struct GoalAngles {
    /// Learned joints, degrees.
    pub mean: Vec<f64>,
    /// Predictive σ (zero for a joint goal).
    pub sigma: Vec<f64>,
}

/// Why a goal is refused, as the client will be told.
#[derive(Debug, Clone, PartialEq)]
pub struct Refusal {
    pub reason: RejectReason,
    pub message: String,
}

impl Refusal {
    pub fn new(reason: RejectReason, message: impl Into<String>) -> Self {
        Self {
            reason,
            message: message.into(),
        }
    }
}

fn pixel_format(code: PixelCode) -> PixelFormat {
    match code {
        PixelCode::Gray8 => PixelFormat::Gray8,
        PixelCode::Rgb8 => PixelFormat::Rgb8,
        PixelCode::Yuyv => PixelFormat::Yuyv,
        PixelCode::Mjpeg => PixelFormat::Mjpeg,
    }
}

/// The wire code of a refusal by the acceptance rule.
pub fn reject_reason(r: Reason) -> RejectReason {
    match r {
        Reason::Uncertain => RejectReason::Uncertain,
        Reason::Unseen => RejectReason::Unseen,
        Reason::Ambiguous => RejectReason::Ambiguous,
    }
}

/// The goal angles of `goal`, refused when `rule` refuses the estimate
/// (an image goal) or the angles lie outside the limits of `cfg` (the
/// daemon's configuration; `model_cfg` is the model's).
pub fn goal_angles(
    goal: &ValidGoal<'_>,
    model: &Model,
    model_cfg: &Config,
    cfg: &Config,
    rule: &Rule,
) -> Result<GoalAngles, Refusal> {
    let g = match goal {
        ValidGoal::Joints(q) => GoalAngles {
            mean: q.clone(),
            sigma: vec![0.0; q.len()],
        },
        ValidGoal::Images { format, cam0, cam1 } => {
            let cam = &model_cfg.cameras[0];
            let frame = |c: usize, data: &[u8]| Frame {
                seq: 0,
                t_ns: 0,
                format: pixel_format(format[c]),
                width: cam.width,
                height: cam.height,
                data: data.to_vec(),
            };
            let bad = |what: String| Refusal::new(RejectReason::BadRequest, what);
            let frames = [frame(0, cam0), frame(1, cam1)];
            let mut fe = front_end(model, model_cfg).map_err(|e| bad(format!("{e:#}")))?;
            let judged = fe
                .features([&frames[0], &frames[1]])
                .map_err(anyhow::Error::from)
                .and_then(|y| Ok(model.judge(&y, rule)?))
                .map_err(|e| bad(format!("goal images: {e:#}")))?;
            if let Some(r) = judged.refusal {
                return Err(Refusal::new(reject_reason(r.reason), r.to_string()));
            }
            let p = judged.prediction;
            GoalAngles {
                mean: p.mean,
                sigma: p.sigma,
            }
        }
    };
    if !cfg.arm.within_limits(&g.mean) {
        let limits: Vec<String> = cfg
            .arm
            .learned_joints()
            .map(|j| format!("{} [{}, {}]", j.name, j.limits_deg[0], j.limits_deg[1]))
            .collect();
        return Err(Refusal::new(
            RejectReason::OutOfLimits,
            format!(
                "goal {:?}° is outside the joint limits {}",
                g.mean,
                limits.join(", ")
            ),
        ));
    }
    Ok(g)
}

/// The plan from `start` to `goal` (learned joints) through the model's
/// roadmap, around the configured keep-out boxes and the obstacle seen
/// live (tested against the model's node silhouettes), and inside the seen
/// region (an unseen goal is refused `Unseen`: a goal request has no flag
/// to ask for one).
pub fn plan_goal(
    cfg: &Config,
    planning: &Planning,
    exec: &ExecutionModel,
    start: &[f64],
    goal: &[f64],
    obstacle: Option<&VisualObstacle>,
) -> Result<Plan, Refusal> {
    let silhouettes = &planning.model.silhouettes;
    let obstacles = Obstacles {
        keep_out: &cfg.plan.keep_out,
        visual: obstacle.map(|obstacle| VisualInput {
            obstacle,
            silhouettes,
        }),
    };
    let planner = Planner::new(
        &planning.roadmap,
        &cfg.arm,
        &cfg.plan,
        obstacles,
        exec.clone(),
    )
    .map_err(|e| Refusal::new(RejectReason::NoPath, e.to_string()))?;
    planner
        .plan(start, goal, cfg.plan.graph)
        .map_err(|e| match e {
            PlanError::OutsideLimits { .. } => {
                Refusal::new(RejectReason::OutOfLimits, e.to_string())
            }
            PlanError::Unseen { .. } => Refusal::new(RejectReason::Unseen, e.to_string()),
            _ => Refusal::new(RejectReason::NoPath, e.to_string()),
        })
}

/// The daemon's planner for the control plane: the model's roadmap with
/// the configured obstacles and execution model.
pub struct RoadmapPlanner {
    pub cfg: Config,
    pub planning: std::sync::Arc<Planning>,
    pub exec: ExecutionModel,
}

impl super::control_core::GoalPlanner for RoadmapPlanner {
    fn plan(
        &self,
        start: &[f64],
        goal: &[f64],
        obstacle: Option<&VisualObstacle>,
    ) -> Result<Plan, Refusal> {
        plan_goal(&self.cfg, &self.planning, &self.exec, start, goal, obstacle)
    }

    fn arm_silhouette(&self, pose: &[f64]) -> Option<[PackedMask; 2]> {
        arm_at(&self.cfg, &self.planning, pose)
    }

    fn path_blocked(&self, obstacle: &VisualObstacle, path: &[Vec<f64>]) -> Option<usize> {
        blocked_on(&self.cfg, &self.planning, obstacle, path)
    }
}

/// The arm's silhouette at `pose` from the model's node silhouettes, when
/// it stores one per roadmap node.
pub fn arm_at(cfg: &Config, planning: &Planning, pose: &[f64]) -> Option<[PackedMask; 2]> {
    let sil = &planning.model.silhouettes;
    (sil.len() == planning.roadmap.len() && !sil.is_empty()).then(|| {
        arm_silhouette(
            &planning.roadmap,
            sil,
            &planning.model_cfg,
            pose,
            &LiveSettings::from_config(cfg),
        )
    })
}

/// The first segment of `path` the obstacle blocks, sampled as the planner samples.
pub fn blocked_on(
    cfg: &Config,
    planning: &Planning,
    obstacle: &VisualObstacle,
    path: &[Vec<f64>],
) -> Option<usize> {
    path_blocked(
        &planning.roadmap,
        &planning.model.silhouettes,
        obstacle,
        path,
        &Sampling::from_config(&cfg.plan),
    )
}
