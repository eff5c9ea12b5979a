//! Work counters of the paper case pinned by snapshot (as diffsol pins step and rhs counts):
//! a change to a method, the controller or the model shows up as a reviewed snapshot diff.

mod common;
use common::*;
use softsweep::ode::Method;
use softsweep::model::Precision;
use softsweep::models::robot::sim::{run_case};

#[test]
fn paper_case_work_counts() {
    let p = paper();
    let mut all = serde_json::Map::new();
    for (name, m) in [
        ("rodas4_5e-8", Method::Rodas4 { rtol: 5e-8, atol: 5e-10 }),
        ("rodas3_1e-7", rodas(1e-7)),
        ("dopri5_1e-8", dopri(1e-8)),
        ("rk4_1e-4", Method::Rk4 { dt: 1e-4 }),
    ] {
        let mut s = solver(m);
        s.steady_tol = 1e-8;
        let o = run_case(&p, &events(3), &s, Precision::F64);
        all.insert(
            name.into(),
            serde_json::json!({ "cycles": o.cycles, "status": o.status, "work": o.stats, "j_vol": format!("{:.6}", o.j_vol) }),
        );
    }
    insta::assert_json_snapshot!(serde_json::Value::Object(all));
}
