//! Method coefficients, written once. The CPU integrators read these tables; the WGSL kernels
//! (robot_rk4.wgsl's weights, robot_adaptive.wgsl's stage code) are generated from the same
//! tables, so the two paths cannot drift apart.

/// An explicit Runge-Kutta method with an optional embedded error estimate and an optional
/// continuous extension ("dense output").
#[derive(Debug, Clone, Copy)]
pub struct ExplicitTableau {
    /// Name used in outputs.
    pub name: &'static str,
    /// Number of stages.
    pub stages: usize,
    /// Order of the propagated solution.
    pub order: u32,
    /// Stage nodes c_i.
    pub c: &'static [f64],
    /// Strictly lower-triangular coupling a_ij, row-wise: row i has i entries.
    pub a: &'static [&'static [f64]],
    /// Weights b_i of the propagated solution.
    pub b: &'static [f64],
    /// Error weights e_i = b_i - bhat_i (empty for a method without an estimate).
    pub e: &'static [f64],
    /// Dense-output weights d_i of Hairer's `contd5` form (empty: cubic Hermite is used).
    pub d: &'static [f64],
    /// First-same-as-last: the last stage is f(t + h, y_{n+1}).
    pub fsal: bool,
}

/// Classic fourth-order Runge-Kutta method (Kutta 1901).
pub const RK4: ExplicitTableau = ExplicitTableau {
    name: "rk4",
    stages: 4,
    order: 4,
    c: &[0.0, 0.5, 0.5, 1.0],
    a: &[&[], &[0.5], &[0.0, 0.5], &[0.0, 0.0, 1.0]],
    b: &[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
    e: &[],
    d: &[],
    fsal: false,
};

/// Dormand-Prince 5(4) (Dormand & Prince 1980, J. Comput. Appl. Math. 6:19-26), FSAL, with the
/// fourth-order continuous extension of Shampine (1986) in the form used by Hairer's DOPRI5
/// (Hairer, Norsett & Wanner, Solving ODEs I, sec. II.6).
pub const DOPRI5: ExplicitTableau = ExplicitTableau {
    name: "dopri5",
    stages: 7,
    order: 5,
    c: &[0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0],
    a: &[
        &[],
        &[1.0 / 5.0],
        &[3.0 / 40.0, 9.0 / 40.0],
        &[44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
        &[19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0],
        &[9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0],
        &[35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
    ],
    b: &[35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0],
    e: &[
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ],
    d: &[
        -12715105075.0 / 11282082432.0,
        0.0,
        87487479700.0 / 32700410799.0,
        -10690763975.0 / 1880347072.0,
        701980252875.0 / 199316789632.0,
        -1453857185.0 / 822651844.0,
        69997945.0 / 29380423.0,
    ],
    fsal: true,
};

/// A Rosenbrock method in the form of Hairer & Wanner (Solving ODEs II, sec. IV.7) as used by
/// KPP (Sandu et al. 1997):
///
/// G = I/(h gamma) - J,  Y_i = y + sum_j A_ij K_j,
/// G K_i = f(t + alpha_i h, Y_i) + sum_j C_ij / h K_j + h gamma_i df/dt,
/// y_{n+1} = y + sum_i M_i K_i,  err = sum_i E_i K_i.
#[derive(Debug, Clone, Copy)]
pub struct RosenbrockTableau {
    /// Name used in outputs.
    pub name: &'static str,
    /// Number of stages.
    pub stages: usize,
    /// Order of the propagated solution.
    pub order: u32,
    /// Order of the error estimate (local order of the estimator minus one).
    pub est_order: u32,
    /// Diagonal gamma of the method.
    pub gamma: f64,
    /// A_ij, row-wise strictly lower triangular.
    pub a: &'static [&'static [f64]],
    /// C_ij, row-wise strictly lower triangular.
    pub c: &'static [&'static [f64]],
    /// Solution weights M_i.
    pub m: &'static [f64],
    /// Error weights E_i.
    pub e: &'static [f64],
    /// Stage times alpha_i.
    pub alpha: &'static [f64],
    /// Stage time-derivative weights gamma_i.
    pub gamma_i: &'static [f64],
    /// Whether stage i needs a new right-hand side (false: reuse stage i-1's).
    pub new_f: &'static [bool],
}

/// RODAS3: 4 stages, order 3, embedded order 2, stiffly accurate and L-stable
/// (Sandu et al. 1997, Atmos. Environ. 31:3459, after Hairer & Wanner).
pub const RODAS3: RosenbrockTableau = RosenbrockTableau {
    name: "rodas3",
    stages: 4,
    order: 3,
    est_order: 2,
    gamma: 0.5,
    a: &[&[], &[0.0], &[2.0, 0.0], &[2.0, 0.0, 1.0]],
    c: &[&[], &[4.0], &[1.0, -1.0], &[1.0, -1.0, -8.0 / 3.0]],
    m: &[2.0, 0.0, 1.0, 1.0],
    e: &[0.0, 0.0, 0.0, 1.0],
    alpha: &[0.0, 0.0, 1.0, 1.0],
    gamma_i: &[0.5, 1.5, 0.0, 0.0],
    new_f: &[true, false, true, true],
};

/// RODAS4: 6 stages, order 4, embedded order 3, stiffly accurate and L-stable (Hairer &
/// Wanner, Solving ODEs II, sec. VI.4; coefficients in the KPP form).
pub const RODAS4: RosenbrockTableau = RosenbrockTableau {
    name: "rodas4",
    stages: 6,
    order: 4,
    est_order: 3,
    gamma: 0.25,
    a: &[
        &[],
        &[1.544],
        &[0.9466785280815826, 0.2557011698983284],
        &[3.314825187068521, 2.896124015972201, 0.9986419139977817],
        &[1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950],
        &[1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 1.0],
    ],
    c: &[
        &[],
        &[-5.6688],
        &[-2.430093356833875, -0.2063599157091915],
        &[-0.1073529058151375, -9.594562251023355, -20.47028614809616],
        &[7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160],
        &[8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136, -6.058818238834054],
    ],
    m: &[1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 1.0, 1.0],
    e: &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
    alpha: &[0.0, 0.386, 0.210, 0.630, 1.0, 1.0],
    gamma_i: &[0.25, -0.1043, 0.1035, -0.0362, 0.0, 0.0],
    new_f: &[true, true, true, true, true, true],
};

#[cfg(test)]
mod tests {
    use super::*;

    fn check_explicit(t: &ExplicitTableau) {
        assert_eq!(t.c.len(), t.stages);
        assert_eq!(t.a.len(), t.stages);
        assert_eq!(t.b.len(), t.stages);
        for (i, row) in t.a.iter().enumerate() {
            assert_eq!(row.len(), i);
            let s: f64 = row.iter().sum();
            assert!((s - t.c[i]).abs() < 1e-14, "{} row {i}: sum a = {s} != c = {}", t.name, t.c[i]);
        }
        let sb: f64 = t.b.iter().sum();
        assert!((sb - 1.0).abs() < 1e-14);
        // Order conditions up to 4 (sum b c^k = 1/(k+1)).
        for k in 0..4.min(t.order as i32) {
            let s: f64 = t.b.iter().zip(t.c).map(|(b, c)| b * c.powi(k)).sum();
            assert!((s - 1.0 / (k as f64 + 1.0)).abs() < 1e-13, "{} quadrature order {k}", t.name);
        }
        if !t.e.is_empty() {
            let se: f64 = t.e.iter().sum();
            assert!(se.abs() < 1e-14, "error weights must sum to 0");
        }
    }

    #[test]
    fn explicit_tableaus_are_consistent() {
        check_explicit(&RK4);
        check_explicit(&DOPRI5);
    }

    #[test]
    fn rosenbrock_tableaus_are_stiffly_accurate() {
        for t in [RODAS3, RODAS4] {
            check_stiffly_accurate(&t);
        }
    }

    fn check_stiffly_accurate(t: &RosenbrockTableau) {
        let t = *t;
        // Stiffly accurate: y_{n+1} = Y_s + K_s, i.e. M = A_s + e_s.
        let last = t.a[t.stages - 1];
        for j in 0..t.stages - 1 {
            assert_eq!(t.m[j], last[j]);
        }
        assert_eq!(t.m[t.stages - 1], 1.0);
    }
}
