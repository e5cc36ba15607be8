//! PNG pictures of a plan (plotters, bitmap backend): the roadmap with the
//! direct move, the roadmap path and the executed path in 3-D and 2-D joint
//! space (like the report's Fig. 3.10–3.11), a filmstrip of the stored
//! silhouettes of the roadmap nodes along the path with the obstacle over
//! them (like Fig. 3.12), and the obstacle's silhouettes alone.

use std::path::Path;

use plotters::prelude::*;

use super::{PackedMask, Plan, Roadmap, VisualObstacle};
use crate::learn::Silhouettes;
use crate::learn::plots::{PlotError, err, font, legend};

/// The first three learned joints of `q` (missing ones at 0).
fn xyz(q: &[f64]) -> (f64, f64, f64) {
    let at = |i: usize| q.get(i).copied().unwrap_or(0.0);
    (at(0), at(1), at(2))
}

/// Colours of the roadmap pictures: nodes, blocked nodes, the direct move,
/// the searched path through the roadmap, the executed (shortcut) path,
/// start and goal.
const NODE: RGBColor = RGBColor(170, 170, 170);
const BLOCKED: RGBColor = RGBColor(220, 40, 40);
const DIRECT: RGBColor = RGBColor(60, 60, 60);
const SEARCHED: RGBColor = RGBColor(240, 150, 20);
const EXECUTED: RGBColor = RGBColor(30, 80, 230);
const START: RGBColor = RGBColor(30, 160, 60);
const GOAL: RGBColor = RGBColor(140, 40, 170);

/// Roadmap nodes (grey; blocked ones red), the direct move from start to
/// goal (dark grey), the searched path through the roadmap (orange) and the
/// shortcut path the waypoints follow (blue), start green and goal purple:
/// in 3-D over the first three learned joints (left) and in 2-D over the
/// first two (right), each with a legend.
pub fn roadmap_3d(
    path: &Path,
    roadmap: &Roadmap,
    blocked: &[u32],
    plan: &Plan,
    joints: &[String],
) -> Result<(), PlotError> {
    font();
    let nodes: Vec<(f64, f64, f64)> = (0..roadmap.len() as u32)
        .map(|i| xyz(roadmap.node(i)))
        .collect();
    let executed: Vec<(f64, f64, f64)> = plan.path.iter().map(|q| xyz(q)).collect();
    let searched: Vec<_> = plan.nodes.iter().map(|&i| nodes[i as usize]).collect();
    let red: Vec<_> = blocked.iter().map(|&i| nodes[i as usize]).collect();
    let direct: Vec<_> = executed
        .first()
        .into_iter()
        .chain(executed.last())
        .copied()
        .collect();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in nodes.iter().chain(&executed) {
        for (k, v) in [p.0, p.1, p.2].into_iter().enumerate() {
            lo[k] = lo[k].min(v);
            hi[k] = hi[k].max(v);
        }
    }
    let range = |k: usize| {
        let pad = ((hi[k] - lo[k]) * 0.05).max(1.0);
        (lo[k] - pad)..(hi[k] + pad)
    };
    let name = |k: usize| joints.get(k).map_or("-", |s| s.as_str());
    let root = BitMapBackend::new(path, (1900, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(path, e))?;
    let (left, right) = root.split_horizontally(1100);
    let title = format!(
        "{} roadmap, {} nodes; path {:.1} deg, direct {:.1} deg",
        plan.graph.name(),
        roadmap.len(),
        plan.length_deg,
        roadmap.distance(
            plan.path.first().map_or(&[][..], |q| q),
            plan.path.last().map_or(&[][..], |q| q)
        ),
    );
    let mut chart = ChartBuilder::on(&left)
        .caption(
            format!("{title}: x {}, y {}, z {} (deg)", name(0), name(1), name(2)),
            ("sans-serif", 18),
        )
        .margin(20)
        .build_cartesian_3d(range(0), range(1), range(2))
        .map_err(|e| err(path, e))?;
    chart.with_projection(|mut p| {
        p.yaw = 0.7;
        p.pitch = 0.35;
        p.scale = 0.85;
        p.into_matrix()
    });
    chart
        .configure_axes()
        .light_grid_style(RGBColor(230, 230, 230))
        .max_light_lines(4)
        .draw()
        .map_err(|e| err(path, e))?;
    let line = |color: RGBColor, width: u32| {
        move |(x, y): (i32, i32)| PathElement::new([(x, y), (x + 18, y)], color.stroke_width(width))
    };
    let disc =
        |color: RGBColor| move |(x, y): (i32, i32)| Circle::new((x + 9, y), 4, color.filled());
    chart
        .draw_series(nodes.iter().map(|&p| Circle::new(p, 1, NODE.filled())))
        .map_err(|e| err(path, e))?
        .label("roadmap node")
        .legend(disc(NODE));
    chart
        .draw_series(red.iter().map(|&p| Circle::new(p, 2, BLOCKED.filled())))
        .map_err(|e| err(path, e))?
        .label("blocked node")
        .legend(disc(BLOCKED));
    chart
        .draw_series(LineSeries::new(direct.clone(), DIRECT.stroke_width(1)))
        .map_err(|e| err(path, e))?
        .label("direct move")
        .legend(line(DIRECT, 1));
    chart
        .draw_series(LineSeries::new(searched.clone(), SEARCHED.stroke_width(2)))
        .map_err(|e| err(path, e))?
        .label("roadmap path (searched)")
        .legend(line(SEARCHED, 2));
    chart
        .draw_series(LineSeries::new(executed.clone(), EXECUTED.stroke_width(3)))
        .map_err(|e| err(path, e))?
        .label("executed path (shortcut)")
        .legend(line(EXECUTED, 3));
    for (q, color, label) in [
        (executed.first(), START, "start"),
        (executed.last(), GOAL, "goal"),
    ] {
        if let Some(&q) = q {
            chart
                .draw_series([Circle::new(q, 7, color.filled())])
                .map_err(|e| err(path, e))?
                .label(label)
                .legend(disc(color));
        }
    }
    legend(path, &mut chart, SeriesLabelPosition::UpperRight)?;

    // The same over the first two joints.
    let flat = |v: &[(f64, f64, f64)]| v.iter().map(|p| (p.0, p.1)).collect::<Vec<_>>();
    let mut chart = ChartBuilder::on(&right)
        .caption(
            format!("{} against {}", name(1), name(0)),
            ("sans-serif", 18),
        )
        .margin(20)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(range(0), range(1))
        .map_err(|e| err(path, e))?;
    chart
        .configure_mesh()
        .x_desc(format!("{} (deg)", name(0)))
        .y_desc(format!("{} (deg)", name(1)))
        .draw()
        .map_err(|e| err(path, e))?;
    chart
        .draw_series(
            flat(&nodes)
                .into_iter()
                .map(|p| Circle::new(p, 1, NODE.filled())),
        )
        .map_err(|e| err(path, e))?;
    chart
        .draw_series(
            flat(&red)
                .into_iter()
                .map(|p| Circle::new(p, 2, BLOCKED.filled())),
        )
        .map_err(|e| err(path, e))?;
    chart
        .draw_series(LineSeries::new(flat(&direct), DIRECT.stroke_width(1)))
        .map_err(|e| err(path, e))?;
    chart
        .draw_series(LineSeries::new(flat(&searched), SEARCHED.stroke_width(2)))
        .map_err(|e| err(path, e))?;
    chart
        .draw_series(LineSeries::new(flat(&executed), EXECUTED.stroke_width(3)))
        .map_err(|e| err(path, e))?;
    for (q, color) in [(executed.first(), START), (executed.last(), GOAL)] {
        if let Some(q) = q {
            chart
                .draw_series([Circle::new((q.0, q.1), 7, color.filled())])
                .map_err(|e| err(path, e))?;
        }
    }
    root.present().map_err(|e| err(path, e))
}

/// Paints one tile per silhouette pair: camera 0 above camera 1 of
/// `tiles` (arm cells from `arm(tile, cam, x, y)`), with the obstacle over
/// them: arm white, obstacle red, both yellow.
fn paint_tiles(
    path: &Path,
    (w, h): (u32, u32),
    tiles: usize,
    obstacle: Option<[&PackedMask; 2]>,
    arm: impl Fn(usize, usize, u32, u32) -> bool,
) -> Result<(), PlotError> {
    let gap = 4u32;
    let size = (tiles as u32 * (w + gap) - gap, 2 * h + gap);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&RGBColor(90, 90, 90)).map_err(|e| err(path, e))?;
    for k in 0..tiles {
        for cam in 0..2 {
            let (x0, y0) = (k as u32 * (w + gap), cam as u32 * (h + gap));
            for y in 0..h {
                for x in 0..w {
                    let obs = obstacle.is_some_and(|m| m[cam].get(x, y));
                    let color = match (arm(k, cam, x, y), obs) {
                        (true, true) => RGBColor(250, 220, 30),
                        (true, false) => WHITE,
                        (false, true) => RGBColor(200, 40, 40),
                        (false, false) => BLACK,
                    };
                    root.draw_pixel(((x0 + x) as i32, (y0 + y) as i32), &color)
                        .map_err(|e| err(path, e))?;
                }
            }
        }
    }
    root.present().map_err(|e| err(path, e))
}

/// The (dilated) obstacle silhouettes, camera 0 above camera 1.
pub fn obstacle(path: &Path, obstacle: &VisualObstacle) -> Result<(), PlotError> {
    let m = obstacle.masks();
    paint_tiles(
        path,
        (m[0].width(), m[0].height()),
        1,
        Some(m),
        |_, _, _, _| false,
    )
}

/// Up to `frames` roadmap nodes along the plan, as the report's Fig. 3.12
/// shows them: the start's nearest node, nodes evenly along the searched
/// path, the goal's nearest node; each by its stored silhouettes with the
/// obstacle over them, camera 0 above camera 1.
pub fn filmstrip(
    path: &Path,
    roadmap: &Roadmap,
    silhouettes: &Silhouettes,
    obstacle: Option<&VisualObstacle>,
    start: &[f64],
    plan: &Plan,
    frames: usize,
) -> Result<(), PlotError> {
    let goal = plan.path.last().map_or(start, |q| q.as_slice());
    let mut along: Vec<u32> = vec![roadmap.nearest_node(start)];
    along.extend(&plan.nodes);
    along.push(roadmap.nearest_node(goal));
    along.dedup();
    let n = frames.clamp(1, along.len());
    let nodes: Vec<usize> = (0..n)
        .map(|k| along[k * (along.len() - 1) / (n - 1).max(1)] as usize)
        .collect();
    paint_tiles(
        path,
        (silhouettes.width, silhouettes.height),
        n,
        obstacle.map(|o| o.masks()),
        |k, cam, x, y| silhouettes.get(nodes[k], cam, x, y),
    )
}
