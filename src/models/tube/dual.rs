//! Second-order forward-mode dual numbers in two variables: a value with its exact gradient
//! and Hessian, for Newton on the tube's total potential (exact derivatives without writing
//! them out by hand). Generic over the scalar, so the f32 and f64 paths share one source.

use crate::real::Real;

/// f(x0, x1) with its gradient and Hessian (h[0] = f_00, h[1] = f_01, h[2] = f_11).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual2<T> {
    /// Value.
    pub v: T,
    /// Gradient.
    pub g: [T; 2],
    /// Hessian, upper triangle.
    pub h: [T; 3],
}

impl<T: Real> Dual2<T> {
    /// A constant.
    pub fn c(v: T) -> Self {
        Dual2 { v, g: [T::zero(); 2], h: [T::zero(); 3] }
    }
    /// Variable `i` (0 or 1) at value `v`.
    pub fn var(v: T, i: usize) -> Self {
        let mut g = [T::zero(); 2];
        g[i] = T::one();
        Dual2 { v, g, h: [T::zero(); 3] }
    }
    /// f(self) from f, f' and f'' at the value (the chain rule to second order).
    pub fn chain(self, f: T, d1: T, d2: T) -> Self {
        let g = self.g;
        Dual2 {
            v: f,
            g: [d1 * g[0], d1 * g[1]],
            h: [d1 * self.h[0] + d2 * g[0] * g[0], d1 * self.h[1] + d2 * g[0] * g[1], d1 * self.h[2] + d2 * g[1] * g[1]],
        }
    }
    /// Square root.
    pub fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        let two = T::c(2.0);
        self.chain(s, T::one() / (two * s), -T::one() / (two * two * s * self.v))
    }
    /// Reciprocal.
    pub fn recip(self) -> Self {
        let r = T::one() / self.v;
        self.chain(r, -r * r, T::c(2.0) * r * r * r)
    }
    /// Times a constant.
    pub fn scale(self, k: T) -> Self {
        Dual2 { v: self.v * k, g: [self.g[0] * k, self.g[1] * k], h: [self.h[0] * k, self.h[1] * k, self.h[2] * k] }
    }
}

impl<T: Real> std::ops::Add for Dual2<T> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Dual2 { v: self.v + o.v, g: [self.g[0] + o.g[0], self.g[1] + o.g[1]], h: [self.h[0] + o.h[0], self.h[1] + o.h[1], self.h[2] + o.h[2]] }
    }
}

impl<T: Real> std::ops::Sub for Dual2<T> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Dual2 { v: self.v - o.v, g: [self.g[0] - o.g[0], self.g[1] - o.g[1]], h: [self.h[0] - o.h[0], self.h[1] - o.h[1], self.h[2] - o.h[2]] }
    }
}

impl<T: Real> std::ops::Mul for Dual2<T> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let (a, b) = (self, o);
        Dual2 {
            v: a.v * b.v,
            g: [a.v * b.g[0] + b.v * a.g[0], a.v * b.g[1] + b.v * a.g[1]],
            h: [
                a.v * b.h[0] + b.v * a.h[0] + T::c(2.0) * a.g[0] * b.g[0],
                a.v * b.h[1] + b.v * a.h[1] + a.g[0] * b.g[1] + a.g[1] * b.g[0],
                a.v * b.h[2] + b.v * a.h[2] + T::c(2.0) * a.g[1] * b.g[1],
            ],
        }
    }
}

impl<T: Real> std::ops::Div for Dual2<T> {
    type Output = Self;
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn div(self, o: Self) -> Self {
        self * o.recip()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_the_closed_forms() {
        // f = sqrt(x0) * x1 / (1 + x0 x1) at (2, 3).
        let (x, y) = (Dual2::var(2.0f64, 0), Dual2::var(3.0, 1));
        let f = x.sqrt() * y / (Dual2::c(1.0) + x * y);
        let fv = |x: f64, y: f64| x.sqrt() * y / (1.0 + x * y);
        let h = 1e-4;
        let d0 = (fv(2.0 + h, 3.0) - fv(2.0 - h, 3.0)) / (2.0 * h);
        let d1 = (fv(2.0, 3.0 + h) - fv(2.0, 3.0 - h)) / (2.0 * h);
        let d00 = (fv(2.0 + h, 3.0) - 2.0 * fv(2.0, 3.0) + fv(2.0 - h, 3.0)) / (h * h);
        let d01 = (fv(2.0 + h, 3.0 + h) - fv(2.0 + h, 3.0 - h) - fv(2.0 - h, 3.0 + h) + fv(2.0 - h, 3.0 - h)) / (4.0 * h * h);
        let d11 = (fv(2.0, 3.0 + h) - 2.0 * fv(2.0, 3.0) + fv(2.0, 3.0 - h)) / (h * h);
        assert!((f.v - fv(2.0, 3.0)).abs() < 1e-15);
        for (a, b) in [(f.g[0], d0), (f.g[1], d1), (f.h[0], d00), (f.h[1], d01), (f.h[2], d11)] {
            assert!((a - b).abs() < 1e-6 * (1.0 + b.abs()), "{a} vs {b}");
        }
    }
}
