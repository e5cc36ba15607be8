//! The seen region: the configurations within `plan.seen_radius_deg`
//! (weighted joint distance, the planner's metric) of a roadmap node. Every
//! node is a filmed configuration, so near one the learned estimate was
//! trained and the cameras can check the arm; the planner keeps every
//! checked sample of a move inside.
//!
//! A move is tested at the samples the obstacle test uses
//! ([`Sampling::check_intervals`]), walking from one end: a sample at
//! distance d from its nearest node proves every point within `radius − d`
//! of it seen (triangle inequality), so the samples that close are skipped,
//! and a move between two nodes at most two radii apart costs no search.

use super::kdtree::dist;
use super::roadmap::Roadmap;
use super::validity::{Sampling, lerp_into};
use crate::kinematics::MAX_JOINTS;

/// A roadmap's nodes and the radius around each that counts as seen.
#[derive(Clone, Copy)]
pub struct SeenRegion<'a> {
    roadmap: &'a Roadmap,
    radius_deg: f64,
}

impl<'a> SeenRegion<'a> {
    pub fn new(roadmap: &'a Roadmap, radius_deg: f64) -> Self {
        Self {
            roadmap,
            radius_deg,
        }
    }

    pub fn radius_deg(&self) -> f64 {
        self.radius_deg
    }

    /// Whether `q` (learned joints, degrees) lies within the radius of a node.
    pub fn contains(&self, q: &[f64]) -> bool {
        self.roadmap.node_distance(q) <= self.radius_deg
    }

    /// Whether every check sample strictly between `a` and `b` is seen.
    /// `on_node` says which ends are roadmap nodes (distance 0, no search).
    pub fn covers(&self, a: &[f64], b: &[f64], on_node: [bool; 2], sampling: &Sampling) -> bool {
        let n = sampling.check_intervals(a, b);
        if n < 2 {
            return true;
        }
        let dim = a.len();
        let (mut sa, mut sb) = ([0.0; MAX_JOINTS], [0.0; MAX_JOINTS]);
        self.roadmap.scale_into(a, &mut sa);
        self.roadmap.scale_into(b, &mut sb);
        let (sa, sb) = (&sa[..dim], &sb[..dim]);
        let step = dist(sa, sb) / n as f64;
        let r = self.radius_deg;
        let node_distance = |s: &[f64], known: bool| {
            if known {
                0.0
            } else {
                self.roadmap.scaled_node_distance(s)
            }
        };
        // Samples within r − d_b of b are seen through b's nearest node.
        let db = node_distance(sb, on_node[1]);
        let covered_by_b = |i: usize| db + (n - i) as f64 * step <= r;
        let mut s = [0.0; MAX_JOINTS];
        let mut i = 0;
        while i < n && !covered_by_b(i) {
            let d = if i == 0 {
                node_distance(sa, on_node[0])
            } else {
                lerp_into(sa, sb, i as f64 / n as f64, &mut s[..dim]);
                self.roadmap.scaled_node_distance(&s[..dim])
            };
            if d > r {
                // An unseen end is the caller's to judge; the samples are not.
                if i > 0 {
                    return false;
                }
                i = 1;
            } else {
                i += ((r - d) / step).floor() as usize + 1;
            }
        }
        true
    }

    /// The largest node distance over every check sample of the polyline
    /// `path`, its vertices included.
    pub fn max_distance(&self, path: &[Vec<f64>], sampling: &Sampling) -> f64 {
        let mut q = [0.0; MAX_JOINTS];
        let mut worst = path.first().map_or(0.0, |p| self.roadmap.node_distance(p));
        for seg in path.windows(2) {
            let (a, b) = (&seg[0], &seg[1]);
            let n = sampling.check_intervals(a, b).max(1);
            for i in 1..=n {
                let q = &mut q[..a.len()];
                lerp_into(a, b, i as f64 / n as f64, q);
                worst = worst.max(self.roadmap.node_distance(q));
            }
        }
        worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::plan::ReportPoints;

    /// Nodes every 2° along the waist from −60° to −20° and from 20° to 60°.
    fn two_stretches() -> (Config, Roadmap) {
        let mut cfg = Config::embedded().unwrap();
        cfg.plan.clusters = 8;
        let configs: Vec<Vec<f64>> = (-30..=-10)
            .chain(10..=30)
            .map(|k| vec![2.0 * k as f64, 10.0, -20.0])
            .collect();
        let rm = Roadmap::build(&cfg.arm, &cfg.plan, 1, &configs, ReportPoints::Joints)
            .unwrap()
            .0;
        (cfg, rm)
    }

    #[test]
    fn a_move_is_covered_only_where_every_sample_is_near_a_node() {
        let (cfg, rm) = two_stretches();
        let sampling = Sampling::from_config(&cfg.plan);
        let seen = SeenRegion::new(&rm, 5.0);
        let at = |waist: f64| vec![waist, 10.0, -20.0];
        // Along one stretch, and 4° off it.
        assert!(seen.covers(&at(-58.0), &at(-22.0), [false; 2], &sampling));
        assert!(seen.covers(
            &[-58.0, 14.0, -20.0],
            &[-22.0, 10.0, -24.0],
            [false; 2],
            &sampling
        ));
        // Across the 40° gap between the stretches: its middle is 20° from any node.
        assert!(!seen.covers(&at(-30.0), &at(30.0), [false; 2], &sampling));
        // 6° off the stretch is outside a 5° radius.
        assert!(!seen.covers(
            &[-50.0, 16.0, -20.0],
            &[-30.0, 16.0, -20.0],
            [false; 2],
            &sampling
        ));
        assert!(seen.contains(&at(-21.0)) && !seen.contains(&at(0.0)));
        // A sample's distance is exact: the gap's middle lies 20° from the nodes at ±20°.
        let d = seen.max_distance(&[at(-30.0), at(30.0)], &sampling);
        assert!((d - 20.0).abs() < 1e-9, "{d}");
        // An unseen end alone (5.5° from the node at −20°) does not fail a
        // move whose samples are seen.
        assert!(!seen.contains(&at(-14.5)));
        assert!(seen.covers(&at(-14.5), &at(-30.0), [false; 2], &sampling));
        let tight = SeenRegion::new(&rm, 1.0);
        assert!(!tight.covers(&at(-14.5), &at(-30.0), [false; 2], &sampling));
    }
}
