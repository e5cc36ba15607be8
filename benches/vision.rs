//! Vision front end speed, one bench per stage and the whole pair, on a
//! rendered sequence with the arm moving (640x480, default config).
//!
//! Times are the bench thread's CPU time (`iter_custom`), not wall time:
//! the build machine is shared, and wall time would count the moments the
//! scheduler hands the core to another process.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Bencher, Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad::config::{Config, PostFilterStep, SubtractorKind};
use visroad::cpu_clock::thread_cpu_time;
use visroad::dataset::synth::{Mode, SynthSpec, plan_angles};
use visroad::sim::{RenderedPair, Renderer};
use visroad::vision::{
    Downscaler, Frontend, Layout, PostFilter, SparseProjection, build_subtractor, to_planes,
};
use visroad_camera::{GrayImage, RgbImage};

struct Fixture {
    cfg: Config,
    plates: [RgbImage; 2],
    pairs: Vec<RenderedPair>,
}

fn fixture() -> Fixture {
    let cfg = Config::embedded().unwrap();
    let spec = SynthSpec {
        n: 64,
        mode: Mode::Sequence,
        seed: cfg.seeds.dataset,
        configurations: None,
        frames: visroad::imageio::FileFormat::Png,
    };
    let renderer = Renderer::new(&cfg);
    let pairs = plan_angles(&cfg, &spec)
        .0
        .iter()
        .enumerate()
        .map(|(k, q)| renderer.render(&cfg.arm.full_joints(q), k as u64))
        .collect();
    let plates = [0, 1].map(|c| renderer.plate(c));
    Fixture { cfg, plates, pairs }
}

/// Runs `step` as often as criterion asks and reports the CPU time it took.
fn cpu_iter(b: &mut Bencher<'_>, mut step: impl FnMut()) {
    b.iter_custom(|iters| {
        let t0 = thread_cpu_time();
        for _ in 0..iters {
            step();
        }
        (thread_cpu_time() - t0).max(Duration::from_nanos(1))
    })
}

fn subtraction(c: &mut Criterion, f: &Fixture) {
    for kind in [SubtractorKind::Vibe, SubtractorKind::Gaussian] {
        let mut cfg = f.cfg.clone();
        cfg.vision.subtractor = kind;
        let space = cfg.vision.color;
        let mut sub = build_subtractor(&cfg, 0, &to_planes(&f.plates[0], space).unwrap());
        let frames: Vec<_> = f
            .pairs
            .iter()
            .map(|p| to_planes(&p.frames[0], space).unwrap())
            .collect();
        let mut mask = GrayImage::new(640, 480);
        let mut k = 0;
        c.bench_function(&format!("subtract_{kind:?}_one_camera_640x480"), |b| {
            cpu_iter(b, || {
                let frame = &frames[k % frames.len()];
                k += 1;
                sub.apply(frame, &mut mask).unwrap();
                black_box(&mask);
            })
        });
    }
}

fn post_filter(c: &mut Criterion, f: &Fixture) {
    let default = f.cfg.vision.post_filter.clone();
    for steps in [
        vec![PostFilterStep::Median3],
        vec![PostFilterStep::FillHoles],
        default,
    ] {
        let mut pf = PostFilter::new(&steps);
        // The steps are idempotent: after the first round this times a mask they keep.
        let mut mask = f.pairs[10].masks[0].clone();
        c.bench_function(&format!("postfilter_{steps:?}_one_mask"), |b| {
            cpu_iter(b, || {
                pf.apply(&mut mask);
                black_box(&mask);
            })
        });
    }
}

fn downscale(c: &mut Criterion, f: &Fixture) {
    let mut d = Downscaler::new((640, 480), (220, 165));
    let mut out = vec![0.0; d.len()];
    let mut k = 0;
    c.bench_function("downscale_one_mask_640x480_to_220x165", |b| {
        cpu_iter(b, || {
            let mask = &f.pairs[k % f.pairs.len()].masks[0];
            k += 1;
            d.apply(mask, &mut out).unwrap();
            black_box(&out);
        })
    });
}

fn projection(c: &mut Criterion, f: &Fixture) {
    let mut d = Downscaler::new((640, 480), (220, 165));
    let silhouettes: Vec<Vec<f32>> = f
        .pairs
        .iter()
        .map(|p| {
            let mut out = vec![0.0; d.len()];
            d.apply(&p.masks[0], &mut out).unwrap();
            out
        })
        .collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let density = |dim: usize| 1.0 / (dim as f64).sqrt();
    let mut stage1 =
        SparseProjection::generate(36_300, 7175, density(36_300), Layout::ByInput, &mut rng);
    let mut stage2 =
        SparseProjection::generate(14_350, 7175, density(14_350), Layout::ByOutput, &mut rng);
    let mut y1 = vec![0.0; 7175];
    let mut k = 0;
    c.bench_function("projection_stage1_one_camera_36300_to_7175", |b| {
        cpu_iter(b, || {
            stage1.project(&silhouettes[k % silhouettes.len()], &mut y1);
            k += 1;
            black_box(&y1);
        })
    });
    let concat: Vec<f32> = y1.iter().chain(&y1).copied().collect();
    let mut y2 = vec![0.0; 7175];
    c.bench_function("projection_stage2_14350_to_7175", |b| {
        cpu_iter(b, || {
            stage2.project(&concat, &mut y2);
            black_box(&y2);
        })
    });
}

fn frontend_pair(c: &mut Criterion, f: &Fixture) {
    let mut fe = Frontend::new(&f.cfg, Some([&f.plates[0], &f.plates[1]])).unwrap();
    let mut k = 0;
    c.bench_function("frontend_features_pair_640x480", |b| {
        cpu_iter(b, || {
            let p = &f.pairs[k % f.pairs.len()];
            k += 1;
            black_box(fe.features([&p.frames[0], &p.frames[1]]).unwrap());
        })
    });
}

fn benches(c: &mut Criterion) {
    let f = fixture();
    subtraction(c, &f);
    post_filter(c, &f);
    downscale(c, &f);
    projection(c, &f);
    frontend_pair(c, &f);
}

criterion_group!(vision, benches);
criterion_main!(vision);
