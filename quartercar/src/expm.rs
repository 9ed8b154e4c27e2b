//! Matrix exponential and exact discretization of ẋ = A x + B u(τ) with a
//! piecewise-linear input u(τ) = u0 + u1 τ on a piece of duration τ.

use nalgebra::{DMatrix, SMatrix, SVector};

/// State dimension of the quarter car.
pub const NX: usize = 4;
/// Input dimension (road height and rate, or hub force and unused).
pub const NU: usize = 2;
const NA: usize = NX + 2 * NU;

/// 4×4 system matrix.
pub type SysMatrix = SMatrix<f64, NX, NX>;
/// 4×2 input matrix.
pub type InputMatrix = SMatrix<f64, NX, NU>;
/// State vector.
pub type State = SVector<f64, NX>;
/// Input vector.
pub type Input = SVector<f64, NU>;

/// exp(M) by scaling and squaring with a diagonal Padé(8, 8) approximant
/// (truncation error below 1e-17 for ‖M/2^s‖₁ ≤ 0.5).
pub fn expm(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    let norm = (0..n)
        .map(|j| (0..n).map(|i| m[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut s = 0i32;
    if norm > 0.5 {
        s = (norm / 0.5).log2().ceil() as i32;
    }
    let a = m / 2f64.powi(s);
    // Padé coefficients c_k = (2q - k)! q! / ((2q)! k! (q - k)!), q = 8.
    let q = 8usize;
    let mut c = [0.0f64; 9];
    c[0] = 1.0;
    for k in 1..=q {
        c[k] = c[k - 1] * (q + 1 - k) as f64 / (k as f64 * (2 * q + 1 - k) as f64);
    }
    let id = DMatrix::<f64>::identity(n, n);
    let mut num = &id * c[0];
    let mut den = &id * c[0];
    let mut power = id.clone();
    for (k, &ck) in c.iter().enumerate().skip(1) {
        power = &power * &a;
        num += &power * ck;
        if k % 2 == 0 {
            den += &power * ck;
        } else {
            den -= &power * ck;
        }
    }
    let mut e = den.lu().solve(&num).unwrap_or(id);
    for _ in 0..s {
        e = &e * &e;
    }
    e
}

/// x(τ) = Φ x(0) + Γ0 u0 + Γ1 u1 for ẋ = A x + B (u0 + u1 t).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Discretization {
    /// Piece duration τ [s].
    pub tau: f64,
    /// e^{Aτ}.
    pub phi: SysMatrix,
    /// ∫₀^τ e^{A(τ−s)} B ds.
    pub gamma0: InputMatrix,
    /// ∫₀^τ e^{A(τ−s)} B s ds.
    pub gamma1: InputMatrix,
}

impl Discretization {
    /// Exact discretization from one exponential of the augmented matrix
    /// [[A, B, 0], [0, 0, I], [0, 0, 0]] τ (Van Loan's construction).
    pub fn new(a: &SysMatrix, b: &InputMatrix, tau: f64) -> Self {
        let mut aug = SMatrix::<f64, NA, NA>::zeros();
        aug.fixed_view_mut::<NX, NX>(0, 0).copy_from(a);
        aug.fixed_view_mut::<NX, NU>(0, NX).copy_from(b);
        for k in 0..NU {
            aug[(NX + k, NX + NU + k)] = 1.0;
        }
        let e = expm(&DMatrix::from_column_slice(NA, NA, (aug * tau).as_slice()));
        let e = SMatrix::<f64, NA, NA>::from_column_slice(e.as_slice());
        Discretization {
            tau,
            phi: e.fixed_view::<NX, NX>(0, 0).into_owned(),
            gamma0: e.fixed_view::<NX, NU>(0, NX).into_owned(),
            gamma1: e.fixed_view::<NX, NU>(0, NX + NU).into_owned(),
        }
    }

    /// Advances the state over this piece.
    #[inline]
    pub fn apply(&self, x: &State, u0: &Input, u1: &Input) -> State {
        self.phi * x + self.gamma0 * u0 + self.gamma1 * u1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    #[test]
    fn expm_of_rotation_generator_is_rotation() {
        let w = 3.7;
        let m = DMatrix::from_row_slice(2, 2, &[0.0, -w, w, 0.0]);
        let e = expm(&m);
        assert!((e[(0, 0)] - w.cos()).abs() < 1e-14);
        assert!((e[(1, 0)] - w.sin()).abs() < 1e-14);
    }

    #[test]
    fn expm_of_large_diagonal_uses_scaling() {
        let m = DMatrix::from_row_slice(2, 2, &[-40.0, 0.0, 0.0, 2.5]);
        let e = expm(&m);
        assert!((e[(0, 0)] / (-40f64).exp() - 1.0).abs() < 1e-12);
        assert!((e[(1, 1)] / 2.5f64.exp() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn discretization_of_integrator_chain_matches_polynomials() {
        // ẋ0 = x1, ẋ1 = u  → with u = u0 + u1 t: x1 = u0 t + u1 t²/2, x0 = u0 t²/2 + u1 t³/6.
        let mut a = SysMatrix::zeros();
        a[(0, 1)] = 1.0;
        let mut b = InputMatrix::zeros();
        b[(1, 0)] = 1.0;
        let t = 0.37;
        let d = Discretization::new(&a, &b, t);
        let x = d.apply(
            &State::zeros(),
            &Input::new(2.0, 0.0),
            &Input::new(3.0, 0.0),
        );
        assert!((x[1] - (2.0 * t + 3.0 * t * t / 2.0)).abs() < 1e-14);
        assert!((x[0] - (2.0 * t * t / 2.0 + 3.0 * t.powi(3) / 6.0)).abs() < 1e-14);
    }
}
