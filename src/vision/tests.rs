//! Tests of the whole front end on simulated sequences: agreement with the
//! ground-truth silhouettes in the lab and the studio, a light step, a
//! moved and a covered camera, distance preservation of the projections,
//! determinism, and bad input.

use std::sync::LazyLock;

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use visroad_camera::{Frame, GrayImage, Picture, PixelFormat, RgbImage};

use super::{DisturbanceReason, Frontend, ViewHealth, VisionError, iou, to_gray};
use crate::config::{Config, ScenePreset};
use crate::dataset::synth::{Mode, SynthSpec, plan_angles};
use crate::sim::{RenderedPair, Renderer, Scratch};

const FRAMES: usize = 200;
const WARMUP: usize = 30;

struct Fixture {
    cfg: Config,
    renderer: Renderer,
    pairs: Vec<RenderedPair>,
    plates: [RgbImage; 2],
}

/// `n` frames of `cfg`'s scene in sequence mode from frame number `first`.
fn fixture(cfg: Config, n: usize, first: u64) -> Fixture {
    let spec = SynthSpec {
        n,
        mode: Mode::Sequence,
        seed: 11,
        configurations: None,
        frames: crate::imageio::FileFormat::Png,
    };
    let renderer = Renderer::new(&cfg);
    let mut scratch = Scratch::default();
    let pairs = plan_angles(&cfg, &spec)
        .0
        .iter()
        .enumerate()
        .map(|(k, q)| renderer.render_with(&cfg.arm.full_joints(q), first + k as u64, &mut scratch))
        .collect();
    // As `dataset synth` writes them: noise from frame numbers no pair uses.
    let plates = [0, 1].map(|c| renderer.plate(c));
    Fixture {
        cfg,
        renderer,
        pairs,
        plates,
    }
}

/// A 200-frame sequence of the default (lab) scene, rendered once for all tests.
static SEQUENCE: LazyLock<Fixture> =
    LazyLock::new(|| fixture(Config::embedded().unwrap(), FRAMES, 0));

/// The same in the studio preset.
static STUDIO: LazyLock<Fixture> = LazyLock::new(|| {
    let mut cfg = Config::embedded().unwrap();
    cfg.sim.scene = ScenePreset::Studio;
    fixture(cfg, 120, 0)
});

fn frontend(f: &Fixture) -> Frontend {
    Frontend::new(&f.cfg, Some([&f.plates[0], &f.plates[1]])).unwrap()
}

/// Mean IoU of `cfg`'s front end against the ground truth over frames
/// WARMUP..n, and the per-pixel ceiling: the IoU of a per-pixel colour test
/// |x - b|₁ >= R x scale with b this frame's own arm-free render (same
/// noise, drift and light) that is told every pixel outside the arm (so a
/// perfect shadow model): only arm pixels within the radius of the
/// background behind them (camouflage, blended edges) are lost.
fn iou_and_bound(f: &Fixture, cfg: &Config, n: usize) -> ([f64; 2], [f64; 2]) {
    let mut fe = Frontend::new(cfg, Some([&f.plates[0], &f.plates[1]])).unwrap();
    let v = &cfg.vision.vibe;
    let radius = (v.radius as f64 * v.color_radius_scale).round() as u32;
    let (mut got, mut bound) = ([0.0; 2], [0.0; 2]);
    for (k, p) in f.pairs[..n].iter().enumerate() {
        fe.features([&p.frames[0], &p.frames[1]]).unwrap();
        if k < WARMUP {
            continue;
        }
        for c in 0..2 {
            got[c] += iou(fe.last_masks()[c], &p.masks[c]);
            let plate = f.renderer.background(c, k as u64);
            let mut detectable = ceiling_mask(&p.frames[c], &plate, radius);
            for (d, &m) in detectable.pixels_mut().iter_mut().zip(p.masks[c].pixels()) {
                *d &= m;
            }
            bound[c] += iou(&detectable, &p.masks[c]);
        }
    }
    let scored = (n - WARMUP) as f64;
    (got.map(|s| s / scored), bound.map(|s| s / scored))
}

/// Pixels of `frame` at least `radius` (L1 over R, G, B) from `plate`.
pub(crate) fn ceiling_mask(frame: &RgbImage, plate: &RgbImage, radius: u32) -> GrayImage {
    let px = frame
        .pixels()
        .chunks_exact(3)
        .zip(plate.pixels().chunks_exact(3))
        .map(|(x, b)| {
            let d: u32 = (0..3).map(|c| x[c].abs_diff(b[c]) as u32).sum();
            if d >= radius { 255 } else { 0 }
        })
        .collect();
    GrayImage::from_vec(frame.width(), frame.height(), px).unwrap()
}

#[test]
fn colour_vibe_silhouettes_match_the_lab_ground_truth() {
    let f = &*SEQUENCE;
    let (got, bound) = iou_and_bound(f, &f.cfg, FRAMES);
    eprintln!(
        "lab, colour ViBe IoU after {WARMUP} warm-up frames: {got:?}; per-pixel ceiling: {bound:?}"
    );
    for c in 0..2 {
        assert!(got[c] >= 0.97, "camera {c}: IoU {:.4}", got[c]);
        // Morphology fills holes a per-pixel test leaves, so the result may
        // pass the per-pixel ceiling; the scene still hides part of the arm.
        assert!(bound[c] > 0.9, "camera {c}: ceiling {:.4}", bound[c]);
        assert!(bound[c] < 0.9999, "camera {c}: no camouflage at all");
    }
}

#[test]
fn gray_vibe_loses_the_arm_against_the_lab_walls() {
    // What the issue measured on independent footage: same luma, other hue.
    let f = &*SEQUENCE;
    let mut cfg = f.cfg.clone();
    cfg.vision.color = crate::config::ColorSpace::Gray;
    let (gray, _) = iou_and_bound(f, &cfg, 90);
    let (colour, _) = iou_and_bound(f, &f.cfg, 90);
    eprintln!("lab, gray ViBe IoU {gray:?} against colour {colour:?}");
    for c in 0..2 {
        assert!(
            gray[c] < colour[c] - 0.05,
            "camera {c}: gray {:.4}, colour {:.4}",
            gray[c],
            colour[c]
        );
    }
}

#[test]
fn shadows_stay_out_of_the_silhouette() {
    let f = &*SEQUENCE;
    let mut cfg = f.cfg.clone();
    cfg.vision.shadow.enabled = false;
    let (without, _) = iou_and_bound(f, &cfg, 90);
    let (with, _) = iou_and_bound(f, &f.cfg, 90);
    eprintln!("lab IoU with the shadow test {with:?}, without {without:?}");
    assert!(with[0] + with[1] > without[0] + without[1] + 0.01);
}

#[test]
fn colour_gaussian_silhouettes_match_the_lab_ground_truth() {
    let f = &*SEQUENCE;
    let mut cfg = f.cfg.clone();
    cfg.vision.subtractor = crate::config::SubtractorKind::Gaussian;
    let (got, _) = iou_and_bound(f, &cfg, 120);
    eprintln!("lab, colour running Gaussian IoU after {WARMUP} warm-up frames: {got:?}");
    for (c, v) in got.iter().enumerate() {
        assert!(*v >= 0.9, "camera {c}: IoU {v:.4}");
    }
}

#[test]
fn studio_silhouettes_stay_exact() {
    let f = &*STUDIO;
    for kind in [
        crate::config::SubtractorKind::Vibe,
        crate::config::SubtractorKind::Gaussian,
    ] {
        let mut cfg = f.cfg.clone();
        cfg.vision.subtractor = kind;
        let (got, bound) = iou_and_bound(f, &cfg, 120);
        eprintln!("studio, {kind:?} IoU {got:?}; ceiling {bound:?}");
        for (c, v) in got.iter().enumerate() {
            assert!(*v >= 0.995, "{kind:?} camera {c}: IoU {v:.4}");
        }
    }
}

#[test]
fn a_light_step_of_30_percent_does_not_flood_the_mask() {
    // Frames around the first step up (30 s, over 0.5 s) of the lab's light.
    let cfg = Config::embedded().unwrap();
    let first = (cfg.sim.light_step_period_s * cfg.sim.fps) as u64 - 40;
    let f = fixture(cfg, 100, first);
    assert!(f.cfg.sim.light_level(first as f64 / f.cfg.sim.fps) == 1.0);
    let run = |cfg: &Config| -> (f64, f64) {
        let mut fe = Frontend::new(cfg, Some([&f.plates[0], &f.plates[1]])).unwrap();
        let (mut worst, mut sum) = (1.0f64, 0.0);
        for p in &f.pairs {
            fe.features([&p.frames[0], &p.frames[1]]).unwrap();
            for c in 0..2 {
                let v = iou(fe.last_masks()[c], &p.masks[c]);
                worst = worst.min(v);
                sum += v;
            }
            assert!(
                fe.view_health().iter().all(ViewHealth::is_healthy) || !cfg.vision.gain.enabled
            );
        }
        (worst, sum / (2 * f.pairs.len()) as f64)
    };
    let (worst, mean) = run(&f.cfg);
    let mut off = f.cfg.clone();
    off.vision.gain.enabled = false;
    let (worst_off, _) = run(&off);
    eprintln!(
        "across the light step: worst IoU {worst:.4}, mean {mean:.4}; without gain compensation worst {worst_off:.4}"
    );
    assert!(worst > 0.85, "worst IoU {worst}");
    assert!(
        worst_off < 0.5,
        "the step floods an uncompensated mask: {worst_off}"
    );
}

#[test]
fn a_moved_camera_is_disturbed_and_recovers_when_it_is_back() {
    let f = &*SEQUENCE;
    let mut moved_cfg = f.cfg.clone();
    // Turned by about 0.9 degrees (knocked): the view moves by 9 pixels.
    moved_cfg.cameras[0].look_at_m[1] += 0.03;
    let moved = Renderer::new(&moved_cfg);
    let mut fe = frontend(f);
    let mut scratch = Scratch::default();
    let angles = plan_angles(
        &f.cfg,
        &SynthSpec {
            n: 120,
            mode: Mode::Sequence,
            seed: 11,
            configurations: None,
            frames: crate::imageio::FileFormat::Png,
        },
    )
    .0;
    let mut verdicts = Vec::new();
    for (k, q) in angles.iter().enumerate() {
        let q = f.cfg.arm.full_joints(q);
        let pair = if (40..80).contains(&k) {
            let shifted = moved.render_with(&q, k as u64, &mut scratch);
            [
                shifted.frames[0].clone(),
                f.renderer.render(&q, k as u64).frames[1].clone(),
            ]
        } else {
            f.renderer.render_with(&q, k as u64, &mut scratch).frames
        };
        fe.features([&pair[0], &pair[1]]).unwrap();
        verdicts.push(fe.view_health());
    }
    assert!(
        verdicts[..40]
            .iter()
            .all(|v| v[0].is_healthy() && v[1].is_healthy())
    );
    // Disturbed within hold_s (15 frames) of the move, camera 1 untouched.
    let hold = (f.cfg.vision.health.hold_s * f.cfg.sim.fps).ceil() as usize;
    let during = &verdicts[40 + hold + 1..80];
    assert!(
        during
            .iter()
            .all(|v| !v[0].is_healthy() && v[1].is_healthy()),
        "{:?}",
        verdicts[40 + hold + 1]
    );
    assert!(matches!(verdicts[79][0], ViewHealth::Disturbed { .. }));
    eprintln!("moved camera: {}", verdicts[79][0]);
    // Healthy again once the camera is back and hold_s has passed.
    assert!(
        verdicts[80 + hold + 2..].iter().all(|v| v[0].is_healthy()),
        "{}",
        verdicts[119][0]
    );
}

#[test]
fn a_covered_camera_is_disturbed_at_once() {
    let f = &*SEQUENCE;
    let mut fe = frontend(f);
    for p in &f.pairs[..10] {
        fe.features([&p.frames[0], &p.frames[1]]).unwrap();
    }
    assert!(fe.view_health()[1].is_healthy());
    // A hand over the lens: dark, a little warm, noisy.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let cover: Vec<u8> = (0..640 * 480 * 3)
        .map(|i| [22u8, 14, 10][i % 3] + rng.random_range(0..4))
        .collect();
    let cover = RgbImage::from_vec(640, 480, cover).unwrap();
    fe.features([&f.pairs[10].frames[0], &cover]).unwrap();
    let v = fe.view_health();
    assert!(v[0].is_healthy(), "{}", v[0]);
    assert!(
        matches!(
            v[1],
            ViewHealth::Disturbed {
                reason: DisturbanceReason::Flooded,
                ..
            }
        ),
        "{}",
        v[1]
    );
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
    // Frames as the cameras deliver them (RGB8), or pictures: the same bits.
    let mut fe = Frontend::new(&f.cfg, Some([&f.plates[0], &f.plates[1]])).unwrap();
    let delivered: Vec<Vec<u32>> = f.pairs[..4]
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let rgb = Frame::from_picture(k as u64, 0, &Picture::Rgb(p.frames[0].clone()));
            let y = match k % 2 {
                0 => fe.features_of_frames([
                    &rgb,
                    &Frame::from_picture(k as u64, 0, &Picture::Rgb(p.frames[1].clone())),
                ]),
                _ => fe.features([
                    &Picture::Rgb(p.frames[0].clone()),
                    &Picture::Rgb(p.frames[1].clone()),
                ]),
            }
            .unwrap();
            y.iter().map(|v| v.to_bits()).collect()
        })
        .collect();
    assert_eq!(a, delivered);
    // In gray, a YUYV frame's luma plane is the gray frame.
    let mut gray_cfg = f.cfg.clone();
    gray_cfg.vision.color = crate::config::ColorSpace::Gray;
    let plates = f.plates.each_ref().map(|p| p.to_gray());
    let mut fe = Frontend::new(&gray_cfg, Some([&plates[0], &plates[1]])).unwrap();
    let mut fe2 = Frontend::new(&gray_cfg, Some([&plates[0], &plates[1]])).unwrap();
    for (k, p) in f.pairs[..3].iter().enumerate() {
        let g = p.frames.each_ref().map(|i| i.to_gray());
        let yuyv = Frame {
            format: PixelFormat::Yuyv,
            data: g[1].pixels().iter().flat_map(|&y| [y, 128]).collect(),
            ..Frame::from_gray(k as u64, 0, &g[1])
        };
        let a = fe.features([&g[0], &g[1]]).unwrap();
        let b = fe2
            .features_of_frames([&Frame::from_gray(k as u64, 0, &g[0]), &yuyv])
            .unwrap();
        assert_eq!(a, b);
    }
    let mut other = f.cfg.clone();
    other.seeds.projection += 1;
    assert_ne!(a, run(&other));
}

#[test]
fn without_backgrounds_the_first_pair_starts_the_models() {
    let f = &*SEQUENCE;
    let mut fe = Frontend::new(&f.cfg, None::<[&RgbImage; 2]>).unwrap();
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
    let small = RgbImage::new(320, 240);
    let err = fe.features([&small, &small]).unwrap_err();
    assert!(
        matches!(err, VisionError::Size { .. }) && err.to_string().contains("expected 640x480"),
        "{err}"
    );
    let err = fe.features([good, &small]).unwrap_err();
    assert!(matches!(err, VisionError::PairMismatch { .. }), "{err}");
    assert!(err.to_string().contains("640x480") && err.to_string().contains("320x240"));
    let gray_small = GrayImage::new(320, 240);
    let err = fe
        .features_from_masks([&gray_small, &f.pairs[0].masks[0]])
        .unwrap_err();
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
    let rgb = Frame::from_picture(4, 0, &Picture::Rgb(good.clone()));
    let err = fe.features_of_frames([&rgb, &frame]).unwrap_err();
    assert!(matches!(err, VisionError::Mjpeg(_)), "{err}");
    let small_frame = Frame::from_picture(4, 0, &Picture::Rgb(small.clone()));
    let err = fe.features_of_frames([&rgb, &small_frame]).unwrap_err();
    assert!(err.to_string().contains("camera 1 is 320x240"), "{err}");
    let short = Frame {
        data: vec![0; 100],
        ..rgb.clone()
    };
    let err = fe
        .features_of_frames([&short, &rgb])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("camera 0 frame") && err.contains("100 bytes"),
        "{err}"
    );
    // A truncated YUYV frame names its camera and both lengths.
    let yuyv = Frame {
        format: PixelFormat::Yuyv,
        data: vec![128; 640 * 480 * 2 - 6],
        ..rgb.clone()
    };
    let err = fe
        .features_of_frames([&rgb, &yuyv])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("camera 1 frame") && err.contains("expected 614400"),
        "{err}"
    );
    // A gray frame where the configuration compares colour.
    let gray = Frame::from_gray(4, 0, &good.to_gray());
    let err = fe.features_of_frames([&gray, &rgb]).unwrap_err();
    assert!(matches!(err, VisionError::GrayInColour { .. }), "{err}");
    assert!(err.to_string().contains("camera 0 frame"), "{err}");
    let gray_plates = f.plates.each_ref().map(|p| p.to_gray());
    let err = Frontend::new(&f.cfg, Some([&gray_plates[0], &gray_plates[1]]))
        .err()
        .unwrap();
    assert!(
        err.to_string().contains("background frame of camera 0"),
        "{err}"
    );
    // The front end still works after refusing bad input.
    let p = &f.pairs[1];
    assert!(fe.features([&p.frames[0], &p.frames[1]]).is_ok());
}
