//! `visroad dataset synth`: labelled datasets rendered by the simulator.
//!
//! `sequence` mode films the arm moving between commanded configurations
//! (like the report's 135 configurations in 32 videos), with the
//! controller's synchronised trapezoidal profile sampled at the camera rate,
//! so consecutive frames are correlated. Each target is random, or with
//! `dataset.tour = "cover"` the best of several random ones at filling the
//! learned volume: a tour of random targets, each pulled in to fit its
//! segment, wanders and leaves wide gaps between its paths. `random` mode draws
//! independent uniform configurations. Both stay inside the learned ranges
//! and reject poses that touch the floor or the arm itself.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::coverage::PoseSet;
use super::{DatasetError, DatasetWriter};
use crate::config::{Config, Tour};
use crate::imageio::FileFormat;
use crate::kinematics::collision;
use crate::sim::{Renderer, Scratch};
use visroad_crs::motion::SyncMove;

/// How configurations follow each other.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// Continuous motion between targets, sampled at the frame rate.
    Sequence,
    /// Independent uniform samples.
    Random,
}

/// What to synthesize.
#[derive(Debug, Clone)]
pub struct SynthSpec {
    pub n: usize,
    pub mode: Mode,
    pub seed: u64,
    /// Targets visited in sequence mode; `None` follows `dataset.frames_per_configuration`.
    pub configurations: Option<usize>,
    /// How frames and backgrounds are stored.
    pub frames: FileFormat,
}

/// Summary of a written dataset.
#[derive(Debug, Clone)]
pub struct SynthReport {
    pub frames: usize,
    pub configurations: usize,
}

/// Learned-joint angles for every frame of the spec (degrees).
pub fn plan_angles(cfg: &Config, spec: &SynthSpec) -> (Vec<Vec<f64>>, usize) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(spec.seed);
    match spec.mode {
        Mode::Random => (
            (0..spec.n).map(|_| sample_free(cfg, &mut rng)).collect(),
            spec.n,
        ),
        Mode::Sequence => sequence(cfg, spec, &mut rng),
    }
}

/// A uniform configuration inside the learned ranges that collides with nothing.
pub fn sample_free(cfg: &Config, rng: &mut impl Rng) -> Vec<f64> {
    loop {
        let q: Vec<f64> = cfg
            .arm
            .learned_joints()
            .map(|j| {
                let [lo, hi] = j.learn_range();
                rng.random_range(lo..=hi)
            })
            .collect();
        if collision::check(&cfg.arm, &cfg.arm.full_joints(&q)).is_none() {
            return q;
        }
    }
}

/// Whether the straight joint-space path between two learned-joint
/// configurations touches nothing (checked at 8 points).
pub fn path_is_free(cfg: &Config, from: &[f64], to: &[f64]) -> bool {
    const STEPS: usize = 8;
    (1..=STEPS).all(|s| {
        let t = s as f64 / STEPS as f64;
        let q: Vec<f64> = from.iter().zip(to).map(|(a, b)| a + (b - a) * t).collect();
        collision::check(&cfg.arm, &cfg.arm.full_joints(&q)).is_none()
    })
}

fn sequence(cfg: &Config, spec: &SynthSpec, rng: &mut impl Rng) -> (Vec<Vec<f64>>, usize) {
    let d = &cfg.dataset;
    let configs = spec
        .configurations
        .unwrap_or_else(|| spec.n.div_ceil(d.frames_per_configuration as usize))
        .clamp(1, spec.n.max(1));
    let speed: Vec<f64> = cfg
        .arm
        .learned_joints()
        .map(|j| j.max_speed_deg_s * d.speed_fraction)
        .collect();
    let accel: Vec<f64> = cfg
        .arm
        .learned_joints()
        .map(|j| j.max_accel_deg_s2 * d.accel_fraction)
        .collect();
    let dt = 1.0 / cfg.sim.fps;
    let candidates = match d.tour {
        Tour::Random => 1,
        Tour::Cover => d.cover_candidates as usize,
    };
    let mut current = sample_free(cfg, rng);
    let mut seen = PoseSet::new(current.len());
    let mut out = Vec::with_capacity(spec.n);
    for c in 0..configs {
        // Frames [start, end) of this segment: an equal share of n.
        let start = c * spec.n / configs;
        let end = (c + 1) * spec.n / configs;
        let budget = (end - start) as f64 * dt - d.dwell_s;
        let mut fitting =
            std::iter::repeat_with(|| fitting_move(cfg, &current, budget, &speed, &accel, rng))
                .take(64 * candidates)
                .flatten();
        let mv = match d.tour {
            Tour::Random => fitting.next(),
            Tour::Cover => fitting
                .take(candidates)
                .map(|mv| {
                    let gain: f64 = frames_of(&mv, end - start, dt)
                        .map(|q| seen.nearest(&q, d.cover_radius_deg))
                        .sum();
                    (gain, mv)
                })
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, mv)| mv),
        }
        // No free target fits: hold still for this segment.
        .unwrap_or_else(|| SyncMove::new(&current, &current, &speed, &accel));
        for q in frames_of(&mv, end - start, dt) {
            seen.push(&q);
            out.push(q);
        }
        current = mv.at(mv.duration());
    }
    (out, configs)
}

/// The `n` frames of a segment that starts with `mv`, `dt` apart.
fn frames_of(mv: &SyncMove, n: usize, dt: f64) -> impl Iterator<Item = Vec<f64>> + '_ {
    (0..n).map(move |k| mv.at(k as f64 * dt))
}

/// A move to a new random free target that fits in `budget` seconds: a
/// target too far for the budget is pulled towards the start until it fits;
/// `None` when the pulled-in path touches something.
fn fitting_move(
    cfg: &Config,
    from: &[f64],
    budget: f64,
    speed: &[f64],
    accel: &[f64],
    rng: &mut impl Rng,
) -> Option<SyncMove> {
    let target = sample_free(cfg, rng);
    let mut scale = 1.0;
    while scale > 0.05 {
        let to: Vec<f64> = from
            .iter()
            .zip(&target)
            .map(|(a, b)| a + (b - a) * scale)
            .collect();
        let mv = SyncMove::new(from, &to, speed, accel);
        if mv.duration() <= budget.max(0.0) {
            return path_is_free(cfg, from, &to).then_some(mv);
        }
        scale *= 0.85;
    }
    None
}

/// Renders and writes the whole dataset to `out`, calling `progress` with
/// the number of pairs written so far.
pub fn write(
    cfg: &Config,
    spec: &SynthSpec,
    out: &Path,
    overwrite: bool,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<SynthReport, DatasetError> {
    let (angles, configurations) = plan_angles(cfg, spec);
    let writer = DatasetWriter::create(out, overwrite, true)?.frames_as(spec.frames);
    let renderer = Renderer::new(cfg);
    // Background plates in the light of frame 0, noise no pair uses.
    for cam in 0..2 {
        writer.write_background(cam, &renderer.plate(cam))?;
    }
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(spec.n.max(1));
    std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| -> Result<(), DatasetError> {
                    let mut scratch = Scratch::default();
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        if k >= angles.len() {
                            return Ok(());
                        }
                        let q = cfg.arm.full_joints(&angles[k]);
                        let pair = renderer.render_with(&q, k as u64, &mut scratch);
                        writer.write_pair(k as u64, &pair.frames, Some(&pair.masks))?;
                        progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                    }
                })
            })
            .collect();
        workers
            .into_iter()
            .try_for_each(|w| w.join().expect("synth worker panicked"))
    })?;
    writer.finish((0..angles.len() as u64).collect(), angles)?;
    Ok(SynthReport {
        frames: spec.n,
        configurations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::coverage::coverage;

    fn spec(n: usize, mode: Mode) -> SynthSpec {
        SynthSpec {
            n,
            mode,
            seed: 3,
            configurations: None,
            frames: FileFormat::Png,
        }
    }

    fn with_tour(tour: Tour) -> Config {
        let mut cfg = Config::embedded().unwrap();
        cfg.dataset.tour = tour;
        cfg
    }

    fn mean_gap(cfg: &Config, n: usize, probes: &PoseSet) -> f64 {
        let (a, _) = plan_angles(cfg, &spec(n, Mode::Sequence));
        let seen = PoseSet::from_poses(3, a.iter().map(|q| q.as_slice()));
        coverage(&seen, probes).unwrap().mean_deg
    }

    #[test]
    fn sequences_stay_in_range_move_smoothly_and_are_reproducible() {
        for tour in [Tour::Cover, Tour::Random] {
            check_sequence(&with_tour(tour));
        }
    }

    fn check_sequence(cfg: &Config) {
        let (a, configs) = plan_angles(cfg, &spec(640, Mode::Sequence));
        assert_eq!(a.len(), 640);
        assert_eq!(configs, 20);
        let dt = 1.0 / cfg.sim.fps;
        for w in a.windows(2) {
            for (j, joint) in cfg.arm.learned_joints().enumerate() {
                let [lo, hi] = joint.learn_range();
                assert!(w[1][j] >= lo - 1e-9 && w[1][j] <= hi + 1e-9);
                let step = (w[1][j] - w[0][j]).abs();
                assert!(step <= joint.max_speed_deg_s * cfg.dataset.speed_fraction * dt + 1e-6);
            }
        }
        let moving = a.windows(2).filter(|w| w[0] != w[1]).count();
        assert!(
            moving > 320,
            "the arm should move most of the time, moved in {moving}"
        );
        for q in &a {
            assert!(collision::check(&cfg.arm, &cfg.arm.full_joints(q)).is_none());
        }
        assert_eq!(plan_angles(cfg, &spec(640, Mode::Sequence)).0, a);
    }

    #[test]
    fn the_cover_tour_leaves_smaller_gaps_than_random_targets() {
        let cfg = Config::embedded().unwrap();
        let mut probe_spec = spec(500, Mode::Random);
        probe_spec.seed = 7;
        let probes = plan_angles(&cfg, &probe_spec).0;
        let probes = PoseSet::from_poses(3, probes.iter().map(|q| q.as_slice()));
        let cover = mean_gap(&with_tour(Tour::Cover), 1280, &probes);
        let random = mean_gap(&with_tour(Tour::Random), 1280, &probes);
        assert!(
            cover < 0.8 * random,
            "mean distance to the nearest frame: cover {cover:.2}°, random {random:.2}°"
        );
    }

    #[test]
    fn random_samples_are_free_and_spread() {
        let cfg = Config::embedded().unwrap();
        let (a, _) = plan_angles(&cfg, &spec(500, Mode::Random));
        for q in &a {
            assert!(collision::check(&cfg.arm, &cfg.arm.full_joints(q)).is_none());
        }
        for (j, joint) in cfg.arm.learned_joints().enumerate() {
            let [lo, hi] = joint.learn_range();
            let min = a.iter().map(|q| q[j]).fold(f64::MAX, f64::min);
            let max = a.iter().map(|q| q[j]).fold(f64::MIN, f64::max);
            assert!(
                min < lo + 0.2 * (hi - lo) && max > hi - 0.2 * (hi - lo),
                "joint {j}: {min}..{max}"
            );
        }
    }
}
