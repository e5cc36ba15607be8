//! A model file as the daemon and the planning commands use it: the model,
//! the configuration stored in it, and its roadmap (read from the file, or
//! built for a model written before roadmaps were stored).

use std::path::Path;

use anyhow::Context as _;

use crate::config::{Config, ConfigSource, ReportSpace};
use crate::learn::{Model, Points};
use crate::plan::{BuildStats, ROADMAP_TAG, ReportPoints, Roadmap, RoadmapError};

/// A model, the configuration stored in it, and its roadmap.
pub struct Planning {
    pub model: std::sync::Arc<Model>,
    pub model_cfg: Config,
    pub roadmap: Roadmap,
}

/// The roadmap over a model's training configurations `nodes`; with
/// `plan.report_space = "image"` the report graph clusters `inputs`, the
/// training pairs' image vectors as the model reads them (the
/// neighbourhood's inputs, one row per node).
pub fn build_roadmap(
    cfg: &Config,
    nodes: &Points,
    inputs: &Points,
) -> Result<(Roadmap, BuildStats), RoadmapError> {
    let rows: Vec<Vec<f64>> = nodes.rows().map(<[f64]>::to_vec).collect();
    let report = match cfg.plan.report_space {
        ReportSpace::Joints => ReportPoints::Joints,
        ReportSpace::Image => ReportPoints::Image {
            vectors: inputs.as_slice(),
            dim: inputs.dim(),
        },
    };
    Roadmap::build(&cfg.arm, &cfg.plan, cfg.seeds.kmeans, &rows, report)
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
    model.check_nodes(&model_cfg.arm, path)?;
    let roadmap = match model.extra.get(&ROADMAP_TAG) {
        Some(bytes) => Roadmap::from_bytes(bytes, &model_cfg.arm.file_angle_bounds())
            .with_context(|| format!("the roadmap section of model {}", path.display()))?,
        None => {
            let (roadmap, stats) =
                build_roadmap(&model_cfg, &model.nodes, model.neighbourhood.inputs())
                    .with_context(|| {
                        format!("the training configurations of {}", path.display())
                    })?;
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
