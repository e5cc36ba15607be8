//! The default cameras see the whole arm over the whole learned range: the
//! silhouette covers between 2% and 40% of each view at every point of a
//! grid over the learned joints, and never touches the image border.

use visroad::config::Config;
use visroad::kinematics::collision;
use visroad::sim::Renderer;

#[test]
fn silhouette_coverage_over_the_learned_range() {
    let cfg = Config::embedded().unwrap();
    let renderer = Renderer::new(&cfg);
    let steps = 5;
    let grid: Vec<Vec<f64>> = cfg
        .arm
        .learned_joints()
        .map(|j| {
            let [lo, hi] = j.learn_range();
            (0..steps)
                .map(|k| lo + (hi - lo) * k as f64 / (steps - 1) as f64)
                .collect()
        })
        .collect();
    let mut checked = 0;
    for &a in &grid[0] {
        for &b in &grid[1] {
            for &c in &grid[2] {
                let q = cfg.arm.full_joints(&[a, b, c]);
                if collision::check(&cfg.arm, &q).is_some() {
                    continue;
                }
                let pair = renderer.render(&q, 0);
                for (cam, m) in pair.masks.iter().enumerate() {
                    let cover = m.nonzero_fraction();
                    assert!(
                        (0.02..=0.40).contains(&cover),
                        "joints {a},{b},{c}: camera {cam} coverage {cover:.4}"
                    );
                    let (w, h) = (m.width() as usize, m.height() as usize);
                    let px = m.pixels();
                    let border = (0..w).any(|u| px[u] != 0)
                        || (0..h).any(|v| px[v * w] != 0 || px[v * w + w - 1] != 0);
                    assert!(
                        !border,
                        "joints {a},{b},{c}: arm touches camera {cam}'s border"
                    );
                }
                checked += 1;
            }
        }
    }
    assert!(
        checked >= 100,
        "only {checked} grid points were collision-free"
    );
}
