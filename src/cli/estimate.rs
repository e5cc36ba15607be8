//! `visroad estimate`: joint angles ± one standard deviation from one image
//! pair, through a trained model (front end initialised from the model's
//! stored background frames, then basis, reducer and GP), and whether the
//! daemon would act on them: the acceptance rule of [`visroad::learn::gating`]
//! with this run's `daemon` thresholds, as the daemon applies it to an image
//! goal.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::Args;

use super::Context;
use super::exit::BadInput;
use visroad::config::{Config, ConfigSource};
use visroad::imageio;
use visroad::learn::gating::Rule;
use visroad::learn::{Method, Model, Prediction};
use visroad::vision::Frontend;

#[derive(Debug, Args)]
pub struct EstimateArgs {
    /// Trained model file (`visroad train --out`).
    #[arg(long, value_name = "FILE")]
    model: PathBuf,
    /// The frame pair: camera 0 then camera 1 (PNG).
    #[arg(long, num_args = 2, value_names = ["CAM0", "CAM1"])]
    images: Vec<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// The front end on one frame pair, initialised from the background frames
/// stored in `model` (whose configuration is `cfg`): the feature vector, and
/// the front end, whose last masks and downscaled silhouettes are the pair's.
pub(super) fn front_end_pair(
    model: &Model,
    cfg: &Config,
    model_path: &Path,
    images: [&Path; 2],
) -> anyhow::Result<(Vec<f32>, Frontend)> {
    let Some(bg) = &model.backgrounds else {
        return Err(BadInput(format!(
            "model {} has no background frames, so one pair cannot be segmented: train it on a dataset with background/",
            model_path.display()
        ))
        .into());
    };
    let pair = [
        imageio::read_picture(images[0])?,
        imageio::read_picture(images[1])?,
    ];
    let mut fe = Frontend::new(cfg, Some([&bg[0], &bg[1]]))?;
    let y = fe
        .features([&pair[0], &pair[1]])
        .with_context(|| format!("images {} and {}", images[0].display(), images[1].display()))?;
    Ok((y, fe))
}

/// One frame pair through `model`: front end, basis, reducer and GP.
pub(super) fn estimate_pair(
    model: &Model,
    cfg: &Config,
    model_path: &Path,
    images: [&Path; 2],
) -> anyhow::Result<Prediction> {
    let (y, _) = front_end_pair(model, cfg, model_path, images)?;
    Ok(model.predict(&y)?)
}

pub fn run(ctx: &Context, args: EstimateArgs) -> anyhow::Result<()> {
    let model = Model::load(&args.model)?;
    let cfg = Config::from_stored_toml(&model.config_toml, ConfigSource::File(args.model.clone()))
        .with_context(|| format!("the configuration stored in model {}", args.model.display()))?;
    model.check_nodes(&cfg.arm, &args.model)?;
    let (y, _) = front_end_pair(
        &model,
        &cfg,
        &args.model,
        [&args.images[0], &args.images[1]],
    )?;
    let judged = model.judge(&y, &Rule::from_config(&ctx.config))?;
    let p = &judged.prediction;
    let names: Vec<String> = cfg
        .arm
        .learned
        .iter()
        .map(|&i| cfg.arm.joints[i].name.clone())
        .collect();
    let c = &judged.checks;
    if args.json {
        let v = serde_json::json!({
            "joints": names,
            "angles_deg": p.mean,
            "sigma_deg": p.sigma,
            "method": model.pipeline.name(),
            "accepted": judged.refusal.is_none(),
            "reason": judged.refusal.map(|r| r.reason),
            "why": judged.refusal.map(|r| r.to_string()),
            "checks": {
                "sigma_max_deg": c.sigma_max_deg,
                "novelty": c.novelty(),
                "spread_deg": c.spread_deg,
            },
        });
        println!("{v}");
    } else {
        for ((n, m), s) in names.iter().zip(&p.mean).zip(&p.sigma) {
            println!("{n:>10}  {m:8.3} ± {s:.3} deg");
        }
        match judged.refusal {
            None => println!(
                "accepted: σ up to {:.2}°, novelty {:.2}, nearest pairs within {:.1}°",
                c.sigma_max_deg,
                c.novelty(),
                c.spread_deg
            ),
            Some(r) => println!("refused ({:?}): {r}", r.reason),
        }
    }
    Ok(())
}
