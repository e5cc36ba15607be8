//! Tests of the whole front end on simulated sequences: agreement with the
//! ground-truth silhouettes, distance preservation of the projections,
//! determinism, and bad input.

use std::sync::LazyLock;

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad_camera::{Frame, GrayImage, PixelFormat};

use super::{Frontend, VisionError, iou, to_gray};
use crate::config::Config;
use crate::dataset::synth::{Mode, SynthSpec, plan_angles};
use crate::sim::{RenderedPair, Renderer, Scratch};

const FRAMES: usize = 200;
const WARMUP: usize = 30;

struct Fixture {
    cfg: Config,
    renderer: Renderer,
    pairs: Vec<RenderedPair>,
    plates: [GrayImage; 2],
}

/// A 200-frame sequence of the default scene, rendered once for all tests.
static SEQUENCE: LazyLock<Fixture> = LazyLock::new(|| {
    let cfg = Config::embedded().unwrap();
    let spec = SynthSpec {
        n: FRAMES,
        mode: Mode::Sequence,
        seed: 11,
        configurations: None,
    };
    let renderer = Renderer::new(&cfg);
    let mut scratch = Scratch::default();
    let pairs = plan_angles(&cfg, &spec)
        .0
        .iter()
        .enumerate()
        .map(|(k, q)| renderer.render_with(&cfg.arm.full_joints(q), k as u64, &mut scratch))
        .collect();
    // As `dataset synth` writes them: noise from frame numbers no pair uses.
    let plates = [0, 1].map(|c| renderer.background(c, u64::MAX - c as u64));
    Fixture {
        cfg,
        renderer,
        pairs,
        plates,
    }
});

fn frontend(f: &Fixture) -> Frontend {
    Frontend::new(&f.cfg, Some([&f.plates[0], &f.plates[1]])).unwrap()
}

/// Mean IoU of `cfg`'s subtractor against the ground truth over frames
/// WARMUP..n, and the camouflage bound: the best any per-pixel test
/// |x - b| >= R can do, with b this frame's own arm-free render (same noise
/// and drift), so that only arm pixels closer than R to the background are
/// lost.
fn iou_and_bound(f: &Fixture, cfg: &Config, n: usize) -> ([f64; 2], [f64; 2]) {
    let mut fe = Frontend::new(cfg, Some([&f.plates[0], &f.plates[1]])).unwrap();
    let radius = cfg.vision.vibe.radius as i32;
    let (mut got, mut bound) = ([0.0; 2], [0.0; 2]);
    for (k, p) in f.pairs[..n].iter().enumerate() {
        fe.features([&p.frames[0], &p.frames[1]]).unwrap();
        if k < WARMUP {
            continue;
        }
        for c in 0..2 {
            got[c] += iou(fe.last_masks()[c], &p.masks[c]);
            let plate = f.renderer.background(c, k as u64);
            let oracle: Vec<u8> = p.frames[c]
                .pixels()
                .iter()
                .zip(plate.pixels())
                .map(|(&x, &b)| {
                    if (x as i32 - b as i32).abs() >= radius {
                        255
                    } else {
                        0
                    }
                })
                .collect();
            let oracle = GrayImage::from_vec(640, 480, oracle).unwrap();
            bound[c] += iou(&oracle, &p.masks[c]);
        }
    }
    let scored = (n - WARMUP) as f64;
    (got.map(|s| s / scored), bound.map(|s| s / scored))
}

#[test]
fn vibe_silhouettes_match_the_ground_truth() {
    let f = &*SEQUENCE;
    let (got, bound) = iou_and_bound(f, &f.cfg, FRAMES);
    eprintln!("ViBe IoU after {WARMUP} warm-up frames: {got:?}; camouflage bound: {bound:?}");
    for c in 0..2 {
        // Measured: 0.99993 / 0.99989 (cam0 / cam1) on these 200 frames,
        // 0.9999 / 0.9999 over 1000 (docs/results/front-end-studio.md); the issue asks for 0.95.
        assert!(got[c] >= 0.995, "camera {c}: IoU {:.4}", got[c]);
        assert!(
            got[c] <= bound[c] + 0.02,
            "camera {c}: {:.4} above the bound {:.4}",
            got[c],
            bound[c]
        );
        // The scene does not hide the arm from a per-pixel test.
        assert!(bound[c] > 0.99, "camera {c}: bound {:.4}", bound[c]);
    }
}

#[test]
fn running_gaussian_silhouettes_match_the_ground_truth() {
    let f = &*SEQUENCE;
    let mut cfg = f.cfg.clone();
    cfg.vision.subtractor = crate::config::SubtractorKind::Gaussian;
    let (got, _) = iou_and_bound(f, &cfg, 120);
    eprintln!("running Gaussian IoU after {WARMUP} warm-up frames: {got:?}");
    for (c, v) in got.iter().enumerate() {
        // Measured: 0.99992 / 0.99990 (cam0 / cam1).
        assert!(*v >= 0.995, "camera {c}: IoU {v:.4}");
    }
}

#[test]
fn projections_preserve_distances_of_near_and_random_pairs() {
    let f = &*SEQUENCE;
    let mut fe = frontend(f);
    let silhouettes: Vec<(Vec<f32>, Vec<f32>)> = f
        .pairs
        .iter()
        .map(|p| {
            let y = fe.features_from_masks([&p.masks[0], &p.masks[1]]).unwrap();
            let [a, b] = fe.last_downscaled();
            (a.iter().chain(b).copied().collect(), y)
        })
        .collect();
    let dist = |a: &[f32], b: &[f32]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (*x as f64 - *y as f64).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    // 100 consecutive pairs that differ (a still arm gives identical masks),
    // then 100 random pairs.
    let mut pairs: Vec<(usize, usize)> = (0..FRAMES - 1)
        .filter(|&k| silhouettes[k].0 != silhouettes[k + 1].0)
        .map(|k| (k, k + 1))
        .take(100)
        .collect();
    assert_eq!(pairs.len(), 100);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    while pairs.len() < 200 {
        let (i, j) = (rng.random_range(0..FRAMES), rng.random_range(0..FRAMES));
        if i.abs_diff(j) > 30 {
            pairs.push((i, j));
        }
    }
    let ratios: Vec<f64> = pairs
        .iter()
        .map(|&(i, j)| {
            let (si, yi) = &silhouettes[i];
            let (sj, yj) = &silhouettes[j];
            dist(yi, yj) / dist(si, sj)
        })
        .collect();
    let inside = ratios.iter().filter(|r| (0.97..=1.03).contains(*r)).count();
    let (near, far) = ratios.split_at(100);
    let spread = |r: &[f64]| {
        r.iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)))
    };
    eprintln!(
        "{inside}/200 ratios in [0.97, 1.03]; near {:?}, random {:?}",
        spread(near),
        spread(far)
    );
    assert!(inside >= 190, "{inside} of 200 ratios in [0.97, 1.03]");
}

#[test]
fn same_seed_and_frames_give_bit_identical_features_on_one_thread_or_two() {
    let f = &*SEQUENCE;
    let run = |cfg: &Config| -> Vec<Vec<u32>> {
        let mut fe = Frontend::new(cfg, Some([&f.plates[0], &f.plates[1]])).unwrap();
        f.pairs[..4]
            .iter()
            .map(|p| {
                let y = fe.features([&p.frames[0], &p.frames[1]]).unwrap();
                assert_eq!(y.len(), fe.dim());
                y.iter().map(|v| v.to_bits()).collect()
            })
            .collect()
    };
    let a = run(&f.cfg);
    assert_eq!(a, run(&f.cfg));
    assert_eq!(a[0].len(), 7175);
    // The cameras on one thread or two: the same bits.
    let mut sequential = f.cfg.clone();
    sequential.vision.parallel_cameras = !f.cfg.vision.parallel_cameras;
    assert_eq!(a, run(&sequential));
    // The models learning right after each pair (as the daemon has them)
    // or first thing at the next: the same bits.
    let mut fe = Frontend::new(&f.cfg, Some([&f.plates[0], &f.plates[1]])).unwrap();
    let early: Vec<Vec<u32>> = f.pairs[..4]
        .iter()
        .map(|p| {
            let y = fe.features([&p.frames[0], &p.frames[1]]).unwrap();
            fe.learn().unwrap();
            y.iter().map(|v| v.to_bits()).collect()
        })
        .collect();
    assert_eq!(a, early);
    // Frames as the cameras deliver them, gray or YUYV: the same bits.
    let mut fe = Frontend::new(&f.cfg, Some([&f.plates[0], &f.plates[1]])).unwrap();
    let delivered: Vec<Vec<u32>> = f.pairs[..4]
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let gray = Frame::from_gray(k as u64, 0, &p.frames[0]);
            let yuyv = Frame {
                format: PixelFormat::Yuyv,
                data: p.frames[1]
                    .pixels()
                    .iter()
                    .flat_map(|&y| [y, 128])
                    .collect(),
                ..Frame::from_gray(k as u64, 0, &p.frames[1])
            };
            let y = fe.features_of_frames([&gray, &yuyv]).unwrap();
            y.iter().map(|v| v.to_bits()).collect()
        })
        .collect();
    assert_eq!(a, delivered);
    let mut other = f.cfg.clone();
    other.seeds.projection += 1;
    assert_ne!(a, run(&other));
}

#[test]
fn without_backgrounds_the_first_pair_starts_the_models() {
    let f = &*SEQUENCE;
    let mut fe = Frontend::new(&f.cfg, None).unwrap();
    let p = &f.pairs[0];
    fe.features([&p.frames[0], &p.frames[1]]).unwrap();
    for c in 0..2 {
        // A model made from this very frame sees (almost) nothing moving.
        assert!(fe.last_masks()[c].nonzero_fraction() < 0.002);
    }
    let q = &f.pairs[60];
    fe.features([&q.frames[0], &q.frames[1]]).unwrap();
    assert!(
        fe.last_masks()[0].nonzero_fraction() > 0.01,
        "the moved arm shows"
    );
}

#[test]
fn given_masks_skip_subtraction() {
    let f = &*SEQUENCE;
    let mut fe = frontend(f);
    let full = GrayImage::from_vec(640, 480, vec![255; 640 * 480]).unwrap();
    let p = &f.pairs[7];
    let y = fe.features_from_masks([&full, &p.masks[1]]).unwrap();
    assert_eq!(y.len(), 7175);
    assert!(fe.last_downscaled()[0].iter().all(|&v| v == 1.0));
    assert_eq!(fe.last_masks()[1], &p.masks[1]);
    let empty = GrayImage::new(640, 480);
    let zero = fe.features_from_masks([&empty, &empty]).unwrap();
    assert!(zero.iter().all(|&v| v == 0.0));
}

#[test]
fn bad_frames_are_errors_not_panics() {
    let f = &*SEQUENCE;
    let mut fe = frontend(f);
    let good = &f.pairs[0].frames[0];
    let small = GrayImage::new(320, 240);
    let err = fe.features([&small, &small]).unwrap_err();
    assert!(
        matches!(err, VisionError::Size { .. }) && err.to_string().contains("expected 640x480"),
        "{err}"
    );
    let err = fe.features([good, &small]).unwrap_err();
    assert!(matches!(err, VisionError::PairMismatch { .. }), "{err}");
    assert!(err.to_string().contains("640x480") && err.to_string().contains("320x240"));
    let err = fe.features_from_masks([&small, good]).unwrap_err();
    assert!(matches!(err, VisionError::PairMismatch { .. }), "{err}");
    let err = Frontend::new(&f.cfg, Some([good, &small])).err().unwrap();
    assert!(
        err.to_string().contains("background frame of camera 1"),
        "{err}"
    );
    // A corrupt MJPEG frame, as a camera would deliver it.
    let frame = Frame {
        seq: 3,
        t_ns: 0,
        format: PixelFormat::Mjpeg,
        width: 640,
        height: 480,
        data: vec![0xFF, 0xD8, 0xFF, 0xDB, 0x00, 0x43, 1, 2, 3],
    };
    let err = to_gray(&frame).unwrap_err();
    assert!(matches!(err, VisionError::Mjpeg(_)), "{err}");
    let gray = Frame::from_gray(4, 0, good);
    let err = fe.features_of_frames([&gray, &frame]).unwrap_err();
    assert!(matches!(err, VisionError::Mjpeg(_)), "{err}");
    let small_frame = Frame::from_gray(4, 0, &small);
    let err = fe.features_of_frames([&gray, &small_frame]).unwrap_err();
    assert!(err.to_string().contains("camera 1 frame"), "{err}");
    let short = Frame {
        data: vec![0; 100],
        ..gray.clone()
    };
    assert!(fe.features_of_frames([&short, &gray]).is_err());
    // The front end still works after refusing bad input.
    let p = &f.pairs[1];
    assert!(fe.features([&p.frames[0], &p.frames[1]]).is_ok());
}
