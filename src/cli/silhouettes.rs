//! `visroad silhouettes`: runs the front end's background subtraction over
//! a dataset in video order, writes the masks it computes, and scores them
//! against the dataset's ground-truth masks when it has them.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::Args;
use visroad_camera::Picture;

use super::Context;
use super::exit::BadInput;
use super::progress;
use visroad::config::SubtractorKind;
use visroad::dataset::{Dataset, frame_path};
use visroad::imageio;
use visroad::vision::{Frontend, iou};

#[derive(Debug, Args)]
pub struct SilhouettesArgs {
    /// Dataset folder (image-folder format), read in index order as video.
    #[arg(long, value_name = "DIR")]
    dataset: PathBuf,
    /// Where the masks go: DIR2/cam0/000000.png, DIR2/cam1/... (0/255 PNG).
    #[arg(long, value_name = "DIR2")]
    out: PathBuf,
    /// Frames at the start that the IoU leaves out while the models settle.
    #[arg(long, value_name = "N", default_value_t = 30)]
    warmup: usize,
    /// Start the models from the first frame pair even when the dataset has
    /// background frames (the arm then leaves a ghost where it started).
    #[arg(long)]
    no_background: bool,
    /// Background subtractor [default: vision.subtractor from the config].
    #[arg(long, value_enum)]
    subtractor: Option<SubtractorKind>,
    /// Print one JSON object: {"frames", "warmup", "iou_per_camera": [c0, c1], ...}.
    #[arg(long)]
    json: bool,
}

pub fn run(ctx: &Context, args: SilhouettesArgs) -> anyhow::Result<()> {
    let mut cfg = ctx.config.clone();
    if let Some(kind) = args.subtractor {
        cfg.vision.subtractor = kind;
    }
    let data = Dataset::open(&args.dataset, &cfg)
        .with_context(|| format!("opening dataset {}", args.dataset.display()))?;
    refuse_overwriting_the_dataset(&args.dataset, &args.out)?;
    for cam in 0..2 {
        let dir = args.out.join(format!("cam{cam}"));
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let use_background = data.has_background() && !args.no_background;
    let backgrounds = if use_background {
        let plate = |c: usize| -> anyhow::Result<Picture> {
            data.background_picture(c)?
                .context("the dataset's background folder has no frame")
        };
        Some([plate(0)?, plate(1)?])
    } else {
        None
    };
    let mut frontend = Frontend::new(&cfg, backgrounds.as_ref().map(|[a, b]| [a, b]))
        .context("setting up the vision front end")?;
    let bar = progress::bar(data.len() as u64, "silhouettes", ctx.quiet);
    let mut iou_sum = [0.0f64; 2];
    let mut scored = 0usize;
    for k in 0..data.len() {
        let frames = [data.picture(0, k)?, data.picture(1, k)?];
        frontend
            .features([&frames[0], &frames[1]])
            .with_context(|| {
                format!(
                    "frame pair {} of {}",
                    data.indices()[k],
                    data.root().display()
                )
            })?;
        let masks = frontend.last_masks();
        for (cam, mask) in masks.iter().enumerate() {
            imageio::write_gray(&frame_path(&args.out, cam, data.indices()[k]), mask)?;
        }
        if k >= args.warmup && data.has_masks() {
            for (cam, mask) in masks.iter().enumerate() {
                let truth = data.mask(cam, k)?.expect("dataset has masks");
                iou_sum[cam] += iou(mask, &truth);
            }
            scored += 1;
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let mean = (scored > 0).then(|| iou_sum.map(|s| s / scored as f64));
    let subtractor = format!("{:?}", cfg.vision.subtractor).to_lowercase();
    let init = if use_background {
        "background"
    } else {
        "first_frame"
    };
    if args.json {
        let iou = mean.map_or("null".into(), |[a, b]| format!("[{a:.4},{b:.4}]"));
        println!(
            "{{\"frames\":{},\"warmup\":{},\"iou_per_camera\":{iou},\"scored\":{scored},\"subtractor\":\"{subtractor}\",\"init\":\"{init}\"}}",
            data.len(),
            args.warmup
        );
    } else {
        println!(
            "wrote {} mask pairs of {} to {} ({subtractor}, models from the {})",
            data.len(),
            args.dataset.display(),
            args.out.display(),
            init.replace('_', " ")
        );
        match mean {
            Some([a, b]) => println!(
                "mean IoU against the ground truth over {scored} pairs after {} warm-up: cam0 {a:.4}, cam1 {b:.4}",
                args.warmup
            ),
            None if !data.has_masks() => println!("no ground-truth masks in the dataset: no IoU"),
            None => println!("no frames after the {} warm-up frames: no IoU", args.warmup),
        }
    }
    Ok(())
}

/// The masks would replace the dataset's own frames if both folders were one.
fn refuse_overwriting_the_dataset(dataset: &Path, out: &Path) -> anyhow::Result<()> {
    let same = match (dataset.canonicalize(), out.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same {
        return Err(BadInput(format!(
            "--out {} is the dataset folder itself; masks would overwrite its frames",
            out.display()
        ))
        .into());
    }
    Ok(())
}
