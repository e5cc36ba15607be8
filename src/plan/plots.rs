//! PNG pictures of a plan (plotters, bitmap backend): the roadmap and the
//! path in 3-D joint space (like the report's Fig. 3.11), a filmstrip of the
//! stored silhouettes along the path with the obstacle over them (like
//! Fig. 3.12), and the obstacle's silhouettes alone.

use std::path::Path;

use plotters::prelude::*;

use super::{PackedMask, Plan, Roadmap, VisualObstacle};
use crate::learn::Silhouettes;
use crate::learn::plots::{PlotError, err, font};

/// The first three learned joints of `q` (missing ones at 0).
fn xyz(q: &[f64]) -> (f64, f64, f64) {
    let at = |i: usize| q.get(i).copied().unwrap_or(0.0);
    (at(0), at(1), at(2))
}

/// Roadmap nodes (grey; blocked ones red), the searched path through them
/// (orange), and the shortcut path the waypoints follow (blue), start green
/// and goal purple, over the first three learned joints.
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
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in nodes
        .iter()
        .chain(plan.path.iter().map(|q| xyz(q)).collect::<Vec<_>>().iter())
    {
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
    let root = BitMapBackend::new(path, (1100, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "{} roadmap, {} nodes: x {}, y {}, z {} (deg)",
                plan.graph.name(),
                roadmap.len(),
                name(0),
                name(1),
                name(2)
            ),
            ("sans-serif", 20),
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
    let dots = |pts: Vec<(f64, f64, f64)>, size: i32, color: RGBColor| {
        PointSeries::of_element(pts, size, color, &|c, s, st| {
            EmptyElement::at(c) + Circle::new((0, 0), s, st.filled())
        })
    };
    chart
        .draw_series(dots(nodes.clone(), 1, RGBColor(170, 170, 170)))
        .map_err(|e| err(path, e))?;
    let red: Vec<_> = blocked.iter().map(|&i| nodes[i as usize]).collect();
    chart
        .draw_series(dots(red, 2, RGBColor(220, 40, 40)))
        .map_err(|e| err(path, e))?;
    let searched: Vec<_> = plan.nodes.iter().map(|&i| nodes[i as usize]).collect();
    chart
        .draw_series(LineSeries::new(
            searched,
            RGBColor(240, 150, 20).stroke_width(2),
        ))
        .map_err(|e| err(path, e))?;
    chart
        .draw_series(LineSeries::new(
            plan.path.iter().map(|q| xyz(q)),
            BLUE.stroke_width(3),
        ))
        .map_err(|e| err(path, e))?;
    let ends = [
        (plan.path.first(), RGBColor(30, 160, 60)),
        (plan.path.last(), RGBColor(140, 40, 170)),
    ];
    for (q, color) in ends {
        if let Some(q) = q {
            chart
                .draw_series(dots(vec![xyz(q)], 7, color))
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

/// `frames` configurations evenly along the waypoints (the start first),
/// each shown by its nearest node's stored silhouettes with the obstacle
/// over them, camera 0 above camera 1.
pub fn filmstrip(
    path: &Path,
    roadmap: &Roadmap,
    silhouettes: &Silhouettes,
    obstacle: Option<&VisualObstacle>,
    start: &[f64],
    plan: &Plan,
    frames: usize,
) -> Result<(), PlotError> {
    let mut along: Vec<&[f64]> = vec![start];
    along.extend(plan.waypoints.iter().map(|w| w.joints_deg.as_slice()));
    let n = frames.clamp(1, along.len());
    let nodes: Vec<usize> = (0..n)
        .map(|k| roadmap.nearest_node(along[k * (along.len() - 1) / (n - 1).max(1)]) as usize)
        .collect();
    paint_tiles(
        path,
        (silhouettes.width, silhouettes.height),
        n,
        obstacle.map(|o| o.masks()),
        |k, cam, x, y| silhouettes.get(nodes[k], cam, x, y),
    )
}
