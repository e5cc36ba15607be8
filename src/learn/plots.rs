//! PNG plots of an evaluation (plotters, bitmap backend): predicted against
//! true angles per joint over the test points with their 2σ intervals (the
//! report's Fig. 3.6–3.8), the error of every method per joint, mean with
//! spread (Fig. 3.9), and 3-D scatters of the training angles and of a
//! method's training embedding coloured by k-means cluster (Fig. 3.4/3.5).
//! Text uses an embedded DejaVu Sans Mono (see `assets/fonts/`), so no
//! system font library is needed.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use super::points::Points;

static FONT: Once = Once::new();

/// A plot could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("cannot write plot {path}: {message}")]
pub struct PlotError {
    pub path: String,
    pub message: String,
}

/// Registers the embedded font once (every plot module calls it first).
pub(crate) fn font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/fonts/DejaVuSansMono.ttf");
        if register_font("sans-serif", FontStyle::Normal, bytes).is_err() {
            tracing::warn!("embedded plot font rejected: plots will have no text");
        }
    });
}

pub(crate) fn err(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// The chart's series legend at `at`, boxed in black on white (every plot
/// here draws its legend so).
pub(crate) fn legend<'a, DB, CT>(
    path: &Path,
    chart: &mut ChartContext<'a, DB, CT>,
    at: SeriesLabelPosition,
) -> Result<(), PlotError>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(at)
        .background_style(WHITE)
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(path, e))
}

/// One panel per joint: true angle (line), prediction (dots) and its 2σ
/// interval (bars) over the test points; `sigma` as reported (calibrated
/// where the model is). `title` names the view ("all 675 test points").
pub fn predicted_vs_truth(
    path: &Path,
    method: &str,
    title: &str,
    joints: &[String],
    truth: &[Vec<f64>],
    pred: &[Vec<f64>],
    sigma: &[Vec<f64>],
) -> Result<(), PlotError> {
    font();
    let n_j = joints.len().max(1);
    let root = BitMapBackend::new(path, (1200, 320 * n_j as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(path, e))?;
    let band =
        |i: usize, j: usize| 2.0 * sigma.get(i).and_then(|s| s.get(j)).copied().unwrap_or(0.0);
    for (j, area) in root.split_evenly((n_j, 1)).iter().enumerate() {
        let vals = truth.iter().map(|t| t[j]).chain(
            pred.iter()
                .enumerate()
                .flat_map(|(i, p)| [p[j] - band(i, j), p[j] + band(i, j)]),
        );
        let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let pad = ((hi - lo) * 0.05).max(1.0);
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("{method}: {}, true vs predicted, {title}", joints[j]),
                ("sans-serif", 18),
            )
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(0usize..truth.len().max(1), (lo - pad)..(hi + pad))
            .map_err(|e| err(path, e))?;
        chart
            .configure_mesh()
            .x_desc("test point")
            .y_desc(format!("{} (deg)", joints[j]))
            .draw()
            .map_err(|e| err(path, e))?;
        let pink = RED.mix(0.25);
        chart
            .draw_series(pred.iter().enumerate().map(|(i, p)| {
                PathElement::new([(i, p[j] - band(i, j)), (i, p[j] + band(i, j))], pink)
            }))
            .map_err(|e| err(path, e))?
            .label("predicted ± 2σ")
            .legend(move |(x, y)| PathElement::new([(x + 8, y - 6), (x + 8, y + 6)], pink));
        chart
            .draw_series(LineSeries::new(
                truth.iter().enumerate().map(|(i, t)| (i, t[j])),
                BLUE.stroke_width(2),
            ))
            .map_err(|e| err(path, e))?
            .label("true")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLUE));
        chart
            .draw_series(
                pred.iter()
                    .enumerate()
                    .map(|(i, p)| Circle::new((i, p[j]), 2, RED.filled())),
            )
            .map_err(|e| err(path, e))?
            .label("predicted")
            .legend(|(x, y)| Circle::new((x + 8, y), 3, RED.filled()));
        legend(path, &mut chart, SeriesLabelPosition::MiddleRight)?;
    }
    root.present().map_err(|e| err(path, e))
}

/// Absolute errors of one method over the test points: per joint and over
/// all joints, their mean, standard deviation, minimum and maximum (deg).
pub struct ErrorSpread {
    pub method: String,
    /// One per learned joint, then one over all of them.
    pub spread: Vec<Spread>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    pub mean: f64,
    pub std: f64,
    pub min: f64,
    pub max: f64,
}

impl Spread {
    fn of(errors: impl Iterator<Item = f64> + Clone) -> Self {
        let n = errors.clone().count().max(1) as f64;
        let mean = errors.clone().sum::<f64>() / n;
        let std = (errors.clone().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
        let (min, max) = errors.fold((f64::INFINITY, 0.0f64), |(a, b), e| (a.min(e), b.max(e)));
        Self {
            mean,
            std,
            min: min.min(max),
            max,
        }
    }
}

impl ErrorSpread {
    /// The spread of |pred - truth| per joint and over all joints.
    pub fn of(method: &str, truth: &[Vec<f64>], pred: &[Vec<f64>]) -> Self {
        let joints = truth.first().map_or(0, Vec::len);
        let err = move |j: usize| {
            truth
                .iter()
                .zip(pred)
                .map(move |(t, p)| (p[j] - t[j]).abs())
        };
        let mut spread: Vec<Spread> = (0..joints).map(|j| Spread::of(err(j))).collect();
        spread.push(Spread::of((0..joints).flat_map(err)));
        Self {
            method: method.to_string(),
            spread,
        }
    }
}

/// Grouped bars: the mean absolute error per joint (and overall) for each
/// method, a whisker from the smallest to the largest error and a box of
/// ± one standard deviation about the mean; the y axis is logarithmic
/// (means of tenths of a degree beside maxima of tens).
pub fn error_comparison(
    path: &Path,
    methods: &[ErrorSpread],
    joints: &[String],
) -> Result<(), PlotError> {
    font();
    let root = BitMapBackend::new(path, (1000, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(path, e))?;
    let groups = joints.len() + 1;
    let all = || methods.iter().flat_map(|m| m.spread.iter());
    let top = all().map(|s| s.max).fold(1e-3f64, f64::max) * 2.0;
    let bottom = all()
        .map(|s| s.mean.min((s.mean - s.std).max(s.min)))
        .filter(|&v| v > 0.0)
        .fold(top, f64::min)
        .clamp(1e-4, 1.0)
        / 2.0;
    let slots = methods.len() * (groups + 1);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "absolute error per joint: mean (bar), ± 1 std (box), min to max (whisker)",
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..slots.max(1) as f64, (bottom..top).log_scale())
        .map_err(|e| err(path, e))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_label_formatter(&|_| String::new())
        .y_desc("absolute error (deg)")
        .draw()
        .map_err(|e| err(path, e))?;
    // Method names above their groups (the x axis carries no numbers).
    chart
        .draw_series(methods.iter().enumerate().map(|(m, r)| {
            let x = (m * (groups + 1)) as f64 + 0.5;
            Text::new(r.method.clone(), (x, top / 1.2), ("sans-serif", 18))
        }))
        .map_err(|e| err(path, e))?;
    let colour = |g: usize| Palette99::pick(g).to_rgba();
    let floor = |v: f64| v.max(bottom);
    for (m, r) in methods.iter().enumerate() {
        for (g, s) in r.spread.iter().enumerate() {
            let x0 = (m * (groups + 1) + g) as f64 + 0.5;
            let mid = x0 + 0.45;
            chart
                .draw_series([
                    Rectangle::new(
                        [(x0, bottom), (x0 + 0.9, floor(s.mean))],
                        colour(g).mix(0.5).filled(),
                    ),
                    Rectangle::new(
                        [
                            (x0 + 0.25, floor(s.mean - s.std)),
                            (x0 + 0.65, floor(s.mean + s.std)),
                        ],
                        BLACK.stroke_width(1),
                    ),
                ])
                .map_err(|e| err(path, e))?;
            chart
                .draw_series([
                    PathElement::new([(mid, floor(s.min)), (mid, floor(s.max))], BLACK),
                    PathElement::new([(x0 + 0.3, floor(s.max)), (x0 + 0.6, floor(s.max))], BLACK),
                    PathElement::new([(x0 + 0.3, floor(s.min)), (x0 + 0.6, floor(s.min))], BLACK),
                ])
                .map_err(|e| err(path, e))?;
        }
    }
    for g in 0..groups {
        let label = joints
            .get(g)
            .cloned()
            .unwrap_or_else(|| "all joints".into());
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())
            .map_err(|e| err(path, e))?
            .label(label)
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour(g).mix(0.5).filled())
            });
    }
    legend(path, &mut chart, SeriesLabelPosition::UpperRight)?;
    root.present().map_err(|e| err(path, e))
}

/// The first three coordinates of `points` (zero past their dimension),
/// each point coloured by its cluster (`clusters[i]`, e.g. a k-means
/// cluster of the training angles), the axes named by `axes`: a training
/// embedding (Fig. 3.5) or the training angles themselves (Fig. 3.4).
pub fn cluster_scatter(
    path: &Path,
    title: &str,
    axes: [&str; 3],
    latent: &Points,
    clusters: &[u32],
) -> Result<(), PlotError> {
    font();
    if clusters.len() != latent.len() {
        return Err(err(
            path,
            format!(
                "{} cluster labels for {} latent points",
                clusters.len(),
                latent.len()
            ),
        ));
    }
    let coord = |i: usize, c: usize| latent.row(i).get(c).copied().unwrap_or(0.0);
    let range = |c: usize| {
        let (lo, hi) = (0..latent.len()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), i| {
            (a.min(coord(i, c)), b.max(coord(i, c)))
        });
        if lo < hi {
            let pad = 0.05 * (hi - lo);
            (lo - pad)..(hi + pad)
        } else {
            -1.0..1.0
        }
    };
    let root = BitMapBackend::new(path, (900, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(20)
        .build_cartesian_3d(range(0), range(1), range(2))
        .map_err(|e| err(path, e))?;
    let (x, y, z) = (range(0), range(1), range(2));
    chart.with_projection(|mut p| {
        p.pitch = 0.45;
        p.yaw = 0.7;
        p.scale = 0.85;
        p.into_matrix()
    });
    chart.configure_axes().draw().map_err(|e| err(path, e))?;
    // plotters' 3-D axes take no descriptions: each name at its axis's far end.
    let label = ("sans-serif", 16);
    chart
        .draw_series([
            Text::new(axes[0].to_string(), (x.end, y.start, z.start), label),
            Text::new(axes[1].to_string(), (x.start, y.end, z.start), label),
            Text::new(axes[2].to_string(), (x.start, y.start, z.end), label),
        ])
        .map_err(|e| err(path, e))?;
    chart
        .draw_series((0..latent.len()).map(|i| {
            let colour = Palette99::pick(clusters[i] as usize).to_rgba();
            Circle::new((coord(i, 0), coord(i, 1), coord(i, 2)), 2, colour.filled())
        }))
        .map_err(|e| err(path, e))?;
    root.present().map_err(|e| err(path, e))
}

/// One method's refusal curve: (share refused, worst accepted error in
/// degrees) as the acceptance rule's limits are scaled, and the point of
/// the configured limits.
pub struct RefusalCurve {
    pub method: String,
    pub points: Vec<(f64, f64)>,
    pub default: (f64, f64),
}

/// The worst joint error the acceptance rule lets through against the
/// share of estimates it refuses, one line per method, the configured
/// limits marked; the y axis is logarithmic (errors span 0.1° to tens).
pub fn refusal_curve(path: &Path, curves: &[RefusalCurve]) -> Result<(), PlotError> {
    font();
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(path, e))?;
    let top = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1).chain([c.default.1]))
        .fold(1.0f64, f64::max)
        * 1.3;
    let bottom = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1))
        .filter(|&w| w > 0.0)
        .fold(top, f64::min)
        .clamp(0.01, 1.0)
        / 1.5;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "goal acceptance: worst accepted error against refusals",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..100f64, (bottom..top).log_scale())
        .map_err(|e| err(path, e))?;
    chart
        .configure_mesh()
        .x_desc("estimates refused (%)")
        .y_desc("worst joint error of an accepted estimate (deg)")
        .draw()
        .map_err(|e| err(path, e))?;
    chart
        .draw_series(LineSeries::new(
            [(0.0, 5.0), (100.0, 5.0)],
            BLACK.mix(0.6).stroke_width(1),
        ))
        .map_err(|e| err(path, e))?
        .label("5°")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLACK.mix(0.6)));
    for (i, c) in curves.iter().enumerate() {
        let colour = Palette99::pick(i).to_rgba();
        let floor = |v: f64| v.max(bottom);
        chart
            .draw_series(LineSeries::new(
                c.points.iter().map(|&(r, w)| (100.0 * r, floor(w))),
                colour.stroke_width(2),
            ))
            .map_err(|e| err(path, e))?
            .label(c.method.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], colour.stroke_width(2)));
        let (r, w) = c.default;
        chart
            .draw_series([Circle::new((100.0 * r, floor(w)), 6, colour.filled())])
            .map_err(|e| err(path, e))?
            .label(format!("{}: configured limits", c.method))
            .legend(move |(x, y)| Circle::new((x + 8, y), 5, colour.filled()));
    }
    legend(path, &mut chart, SeriesLabelPosition::LowerLeft)?;
    root.present().map_err(|e| err(path, e))
}
