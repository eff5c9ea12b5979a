//! Generated extreme cases: no panic, and every case ends with outputs that are finite or a
//! status that says why (the full extremes suite is issue 5).

mod common;
use common::*;
use proptest::prelude::*;
use softsweep::models::robot::{WaveKind, Waveform};
use softsweep::model::Precision;
use softsweep::models::robot::sim::{run_case};

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]
    #[test]
    fn extreme_cases_end_with_a_status(
        lk2 in -12.0f64..-5.0, lk3 in -12.0f64..-5.0, amp in 1e3f64..2e6, lper in -1.0f64..1.5,
        f32p in any::<bool>(), method in 0usize..3,
    ) {
        let mut p = paper();
        p.k[1] = 10f64.powf(lk2);
        p.k[2] = 10f64.powf(lk3);
        p.input = Waveform { kind: WaveKind::Square, low: 0.0, high: amp, period: 10f64.powf(lper), duty: 0.5, rise: 0.0 };
        let m = match method {
            0 => softsweep::ode::Method::Rodas4 { rtol: 1e-6, atol: 1e-8 },
            1 => rodas(1e-6),
            _ => dopri(1e-6),
        };
        let mut s = solver(m);
        s.max_cycles = 20;
        s.max_steps = 200_000;
        let o = run_case(&p, &events(3), &s, if f32p { Precision::F32 } else { Precision::F64 });
        if o.status.has_objective() {
            prop_assert!(o.j_vol.is_finite() && o.v_fwd.is_finite() && o.v_rev.is_finite(), "{o:?}");
            prop_assert!(o.v_min.iter().chain(&o.v_max).all(|v| v.is_finite()));
        } else {
            prop_assert!(!o.message.is_empty());
        }
        for t in [o.t_b, o.t_c, o.t_e, o.t_f].into_iter().flatten() {
            prop_assert!(t >= 0.0 && t <= p.input.period + 1e-9);
        }
    }
}
