//! The cluster scatter plot: a valid PNG of the stated size, and a clear
//! error when labels and points disagree; the error spread the error plot
//! draws, and that plot and the σ-banded prediction plot as PNGs.

use super::random_points;
use crate::learn::plots::{
    ErrorSpread, Spread, cluster_scatter, error_comparison, predicted_vs_truth,
};

const AXES: [&str; 3] = ["a", "b", "c"];

fn is_drawn_png(path: &std::path::Path) -> (u32, u32) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    // Not a blank canvas: some pixels are not white.
    assert!(buf.iter().any(|&b| b != 255));
    (info.width, info.height)
}

#[test]
fn cluster_scatter_writes_a_png() {
    let dir = tempfile::tempdir().unwrap();
    // Two-dimensional latents: the third axis is zero.
    for dim in [5, 2] {
        let x = random_points(50, dim, 41);
        let clusters: Vec<u32> = (0..50).map(|i| i % 4).collect();
        let path = dir.path().join(format!("latent_{dim}.png"));
        cluster_scatter(&path, "test", AXES, &x, &clusters).unwrap();
        assert_eq!(is_drawn_png(&path), (900, 800));
    }
    let e = cluster_scatter(
        &dir.path().join("bad.png"),
        "test",
        AXES,
        &random_points(5, 3, 1),
        &[0, 1],
    )
    .unwrap_err();
    assert!(e.to_string().contains("2 cluster labels for 5"), "{e}");
}

#[test]
fn the_error_spread_is_per_joint_then_over_all_joints() {
    let truth = vec![
        vec![0.0, 10.0],
        vec![0.0, 10.0],
        vec![0.0, 10.0],
        vec![0.0, 10.0],
    ];
    let pred = vec![
        vec![1.0, 10.0],
        vec![-1.0, 12.0],
        vec![3.0, 8.0],
        vec![-3.0, 10.0],
    ];
    let s = ErrorSpread::of("m", &truth, &pred);
    assert_eq!(s.method, "m");
    assert_eq!(s.spread.len(), 3);
    // Waist errors 1, 1, 3, 3: mean 2, std 1.
    assert_eq!(
        s.spread[0],
        Spread {
            mean: 2.0,
            std: 1.0,
            min: 1.0,
            max: 3.0
        }
    );
    assert_eq!(s.spread[1].mean, 1.0);
    assert_eq!((s.spread[1].min, s.spread[1].max), (0.0, 2.0));
    // All eight errors: 1, 1, 3, 3, 0, 2, 2, 0.
    assert_eq!(
        (s.spread[2].mean, s.spread[2].min, s.spread[2].max),
        (1.5, 0.0, 3.0)
    );
}

#[test]
fn error_and_prediction_plots_write_pngs() {
    let dir = tempfile::tempdir().unwrap();
    let joints = vec!["waist".to_string(), "shoulder".to_string()];
    let truth: Vec<Vec<f64>> = (0..40).map(|i| vec![i as f64, -(i as f64)]).collect();
    let pred: Vec<Vec<f64>> = truth
        .iter()
        .enumerate()
        .map(|(i, t)| vec![t[0] + (i % 3) as f64 * 0.4, t[1] - 0.01])
        .collect();
    let sigma = vec![vec![0.5, 0.2]; 40];
    let errors = dir.path().join("errors.png");
    let spreads = [
        ErrorSpread::of("a", &truth, &pred),
        ErrorSpread::of("b", &truth, &truth),
    ];
    error_comparison(&errors, &spreads, &joints).unwrap();
    assert_eq!(is_drawn_png(&errors), (1000, 560));
    let pvt = dir.path().join("pvt.png");
    predicted_vs_truth(
        &pvt,
        "a",
        "all 40 test points",
        &joints,
        &truth,
        &pred,
        &sigma,
    )
    .unwrap();
    assert_eq!(is_drawn_png(&pvt), (1200, 640));
}
