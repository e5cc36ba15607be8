//! Obstacles seen live: the foreground of both cameras that the arm's own
//! silhouette does not explain, held over time, as a [`VisualObstacle`] the
//! planner tests the roadmap's node silhouettes against (see [`super::visual`]).
//!
//! The arm's silhouette at a pose comes from the stored silhouettes of the
//! roadmap nodes nearest to it (the model keeps every node's pair)
//! ([`arm_silhouette`]): no renderer, so it works on a real rig. A node
//! lies up to several degrees from the pose (more where the roadmap is
//! sparse or the arm stands between filmed configurations), and the arm's
//! image there is shifted against the node's by as much as its joints'
//! images moved between the two: a fixed margin left that shift's far side
//! unexplained, a sliver along the arm that persisted while the arm stood
//! still and blocked its own position. So each node's silhouette is dilated
//! by a fixed margin (segmentation noise) plus that shift, projected with
//! the model's cameras ([`image_shift_cells`]), and the arm is where all of
//! them agree. What the
//! foreground has beyond it is noise, the arm's edges in motion (its pose
//! is the controller's reading interpolated to the capture time), or an
//! obstacle. [`ObstacleWatch`] tells them apart by time: a cell
//! counts once it stayed unexplained in every pair for `persist`, and the
//! obstacle is every cell that counted within the last `keep`, so a box
//! the arm hides for a moment is not forgotten at once.
//!
//! The watch is a sans-IO state machine: time is the pairs' capture time,
//! passed in; the daemon's control plane feeds it and decides what a
//! change means for the motion in flight.

use std::collections::VecDeque;
use std::time::Duration;

use super::mask::PackedMask;
use super::roadmap::Roadmap;
use super::validity::{Sampling, lerp_into};
use super::visual::VisualObstacle;
use crate::config::Config;
use crate::kinematics::forward;
use crate::learn::Silhouettes;
use crate::sim::pinhole::Pinhole;

/// Thresholds of the live obstacle test (`[daemon]` `obstacle_*`, and
/// `plan.obstacle_margin_cells` for the obstacle's own dilation).
#[derive(Debug, Clone, PartialEq)]
pub struct LiveSettings {
    /// A cell must stay unexplained this long before it counts.
    pub persist: Duration,
    /// …and counts this long after it was last confirmed.
    pub keep: Duration,
    /// Fewer confirmed cells than this in either view is noise.
    pub min_cells: usize,
    /// Nodes within this weighted joint distance of the pose make the arm's silhouette…
    pub arm_radius_deg: f64,
    /// …at most this many of them, nearest first.
    pub arm_nodes: usize,
    /// Dilation of the arm's silhouette, in cells.
    pub arm_margin_cells: u32,
    /// Dilation of the obstacle, in cells (as `visroad plan`'s obstacles).
    pub obstacle_margin_cells: u32,
}

impl LiveSettings {
    /// From a validated configuration.
    pub fn from_config(cfg: &Config) -> Self {
        let d = &cfg.daemon;
        Self {
            persist: crate::config::seconds::from_validated(d.obstacle_persist_s),
            keep: crate::config::seconds::from_validated(d.obstacle_keep_s),
            min_cells: d.obstacle_min_cells,
            arm_radius_deg: d.obstacle_arm_radius_deg,
            arm_nodes: d.obstacle_arm_nodes,
            arm_margin_cells: d.obstacle_arm_margin_cells,
            obstacle_margin_cells: cfg.plan.obstacle_margin_cells,
        }
    }
}

/// Both views' cells set where at least `min_fill` of a cell is covered
/// (`fills[cam]`: per-cell fill fractions of a `width × height` grid), in
/// the layout of the model's node silhouettes.
pub fn foreground_cells(
    fills: [&[f32]; 2],
    width: u32,
    height: u32,
    min_fill: f32,
) -> [PackedMask; 2] {
    let mut sil = Silhouettes::new(width, height);
    sil.push(fills, min_fill);
    [0, 1]
        .map(|c| PackedMask::from_words(width, height, sil.image(0, c).to_vec()).expect("one pair"))
}

/// The union of the stored silhouettes of `nodes`, dilated by `margin[c]`
/// cells in view `c`.
pub fn nodes_silhouette(
    silhouettes: &Silhouettes,
    nodes: &[u32],
    margin: [u32; 2],
) -> [PackedMask; 2] {
    [0, 1].map(|c| {
        let mut words = vec![0u64; silhouettes.words_per_image()];
        for &k in nodes {
            for (w, s) in words.iter_mut().zip(silhouettes.image(k as usize, c)) {
                *w |= s;
            }
        }
        PackedMask::from_words(silhouettes.width, silhouettes.height, words)
            .expect("stored silhouettes")
            .dilate(margin[c])
    })
}

/// How many silhouette cells (Chebyshev, as [`PackedMask::dilate`]) the
/// arm's image at `a` lies from its image at `b` (learned joints) in each
/// of `cfg`'s cameras, rounded up: the largest image shift of its joints
/// and tool tip. A point of a rigid link moves by a blend of its ends'
/// moves, so the link's axis moves no further than its ends; what a link's
/// own rotation moves its surface by beyond that (its radius times the
/// angle, a few millimetres) is left to the fixed margin.
pub fn image_shift_cells(cfg: &Config, a: &[f64], b: &[f64]) -> [u32; 2] {
    let [pa, pb] = [a, b].map(|q| forward(&cfg.arm, &cfg.arm.full_joints(q)));
    let points = |p: &crate::kinematics::ArmPose| [p.shoulder, p.elbow, p.wrist, p.tip];
    let [gw, gh] = cfg.vision.downscale;
    [0, 1].map(|c| {
        let cam = Pinhole::new(&cfg.cameras[c]);
        let cell = [cam.width as f64 / gw as f64, cam.height as f64 / gh as f64];
        let shift = points(&pa)
            .iter()
            .zip(points(&pb).iter())
            .map(|(p, q)| {
                let ((u0, v0, _), (u1, v1, _)) = (cam.project(p), cam.project(q));
                ((u0 - u1).abs() / cell[0]).max((v0 - v1).abs() / cell[1])
            })
            .fold(0.0, f64::max);
        // A point behind the camera projects to nonsense; such a rig sees nothing.
        if shift.is_finite() {
            shift.ceil() as u32
        } else {
            0
        }
    })
}

/// The arm's silhouette at `pose` (learned joints, degrees): the
/// intersection, over the nodes of `roadmap` near it
/// ([`Roadmap::nodes_near`]), of each node's stored silhouette dilated per
/// view by the fixed margin and its image shift from the pose
/// ([`image_shift_cells`] with `cfg`, the model's configuration). Each of
/// them covers the arm, so their intersection does, and it is tighter than
/// any one: nodes on either side of the pose bound the arm from both
/// sides, and an obstacle beside the arm is hidden no more than it must be.
pub fn arm_silhouette(
    roadmap: &Roadmap,
    silhouettes: &Silhouettes,
    cfg: &Config,
    pose: &[f64],
    s: &LiveSettings,
) -> [PackedMask; 2] {
    let near = roadmap.nodes_near(pose, s.arm_radius_deg, s.arm_nodes);
    let covers = near.iter().map(|&k| {
        // Far from every node the widened arm hides obstacles near it: where
        // the model never filmed the arm, the cameras cannot tell it apart.
        let shift = image_shift_cells(cfg, pose, roadmap.node(k));
        nodes_silhouette(
            silhouettes,
            &[k],
            shift.map(|d| s.arm_margin_cells.saturating_add(d)),
        )
    });
    covers
        .reduce(|a, b| [0, 1].map(|c| a[c].minus(&a[c].minus(&b[c]))))
        .expect("nodes_near returns the nearest node at least")
}

/// The foreground the arm does not explain, per view.
pub fn unexplained(foreground: &[PackedMask; 2], arm: &[PackedMask; 2]) -> [PackedMask; 2] {
    [0, 1].map(|c| foreground[c].minus(&arm[c]))
}

/// The first segment of `path` (learned joints, one configuration per
/// entry) with a check sample whose nearest node `obstacle` blocks: the
/// planner's own test between nodes ([`super::Planner::point_blocker`]).
pub fn path_blocked(
    roadmap: &Roadmap,
    silhouettes: &Silhouettes,
    obstacle: &VisualObstacle,
    path: &[Vec<f64>],
    sampling: &Sampling,
) -> Option<usize> {
    if obstacle.is_empty() || silhouettes.len() != roadmap.len() {
        return None;
    }
    let blocked = |q: &[f64]| {
        let k = roadmap.nearest_node(q) as usize;
        obstacle.blocks([silhouettes.image(k, 0), silhouettes.image(k, 1)])
    };
    if path.len() == 1 {
        return blocked(&path[0]).then_some(0);
    }
    let mut q = vec![0.0; roadmap.dim()];
    path.windows(2).position(|ab| {
        let n = sampling.check_intervals(&ab[0], &ab[1]).max(1);
        (0..=n).any(|i| {
            lerp_into(&ab[0], &ab[1], i as f64 / n as f64, &mut q);
            blocked(&q)
        })
    })
}

/// What one pair did to the held obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Change {
    /// The obstacle is as it was (or still none).
    Same,
    /// It appeared or changed shape.
    Changed,
    /// It expired: nothing is held any more.
    Cleared,
}

/// Unexplained foreground over time to a held obstacle.
#[derive(Debug, Clone)]
pub struct ObstacleWatch {
    s: LiveSettings,
    /// The pairs' unexplained cells, the oldest the newest at or before `persist` ago.
    recent: VecDeque<(u64, [PackedMask; 2])>,
    /// Cells that persisted, by when, within `keep`.
    confirmed: VecDeque<(u64, [PackedMask; 2])>,
    held: Option<[PackedMask; 2]>,
    obstacle: Option<VisualObstacle>,
}

impl ObstacleWatch {
    pub fn new(s: LiveSettings) -> Self {
        Self {
            s,
            recent: VecDeque::new(),
            confirmed: VecDeque::new(),
            held: None,
            obstacle: None,
        }
    }

    pub fn settings(&self) -> &LiveSettings {
        &self.s
    }

    /// The obstacle held now, dilated by the obstacle margin.
    pub fn obstacle(&self) -> Option<&VisualObstacle> {
        self.obstacle.as_ref()
    }

    /// Cells held per view (before the obstacle's dilation).
    pub fn held_cells(&self) -> [usize; 2] {
        self.held
            .as_ref()
            .map_or([0, 0], |h| [h[0].count(), h[1].count()])
    }

    /// Forgets everything (the views moved or were lost: old cells mean nothing).
    pub fn reset(&mut self) -> Change {
        self.recent.clear();
        self.confirmed.clear();
        self.held = None;
        match self.obstacle.take() {
            Some(_) => Change::Cleared,
            None => Change::Same,
        }
    }

    /// Takes the unexplained cells of the pair captured at `t_ns` (times
    /// non-decreasing).
    pub fn observe(&mut self, t_ns: u64, unexplained: [PackedMask; 2]) -> Change {
        let persist = self.s.persist.as_nanos() as u64;
        let keep = self.s.keep.as_nanos() as u64;
        self.recent.push_back((t_ns, unexplained));
        // Only a window that reaches back `persist` can show persistence.
        let horizon = t_ns.checked_sub(persist);
        if let Some(h) = horizon {
            while self.recent.len() >= 2 && self.recent[1].0 <= h {
                self.recent.pop_front();
            }
        }
        if horizon.is_some_and(|h| self.recent[0].0 <= h)
            && let Some(p) = self.persistent()
        {
            self.confirmed.push_back((t_ns, p));
        }
        let expired = t_ns.saturating_sub(keep);
        while self.confirmed.front().is_some_and(|(t, _)| *t < expired) {
            self.confirmed.pop_front();
        }
        let held = self.union();
        if held == self.held {
            return Change::Same;
        }
        self.held = held;
        let m = self.s.obstacle_margin_cells;
        self.obstacle = self
            .held
            .clone()
            .map(|h| VisualObstacle::new(h, m))
            .filter(|o| !o.is_empty());
        match self.obstacle {
            Some(_) => Change::Changed,
            None => Change::Cleared,
        }
    }

    /// The cells unexplained in every pair of the window, if enough in both views.
    fn persistent(&self) -> Option<[PackedMask; 2]> {
        let (_, first) = self.recent.front()?;
        let and = [0, 1].map(|c| {
            let words =
                self.recent
                    .iter()
                    .skip(1)
                    .fold(first[c].words().to_vec(), |mut acc, (_, m)| {
                        for (a, b) in acc.iter_mut().zip(m[c].words()) {
                            *a &= b;
                        }
                        acc
                    });
            PackedMask::from_words(first[c].width(), first[c].height(), words).expect("same grid")
        });
        and.iter()
            .all(|m| m.count() >= self.s.min_cells.max(1))
            .then_some(and)
    }

    /// Every confirmed cell within `keep`, or none.
    fn union(&self) -> Option<[PackedMask; 2]> {
        let (_, first) = self.confirmed.front()?;
        Some([0, 1].map(|c| {
            let words =
                self.confirmed
                    .iter()
                    .skip(1)
                    .fold(first[c].words().to_vec(), |mut acc, (_, m)| {
                        for (a, b) in acc.iter_mut().zip(m[c].words()) {
                            *a |= b;
                        }
                        acc
                    });
            PackedMask::from_words(first[c].width(), first[c].height(), words).expect("same grid")
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn settings() -> LiveSettings {
        LiveSettings {
            persist: Duration::from_millis(100),
            keep: Duration::from_millis(500),
            min_cells: 4,
            arm_radius_deg: 5.0,
            arm_nodes: 4,
            arm_margin_cells: 1,
            obstacle_margin_cells: 2,
        }
    }

    fn square(x0: u32, y0: u32, side: u32) -> PackedMask {
        PackedMask::from_fn(40, 30, |x, y| {
            x >= x0 && x < x0 + side && y >= y0 && y < y0 + side
        })
        .unwrap()
    }

    fn both(m: PackedMask) -> [PackedMask; 2] {
        [m.clone(), m]
    }

    #[test]
    fn a_region_counts_only_after_it_persisted_and_is_kept_after_it_went() {
        let mut w = ObstacleWatch::new(settings());
        let boxed = || both(square(10, 10, 4));
        // Every 30 ms: 0, 30, 60, 90 — the window does not reach back 100 ms yet.
        for k in 0..4 {
            assert_eq!(w.observe(k * 30 * MS, boxed()), Change::Same, "pair {k}");
        }
        assert!(w.obstacle().is_none());
        // At 120 ms the pair at 0 lies 100 ms back or more: it counts.
        assert_eq!(w.observe(120 * MS, boxed()), Change::Changed);
        assert_eq!(w.held_cells(), [16, 16]);
        let o = w.obstacle().unwrap();
        assert_eq!(o.masks()[0].count(), 64, "dilated by 2 cells");
        // Gone from the views: held for `keep` after its last confirmation.
        let empty = || both(square(0, 0, 0));
        assert_eq!(w.observe(150 * MS, empty()), Change::Same);
        assert_eq!(w.observe(600 * MS, empty()), Change::Same);
        assert!(w.obstacle().is_some());
        assert_eq!(w.observe(630 * MS, empty()), Change::Cleared);
        assert!(w.obstacle().is_none());
    }

    #[test]
    fn flicker_motion_blur_and_specks_never_count() {
        let mut w = ObstacleWatch::new(settings());
        // A region that drops out for one pair in every three (noise), one
        // that moves a cell a pair (the arm's edge) and a 3-cell speck.
        for k in 0..40u64 {
            let flicker = if k % 3 == 2 { 0 } else { 5 };
            let moving = square(20 + (k % 8) as u32, 2, 1);
            let speck =
                PackedMask::from_fn(40, 30, |x, y| y == 25 && (30..33).contains(&x)).unwrap();
            let m = PackedMask::from_fn(40, 30, |x, y| {
                square(2, 20, flicker).get(x, y) || moving.get(x, y) || speck.get(x, y)
            })
            .unwrap();
            assert_eq!(w.observe(k * 30 * MS, both(m)), Change::Same, "pair {k}");
        }
        assert!(w.obstacle().is_none());
    }

    #[test]
    fn one_view_alone_holds_nothing_and_reset_forgets() {
        let mut w = ObstacleWatch::new(settings());
        for k in 0..6 {
            w.observe(k * 30 * MS, [square(5, 5, 4), square(0, 0, 0)]);
        }
        assert!(w.obstacle().is_none());
        for k in 6..12 {
            w.observe(k * 30 * MS, both(square(5, 5, 4)));
        }
        assert!(w.obstacle().is_some());
        assert_eq!(w.reset(), Change::Cleared);
        assert!(w.obstacle().is_none() && w.held_cells() == [0, 0]);
    }

    fn silhouettes(masks: &[[PackedMask; 2]]) -> Silhouettes {
        let mut s = Silhouettes::new(40, 30);
        for m in masks {
            s.words.extend(m[0].words());
            s.words.extend(m[1].words());
        }
        s
    }

    #[test]
    fn the_arm_is_the_union_of_its_nodes_and_explains_its_own_foreground() {
        let sil = silhouettes(&[both(square(0, 0, 2)), both(square(10, 0, 2))]);
        let arm = nodes_silhouette(&sil, &[0, 1], [1, 1]);
        assert_eq!(arm[0].count(), 9 + 12);
        assert!(arm[1].get(12, 2) && arm[1].get(2, 0) && !arm[1].get(5, 0));
        let fg = both(
            PackedMask::from_fn(40, 30, |x, y| {
                square(0, 0, 2).get(x, y) || square(30, 20, 3).get(x, y)
            })
            .unwrap(),
        );
        let left = unexplained(&fg, &arm);
        assert_eq!(left[0], square(30, 20, 3));
        let cells = foreground_cells([&[0.0, 0.6, 0.2, 1.0], &[0.0; 4]], 2, 2, 0.5);
        assert_eq!(cells[0].count(), 2);
        assert!(cells[0].get(1, 0) && cells[0].get(1, 1) && cells[1].count() == 0);
    }

    #[test]
    fn the_image_shift_is_zero_at_the_node_and_grows_with_the_move() {
        let cfg = Config::embedded().unwrap();
        // Reaching out, so that the waist swings the tool far.
        let q = [10.0, 40.0, 40.0];
        assert_eq!(image_shift_cells(&cfg, &q, &q), [0, 0]);
        let shift = |dq: [f64; 3]| {
            let b: Vec<f64> = q.iter().zip(dq).map(|(a, d)| a + d).collect();
            image_shift_cells(&cfg, &q, &b)
        };
        let (small, large) = (shift([2.0, 0.0, 0.0]), shift([8.0, 0.0, 0.0]));
        for c in 0..2 {
            assert!(
                small[c] >= 1 && large[c] > 2 * small[c],
                "{small:?} {large:?}"
            );
        }
        // The elbow moves less of the arm than the waist does.
        let elbow = shift([0.0, 0.0, 8.0]);
        assert!((0..2).any(|c| elbow[c] < large[c]), "{elbow:?} {large:?}");
    }

    #[test]
    fn a_node_widened_by_its_image_shift_covers_the_arm_beside_it() {
        let cfg = Config::embedded().unwrap();
        let node = vec![-20.0, 35.0, 45.0];
        for dq in [[6.0, 0.0, 0.0], [0.0, -7.0, 5.0], [-5.0, 5.0, -8.0]] {
            let pose: Vec<f64> = node.iter().zip(dq).map(|(a, d)| a + d).collect();
            let sil =
                crate::plan::simulated::node_silhouettes(&cfg, &[node.clone(), pose.clone()], 0.5);
            let shift = image_shift_cells(&cfg, &pose, &node);
            // One cell for the area downscale's rounding.
            let widened = nodes_silhouette(&sil, &[0], shift.map(|d| d + 1));
            let fixed = nodes_silhouette(&sil, &[0], [1, 1]);
            let mut beyond_fixed = 0;
            for (c, (wide, narrow)) in widened.iter().zip(&fixed).enumerate() {
                let at = PackedMask::from_words(sil.width, sil.height, sil.image(1, c).to_vec())
                    .unwrap();
                beyond_fixed += at.minus(narrow).count();
                assert_eq!(
                    at.minus(wide).count(),
                    0,
                    "view {c}, {dq:?}: shift {shift:?}"
                );
            }
            assert!(
                beyond_fixed > 0,
                "{dq:?}: a move a 1-cell margin covers tests nothing"
            );
        }
    }
}
