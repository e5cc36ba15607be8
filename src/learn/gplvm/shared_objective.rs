//! The shared GPLVM's objective: one latent space, two views (image
//! features and joint angles), the sum of the two views' GPLVM negative log
//! likelihoods ([`view_objective`], exact or sparse, each with its own
//! SE-ARD + bias + white kernel and inducing inputs) plus the unit Gaussian
//! prior on X. Latent columns: `[shared | image-private | angle-private]`;
//! the image view sees the first two blocks, the angle view the first and
//! the last. The shared and image-private columns (what an image must
//! determine) are back-constrained from the image features, `K_bc A + Y_bc B`;
//! the angle-private columns are free.
//!
//! Parameters, one flat vector: `[A (N × q_b), B (bc_dims × q_b), X_ap
//! (N × q_ap), Z_image (M × q_image), Z_angles (M × q_angles),
//! θ_image, θ_angles]` (no Z blocks for the exact objective, M = 0).

use super::backconstraint::BcGram;
use super::kernel::ArdBias;
use super::{Targets, add_mat, prior, view_objective};
use crate::learn::error::LearnError;
use crate::learn::points::Points;

/// How the latent columns are split between the views.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    pub shared: usize,
    pub private_image: usize,
    pub private_angles: usize,
}

impl Layout {
    /// Latent dimension Q.
    pub fn q(&self) -> usize {
        self.shared + self.private_image + self.private_angles
    }

    /// Columns mapped from the image (shared + image-private), the leading ones.
    pub fn mapped(&self) -> usize {
        self.shared + self.private_image
    }

    /// Latent columns view 0 (image) or 1 (angles) sees.
    pub fn cols(&self, view: usize) -> Vec<usize> {
        if view == 0 {
            (0..self.mapped()).collect()
        } else {
            (0..self.shared).chain(self.mapped()..self.q()).collect()
        }
    }

    /// The angle-private columns.
    pub fn free_cols(&self) -> Vec<usize> {
        (self.mapped()..self.q()).collect()
    }
}

/// The parameter vector, unpacked.
pub struct Parts {
    pub a: Points,
    pub b: Points,
    pub free: Points,
    pub z: [Option<Points>; 2],
    pub kern: [ArdBias; 2],
}

/// The objective over the two views' targets.
pub struct SharedProblem<'a> {
    /// Image view, angle view.
    pub views: [&'a Targets; 2],
    pub layout: Layout,
    pub n: usize,
    /// Inducing points per view (0: exact objective).
    pub m: usize,
    pub bc: &'a BcGram,
    /// Jitter on each view's K_mm.
    pub jitter: [f64; 2],
}

/// `[a | b]` column-wise.
pub fn hcat(a: &Points, b: &Points) -> Points {
    let data = a
        .rows()
        .zip(b.rows())
        .flat_map(|(r, s)| r.iter().chain(s).copied())
        .collect();
    Points::new(a.len(), a.dim() + b.dim(), data)
}

impl SharedProblem<'_> {
    pub fn unpack(&self, p: &[f64]) -> Parts {
        let (n, l) = (self.n, self.layout);
        let mut at = 0;
        let mut take = |rows: usize, cols: usize| {
            let v = Points::new(rows, cols, p[at..at + rows * cols].to_vec());
            at += rows * cols;
            v
        };
        let a = take(n, l.mapped());
        let b = take(self.bc.dims(), l.mapped());
        let free = take(n, l.private_angles);
        let z = [0, 1].map(|v| (self.m > 0).then(|| take(self.m, l.cols(v).len())));
        let kern = [0, 1].map(|v| {
            let k = ArdBias::n_params(l.cols(v).len());
            let theta = &p[at..at + k];
            at += k;
            ArdBias::from_params(theta)
        });
        Parts {
            a,
            b,
            free,
            z,
            kern,
        }
    }

    /// The latent points (N × Q) of unpacked parameters.
    pub fn latent(&self, parts: &Parts) -> Points {
        hcat(&self.bc.apply(&parts.a, &parts.b), &parts.free)
    }

    /// Objective value and gradient.
    pub fn eval(&self, p: &[f64]) -> Result<(f64, Vec<f64>), LearnError> {
        let parts = self.unpack(p);
        let x = self.latent(&parts);
        let mut value = prior(&x);
        let mut gx = x.clone();
        let (mut gz, mut gtheta) = (Vec::new(), Vec::new());
        for v in 0..2 {
            let cols = self.layout.cols(v);
            let (f, g) = view_objective(
                self.views[v],
                &x.columns(&cols),
                parts.z[v].as_ref(),
                &parts.kern[v],
                self.jitter[v],
            )?;
            value += f;
            for i in 0..self.n {
                let row = gx.row_mut(i);
                for (k, &c) in cols.iter().enumerate() {
                    row[c] += g.x[(i, k)];
                }
            }
            if let Some(z) = &g.z {
                add_mat(&mut gz, z);
            }
            gtheta.extend(g.theta);
        }
        let mapped: Vec<usize> = (0..self.layout.mapped()).collect();
        let (ga, gb) = self.bc.pull_back(&gx.columns(&mapped));
        let mut out = ga.as_slice().to_vec();
        out.extend_from_slice(gb.as_slice());
        out.extend_from_slice(gx.columns(&self.layout.free_cols()).as_slice());
        out.extend(gz);
        out.extend(gtheta);
        Ok((value, out))
    }
}
