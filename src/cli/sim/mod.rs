//! `visroad sim ...`: look at what the simulator renders.

use std::path::PathBuf;

use anyhow::Context as _;
use clap::{Args, Subcommand};

mod controller;

use crate::cli::exit::BadInput;
use crate::cli::{Angles, Context, check_learned_count};
use visroad::imageio::{self, ImageFile};
use visroad::kinematics::collision;
use visroad::sim::Renderer;

#[derive(Debug, Subcommand)]
pub enum SimCommand {
    /// Render both camera views and the arm's silhouettes at given joint angles.
    Render(RenderArgs),
    /// Run a simulated CRS controller on a pseudo-terminal: prints the
    /// slave path (/dev/pts/N) on the first line, then runs until interrupted.
    Controller(controller::ControllerArgs),
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Learned joint angles in degrees, comma-separated (default: waist,shoulder,elbow).
    #[arg(long, value_name = "DEG,DEG,...", allow_hyphen_values = true)]
    joints: Angles,
    /// Output folder for cam0.png, cam1.png, mask0.png, mask1.png.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Frame number (fixes sensor noise and brightness drift).
    #[arg(long, default_value_t = 0)]
    frame: u64,
}

pub fn run(ctx: &Context, cmd: SimCommand) -> anyhow::Result<()> {
    match cmd {
        SimCommand::Render(args) => render(ctx, args),
        SimCommand::Controller(args) => controller::run(ctx, args),
    }
}

fn render(ctx: &Context, args: RenderArgs) -> anyhow::Result<()> {
    let cfg = &ctx.config;
    let joints = &args.joints.0;
    check_learned_count(cfg, joints, "--joints")?;
    for (j, (&a, joint)) in joints.iter().zip(cfg.arm.learned_joints()).enumerate() {
        let [lo, hi] = joint.limits_deg;
        if a < lo || a > hi {
            return Err(BadInput(format!(
                "--joints: {} = {a} deg is outside its limits [{lo}, {hi}] (joint {j})",
                joint.name
            ))
            .into());
        }
    }
    let q = cfg.arm.full_joints(joints);
    if let Some(c) = collision::check(&cfg.arm, &q) {
        tracing::warn!(?c, "this configuration collides; rendering it anyway");
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let pair = Renderer::new(cfg).render(&q, args.frame);
    for c in 0..2 {
        pair.frames[c].write_png(&args.out.join(format!("cam{c}.png")))?;
        imageio::write_gray(&args.out.join(format!("mask{c}.png")), &pair.masks[c])?;
    }
    println!(
        "rendered joints {:?} to {}: cam0.png cam1.png mask0.png mask1.png (arm covers {:.1}% / {:.1}% of the views)",
        joints,
        args.out.display(),
        100.0 * pair.masks[0].nonzero_fraction(),
        100.0 * pair.masks[1].nonzero_fraction()
    );
    Ok(())
}
