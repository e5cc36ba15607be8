//! `visroad bench vision`: the whole front end over a rendered sequence with
//! the arm moving in view (the cameras on one thread or two, as
//! `vision.parallel_cameras` says): per-stage and total time per frame pair.

use std::time::Instant;

use clap::Args;

use crate::cli::Context;
use crate::cli::exit::BadInput;
use crate::cli::progress;
use crate::cli::stats::p50_p95;
use visroad::config::SubtractorKind;
use visroad::cpu_clock::thread_cpu_time;
use visroad::dataset::synth::{Mode, SynthSpec, plan_angles};
use visroad::sim::{Renderer, Scratch};
use visroad::vision::Frontend;

#[derive(Debug, Args)]
pub struct VisionBenchArgs {
    /// Frame pairs of the rendered sequence (rendered before timing starts).
    #[arg(long, value_name = "N", default_value_t = 300)]
    pairs: usize,
    /// Background subtractor [default: vision.subtractor from the config].
    #[arg(long, value_enum)]
    subtractor: Option<SubtractorKind>,
    /// Pause between pairs, like a camera's frame interval (0: back to back).
    /// Paced, the front end starts each pair with caches other work has
    /// evicted, as it does in the daemon.
    #[arg(long, value_name = "MS", default_value_t = 0.0)]
    interval_ms: f64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(ctx: &Context, args: VisionBenchArgs) -> anyhow::Result<()> {
    if args.pairs == 0 || args.pairs > 10_000 {
        return Err(BadInput(format!("--pairs {}: expected 1 to 10000", args.pairs)).into());
    }
    let mut cfg = ctx.config.clone();
    if let Some(kind) = args.subtractor {
        cfg.vision.subtractor = kind;
    }
    let spec = SynthSpec {
        n: args.pairs,
        mode: Mode::Sequence,
        seed: cfg.seeds.dataset,
        configurations: None,
        frames: visroad::imageio::FileFormat::Png,
    };
    let (angles, _) = plan_angles(&cfg, &spec);
    let renderer = Renderer::new(&cfg);
    let mut scratch = Scratch::default();
    let bar = progress::bar(args.pairs as u64, "rendering", ctx.quiet);
    let frames: Vec<_> = angles
        .iter()
        .enumerate()
        .map(|(k, q)| {
            bar.inc(1);
            renderer
                .render_with(&cfg.arm.full_joints(q), k as u64, &mut scratch)
                .frames
        })
        .collect();
    bar.finish_and_clear();
    // Background plates with noise from frame numbers the sequence never uses, as `dataset synth`.
    let plates = [0, 1].map(|c| renderer.plate(c));
    let mut frontend = Frontend::new(&cfg, Some([&plates[0], &plates[1]]))?;
    let n = frames.len();
    let mut sub = Vec::with_capacity(n);
    let mut post = Vec::with_capacity(n);
    let mut down = Vec::with_capacity(n);
    let mut proj = Vec::with_capacity(n);
    let mut total = Vec::with_capacity(n);
    let mut cpu = Vec::with_capacity(n);
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    if !(0.0..=1000.0).contains(&args.interval_ms) {
        return Err(BadInput(format!(
            "--interval-ms {}: expected 0 to 1000",
            args.interval_ms
        ))
        .into());
    }
    let interval = std::time::Duration::from_secs_f64(args.interval_ms / 1e3);
    for pair in &frames {
        std::thread::sleep(interval);
        let (t, c) = (Instant::now(), thread_cpu_time());
        std::hint::black_box(frontend.features([&pair[0], &pair[1]])?);
        total.push(ms(t.elapsed()));
        cpu.push(ms(thread_cpu_time() - c));
        let s = frontend.last_times();
        sub.push(ms(s.subtraction));
        post.push(ms(s.post_filter));
        down.push(ms(s.downscale));
        proj.push(ms(s.projection));
    }
    let (sub50, sub95) = p50_p95(&mut sub);
    let (post50, post95) = p50_p95(&mut post);
    let (down50, down95) = p50_p95(&mut down);
    let (proj50, proj95) = p50_p95(&mut proj);
    let (tot50, tot95) = p50_p95(&mut total);
    let (cpu50, cpu95) = p50_p95(&mut cpu);
    let (w, h) = (cfg.cameras[0].width, cfg.cameras[0].height);
    let name = format!("{:?}", cfg.vision.subtractor).to_lowercase();
    let threads = if cfg.vision.parallel_cameras { 2 } else { 1 };
    if args.json {
        println!(
            "{{\"pairs\":{n},\"width\":{w},\"height\":{h},\"subtractor\":\"{name}\",\"vibe_ms_p50\":{sub50:.3},\"vibe_ms_p95\":{sub95:.3},\"postfilter_ms_p50\":{post50:.3},\"downscale_ms_p50\":{down50:.3},\"projection_ms_p50\":{proj50:.3},\"total_ms_p50\":{tot50:.3},\"total_ms_p95\":{tot95:.3},\"cpu_ms_p50\":{cpu50:.3},\"cpu_ms_p95\":{cpu95:.3},\"threads\":{threads},\"interval_ms\":{}}}",
            args.interval_ms
        );
    } else {
        println!(
            "vision front end: {n} frame pairs of {w}x{h}, arm moving, {threads} thread(s) ({name})"
        );
        println!("  per frame pair (stages: both cameras added)  p50 ms    p95 ms");
        for (stage, p50, p95) in [
            ("background subtraction", sub50, sub95),
            ("post-filter", post50, post95),
            ("downscale", down50, down95),
            ("projection (both stages)", proj50, proj95),
            ("total", tot50, tot95),
        ] {
            println!("  {stage:<32} {p50:>7.3}   {p95:>7.3}");
        }
        println!(
            "  {:<32} {cpu50:>7.3}   {cpu95:>7.3}",
            "total, this thread's CPU time"
        );
    }
    Ok(())
}
