//! Per-column affine normalisation: inputs to zero mean and unit variance
//! before the GP sees them, outputs likewise so one prior fits every joint.

/// `z = (v − mean) / scale`, per column.
#[derive(Debug, Clone, PartialEq)]
pub struct Standardiser {
    pub mean: Vec<f64>,
    pub scale: Vec<f64>,
}

impl Standardiser {
    /// Column means and standard deviations of `rows`; a constant column keeps scale 1.
    pub fn fit(rows: &super::points::Points) -> Self {
        let n = rows.len().max(1) as f64;
        let d = rows.dim();
        let mut mean = vec![0.0; d];
        for r in rows.rows() {
            for (m, v) in mean.iter_mut().zip(r) {
                *m += v / n;
            }
        }
        let mut var = vec![0.0; d];
        for r in rows.rows() {
            for ((s, v), m) in var.iter_mut().zip(r).zip(&mean) {
                *s += (v - m) * (v - m) / n;
            }
        }
        let scale = var
            .into_iter()
            .map(|v| if v.sqrt() > 1e-12 { v.sqrt() } else { 1.0 })
            .collect();
        Self { mean, scale }
    }

    pub fn apply(&self, v: &[f64]) -> Vec<f64> {
        v.iter()
            .zip(self.mean.iter().zip(&self.scale))
            .map(|(v, (m, s))| (v - m) / s)
            .collect()
    }

    pub fn apply_all(&self, rows: &super::points::Points) -> super::points::Points {
        let data = rows.rows().flat_map(|r| self.apply(r)).collect();
        super::points::Points::new(rows.len(), rows.dim(), data)
    }
}
