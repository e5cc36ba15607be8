//! Silhouettes from the simulator, for roadmaps built straight from
//! configurations (tests, benchmarks): each node's arm masks rendered,
//! area-downscaled by the vision front end's downscaler and packed, and an
//! obstacle's masks taken from renders of the arm-free scene with and
//! without it. Also the model's estimate at configurations the simulator
//! renders ([`predict_rendered`]): the σ a plan's path would be watched with.

use visroad_camera::GrayImage;

use super::PackedMask;
use crate::config::{BoxObstacle, Config};
use crate::learn::{LearnError, Model, Prediction, Silhouettes};
use crate::sim::{Renderer, Scratch};
use crate::vision::{Downscaler, Frontend, VisionError};

/// A low box beside the arm at a waist angle of about 33°, in reach of the
/// tool when the shoulder leans forward: the example obstacle of tests.
pub const EXAMPLE_BOX: BoxObstacle = BoxObstacle {
    min_m: [0.35, 0.2, 0.0],
    max_m: [0.6, 0.42, 0.55],
    albedo: 90.0,
    appear_s: None,
};

/// A box in front of the arm at mid height, inside the learned workspace:
/// it blocks a sizeable share of a roadmap trained on the learned ranges,
/// the benchmarks' obstacle.
pub const WORKSPACE_BOX: BoxObstacle = BoxObstacle {
    min_m: [0.3, -0.1, 0.5],
    max_m: [0.5, 0.1, 0.8],
    albedo: 90.0,
    appear_s: None,
};

fn downscaler(cfg: &Config) -> Downscaler {
    let cam = &cfg.cameras[0];
    let [w, h] = cfg.vision.downscale;
    Downscaler::new((cam.width, cam.height), (w, h))
}

/// Appends a pair of full-size 0/255 masks to `out` as cells of `[vision]
/// downscale`, set where at least `min_fill` of a cell is covered (`0`:
/// wherever anything is).
fn push_pair(down: &mut Downscaler, masks: [&GrayImage; 2], min_fill: f32, out: &mut Silhouettes) {
    let fills = masks.map(|m| {
        let mut fill = vec![0.0; down.len()];
        down.apply(m, &mut fill)
            .expect("renders have the configured camera size");
        fill
    });
    out.push([&fills[0], &fills[1]], min_fill);
}

/// Each configuration's arm silhouettes in both views, rendered in `cfg`'s
/// scene and packed as training packs them (cells at least `min_fill`
/// covered).
pub fn node_silhouettes(cfg: &Config, nodes: &[Vec<f64>], min_fill: f32) -> Silhouettes {
    let renderer = Renderer::new(cfg);
    let [w, h] = cfg.vision.downscale;
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get());
    let chunk = nodes.len().div_ceil(threads).max(1);
    let words = std::thread::scope(|s| {
        let parts: Vec<_> = nodes
            .chunks(chunk)
            .map(|part| {
                let renderer = &renderer;
                s.spawn(move || {
                    let mut scratch = Scratch::default();
                    let mut down = downscaler(cfg);
                    let mut sil = Silhouettes::new(w, h);
                    for q in part {
                        let pair = renderer.render_with(&cfg.arm.full_joints(q), 0, &mut scratch);
                        push_pair(
                            &mut down,
                            [&pair.masks[0], &pair.masks[1]],
                            min_fill,
                            &mut sil,
                        );
                    }
                    sil.words
                })
            })
            .collect();
        parts
            .into_iter()
            .flat_map(|p| p.join().expect("render worker panicked"))
            .collect()
    });
    Silhouettes {
        width: w,
        height: h,
        words,
    }
}

/// The silhouettes of `boxes` in each view: every cell touched by a pixel
/// where the arm-free scene with the boxes differs from `cfg`'s scene
/// without them (same frame number, so the same sensor noise).
pub fn obstacle_silhouettes(cfg: &Config, boxes: &[BoxObstacle]) -> [PackedMask; 2] {
    let mut with = cfg.clone();
    // Each box as it stands once there, whenever it appears in a live run.
    with.sim.obstacles.extend(boxes.iter().map(|b| BoxObstacle {
        appear_s: None,
        ..*b
    }));
    let (plain, boxed) = (Renderer::new(cfg), Renderer::new(&with));
    let masks = [0, 1].map(|c| {
        let (a, b) = (plain.background(c, 0), boxed.background(c, 0));
        let diff: Vec<u8> = a
            .pixels()
            .chunks_exact(3)
            .zip(b.pixels().chunks_exact(3))
            .map(|(x, y)| if x != y { 255 } else { 0 })
            .collect();
        GrayImage::from_vec(a.width(), a.height(), diff).expect("same size")
    });
    let [w, h] = cfg.vision.downscale;
    let mut sil = Silhouettes::new(w, h);
    push_pair(&mut downscaler(cfg), [&masks[0], &masks[1]], 0.0, &mut sil);
    [0, 1].map(|c| PackedMask::from_words(w, h, sil.image(0, c).to_vec()).expect("one pair"))
}

/// Why the model gave no estimate at a rendered configuration.
#[derive(Debug, thiserror::Error)]
pub enum PredictError {
    #[error("the front end on a rendered pair: {0}")]
    Vision(#[from] VisionError),
    #[error("the model on a rendered pair: {0}")]
    Learn(#[from] LearnError),
}

/// The model's estimate (mean ± σ, learned joints) at each configuration,
/// from the pair the simulator renders of `cfg`'s scene (the model's own
/// configuration), through one front end started on the arm-free frames,
/// as the daemon would watch the arm pass through them in turn.
pub fn predict_rendered(
    cfg: &Config,
    model: &Model,
    configs: &[Vec<f64>],
) -> Result<Vec<Prediction>, PredictError> {
    let renderer = Renderer::new(cfg);
    let bg = [renderer.background(0, 0), renderer.background(1, 0)];
    let mut fe = Frontend::new(cfg, Some([&bg[0], &bg[1]]))?;
    let mut scratch = Scratch::default();
    configs
        .iter()
        .enumerate()
        .map(|(k, q)| {
            let pair = renderer.render_with(&cfg.arm.full_joints(q), 1 + k as u64, &mut scratch);
            let y = fe.features([&pair.frames[0], &pair.frames[1]])?;
            Ok(model.predict(&y)?)
        })
        .collect()
}
