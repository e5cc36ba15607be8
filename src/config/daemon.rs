//! How the daemon runs: its model, its IPC domain, and the thresholds of
//! goal acceptance and supervision.

use serde::Deserialize;

/// `[daemon]`
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DaemonConfig {
    /// The trained model file (`visroad train --out`); `--model` overrides it.
    pub model: String,
    /// iceoryx2 prefix: only processes with the same prefix see each other,
    /// so dry runs and tests use their own.
    pub ipc_prefix: String,
    /// Image goals whose estimate has a larger σ on any joint are rejected (`Uncertain`).
    pub max_goal_sigma_deg: f64,
    /// The training pairs nearest to a goal's input that must agree with its
    /// estimate (`eval --gating` measures this rule).
    #[serde(default = "goal_neighbours")]
    pub goal_neighbours: usize,
    /// …within this many degrees on every joint, else the goal is `Ambiguous`.
    #[serde(default = "max_goal_spread_deg")]
    pub max_goal_spread_deg: f64,
    /// A goal input farther from every training input than this many times
    /// the training inputs' median nearest-neighbour distance is `Unseen`.
    #[serde(default = "max_goal_novelty")]
    pub max_goal_novelty: f64,
    /// The visual estimate and the controller's position may differ by this much…
    pub divergence_deg: f64,
    /// …for at most this long before the arm is halted (`Diverged`).
    pub divergence_s: f64,
    /// No estimate for this long while moving means the cameras are lost.
    pub estimate_stale_s: f64,
    /// A position reading older than this is not fresh enough to plan from.
    pub position_fresh_s: f64,
    /// The systemd watchdog is fed only while every thread beat within this time.
    pub heartbeat_max_age_s: f64,
    /// The idle arm's position is read this often (supervision, fresh readings).
    pub position_poll_s: f64,
    /// After a driver fault, the first wait before reconnecting; doubled
    /// on each failed attempt up to `reconnect_backoff_max_s`.
    pub reconnect_backoff_s: f64,
    pub reconnect_backoff_max_s: f64,
    /// A lost link (or lost cameras) for this long ends the process with a
    /// non-zero exit, so that systemd restarts it.
    pub fault_exit_s: f64,
    /// Turn what both cameras see beyond the arm into obstacles
    /// (`plan::live`): block the roadmap nodes they overlap, halt a motion
    /// they come to lie on.
    #[serde(default = "live_obstacles")]
    pub live_obstacles: bool,
    /// Foreground the arm does not explain must persist this long to count…
    #[serde(default = "obstacle_persist_s")]
    pub obstacle_persist_s: f64,
    /// …and counts this long after it was last seen.
    #[serde(default = "obstacle_keep_s")]
    pub obstacle_keep_s: f64,
    /// Fewer persisting cells than this in either view are noise.
    #[serde(default = "obstacle_min_cells")]
    pub obstacle_min_cells: usize,
    /// The arm's own silhouette is the intersection of the stored
    /// silhouettes of the nodes within this weighted joint distance of its
    /// pose…
    #[serde(default = "obstacle_arm_radius_deg")]
    pub obstacle_arm_radius_deg: f64,
    /// …at most this many, nearest first (the nearest always counts; each
    /// costs a dilation per pair)…
    #[serde(default = "obstacle_arm_nodes")]
    pub obstacle_arm_nodes: usize,
    /// …each dilated by this many downscaled cells and by its image shift
    /// from the pose (`plan::live::arm_silhouette`).
    #[serde(default = "obstacle_arm_margin_cells")]
    pub obstacle_arm_margin_cells: u32,
}

/// On: with the arm's silhouette widened by its image shift from the
/// nodes (`plan::live::arm_silhouette`), no daemon test without a box sees
/// one (docs/results/obstacles.md).
fn live_obstacles() -> bool {
    true
}

fn obstacle_persist_s() -> f64 {
    0.3
}

fn obstacle_keep_s() -> f64 {
    3.0
}

fn obstacle_min_cells() -> usize {
    12
}

fn obstacle_arm_radius_deg() -> f64 {
    8.0
}

fn obstacle_arm_nodes() -> usize {
    2
}

fn obstacle_arm_margin_cells() -> u32 {
    3
}

fn goal_neighbours() -> usize {
    4
}

fn max_goal_spread_deg() -> f64 {
    15.0
}

fn max_goal_novelty() -> f64 {
    10.0
}
