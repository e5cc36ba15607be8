//! What `visroad train`, `visroad plan` and `visroad bench plan` share: the
//! roadmap built from (or stored in) a model file, the CRS driver's
//! execution model that times waypoints, and obstacle silhouettes from
//! masks or from frames.

use std::path::{Path, PathBuf};

use anyhow::Context as _;

use super::arm_setup::{arm_model, driver_settings};
use super::estimate_cmd::front_end_pair;
use super::exit::BadInput;
use crate::config::{Config, ConfigSource};
use crate::imageio;
use crate::learn::{Model, Points, Silhouettes};
use crate::plan::{
    BuildStats, ExecutionModel, PackedMask, Polling, ROADMAP_TAG, Roadmap, RoadmapError,
    VisualObstacle, explaining_node,
};
use crate::vision::Downscaler;
use visroad_crs::codec::{Command, PointName};
use visroad_crs::fixtures::STATUS_G3000;
use visroad_crs::settings::W2_REPLY_BYTES;
use visroad_crs::{Completion, Pulses};

/// A model, the configuration stored in it, and its roadmap.
pub struct Planning {
    pub model: std::sync::Arc<Model>,
    pub model_cfg: Config,
    pub roadmap: Roadmap,
}

/// The roadmap over a model's training configurations.
pub fn build_roadmap(cfg: &Config, nodes: &Points) -> Result<(Roadmap, BuildStats), RoadmapError> {
    let rows: Vec<Vec<f64>> = nodes.rows().map(<[f64]>::to_vec).collect();
    Roadmap::build(&cfg.arm, &cfg.plan, cfg.seeds.kmeans, &rows)
}

/// A one-line account of a build.
pub fn describe(stats: &BuildStats) -> String {
    format!(
        "{} valid nodes, kNN graph {} edges in {} component(s), report graph {} clusters \
         (k-means {} after {} iterations); {:.0} ms",
        stats.valid_nodes,
        stats.knn_edges,
        stats.components,
        stats.clusters,
        if stats.kmeans_converged {
            "converged"
        } else {
            "stopped"
        },
        stats.kmeans_iterations,
        stats.common_ms + stats.knn_ms + stats.report_ms
    )
}

/// Loads `path`: the model, its stored configuration and its roadmap (a
/// model written before roadmaps were stored gets one built now).
pub fn load(path: &Path) -> anyhow::Result<Planning> {
    let model = Model::load(path)?;
    let model_cfg =
        Config::from_stored_toml(&model.config_toml, ConfigSource::File(path.to_path_buf()))
            .with_context(|| format!("the configuration stored in model {}", path.display()))?;
    let roadmap = match model.extra.get(&ROADMAP_TAG) {
        Some(bytes) => Roadmap::from_bytes(bytes)
            .with_context(|| format!("the roadmap section of model {}", path.display()))?,
        None => {
            let (roadmap, stats) = build_roadmap(&model_cfg, &model.nodes)
                .with_context(|| format!("the training configurations of {}", path.display()))?;
            tracing::warn!(
                "model {} has no roadmap section (trained before roadmaps were stored); built one: {}",
                path.display(),
                describe(&stats)
            );
            roadmap
        }
    };
    if roadmap.len() != model.nodes.len() || roadmap.dim() != model.nodes.dim() {
        return Err(RoadmapError::Corrupt(format!(
            "{} nodes of {} joints for {} training configurations of {}",
            roadmap.len(),
            roadmap.dim(),
            model.nodes.len(),
            model.nodes.dim()
        ))
        .into());
    }
    Ok(Planning {
        model: std::sync::Arc::new(model),
        model_cfg,
        roadmap,
    })
}

/// How the CRS driver configured in `cfg` executes waypoints: at its SPEED,
/// a `POINT` and a `MOVE` each, then polls a poll period apart until the
/// move counts as done (stable `W2` over two polls, or `STATUS` DONE flags
/// and one `W2`).
pub fn execution_model(cfg: &Config) -> anyhow::Result<ExecutionModel> {
    let settings = driver_settings(cfg);
    let arm = arm_model(cfg)?;
    // The longest POINT line: every joint at its farthest limit.
    let far: Vec<f64> = cfg
        .arm
        .joints
        .iter()
        .map(|j| {
            if j.limits_deg[0].abs() > j.limits_deg[1].abs() {
                j.limits_deg[0]
            } else {
                j.limits_deg[1]
            }
        })
        .collect();
    let name = PointName::new("WP000").expect("static name");
    let pulses: Vec<Pulses> = arm.pulses.to_pulses(&far);
    let point = Command::Point {
        name: name.clone(),
        pulses,
    }
    .encode()
    .context("encoding a POINT for the duration estimate")?;
    let moving = Command::Move(name).encode().context("encoding a MOVE")?;
    // Each command's echo comes back as it is sent; the reply ends "\r\n>>".
    let prompt = 4;
    let status_bytes: usize = STATUS_G3000.iter().map(|l| l.len() + 2).sum::<usize>() + 12;
    let secs = |bytes: usize| settings.transfer_time(bytes).as_secs_f64();
    let (read_s, confirm_polls) = match settings.completion {
        Completion::StableW2 => (secs(W2_REPLY_BYTES), 1),
        Completion::DoneFlags => (secs(status_bytes + W2_REPLY_BYTES), 0),
    };
    let polling = Polling {
        command_s: secs(point.len() + moving.len() + 2 * prompt),
        poll_s: settings.poll_period().as_secs_f64(),
        read_s,
        confirm_polls,
    };
    Ok(ExecutionModel::new(
        &cfg.arm,
        f64::from(settings.speed.get()),
        polling,
    ))
}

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
    let mut sil = Silhouettes::new(w, h);
    sil.push([&fills[0], &fills[1]], min_fill);
    Ok([0, 1].map(|c| PackedMask::from_words(w, h, sil.image(0, c).to_vec()).expect("one pair")))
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
    let obstacle = [0, 1].map(|c| {
        let arm = PackedMask::from_words(sil.width, sil.height, sil.image(node, c).to_vec())
            .expect("stored silhouettes");
        foreground[c].minus(&arm.dilate(margin))
    });
    Ok(VisualObstacle::new(obstacle, margin))
}
