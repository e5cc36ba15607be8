//! The CCA/NCCA start of the shared GPLVM (`learn.sgplvm.init = "cca"`),
//! the one the report used, after Ek et al. 2008 ("Ambiguity modelling in
//! latent spaces"). The shared columns are what the two views have in
//! common by construction: regularised canonical correlation analysis of
//! the centred views, and the mean of the two views' canonical variates
//! for the leading pairs. Each private block is non-consolidating
//! components analysis (NCCA): the directions of largest variance of its
//! view orthogonal to that view's canonical directions (in the view's
//! covariance metric, see [`ncca`]), so a private column is uncorrelated
//! with the view's canonical variates and holds what the other view cannot
//! explain linearly rather than a second copy of the shared signal.
//!
//! CCA yields at most as many pairs as the smaller view has columns (the
//! angle view has one per learned joint), and NCCA at most the columns
//! left beside the canonical directions, so both counts are checked and
//! refused with the key that asked for too many.

use faer::linalg::solvers::Qr;
use faer::{Mat, MatRef};

use super::shared::pca_columns;
use super::shared_objective::{Layout, hcat};
use crate::learn::error::{LearnError, check_dim};
use crate::learn::linalg::sym_eigen;
use crate::learn::pca::centred;
use crate::learn::points::Points;

/// Ridge added to each view's covariance before whitening, relative to its
/// mean variance: it keeps the whitening finite for a view with a direction
/// of (almost) no variance, and is too small to move the directions of a
/// well-conditioned one.
const RIDGE: f64 = 1e-4;

/// A fitted canonical correlation analysis of two views.
pub struct Cca {
    /// Canonical correlations of the kept pairs, decreasing.
    pub correlations: Vec<f64>,
    /// Per view, the canonical variates (N × k): the centred view times its
    /// canonical directions, unit variance up to the ridge.
    pub variates: [Mat<f64>; 2],
}

/// `(C + ridge)^{-1/2}` for the covariance `C` of the centred view `x`.
fn whitening(x: MatRef<'_, f64>, what: &str) -> Result<Mat<f64>, LearnError> {
    let d = x.ncols();
    let mut c = x.transpose() * x * faer::Scale(1.0 / (x.nrows().max(2) - 1) as f64);
    let trace: f64 = (0..d).map(|i| c[(i, i)]).sum();
    if !(trace.is_finite() && trace > 0.0) {
        return Err(LearnError::Invalid(format!(
            "shared GPLVM CCA start: the {what} view has no variance"
        )));
    }
    for i in 0..d {
        c[(i, i)] += RIDGE * trace / d as f64;
    }
    let (values, vectors) = sym_eigen(c.as_ref(), &format!("CCA whitening of the {what} view"))?;
    // The ridge keeps every eigenvalue positive.
    let scaled = Mat::from_fn(d, d, |i, k| vectors[(i, k)] / values[k].sqrt());
    Ok(&scaled * vectors.transpose())
}

impl Cca {
    /// The leading `k` canonical pairs of the image view `views[0]` and the
    /// angle view `views[1]` (rows are the same training points).
    pub fn fit(views: [&Points; 2], k: usize) -> Result<Self, LearnError> {
        check_dim("CCA second view (rows)", views[0].len(), views[1].len())?;
        let limit = views[0].dim().min(views[1].dim());
        if k > limit {
            return Err(LearnError::Invalid(format!(
                "learn.sgplvm.shared = {k}: the CCA start (learn.sgplvm.init = \"cca\") has at most \
                 {limit} canonical pairs, the columns of the smaller view"
            )));
        }
        let x = views.map(|v| centred(v).1);
        let w = [
            whitening(x[0].as_ref(), "image")?,
            whitening(x[1].as_ref(), "angle")?,
        ];
        let scale = faer::Scale(1.0 / (x[0].nrows().max(2) - 1) as f64);
        let cross = &w[0] * (x[0].transpose() * &x[1] * scale) * &w[1];
        let svd = cross.thin_svd().map_err(|_| LearnError::Decomposition {
            what: "CCA cross-covariance".into(),
        })?;
        // The singular vectors of the whitened cross-covariance come in
        // pairs of one sign (uᵀ M v = s ≥ 0), so paired variates correlate
        // positively and their mean keeps the shared signal.
        let variates = [
            &x[0] * (&w[0] * svd.U().subcols(0, k)),
            &x[1] * (&w[1] * svd.V().subcols(0, k)),
        ];
        let s = svd.S().column_vector();
        Ok(Self {
            correlations: (0..k).map(|i| s[i]).collect(),
            variates,
        })
    }

    /// The shared latent columns: the mean of the two views' variates.
    pub fn shared(&self) -> Points {
        let mean = (&self.variates[0] + &self.variates[1]) * faer::Scale(0.5);
        Points::from_mat(mean.as_ref())
    }
}

/// NCCA: `view`'s coordinates on its `k` directions of largest variance
/// orthogonal to its canonical directions in the view's covariance metric,
/// i.e. PCA of the view less its least-squares fit from its canonical
/// `variates` (N × shared). Plain Euclidean orthogonality in the view's
/// coordinates would not do: whitening stretches the low-variance
/// coordinates, so the canonical directions lean into them, and the
/// Euclidean complement keeps part of the shared signal (on the unit
/// test's views, private columns correlated up to 0.12 with the latent,
/// against 0.001 this way). `key` names the setting that asked for `k`.
pub fn ncca(
    view: &Points,
    variates: MatRef<'_, f64>,
    k: usize,
    key: &str,
) -> Result<Points, LearnError> {
    let shared = variates.ncols();
    let left = view.dim() - shared;
    if k > left {
        return Err(LearnError::Invalid(format!(
            "{key} = {k}: the CCA start (learn.sgplvm.init = \"cca\") finds private directions \
             only beside the {shared} canonical ones (learn.sgplvm.shared) of a {}-column view, \
             at most {left}",
            view.dim()
        )));
    }
    if k == 0 {
        return Ok(Points::zeros(view.len(), 0));
    }
    let (_, x) = centred(view);
    let q = Qr::new(variates).compute_thin_Q();
    let rest: Mat<f64> = &x - &q * (q.transpose() * &x);
    pca_columns(&Points::from_mat(rest.as_ref()), k, key)
}

/// The start latents (unstandardised) of the layout `l` for the image view
/// `views[0]` and the angle view `views[1]`: shared columns, then the
/// image-private block, then the angle-private block.
pub fn start(views: [&Points; 2], l: Layout) -> Result<Points, LearnError> {
    let cca = Cca::fit(views, l.shared)?;
    let mut x = cca.shared();
    for (v, k, key) in [
        (0, l.private_image, "learn.sgplvm.private_image"),
        (1, l.private_angles, "learn.sgplvm.private_angles"),
    ] {
        x = hcat(&x, &ncca(views[v], cca.variates[v].as_ref(), k, key)?);
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    use rand_xoshiro::Xoshiro256PlusPlus;

    use super::*;

    const N: usize = 400;

    /// Two views of one 2-d latent `z` (returned third): the image view is a
    /// linear map of z into 5 columns plus 2 columns of its own noise, the
    /// angle view another map into 3 columns plus 1 of its own; every column
    /// has a little independent noise.
    fn two_views(seed: u64) -> (Points, Points, Points) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut g = || -> f64 { StandardNormal.sample(&mut rng) };
        let z = Points::new(N, 2, (0..2 * N).map(|_| g()).collect());
        let m_image: Vec<f64> = (0..2 * 5).map(|_| g()).collect();
        let m_angles: Vec<f64> = (0..2 * 3).map(|_| g()).collect();
        let (mut image, mut angles) = (Vec::new(), Vec::new());
        for r in z.rows() {
            for c in 0..5 {
                image.push(r[0] * m_image[c] + r[1] * m_image[5 + c] + 0.01 * g());
            }
            image.extend([2.0 * g(), 1.5 * g()]);
            for c in 0..3 {
                angles.push(r[0] * m_angles[c] + r[1] * m_angles[3 + c] + 0.01 * g());
            }
            angles.push(g());
        }
        (Points::new(N, 7, image), Points::new(N, 4, angles), z)
    }

    fn correlation(a: &[f64], b: &[f64]) -> f64 {
        let n = a.len() as f64;
        let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
        let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
        let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
        let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
        cov / (va * vb).sqrt()
    }

    /// Share of `target`'s variance the least-squares fit from `cols` (and a
    /// constant) leaves unexplained.
    fn unexplained(cols: &Points, target: &[f64]) -> f64 {
        let a = Mat::from_fn(N, cols.dim() + 1, |i, c| {
            if c == 0 { 1.0 } else { cols.row(i)[c - 1] }
        });
        let q = Qr::new(a.as_ref()).compute_thin_Q();
        let t = Mat::from_fn(N, 1, |i, _| target[i]);
        let resid = &t - &q * (q.transpose() * &t);
        let mean = target.iter().sum::<f64>() / N as f64;
        let total: f64 = target.iter().map(|v| (v - mean).powi(2)).sum();
        (0..N).map(|i| resid[(i, 0)].powi(2)).sum::<f64>() / total
    }

    #[test]
    fn cca_finds_the_shared_latent_of_two_views() {
        let (image, angles, z) = two_views(7);
        let cca = Cca::fit([&image, &angles], 2).unwrap();
        for (i, r) in cca.correlations.iter().enumerate() {
            assert!(*r > 0.99, "canonical correlation {i}: {r}");
        }
        let shared = cca.shared();
        for c in 0..2 {
            let u = unexplained(&shared, &z.column(c));
            assert!(u < 1e-3, "latent {c}: {u} of its variance unexplained");
        }
        for (v, dir) in cca.variates.iter().enumerate() {
            for k in 0..2 {
                let var = (0..N).map(|i| dir[(i, k)].powi(2)).sum::<f64>() / (N - 1) as f64;
                assert!(
                    (var - 1.0).abs() < 1e-2,
                    "view {v} variate {k}: variance {var}"
                );
            }
        }
    }

    #[test]
    fn ncca_private_columns_are_uncorrelated_with_the_shared_ones() {
        let (image, angles, z) = two_views(8);
        let l = Layout {
            shared: 2,
            private_image: 2,
            private_angles: 1,
        };
        let x = start([&image, &angles], l).unwrap();
        assert_eq!(x.dim(), 5);
        for p in 2..5 {
            for s in 0..2 {
                let r = correlation(&x.column(p), &x.column(s));
                assert!(
                    r.abs() < 0.05,
                    "private {p} and shared {s}: correlation {r}"
                );
            }
            // And they carry the views' own noise, not the latent.
            for c in 0..2 {
                let r = correlation(&x.column(p), &z.column(c));
                assert!(
                    r.abs() < 0.05,
                    "private {p} and latent {c}: correlation {r}"
                );
            }
        }
        // The private blocks span the views' own noise columns, up to the
        // part of them that happens to correlate with the canonical
        // variates in 400 samples (r ~ 1/√N) and was taken out with them.
        for c in 5..7 {
            let u = unexplained(&x.columns(&[2, 3]), &image.column(c));
            assert!(u < 0.05, "image noise column {c}: {u} unexplained");
        }
        let u = unexplained(&x.columns(&[4]), &angles.column(3));
        assert!(u < 0.05, "angle noise column: {u} unexplained");
    }

    #[test]
    fn more_shared_dimensions_than_the_smaller_view_has_are_refused() {
        let (image, angles, _) = two_views(9);
        let msg = Cca::fit([&image, &angles], 5).err().unwrap().to_string();
        assert!(
            msg.contains("learn.sgplvm.shared = 5") && msg.contains("at most 4"),
            "{msg}"
        );
    }

    #[test]
    fn more_private_dimensions_than_beside_the_canonical_ones_are_refused() {
        let (image, angles, _) = two_views(10);
        let l = Layout {
            shared: 3,
            private_image: 1,
            private_angles: 2,
        };
        let msg = start([&image, &angles], l).err().unwrap().to_string();
        assert!(
            msg.contains("learn.sgplvm.private_angles = 2") && msg.contains("at most 1"),
            "{msg}"
        );
    }
}
