//! What `visroad plan` and `visroad bench plan` share beyond the model
//! bundle: obstacle silhouettes from masks or from frames.

use std::path::{Path, PathBuf};

use anyhow::Context as _;

use crate::cli::estimate::front_end_pair;
use crate::cli::exit::BadInput;
use visroad::bundle::Planning;
use visroad::config::Config;
use visroad::imageio;
use visroad::plan::live::{foreground_cells, nodes_silhouette, unexplained};
use visroad::plan::{PackedMask, VisualObstacle, explaining_node};
use visroad::vision::Downscaler;

/// `[vision] downscale` cells of two 0/255 camera-size masks, set where at
/// least `min_fill` of a cell is covered (`0`: wherever anything is).
fn cells(
    cfg: &Config,
    masks: [&visroad_camera::GrayImage; 2],
    min_fill: f32,
) -> anyhow::Result<[PackedMask; 2]> {
    let cam = &cfg.cameras[0];
    let [w, h] = cfg.vision.downscale;
    let mut down = Downscaler::new((cam.width, cam.height), (w, h));
    let mut fills = [vec![0.0; down.len()], vec![0.0; down.len()]];
    for (m, f) in masks.iter().zip(&mut fills) {
        down.apply(m, f)?;
    }
    Ok(foreground_cells([&fills[0], &fills[1]], w, h, min_fill))
}

/// Obstacle silhouettes from two PNG masks (non-zero = obstacle), either at
/// the camera size of the model's configuration `model_cfg` (every cell they
/// touch counts) or at its downscaled size; dilated by `margin` cells.
pub fn obstacle_from_masks(
    model_cfg: &Config,
    margin: u32,
    paths: &[PathBuf],
) -> anyhow::Result<VisualObstacle> {
    let masks = [
        imageio::read_gray(&paths[0])?,
        imageio::read_gray(&paths[1])?,
    ];
    let cam = (model_cfg.cameras[0].width, model_cfg.cameras[0].height);
    let [w, h] = model_cfg.vision.downscale;
    let sizes = masks.each_ref().map(|m| (m.width(), m.height()));
    let packed = if sizes.iter().all(|&s| s == cam) {
        cells(model_cfg, [&masks[0], &masks[1]], 0.0)?
    } else if sizes.iter().all(|&s| s == (w, h)) {
        masks.each_ref().map(|m| {
            PackedMask::from_fn(w, h, |x, y| m.pixels()[(y * w + x) as usize] != 0)
                .expect("the configured size")
        })
    } else {
        return Err(BadInput(format!(
            "--obstacle-masks {} and {} are {}x{} and {}x{}: expected both at the camera size {}x{} or at the downscaled size {w}x{h}",
            paths[0].display(),
            paths[1].display(),
            sizes[0].0,
            sizes[0].1,
            sizes[1].0,
            sizes[1].1,
            cam.0,
            cam.1
        ))
        .into());
    };
    Ok(VisualObstacle::new(packed, margin))
}

/// Obstacle silhouettes from a frame pair with the obstacle in view and the
/// arm anywhere: the foreground against the model's background frames, less
/// the arm's silhouette at its estimated configuration. The configuration is
/// the roadmap node whose stored silhouettes the foreground explains best
/// (a regression over the whole image is thrown off by the obstacle); its
/// silhouette is dilated by the margin before it is taken away.
pub fn obstacle_from_images(
    planning: &Planning,
    margin: u32,
    model_path: &Path,
    paths: &[PathBuf],
) -> anyhow::Result<VisualObstacle> {
    let (_, fe) = front_end_pair(
        &planning.model,
        &planning.model_cfg,
        model_path,
        [&paths[0], &paths[1]],
    )
    .context("--obstacle-images")?;
    let foreground = cells(
        &planning.model_cfg,
        fe.last_masks(),
        planning.model_cfg.learn.silhouette_min_fill,
    )?;
    let sil = &planning.model.silhouettes;
    let node = explaining_node(sil, [&foreground[0], &foreground[1]]).ok_or_else(|| {
        BadInput(format!(
            "model {} stores no silhouettes to tell the arm from the obstacle",
            model_path.display()
        ))
    })?;
    tracing::info!(
        "--obstacle-images: the arm is taken at node {node} {:?}",
        planning.roadmap.node(node as u32)
    );
    let arm = nodes_silhouette(sil, &[node as u32], [margin; 2]);
    Ok(VisualObstacle::new(unexplained(&foreground, &arm), margin))
}
