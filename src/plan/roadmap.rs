//! The roadmap: the training configurations as nodes, the kNN graph over
//! them with collision-free edges and its connected components, and the
//! report's k-means clusters. Built once (by `visroad train`) and stored in
//! the model file via [`Roadmap::to_bytes`]; obstacles are applied per
//! query, never baked in.
//!
//! The report graph clusters either the nodes' weighted joint angles or one
//! vector per node given by the caller (the training image vectors,
//! `plan.report_space = "image"`): the rank weights only need distances
//! between centroids, so the graph's search is the same either way, and the
//! roadmap stores which space its centroids live in.
//!
//! Nodes keep the index of the training configuration they came from. A
//! node outside the joint limits or touching the floor or itself stays in
//! the list (its index and silhouette still count as "nearest stored
//! silhouette") but is never visited.

use std::time::Instant;

use super::codec::{Reader, Writer};
use super::graph::Csr;
use super::kdtree::KdTree;
use super::par::par_map;
use super::report::ReportGraph;
use super::validity::{Sampling, StaticCheck};
use crate::config::plan_limits::{
    CHECK_STEP_DEG, JOINT_WEIGHT, MAX_CLUSTERS, MAX_NEIGHBOURS, MAX_STEP_DEG,
};
use crate::config::{ArmConfig, PlanConfig, ReportSpace};
use crate::kinematics::FILE_ANGLE_MARGIN_DEG;

const MAGIC: &[u8; 4] = b"VRRM";
/// Version 2 added the report graph's space; version 1 clustered joints.
const VERSION: u32 = 2;
/// Coordinates of an image vector the report graph accepts (`learn.basis_dims` at most).
const MAX_REPORT_DIM: usize = 2_000;

/// Configurations a roadmap cannot be built from, or bytes that are not one.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RoadmapError {
    #[error("no training configurations to build a roadmap from")]
    Empty,
    #[error("configuration {index} has {got} angles, expected {expected} (one per learned joint)")]
    Dimension {
        index: usize,
        expected: usize,
        got: usize,
    },
    #[error("configuration {index} has an angle that is not a finite number")]
    NotFinite { index: usize },
    #[error(
        "none of the {n} configurations is inside the joint limits and free of floor and self contact"
    )]
    NoValidNode { n: usize },
    #[error("the report graph's image vectors: {0}")]
    ReportVectors(String),
    #[error("roadmap data is corrupt: {0}")]
    Corrupt(String),
}

/// What the report graph's k-means and rank weights are measured on.
#[derive(Debug, Clone, Copy)]
pub enum ReportPoints<'a> {
    /// The nodes' weighted joint angles.
    Joints,
    /// One vector of `dim` coordinates per node, in node order: the training
    /// image vectors in the model's basis.
    Image { vectors: &'a [f64], dim: usize },
}

/// How long each part of a build took, and what came out.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildStats {
    /// Node checks, weighting, the kd-tree and the kNN graph's components
    /// (both graphs need them).
    pub common_ms: f64,
    pub knn_ms: f64,
    pub report_ms: f64,
    pub valid_nodes: usize,
    pub knn_edges: usize,
    pub components: usize,
    pub clusters: usize,
    pub kmeans_iterations: usize,
    pub kmeans_converged: bool,
}

/// Nodes, both graphs and the derived search structures.
#[derive(Debug, Clone)]
pub struct Roadmap {
    dim: usize,
    /// Node angles in degrees, `dim` per node.
    nodes: Vec<f64>,
    weights: Vec<f64>,
    /// The resolution the kNN edges were checked at.
    sampling: Sampling,
    /// [`arm_fingerprint`] of the geometry and limits nodes and edges were checked against.
    arm: u64,
    valid: Vec<bool>,
    knn: Csr,
    report: ReportGraph,
    report_space: ReportSpace,
    /// Weighted coordinates (`w_j * q_j`), the space every distance is taken in.
    scaled: Vec<f64>,
    tree: KdTree,
    component: Vec<u32>,
    components: usize,
}

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

impl Roadmap {
    /// Builds both graphs over `configs` (learned joints, degrees) with the
    /// arm's geometry and the `[plan]` settings; `kmeans_seed` seeds the
    /// report graph's clustering of `report` (`plan.report_space` is the
    /// caller's to map to it: `bundle::build_roadmap` does).
    pub fn build(
        arm: &ArmConfig,
        plan: &PlanConfig,
        kmeans_seed: u64,
        configs: &[Vec<f64>],
        report: ReportPoints,
    ) -> Result<(Self, BuildStats), RoadmapError> {
        let t0 = Instant::now();
        let dim = arm.learned.len();
        if configs.is_empty() {
            return Err(RoadmapError::Empty);
        }
        for (index, q) in configs.iter().enumerate() {
            if q.len() != dim {
                return Err(RoadmapError::Dimension {
                    index,
                    expected: dim,
                    got: q.len(),
                });
            }
            if q.iter().any(|v| !v.is_finite()) {
                return Err(RoadmapError::NotFinite { index });
            }
        }
        let (report_space, report_points, report_dim) = match report {
            ReportPoints::Joints => (ReportSpace::Joints, None, dim),
            ReportPoints::Image { vectors, dim: d } => {
                check_report_vectors(vectors, d, configs.len())?;
                (ReportSpace::Image, Some(vectors), d)
            }
        };
        let check = StaticCheck::new(arm);
        let valid = par_map(configs.len(), |i| check.point(&configs[i]).is_none());
        let n_valid = valid.iter().filter(|&&v| v).count();
        if n_valid == 0 {
            return Err(RoadmapError::NoValidNode { n: configs.len() });
        }
        let nodes: Vec<f64> = configs.iter().flatten().copied().collect();
        let weights = plan.joint_weights.clone();
        let scaled = scale_all(&nodes, &weights);
        let tree = KdTree::new(&scaled, dim);
        let common_ms = ms_since(t0);

        let t1 = Instant::now();
        let sampling = Sampling::from_config(plan);
        let knn = knn_graph(&nodes, &scaled, dim, &tree, &valid, plan, &check);
        let knn_ms = ms_since(t1);

        let t2 = Instant::now();
        let (report, km) = ReportGraph::build(
            report_points.unwrap_or(&scaled),
            report_dim,
            plan.clusters,
            plan.kmeans_max_iterations,
            kmeans_seed,
        );
        let report_ms = ms_since(t2);

        // Components are found here, with the search structures.
        let t3 = Instant::now();
        let knn_edges = knn.edge_count();
        let roadmap = Self::assemble(
            nodes,
            weights,
            sampling,
            arm_fingerprint(arm),
            valid,
            knn,
            (report, report_space),
        );
        let stats = BuildStats {
            common_ms: common_ms + ms_since(t3),
            knn_ms,
            report_ms,
            valid_nodes: n_valid,
            knn_edges,
            components: roadmap.valid_components(),
            clusters: roadmap.report.clusters(),
            kmeans_iterations: km.iterations,
            kmeans_converged: km.converged,
        };
        Ok((roadmap, stats))
    }

    /// The roadmap from its stored parts, with the structures derived from them.
    fn assemble(
        nodes: Vec<f64>,
        weights: Vec<f64>,
        sampling: Sampling,
        arm: u64,
        valid: Vec<bool>,
        knn: Csr,
        (report, report_space): (ReportGraph, ReportSpace),
    ) -> Self {
        let dim = weights.len();
        let scaled = scale_all(&nodes, &weights);
        let tree = KdTree::new(&scaled, dim);
        let (component, components) = knn.components();
        Self {
            dim,
            nodes,
            weights,
            sampling,
            arm,
            valid,
            knn,
            report,
            report_space,
            scaled,
            tree,
            component,
            components,
        }
    }

    /// Number of nodes (training configurations).
    pub fn len(&self) -> usize {
        self.valid.len()
    }

    pub fn is_empty(&self) -> bool {
        self.valid.is_empty()
    }

    /// Number of learned joints per node.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Node `i`'s angles in degrees.
    pub fn node(&self, i: u32) -> &[f64] {
        &self.nodes[i as usize * self.dim..(i as usize + 1) * self.dim]
    }

    /// Whether node `i` is inside the limits and free of floor and self contact.
    pub fn is_valid(&self, i: u32) -> bool {
        self.valid[i as usize]
    }

    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The resolution the kNN graph's edges were checked at.
    pub fn sampling(&self) -> Sampling {
        self.sampling
    }

    /// Whether nodes and edges were checked against exactly this arm's
    /// geometry, limits and fixed joints (else a query re-checks them).
    pub fn checked_for(&self, arm: &ArmConfig) -> bool {
        self.arm == arm_fingerprint(arm)
    }

    pub fn knn(&self) -> &Csr {
        &self.knn
    }

    pub fn report(&self) -> &ReportGraph {
        &self.report
    }

    /// What the report graph's clusters were measured on.
    pub fn report_space(&self) -> ReportSpace {
        self.report_space
    }

    /// kNN-graph component of node `i`.
    pub fn component(&self, i: u32) -> u32 {
        self.component[i as usize]
    }

    /// Nodes in each kNN-graph component label.
    pub fn component_sizes(&self) -> Vec<usize> {
        let mut sizes = vec![0; self.components];
        for &c in &self.component {
            sizes[c as usize] += 1;
        }
        sizes
    }

    /// Components that hold at least one valid node.
    pub fn valid_components(&self) -> usize {
        count_valid_components(&self.component, &self.valid)
    }

    pub(super) fn scaled(&self, i: u32) -> &[f64] {
        &self.scaled[i as usize * self.dim..(i as usize + 1) * self.dim]
    }

    pub(super) fn scaled_all(&self) -> &[f64] {
        &self.scaled
    }

    pub(super) fn tree(&self) -> &KdTree {
        &self.tree
    }

    /// Weighted coordinates of `q` into `out`.
    pub(super) fn scale_into(&self, q: &[f64], out: &mut [f64]) {
        for ((o, v), w) in out.iter_mut().zip(q).zip(&self.weights) {
            *o = v * w;
        }
    }

    /// The node nearest to `q` (learned joints, degrees), valid or not: the
    /// one whose stored silhouette stands for `q`.
    pub fn nearest_node(&self, q: &[f64]) -> u32 {
        let mut s = [0.0; crate::kinematics::MAX_JOINTS];
        self.scale_into(q, &mut s);
        self.tree
            .nearest(&s[..self.dim], |_, _| true)
            .expect("a roadmap has nodes")
            .0
    }

    /// Up to `k` nodes nearest to `q` (learned joints, degrees), valid or
    /// not, within `radius_deg` (weighted degrees), nearest first; always at
    /// least the nearest one.
    pub fn nodes_near(&self, q: &[f64], radius_deg: f64, k: usize) -> Vec<u32> {
        let mut s = [0.0; crate::kinematics::MAX_JOINTS];
        self.scale_into(q, &mut s);
        let mut out = Vec::with_capacity(k.max(1));
        let r2 = radius_deg * radius_deg;
        self.tree
            .knn_into(&s[..self.dim], k.max(1), |_, _| true, &mut out);
        out.iter()
            .enumerate()
            .filter(|&(rank, &(d2, _))| rank == 0 || d2 <= r2)
            .map(|(_, &(_, id))| id)
            .collect()
    }

    /// `q` (learned joints, degrees) in the weighted coordinates, in which
    /// the Euclidean distance is the planner's metric.
    pub(super) fn scaled_point(&self, q: &[f64]) -> Vec<f64> {
        let mut s = vec![0.0; q.len()];
        self.scale_into(q, &mut s);
        s
    }

    /// Weighted joint-space distance from `q` (learned joints, degrees) to
    /// the nearest node, valid or not: every node is a filmed configuration.
    pub fn node_distance(&self, q: &[f64]) -> f64 {
        let mut s = [0.0; crate::kinematics::MAX_JOINTS];
        self.scale_into(q, &mut s);
        self.scaled_node_distance(&s[..self.dim])
    }

    /// [`Roadmap::node_distance`] of a point already in weighted coordinates.
    pub(super) fn scaled_node_distance(&self, s: &[f64]) -> f64 {
        self.tree
            .nearest(s, |_, _| true)
            .expect("a roadmap has nodes")
            .1
            .sqrt()
    }

    /// Whether the cameras have seen `q`: `Some(distance to the nearest
    /// node)` when that lies within `radius_deg` (weighted degrees, the
    /// planner's metric; `plan.seen_radius_deg`), else `None`.
    pub fn seen(&self, q: &[f64], radius_deg: f64) -> Option<f64> {
        let d = self.node_distance(q);
        (d <= radius_deg).then_some(d)
    }

    /// Weighted joint-space distance.
    pub fn distance(&self, a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .zip(&self.weights)
            .map(|((x, y), w)| (w * (x - y)).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// The roadmap as bytes for the model file (its checksum covers them).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer::default();
        w.bytes.extend_from_slice(MAGIC);
        w.u32(VERSION);
        w.u32(self.dim as u32);
        w.u32(self.len() as u32);
        w.f64s(&self.weights);
        w.f64(self.sampling.check_step_deg);
        w.f64(self.sampling.max_step_deg);
        w.bytes.extend_from_slice(&self.arm.to_le_bytes());
        w.f64s(&self.nodes);
        w.bytes.extend(self.valid.iter().map(|&v| v as u8));
        let edges: Vec<(u32, u32, f64)> = (0..self.len() as u32)
            .flat_map(|u| {
                self.knn
                    .neighbours(u)
                    .filter(move |&(v, _)| v > u)
                    .map(move |(v, wt)| (u, v, wt))
            })
            .collect();
        w.u32(edges.len() as u32);
        for (u, v, wt) in edges {
            w.u32(u);
            w.u32(v);
            w.f64(wt);
        }
        w.u32(self.report.clusters() as u32);
        w.bytes.push(match self.report_space {
            ReportSpace::Joints => 0,
            ReportSpace::Image => 1,
        });
        w.u32(self.report.dim() as u32);
        w.f64s(self.report.centroids());
        for &a in self.report.assignment() {
            w.u32(a);
        }
        w.bytes
    }

    /// Reads [`Roadmap::to_bytes`] output, checking every count, index and
    /// number, and rebuilds the derived structures. `bounds` is the range
    /// each joint's angle may take in a file
    /// ([`ArmConfig::file_angle_bounds`]): node angles and centroids outside
    /// it, and counts and steps outside the configured limits
    /// ([`crate::config::plan`]), are refused naming the field, as a
    /// configuration with them would be.
    pub fn from_bytes(bytes: &[u8], bounds: &[[f64; 2]]) -> Result<Self, RoadmapError> {
        decode(bytes, bounds).map_err(RoadmapError::Corrupt)
    }
}

/// FNV-1a over everything of the arm a node or edge check depends on:
/// stable across builds and platforms, unlike `std`'s hasher.
fn arm_fingerprint(arm: &ArmConfig) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    };
    let l = &arm.links;
    for v in [l.base_m, l.upper_arm_m, l.forearm_m, l.tool_m]
        .iter()
        .chain(&arm.radii_m)
    {
        eat(&v.to_le_bytes());
    }
    for &i in &arm.learned {
        eat(&(i as u64).to_le_bytes());
    }
    for j in &arm.joints {
        for v in [j.limits_deg[0], j.limits_deg[1], j.fixed_deg] {
            eat(&v.to_le_bytes());
        }
    }
    eat(&crate::kinematics::collision::CLEARANCE_M.to_le_bytes());
    h
}

fn scale_all(nodes: &[f64], weights: &[f64]) -> Vec<f64> {
    nodes
        .chunks_exact(weights.len())
        .flat_map(|q| q.iter().zip(weights).map(|(v, w)| v * w))
        .collect()
}

fn count_valid_components(component: &[u32], valid: &[bool]) -> usize {
    let mut labels: Vec<u32> = component
        .iter()
        .zip(valid)
        .filter(|(_, v)| **v)
        .map(|(c, _)| *c)
        .collect();
    labels.sort_unstable();
    labels.dedup();
    labels.len()
}

/// The kNN graph: each valid node linked to its `plan.neighbours` nearest
/// valid nodes at least `min_separation_deg` away (weighted), edges kept
/// when the straight move is free of floor and self contact.
fn knn_graph(
    nodes: &[f64],
    scaled: &[f64],
    dim: usize,
    tree: &KdTree,
    valid: &[bool],
    plan: &PlanConfig,
    check: &StaticCheck,
) -> Csr {
    let n = valid.len();
    let sampling = &Sampling::from_config(plan);
    let min2 = plan.min_separation_deg * plan.min_separation_deg;
    let mut candidates: Vec<(u32, u32, f64)> = par_map(n, |i| {
        let mut out = Vec::with_capacity(plan.neighbours);
        if valid[i] {
            let p = &scaled[i * dim..(i + 1) * dim];
            tree.knn_into(
                p,
                plan.neighbours,
                |id, d2| id as usize != i && valid[id as usize] && d2 >= min2,
                &mut out,
            );
        }
        out.into_iter()
            .map(|(d2, j)| ((i as u32).min(j), (i as u32).max(j), d2.sqrt()))
            .collect::<Vec<_>>()
    })
    .into_iter()
    .flatten()
    .collect();
    candidates.sort_by_key(|a| (a.0, a.1));
    candidates.dedup_by(|a, b| (a.0, a.1) == (b.0, b.1));
    let node = |i: u32| &nodes[i as usize * dim..(i as usize + 1) * dim];
    let free = par_map(candidates.len(), |e| {
        let (u, v, _) = candidates[e];
        check.segment(node(u), node(v), sampling).is_none()
    });
    let edges: Vec<(u32, u32, f64)> = candidates
        .into_iter()
        .zip(free)
        .filter_map(|(e, ok)| ok.then_some(e))
        .collect();
    Csr::from_edges(n, &edges)
}

/// Image vectors for the report graph: `dim` finite coordinates for each of
/// `n` nodes.
fn check_report_vectors(vectors: &[f64], dim: usize, n: usize) -> Result<(), RoadmapError> {
    let bad = |m: String| Err(RoadmapError::ReportVectors(m));
    if !(1..=MAX_REPORT_DIM).contains(&dim) {
        return bad(format!(
            "{dim} coordinates each, expected 1 to {MAX_REPORT_DIM}"
        ));
    }
    if vectors.len() != n * dim {
        return bad(format!(
            "{} coordinates for {n} nodes of {dim} each",
            vectors.len()
        ));
    }
    match vectors.iter().position(|v| !v.is_finite()) {
        Some(i) => bad(format!(
            "vector {} has a coordinate that is not finite",
            i / dim
        )),
        None => Ok(()),
    }
}

/// `what`'s angles (`dim` per row) that lie outside `bounds`, as an error
/// naming the first.
fn check_angles(values: &[f64], bounds: &[[f64; 2]], what: &str) -> Result<(), String> {
    for (i, row) in values.chunks_exact(bounds.len()).enumerate() {
        for (j, (&a, &[lo, hi])) in row.iter().zip(bounds).enumerate() {
            if !(lo..=hi).contains(&a) {
                return Err(format!(
                    "{what} {i}: joint {j} = {a:?} deg lies outside [{lo}, {hi}] (its limits with a {FILE_ANGLE_MARGIN_DEG} degree margin)"
                ));
            }
        }
    }
    Ok(())
}

/// `value` of `field` inside the configured `[lo, hi]` of its key.
fn check_within(field: &str, value: f64, [lo, hi]: [f64; 2], key: &str) -> Result<(), String> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(format!(
            "{field} {value:?} lies outside [{lo}, {hi}] (the limits of {key})"
        ))
    }
}

fn decode(bytes: &[u8], bounds: &[[f64; 2]]) -> Result<Roadmap, String> {
    let mut r = Reader::new(bytes);
    if r.take(4, "magic")? != MAGIC {
        return Err("not a roadmap (bad magic)".into());
    }
    let version = r.u32("version")?;
    if !(1..=VERSION).contains(&version) {
        return Err(format!(
            "roadmap format version {version}, this program reads 1 to {VERSION}"
        ));
    }
    let dim = r.u32("joint count")? as usize;
    let n = r.u32("node count")? as usize;
    if dim == 0 || dim != bounds.len() || n == 0 {
        return Err(format!(
            "{n} nodes of {dim} joints, for an arm that learns {} joints",
            bounds.len()
        ));
    }
    let weights = r.f64s(dim, "joint weights")?;
    for &w in &weights {
        check_within("joint weight", w, JOINT_WEIGHT, "plan.joint_weights")?;
    }
    let sampling = Sampling {
        check_step_deg: r.f64("check step")?,
        max_step_deg: r.f64("max step")?,
    };
    check_within(
        "check step",
        sampling.check_step_deg,
        CHECK_STEP_DEG,
        "plan.check_step_deg",
    )?;
    check_within(
        "max step",
        sampling.max_step_deg,
        MAX_STEP_DEG,
        "plan.max_step_deg",
    )?;
    let arm = u64::from_le_bytes(r.take(8, "arm fingerprint")?.try_into().expect("8 bytes"));
    let nodes = r.f64s(n * dim, "node angles")?;
    check_angles(&nodes, bounds, "node")?;
    let valid = r
        .take(n, "node flags")?
        .iter()
        .map(|&b| match b {
            0 => Ok(false),
            1 => Ok(true),
            other => Err(format!("node flag {other} is neither 0 nor 1")),
        })
        .collect::<Result<Vec<bool>, String>>()?;
    let n_edges = r.u32("edge count")? as usize;
    // A kNN graph links each node to at most plan.neighbours others.
    if n_edges > n.saturating_mul(MAX_NEIGHBOURS) {
        return Err(format!(
            "edge count {n_edges} exceeds {n} nodes × {MAX_NEIGHBOURS} (the limit of plan.neighbours)"
        ));
    }
    let raw = r.take(
        n_edges.checked_mul(16).ok_or("edge count overflows")?,
        "edges",
    )?;
    let mut edges = Vec::with_capacity(n_edges);
    for e in raw.chunks_exact(16) {
        let u = u32::from_le_bytes(e[0..4].try_into().expect("4 bytes"));
        let v = u32::from_le_bytes(e[4..8].try_into().expect("4 bytes"));
        let w = f64::from_le_bytes(e[8..16].try_into().expect("8 bytes"));
        if u as usize >= n || v as usize >= n || u == v {
            return Err(format!("edge {u}-{v} does not join two of the {n} nodes"));
        }
        if !valid[u as usize] || !valid[v as usize] {
            return Err(format!("edge {u}-{v} touches an invalid node"));
        }
        if !(w.is_finite() && w >= 0.0) {
            return Err(format!("edge {u}-{v} has weight {w}"));
        }
        edges.push((u, v, w));
    }
    let k = r.u32("cluster count")? as usize;
    if k == 0 || k > n || k > MAX_CLUSTERS {
        return Err(format!(
            "cluster count {k} for {n} nodes (at most the nodes and {MAX_CLUSTERS}, the limit of plan.clusters)"
        ));
    }
    let (space, report_dim) = if version == 1 {
        (ReportSpace::Joints, dim)
    } else {
        let space = match r.take(1, "report space")?[0] {
            0 => ReportSpace::Joints,
            1 => ReportSpace::Image,
            other => {
                return Err(format!(
                    "report space {other} is neither 0 (joints) nor 1 (image)"
                ));
            }
        };
        let d = r.u32("report graph dimension")? as usize;
        let fits = match space {
            ReportSpace::Joints => d == dim,
            ReportSpace::Image => (1..=MAX_REPORT_DIM).contains(&d),
        };
        if !fits {
            return Err(format!(
                "report graph of {d} coordinates in {} space ({dim} joints; image vectors hold 1 to {MAX_REPORT_DIM})",
                space.name()
            ));
        }
        (space, d)
    };
    let centroids = r.f64s(k * report_dim, "centroids")?;
    if space == ReportSpace::Joints {
        check_angles(&centroids, bounds, "centroid")?;
    }
    let assignment = r.u32s(n, "cluster assignment")?;
    r.finish()?;
    let report = ReportGraph::from_parts(report_dim, centroids, assignment)?;
    let knn = Csr::from_edges(n, &edges);
    Ok(Roadmap::assemble(
        nodes,
        weights,
        sampling,
        arm,
        valid,
        knn,
        (report, space),
    ))
}
