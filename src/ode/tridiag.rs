//! Tridiagonal matrices of the serial chain and their O(N) LU solve (Thomas algorithm).
//!
//! Hand-written on purpose: the robot's Jacobian couples each actuator only to its neighbours,
//! so the Rosenbrock matrix I/(h gamma) - J is tridiagonal; the Thomas algorithm solves it in
//! O(N) with no allocation, and the WGSL kernels use the same algorithm (nalgebra's dense LU
//! is O(N^3) and not available in a shader). Tests check it against nalgebra's LU.

use crate::real::Real;

/// A tridiagonal N x N matrix: `sub[i]` = M[i][i-1] (sub[0] unused), `diag[i]` = M[i][i],
/// `sup[i]` = M[i][i+1] (sup[N-1] unused).
#[derive(Debug, Clone, Copy)]
pub struct Tridiag<T: Real, const N: usize> {
    /// Sub-diagonal.
    pub sub: [T; N],
    /// Diagonal.
    pub diag: [T; N],
    /// Super-diagonal.
    pub sup: [T; N],
}

/// LU factors of a tridiagonal matrix without pivoting.
#[derive(Debug, Clone, Copy)]
pub struct TridiagLu<T: Real, const N: usize> {
    m: [T; N],
    /// Reciprocal pivots (the solve multiplies; each stage of a step solves once).
    inv_w: [T; N],
    sup: [T; N],
}

impl<T: Real, const N: usize> Tridiag<T, N> {
    /// Zero matrix.
    pub fn zero() -> Self {
        Tridiag { sub: [T::zero(); N], diag: [T::zero(); N], sup: [T::zero(); N] }
    }
    /// Matrix-vector product.
    pub fn mul(&self, x: &[T; N]) -> [T; N] {
        let mut y = [T::zero(); N];
        for i in 0..N {
            let mut s = self.diag[i] * x[i];
            if i > 0 {
                s += self.sub[i] * x[i - 1];
            }
            if i + 1 < N {
                s += self.sup[i] * x[i + 1];
            }
            y[i] = s;
        }
        y
    }
    /// Factor `shift * I - self` (the Rosenbrock matrix with shift = 1/(h gamma)).
    /// Returns None when a pivot is zero or not finite.
    pub fn factor_shifted(&self, shift: T) -> Option<TridiagLu<T, N>> {
        let mut m = [T::zero(); N];
        let mut w = [T::zero(); N];
        let mut sup = [T::zero(); N];
        for i in 0..N {
            sup[i] = -self.sup[i];
        }
        w[0] = shift - self.diag[0];
        let tiny = T::min_positive_value();
        if !(w[0].abs() > tiny) || !w[0].is_finite() {
            return None;
        }
        for i in 1..N {
            m[i] = -self.sub[i] / w[i - 1];
            // (one division per pivot in the factorisation; the solves multiply)
            w[i] = (shift - self.diag[i]) - m[i] * sup[i - 1];
            if !(w[i].abs() > tiny) || !w[i].is_finite() {
                return None;
            }
        }
        let mut inv_w = [T::zero(); N];
        for i in 0..N {
            inv_w[i] = T::one() / w[i];
        }
        Some(TridiagLu { m, inv_w, sup })
    }
}

impl<T: Real, const N: usize> TridiagLu<T, N> {
    /// Solve (shift I - A) x = b.
    #[inline]
    pub fn solve(&self, b: &[T; N]) -> [T; N] {
        let mut z = *b;
        for i in 1..N {
            z[i] = z[i] - self.m[i] * z[i - 1];
        }
        let mut x = [T::zero(); N];
        x[N - 1] = z[N - 1] * self.inv_w[N - 1];
        for i in (0..N - 1).rev() {
            x[i] = (z[i] - self.sup[i] * x[i + 1]) * self.inv_w[i];
        }
        x
    }
}

/// The slice forms, for systems whose size is known at run time (the spiral rod's segment
/// constraints): factor once, solve many times (a chord iteration reuses the factors).
/// Factor the tridiagonal matrix (sub, diag, sup) in place: sub becomes the elimination
/// multipliers, diag the pivots' reciprocals (one division per row); false if a pivot vanishes.
pub fn factor<T: Real>(sub: &mut [T], diag: &mut [T], sup: &[T]) -> bool {
    for i in 0..diag.len() {
        if i > 0 {
            sub[i] *= diag[i - 1];
            diag[i] -= sub[i] * sup[i - 1];
        }
        if diag[i] == T::zero() {
            return false;
        }
        diag[i] = T::one() / diag[i];
    }
    true
}

/// Solve with a [`factor`]ed matrix; rhs becomes x.
pub fn solve_factored<T: Real>(sub: &[T], inv: &[T], sup: &[T], rhs: &mut [T]) {
    let n = inv.len();
    for i in 1..n {
        let r = rhs[i - 1];
        rhs[i] -= sub[i] * r;
    }
    rhs[n - 1] *= inv[n - 1];
    for i in (0..n - 1).rev() {
        let r = rhs[i + 1];
        rhs[i] = (rhs[i] - sup[i] * r) * inv[i];
    }
}

/// Solve the tridiagonal system (sub, diag, sup) x = rhs in place (rhs becomes x; sub and diag
/// are overwritten); false if a pivot vanishes.
pub fn thomas<T: Real>(sub: &mut [T], diag: &mut [T], sup: &[T], rhs: &mut [T]) -> bool {
    if !factor(sub, diag, sup) {
        return false;
    }
    solve_factored(sub, diag, sup, rhs);
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn the_slice_form_matches_nalgebra_and_reuses_its_factors() {
        let (sub, diag, sup): ([f64; 5], [f64; 5], [f64; 5]) = ([0.0, 0.3, -1.2, 0.7, 0.2], [-2.0, -3.5, -1.0, -4.0, 2.5], [0.5, 1.1, -0.4, 0.9, 0.0]);
        let m = DMatrix::from_fn(5, 5, |i, j| if i == j { diag[i] } else if j + 1 == i { sub[i] } else if i + 1 == j { sup[i] } else { 0.0 });
        let (mut l, mut d) = (sub, diag);
        assert!(factor(&mut l, &mut d, &sup));
        for b in [[1.0, -2.0, 0.5, 3.0, -1.0], [0.0, 1.0, 0.0, 0.0, 2.0]] {
            let want = m.clone().lu().solve(&DVector::from_row_slice(&b)).unwrap();
            let mut x = b;
            solve_factored(&l, &d, &sup, &mut x);
            let (mut l2, mut d2, mut y) = (sub, diag, b);
            assert!(thomas(&mut l2, &mut d2, &sup, &mut y));
            for i in 0..5 {
                assert!((x[i] - want[i]).abs() < 1e-13 && (y[i] - want[i]).abs() < 1e-13, "{i}: {} {} {}", x[i], y[i], want[i]);
            }
        }
        let (mut l, mut d): ([f64; 2], [f64; 2]) = ([0.0, 1.0], [0.0, 1.0]);
        assert!(!factor(&mut l, &mut d, &[1.0, 0.0]));
    }

    #[test]
    fn thomas_matches_nalgebra_lu() {
        let a = Tridiag::<f64, 4> {
            sub: [0.0, 0.3, -1.2, 0.7],
            diag: [-2.0, -3.5, -1.0, -4.0],
            sup: [0.5, 1.1, -0.4, 0.0],
        };
        let shift = 2.5;
        let b = [1.0, -2.0, 0.5, 3.0];
        let x = a.factor_shifted(shift).unwrap().solve(&b);
        let mut dense = DMatrix::<f64>::zeros(4, 4);
        for i in 0..4 {
            dense[(i, i)] = shift - a.diag[i];
            if i > 0 {
                dense[(i, i - 1)] = -a.sub[i];
            }
            if i < 3 {
                dense[(i, i + 1)] = -a.sup[i];
            }
        }
        let xr = dense.lu().solve(&DVector::from_row_slice(&b)).unwrap();
        for i in 0..4 {
            assert!((x[i] - xr[i]).abs() < 1e-13, "{} vs {}", x[i], xr[i]);
        }
    }

    #[test]
    fn singular_pivot_is_reported() {
        let a = Tridiag::<f64, 2> { sub: [0.0, 1.0], diag: [1.0, 0.0], sup: [1.0, 0.0] };
        assert!(a.factor_shifted(1.0).is_none());
    }
}
