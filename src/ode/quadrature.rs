//! Gauss-Legendre quadrature on [-1, 1]: the rule of n points (exact for polynomials of degree
//! 2n - 1), computed once per n and shared by every model that integrates over a section or a
//! wall (the tube's wall integral, the spiral's section moment).

/// The most points a cached rule may have.
pub const MAX_QUADRATURE: usize = 32;

/// Gauss-Legendre nodes and weights on [-1, 1] with `n` points (Newton on the Legendre
/// polynomial P_n from the Chebyshev-like initial guesses; exact for degree 2n - 1).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let (mut x, mut w) = (vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            // P_n(z) and P_n'(z) by the three-term recurrence.
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 { 1.0 } else if n == 1 { z } else { p1 };
            let pm = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (z * pn - pm) / (z * z - 1.0);
            let dz = pn / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// The Gauss-Legendre rule of `n` points on [-1, 1] (1..=[`MAX_QUADRATURE`]), computed once
/// per n (the CPU and the kernel's table take it from here).
pub fn rule(n: usize) -> &'static (Vec<f64>, Vec<f64>) {
    static RULES: [std::sync::OnceLock<(Vec<f64>, Vec<f64>)>; MAX_QUADRATURE + 1] = [const { std::sync::OnceLock::new() }; MAX_QUADRATURE + 1];
    let n = n.clamp(1, MAX_QUADRATURE);
    RULES[n].get_or_init(|| gauss_legendre(n))
}
