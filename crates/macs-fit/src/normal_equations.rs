//! Gauss–Newton normal equations of one hand, accumulated residual by residual.
//!
//! The fitter never stores the Jacobian: every residual adds its outer product to `JᵀJ` and its
//! gradient to `Jᵀr` at once, so memory stays fixed (29 × 29) however many vertices touch.

use macs_core::hand::{PARAM_COUNT, PointJacobian};
use nalgebra::{SMatrix, SVector};

use glam::DVec3;

/// A square matrix over the hand parameters.
pub type ParamMatrix = SMatrix<f64, PARAM_COUNT, PARAM_COUNT>;
/// A vector over the hand parameters.
pub type ParamVector = SVector<f64, PARAM_COUNT>;

/// `JᵀJ`, `Jᵀr` and the cost `Σ r²` of a set of weighted residuals.
#[derive(Debug, Clone)]
pub struct NormalEquations {
    /// `Σ w JᵀJ`.
    pub jtj: ParamMatrix,
    /// `Σ w Jᵀr`.
    pub jtr: ParamVector,
    /// `Σ w r²`.
    pub cost: f64,
}

impl Default for NormalEquations {
    fn default() -> Self {
        Self {
            jtj: ParamMatrix::zeros(),
            jtr: ParamVector::zeros(),
            cost: 0.0,
        }
    }
}

impl NormalEquations {
    /// Adds the 3-vector residual `r` with Jacobian `jacobian`, weighted by `weight`.
    pub fn add_point(&mut self, weight: f64, r: DVec3, jacobian: &PointJacobian) {
        // Only the non-zero columns matter: most angles do not move most points.
        let mut active = [0usize; PARAM_COUNT];
        let mut count = 0;
        for (i, column) in jacobian.iter().enumerate() {
            if *column != DVec3::ZERO {
                active[count] = i;
                count += 1;
            }
        }
        let active = &active[..count];
        for (a, &i) in active.iter().enumerate() {
            let ci = jacobian[i];
            self.jtr[i] += weight * ci.dot(r);
            for &j in &active[a..] {
                let value = weight * ci.dot(jacobian[j]);
                self.jtj[(i, j)] += value;
                if i != j {
                    self.jtj[(j, i)] += value;
                }
            }
        }
        self.cost += weight * r.length_squared();
    }

    /// Adds the scalar residual `r` whose only non-zero derivative is 1 along parameter `i`.
    pub fn add_parameter(&mut self, weight: f64, r: f64, i: usize) {
        self.jtj[(i, i)] += weight;
        self.jtr[i] += weight * r;
        self.cost += weight * r * r;
    }

    /// The decrease of the cost that the Gauss–Newton model predicts for `step`:
    /// `−(Jᵀr·δ + ½·δᵀJᵀJ·δ)`, times 2 because the cost is `Σ r²` rather than `½ Σ r²`.
    pub fn predicted_decrease(&self, step: &ParamVector) -> f64 {
        -(2.0 * self.jtr.dot(step) + (step.transpose() * self.jtj * step)[(0, 0)])
    }

    /// The Levenberg–Marquardt step `−(JᵀJ + μ·D)⁻¹ Jᵀr`, with `D` the diagonal of `JᵀJ`
    /// (floored, so parameters no residual sees stay put) — Marquardt's scaling makes the damping
    /// indifferent to the mixed units of metres and radians. `None` when the system is singular.
    pub fn damped_step(&self, mu: f64) -> Option<ParamVector> {
        self.damped_step_holding(mu, &[false; PARAM_COUNT])
    }

    /// [`Self::damped_step`] with the parameters marked in `held` kept where they are: their
    /// rows and columns leave the system, and the others are solved for as if those could not
    /// move (the minimiser of the damped model over the free parameters alone).
    pub fn damped_step_holding(&self, mu: f64, held: &[bool; PARAM_COUNT]) -> Option<ParamVector> {
        let mut system = self.jtj;
        let mut gradient = self.jtr;
        for i in 0..PARAM_COUNT {
            system[(i, i)] += mu * self.jtj[(i, i)].max(1e-9);
        }
        for (i, _) in held.iter().enumerate().filter(|(_, held)| **held) {
            system.row_mut(i).fill(0.0);
            system.column_mut(i).fill(0.0);
            system[(i, i)] = 1.0;
            gradient[i] = 0.0;
        }
        system.cholesky().map(|c| -c.solve(&gradient))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn accumulates_like_an_explicit_jacobian() {
        // Two point residuals and one parameter residual, checked against dense JᵀJ, Jᵀr.
        let mut jacobian_a = [DVec3::ZERO; PARAM_COUNT];
        jacobian_a[0] = DVec3::new(1.0, 2.0, 0.0);
        jacobian_a[7] = DVec3::new(0.0, -1.0, 3.0);
        let mut jacobian_b = [DVec3::ZERO; PARAM_COUNT];
        jacobian_b[7] = DVec3::new(2.0, 0.5, 0.0);
        let (ra, rb) = (DVec3::new(0.1, -0.2, 0.3), DVec3::new(1.0, 0.0, -1.0));
        let mut equations = NormalEquations::default();
        equations.add_point(2.0, ra, &jacobian_a);
        equations.add_point(0.5, rb, &jacobian_b);
        equations.add_parameter(3.0, 0.4, 7);

        let mut dense = nalgebra::DMatrix::<f64>::zeros(7, PARAM_COUNT);
        let mut residual = nalgebra::DVector::<f64>::zeros(7);
        let mut weights = nalgebra::DVector::<f64>::zeros(7);
        for (block, (w, r, jacobian)) in [(2.0, ra, jacobian_a), (0.5, rb, jacobian_b)]
            .iter()
            .enumerate()
        {
            for axis in 0..3 {
                let row = 3 * block + axis;
                residual[row] = r[axis];
                weights[row] = *w;
                for (col, c) in jacobian.iter().enumerate() {
                    dense[(row, col)] = c[axis];
                }
            }
        }
        dense[(6, 7)] = 1.0;
        residual[6] = 0.4;
        weights[6] = 3.0;
        let weighted = nalgebra::DMatrix::from_diagonal(&weights);
        let jtj = dense.transpose() * &weighted * &dense;
        let jtr = dense.transpose() * &weighted * &residual;
        for i in 0..PARAM_COUNT {
            assert!((equations.jtr[i] - jtr[i]).abs() < 1e-12);
            for j in 0..PARAM_COUNT {
                assert!((equations.jtj[(i, j)] - jtj[(i, j)]).abs() < 1e-12);
            }
        }
        let cost: f64 = residual
            .iter()
            .zip(weights.iter())
            .map(|(r, w)| w * r * r)
            .sum();
        assert!((equations.cost - cost).abs() < 1e-12);

        // Holding parameter 7 solves the damped system of the others alone.
        let mut held = [false; PARAM_COUNT];
        held[7] = true;
        let step = equations.damped_step_holding(0.1, &held).unwrap();
        assert_eq!(step[7], 0.0);
        let free: Vec<usize> = (0..PARAM_COUNT).filter(|&i| i != 7).collect();
        let n = free.len();
        let mut system = nalgebra::DMatrix::<f64>::zeros(n, n);
        let mut gradient = nalgebra::DVector::<f64>::zeros(n);
        for (a, &i) in free.iter().enumerate() {
            gradient[a] = jtr[i];
            for (b, &j) in free.iter().enumerate() {
                system[(a, b)] = jtj[(i, j)];
            }
            system[(a, a)] += 0.1 * jtj[(i, i)].max(1e-9);
        }
        let expected = -system.lu().solve(&gradient).unwrap();
        for (a, &i) in free.iter().enumerate() {
            assert!((step[i] - expected[a]).abs() < 1e-9 * (1.0 + expected[a].abs()));
        }
    }
}
