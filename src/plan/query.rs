//! Queries: from a start and a goal configuration to timed waypoints.
//!
//! 1. Start and goal are checked: dimension, joint limits, floor and self
//!    contact, keep-out boxes, the visual obstacle (by the nearest stored
//!    silhouette), and for the goal the seen region ([`super::seen`]; an
//!    unseen goal is refused unless the query allows it). Each failure
//!    names its reason.
//! 2. Each connects to the nearest roadmap node it reaches by a free
//!    straight move that stays seen (A1, B1; the `plan.connect_candidates`
//!    nearest free nodes are tried, and on the kNN graph a pair in one
//!    component is preferred). An unseen end (the arm may stand anywhere;
//!    a goal only when allowed) connects without the seen test.
//! 3. The graph is searched with this query's obstacles taken out: A* on the
//!    kNN graph, Dijkstra over the clusters on the report graph; an edge or
//!    hop must stay seen too.
//! 4. The path A → A1 … B1 → B is shortcut where the direct move is free
//!    and seen and keeps within `plan.shortcut_deviation_deg` of the
//!    stretch it replaces, and split into waypoints ([`super::timing`]).
//!    A node-distance radius alone would let a shortcut run along the rim
//!    of the seen region, far from the filmed path, through poses whose
//!    nearest nodes show the arm elsewhere: there the estimate can be wrong
//!    while the roadmap calls the pose seen.

use super::graph::astar;
use super::kdtree::dist;
use super::report::Forbidden;
use super::roadmap::Roadmap;
use super::seen::SeenRegion;
use super::shortcut::{deviation, length, shortcut};
use super::timing::{ExecutionModel, Waypoint, waypoints};
use super::validity::{Blocker, Sampling, StaticCheck, lerp_into};
use super::visual::{VisualBlock, VisualObstacle};
use crate::config::{ArmConfig, GraphKind, KeepOutBox, PlanConfig};
use crate::learn::Silhouettes;

use crate::kinematics::MAX_JOINTS;

/// Re-runs of the report graph's search after finding a blocked hop.
const REPORT_REPAIRS: usize = 256;

/// Which end of a query.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Endpoint {
    Start,
    Goal,
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Start => "start",
            Self::Goal => "goal",
        })
    }
}

/// A query that has no plan, and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("the roadmap has {roadmap} learned joints but the configuration learns {config}")]
    JointCount { roadmap: usize, config: usize },
    #[error("{which} has {got} angles, expected {expected} (one per learned joint)")]
    Dimension {
        which: Endpoint,
        expected: usize,
        got: usize,
    },
    #[error("{which} {joint} = {value}° is outside its limits [{lo}°, {hi}°]")]
    OutsideLimits {
        which: Endpoint,
        joint: String,
        value: f64,
        lo: f64,
        hi: f64,
    },
    #[error("{which} is in a blocked region: {reason}")]
    Blocked { which: Endpoint, reason: Blocker },
    #[error(
        "the goal lies {distance_deg:.1}° (weighted) from the nearest roadmap node, outside plan.seen_radius_deg = {radius_deg}°: the cameras never saw the arm near it, so its estimate and the motion's supervision are unchecked there (plan --allow-unseen takes it anyway)"
    )]
    Unseen { distance_deg: f64, radius_deg: f64 },
    #[error(
        "no roadmap node can be reached from the {which} by a free straight move ({tried} nearest free nodes tried; raise plan.connect_candidates or train closer to it)"
    )]
    NoConnection { which: Endpoint, tried: usize },
    #[error(
        "start and goal lie in different components of the roadmap: the start reaches component(s) {start:?}, the goal component(s) {goal:?}, of {components}; more training configurations or a larger plan.neighbours would join them"
    )]
    Components {
        start: Vec<u32>,
        goal: Vec<u32>,
        components: usize,
    },
    #[error(
        "the goal is unreachable: the obstacles cut every roadmap path from the start to the goal ({blocked} of {nodes} nodes blocked)"
    )]
    Unreachable { blocked: usize, nodes: usize },
    #[error(
        "the report graph found no collision-free path after {0} repairs of blocked hops between clusters (its edges are long jumps; graph = \"knn\" checks edges)"
    )]
    RepairLimit(usize),
    #[error("{got} node silhouettes given for a roadmap of {expected} nodes")]
    SilhouetteCount { expected: usize, got: usize },
    #[error(
        "obstacle silhouette of camera {camera} is {got:?} cells but node silhouettes are {expected:?}"
    )]
    MaskSize {
        camera: usize,
        expected: (u32, u32),
        got: (u32, u32),
    },
    #[error(
        "waypoint {index} has {joint} at {value}°, outside its limits: the roadmap was built under other limits, retrain it"
    )]
    WaypointOutsideLimits {
        index: usize,
        joint: String,
        value: f64,
    },
}

/// A visual obstacle and the roadmap's node silhouettes it is tested against.
#[derive(Clone, Copy)]
pub struct VisualInput<'a> {
    pub obstacle: &'a VisualObstacle,
    /// One pair (camera 0, camera 1) per roadmap node, in node order: the
    /// model file's.
    pub silhouettes: &'a Silhouettes,
}

/// What a query must avoid besides the floor and the arm itself.
#[derive(Clone, Copy, Default)]
pub struct Obstacles<'a> {
    pub keep_out: &'a [KeepOutBox],
    pub visual: Option<VisualInput<'a>>,
}

/// A planned motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub graph: GraphKind,
    /// Roadmap nodes the search went through, A1 … B1.
    pub nodes: Vec<u32>,
    /// The shortcut path: start, the nodes kept, goal.
    pub path: Vec<Vec<f64>>,
    /// Commanded configurations after the start, with arrival times.
    pub waypoints: Vec<Waypoint>,
    /// Joint-space length of `path` (weighted degrees).
    pub length_deg: f64,
    /// Expected execution time of the waypoints, in seconds.
    pub duration_s: f64,
}

/// How a plan relates to the straight move and to the seen region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathMetrics {
    /// Weighted joint-space length of the straight move start → goal.
    pub straight_deg: f64,
    /// The largest distance of any check sample of the path from its
    /// nearest roadmap node (weighted degrees).
    pub max_node_distance_deg: f64,
}

/// A roadmap with one set of obstacles applied, ready for queries.
pub struct Planner<'a> {
    roadmap: &'a Roadmap,
    check: StaticCheck<'a>,
    joint_names: Vec<&'a str>,
    sampling: Sampling,
    /// Whether the roadmap's stored checks (nodes, kNN edges) hold for this arm and sampling.
    trust_build: bool,
    keep_out: &'a [KeepOutBox],
    visual: Option<VisualBlock>,
    /// Nodes this planner may visit.
    free: Vec<bool>,
    /// Why each node this query's obstacles block is blocked.
    blocked: Vec<(u32, Blocker)>,
    model: ExecutionModel,
    candidates: usize,
    seen_radius_deg: f64,
    shortcut_deviation_deg: f64,
    allow_unseen_goal: bool,
}

impl<'a> Planner<'a> {
    /// Applies `obstacles` to `roadmap` for the arm and `[plan]` settings
    /// given; waypoints are timed by `model`.
    pub fn new(
        roadmap: &'a Roadmap,
        arm: &'a ArmConfig,
        plan: &'a PlanConfig,
        obstacles: Obstacles<'a>,
        model: ExecutionModel,
    ) -> Result<Self, PlanError> {
        if arm.learned.len() != roadmap.dim() {
            return Err(PlanError::JointCount {
                roadmap: roadmap.dim(),
                config: arm.learned.len(),
            });
        }
        let check = StaticCheck::new(arm);
        let sampling = Sampling::from_config(plan);
        let trust_build = roadmap.checked_for(arm) && roadmap.sampling() == sampling;
        let visual = match obstacles.visual {
            None => None,
            Some(v) => Some(visual_block(roadmap, v)?),
        };
        let n = roadmap.len() as u32;
        let mut free = Vec::with_capacity(n as usize);
        let mut blocked = Vec::new();
        for i in 0..n {
            let q = roadmap.node(i);
            let statically = if trust_build {
                roadmap.is_valid(i)
            } else {
                roadmap.is_valid(i) && check.point(q).is_none()
            };
            let reason = obstacles
                .keep_out
                .iter()
                .position(|b| b.contains(q))
                .map(|index| Blocker::KeepOut { index })
                .or_else(|| {
                    visual
                        .as_ref()
                        .is_some_and(|v| v.blocked[i as usize])
                        .then_some(Blocker::Obstacle)
                });
            if let Some(r) = reason {
                blocked.push((i, r));
            }
            free.push(statically && reason.is_none());
        }
        Ok(Self {
            roadmap,
            check,
            joint_names: arm.learned_joints().map(|j| j.name.as_str()).collect(),
            sampling,
            trust_build,
            keep_out: obstacles.keep_out,
            visual,
            free,
            blocked,
            model,
            candidates: plan.connect_candidates,
            seen_radius_deg: plan.seen_radius_deg,
            shortcut_deviation_deg: plan.shortcut_deviation_deg,
            allow_unseen_goal: false,
        })
    }

    /// This planner, taking goals outside the seen region when `allow`
    /// (the client asked for one explicitly) instead of refusing them.
    pub fn allow_unseen_goal(mut self, allow: bool) -> Self {
        self.allow_unseen_goal = allow;
        self
    }

    /// The region within `plan.seen_radius_deg` of a node.
    pub fn seen(&self) -> SeenRegion<'a> {
        SeenRegion::new(self.roadmap, self.seen_radius_deg)
    }

    /// `plan` against the straight move and the seen region.
    pub fn metrics(&self, plan: &Plan) -> PathMetrics {
        let (first, last) = (&plan.path[0], &plan.path[plan.path.len() - 1]);
        PathMetrics {
            straight_deg: self.roadmap.distance(first, last),
            max_node_distance_deg: self.seen().max_distance(&plan.path, &self.sampling),
        }
    }

    /// Nodes this planner's obstacles block, with the reason.
    pub fn blocked_nodes(&self) -> &[(u32, Blocker)] {
        &self.blocked
    }

    /// Whether a query may visit node `i`.
    pub fn node_is_free(&self, i: u32) -> bool {
        self.free[i as usize]
    }

    /// Plans from `start` to `goal` (learned joints, degrees) on `graph`.
    pub fn plan(&self, start: &[f64], goal: &[f64], graph: GraphKind) -> Result<Plan, PlanError> {
        self.check_endpoint(start, Endpoint::Start)?;
        self.check_endpoint(goal, Endpoint::Goal)?;
        let seen = self.seen();
        let goal_distance = self.roadmap.node_distance(goal);
        let goal_seen = goal_distance <= self.seen_radius_deg;
        if !goal_seen && !self.allow_unseen_goal {
            return Err(PlanError::Unseen {
                distance_deg: goal_distance,
                radius_deg: self.seen_radius_deg,
            });
        }
        let from = self.connect(start, Endpoint::Start, seen.contains(start))?;
        let to = self.connect(goal, Endpoint::Goal, goal_seen)?;
        let nodes = match graph {
            GraphKind::Knn => {
                let (a, b) = self.pick_pair(&from, &to)?;
                self.knn_search(a, b)?
            }
            GraphKind::Report => self.report_search(from[0].0, to[0].0)?,
        };
        let mut full: Vec<Vec<f64>> = Vec::with_capacity(nodes.len() + 2);
        full.push(start.to_vec());
        full.extend(nodes.iter().map(|&i| self.roadmap.node(i).to_vec()));
        full.push(goal.to_vec());
        let scaled: Vec<Vec<f64>> = full.iter().map(|q| self.roadmap.scaled_point(q)).collect();
        let keep = shortcut(&full, |i, j| {
            let (a, b) = (&full[i], &full[j]);
            deviation(&scaled[i..=j]) <= self.shortcut_deviation_deg
                && seen.covers(a, b, [false; 2], &self.sampling)
                && self.segment_blocker(a, b, None, None, true).is_none()
        });
        let path: Vec<Vec<f64>> = keep.into_iter().map(|i| full[i].clone()).collect();
        let waypoints = waypoints(&path, &self.sampling, &self.model);
        self.check_waypoint_limits(&waypoints)?;
        Ok(Plan {
            graph,
            nodes,
            length_deg: length(&path, |a, b| self.roadmap.distance(a, b)),
            duration_s: waypoints.last().map_or(0.0, |w| w.t_s),
            path,
            waypoints,
        })
    }

    /// What blocks configuration `q`, if anything.
    pub fn point_blocker(&self, q: &[f64]) -> Option<Blocker> {
        if let Some(b) = self.check.point(q) {
            return Some(b);
        }
        if let Some(index) = self.keep_out.iter().position(|b| b.contains(q)) {
            return Some(Blocker::KeepOut { index });
        }
        let v = self.visual.as_ref()?;
        v.blocked[self.roadmap.nearest_node(q) as usize].then_some(Blocker::Obstacle)
    }

    /// What blocks the straight move a → b (end points included), if anything.
    pub fn move_blocker(&self, a: &[f64], b: &[f64]) -> Option<Blocker> {
        self.point_blocker(a)
            .or_else(|| self.point_blocker(b))
            .or_else(|| self.segment_blocker(a, b, None, None, true))
    }

    /// What blocks the straight move a → b between its end points (which
    /// the caller has checked), if anything. `a_node`/`b_node` name the
    /// roadmap nodes the ends are, when they are. `with_static` checks floor
    /// and self contact too.
    fn segment_blocker(
        &self,
        a: &[f64],
        b: &[f64],
        a_node: Option<u32>,
        b_node: Option<u32>,
        with_static: bool,
    ) -> Option<Blocker> {
        if let Some(index) = self.keep_out.iter().position(|k| k.meets_segment(a, b)) {
            return Some(Blocker::KeepOut { index });
        }
        if with_static && let Some(blocker) = self.check.segment(a, b, &self.sampling) {
            return Some(blocker);
        }
        let v = self.visual.as_ref().filter(|v| v.any())?;
        let dim = a.len();
        let (mut sa, mut sb) = ([0.0; MAX_JOINTS], [0.0; MAX_JOINTS]);
        self.roadmap.scale_into(a, &mut sa);
        self.roadmap.scale_into(b, &mut sb);
        let (sa, sb) = (&sa[..dim], &sb[..dim]);
        // A sample within len/2 of an end whose nearest blocked node is
        // farther than len has a free node nearer than any blocked one.
        let len = dist(sa, sb);
        let clear = |node: Option<u32>, p: &[f64]| match node {
            Some(i) => v.node_clearance(i, p),
            None => v.clearance_of(p),
        };
        let (skip_first, skip_second) = (clear(a_node, sa) > len, clear(b_node, sb) > len);
        if skip_first && skip_second {
            return None;
        }
        let n = self.sampling.check_intervals(a, b);
        let mut s = [0.0; MAX_JOINTS];
        (1..n).find_map(|i| {
            let t = i as f64 / n as f64;
            if (t <= 0.5 && skip_first) || (t > 0.5 && skip_second) {
                return None;
            }
            lerp_into(sa, sb, t, &mut s[..dim]);
            let near = self.roadmap.tree().nearest(&s[..dim], |_, _| true);
            near.filter(|&(id, _)| v.blocked[id as usize])
                .map(|_| Blocker::Obstacle)
        })
    }

    fn check_endpoint(&self, q: &[f64], which: Endpoint) -> Result<(), PlanError> {
        let expected = self.roadmap.dim();
        if q.len() != expected {
            return Err(PlanError::Dimension {
                which,
                expected,
                got: q.len(),
            });
        }
        match self.point_blocker(q) {
            None => Ok(()),
            Some(Blocker::Limits { joint }) => Err(PlanError::OutsideLimits {
                which,
                joint: self.joint_names[joint].to_string(),
                value: q[joint],
                lo: self.check.limits()[joint][0],
                hi: self.check.limits()[joint][1],
            }),
            Some(reason) => Err(PlanError::Blocked { which, reason }),
        }
    }

    /// Free nodes `q` reaches by a free straight move, nearest first, with
    /// distances; a move that stays seen when `q` is (else the end's own
    /// unseen stretch could not be left).
    fn connect(
        &self,
        q: &[f64],
        which: Endpoint,
        q_seen: bool,
    ) -> Result<Vec<(u32, f64)>, PlanError> {
        let seen = self.seen();
        let mut s = [0.0; MAX_JOINTS];
        self.roadmap.scale_into(q, &mut s);
        let mut near = Vec::new();
        self.roadmap.tree().knn_into(
            &s[..q.len()],
            self.candidates,
            |id, _| self.free[id as usize],
            &mut near,
        );
        let reachable: Vec<(u32, f64)> = near
            .iter()
            .filter(|&&(_, id)| {
                let node = self.roadmap.node(id);
                (!q_seen || seen.covers(q, node, [false, true], &self.sampling))
                    && self
                        .segment_blocker(q, node, None, Some(id), true)
                        .is_none()
            })
            .map(|&(d2, id)| (id, d2.sqrt()))
            .collect();
        if reachable.is_empty() {
            return Err(PlanError::NoConnection {
                which,
                tried: near.len(),
            });
        }
        Ok(reachable)
    }

    /// The start and goal nodes in one kNN component nearest to their ends.
    fn pick_pair(&self, from: &[(u32, f64)], to: &[(u32, f64)]) -> Result<(u32, u32), PlanError> {
        let comp = |i: u32| self.roadmap.component(i);
        let best = from
            .iter()
            .flat_map(|&(a, da)| {
                to.iter()
                    .filter(move |&&(b, _)| comp(a) == comp(b))
                    .map(move |&(b, db)| (da + db, a, b))
            })
            .min_by(|x, y| x.0.total_cmp(&y.0));
        match best {
            Some((_, a, b)) => Ok((a, b)),
            None => {
                let labels = |ends: &[(u32, f64)]| {
                    let mut c: Vec<u32> = ends.iter().map(|&(i, _)| comp(i)).collect();
                    c.sort_unstable();
                    c.dedup();
                    c
                };
                Err(PlanError::Components {
                    start: labels(from),
                    goal: labels(to),
                    components: self.roadmap.valid_components(),
                })
            }
        }
    }

    fn unreachable(&self) -> PlanError {
        PlanError::Unreachable {
            blocked: self.blocked.len(),
            nodes: self.roadmap.len(),
        }
    }

    fn knn_search(&self, a: u32, b: u32) -> Result<Vec<u32>, PlanError> {
        let rm = self.roadmap;
        let check_edges = !self.trust_build
            || !self.keep_out.is_empty()
            || self.visual.as_ref().is_some_and(|v| v.any());
        let goal = rm.scaled(b);
        let seen = self.seen();
        let found = astar(
            rm.knn(),
            a,
            b,
            |v| dist(rm.scaled(v), goal),
            |v| self.free[v as usize],
            |u, v| {
                seen.covers(rm.node(u), rm.node(v), [true; 2], &self.sampling)
                    && (!check_edges
                        || self
                            .segment_blocker(
                                rm.node(u),
                                rm.node(v),
                                Some(u),
                                Some(v),
                                !self.trust_build,
                            )
                            .is_none())
            },
        );
        found.map(|(p, _)| p).ok_or_else(|| self.unreachable())
    }

    /// Dijkstra over the report graph's clusters, then a node per cluster:
    /// the free member nearest the previous node whose hop is collision-free.
    /// A cluster pair with no free hop is taken out and the search re-run.
    fn report_search(&self, a: u32, b: u32) -> Result<Vec<u32>, PlanError> {
        let rm = self.roadmap;
        let rg = rm.report();
        let k = rg.clusters();
        let passable: Vec<bool> = (0..k as u32)
            .map(|c| rg.members(c).iter().any(|&m| self.free[m as usize]))
            .collect();
        let seen = self.seen();
        let hop_ok = |u: u32, v: u32| {
            let (a, b) = (rm.node(u), rm.node(v));
            seen.covers(a, b, [true; 2], &self.sampling)
                && self.segment_blocker(a, b, Some(u), Some(v), true).is_none()
        };
        let mut forbidden: Option<Forbidden> = None;
        for _ in 0..REPORT_REPAIRS {
            let (seq, _) = rg
                .cluster_path(a, b, &passable, forbidden.as_ref())
                .ok_or_else(|| self.unreachable())?;
            let mut path = vec![a];
            let mut broken = None;
            for (i, &c) in seq.iter().enumerate().skip(1) {
                let prev = path[path.len() - 1];
                let next = if i == seq.len() - 1 {
                    hop_ok(prev, b).then_some(b)
                } else {
                    let mut members: Vec<u32> = rg
                        .members(c)
                        .iter()
                        .copied()
                        .filter(|&m| m != prev && self.free[m as usize])
                        .collect();
                    let d = |m: u32| dist(rm.scaled(prev), rm.scaled(m));
                    members.sort_by(|&x, &y| d(x).total_cmp(&d(y)));
                    members.into_iter().find(|&m| hop_ok(prev, m))
                };
                match next {
                    Some(m) => path.push(m),
                    None => {
                        broken = Some((rg.cluster_of(prev), c));
                        break;
                    }
                }
            }
            match broken {
                None => return Ok(path),
                Some((x, y)) => forbidden
                    .get_or_insert_with(|| Forbidden::new(k))
                    .insert(x, y),
            }
        }
        Err(PlanError::RepairLimit(REPORT_REPAIRS))
    }

    fn check_waypoint_limits(&self, waypoints: &[Waypoint]) -> Result<(), PlanError> {
        for (index, w) in waypoints.iter().enumerate() {
            if let Some(j) = w
                .joints_deg
                .iter()
                .zip(self.check.limits())
                .position(|(v, l)| !(*v >= l[0] && *v <= l[1]))
            {
                return Err(PlanError::WaypointOutsideLimits {
                    index,
                    joint: self.joint_names[j].to_string(),
                    value: w.joints_deg[j],
                });
            }
        }
        Ok(())
    }
}

fn visual_block(roadmap: &Roadmap, v: VisualInput) -> Result<VisualBlock, PlanError> {
    if v.silhouettes.len() != roadmap.len() {
        return Err(PlanError::SilhouetteCount {
            expected: roadmap.len(),
            got: v.silhouettes.len(),
        });
    }
    let expected = (v.silhouettes.width, v.silhouettes.height);
    for (camera, got) in v.obstacle.size().into_iter().enumerate() {
        if got != expected {
            return Err(PlanError::MaskSize {
                camera,
                expected,
                got,
            });
        }
    }
    Ok(VisualBlock::new(
        v.obstacle,
        v.silhouettes,
        roadmap.scaled_all(),
        roadmap.dim(),
    ))
}
