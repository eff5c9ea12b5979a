//! The impact analysis's work-precision (docs/PERFORMANCE.md, "Spiral"): time to impact, peak
//! force and tip speed of three designs of sweeps/seed001-bbd.toml (the centre and two
//! corners) against N = 256 segments, for N = 8 .. 128 at the default courant 0.7, then the
//! step at N = 32 (courant 0.7, 0.35, 0.175); CPU time per case and observed orders.
//! Run: `cargo run --release --example seed001_convergence`.

use softsweep::model::Model;
use softsweep::models::spiral::rod::{simulate, Drive, Impact, Rod};
use softsweep::models::spiral::SpiralModel;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let file = "sweeps/seed001-bbd.toml";
    let (model, _) = SpiralModel::parse(&std::fs::read_to_string(file)?, file, "seed001-bbd")?;
    let designs = [(2.25, 64.0, 4.0), (1.5, 88.0, 4.0), (3.0, 64.0, 2.5)];
    type Case = (Rod, Drive, (f64, f64, f64));
    let case = |d: (f64, f64, f64), n: usize| -> Result<Case, Box<dyn std::error::Error>> {
        let mut m = model.clone();
        m.scene.impact.segments = n;
        let mut p = m.base().clone();
        for (k, v) in [("BT", d.0), ("CS", d.1), ("TT", d.2)] {
            let key = m.parse_key(k)?;
            m.set(&mut p, key, v);
        }
        let c = m.resolve(&p);
        let ic = c.impact.ok_or("impact")?;
        Ok((ic.rod.ok_or("rod")?, ic.drive, (ic.time_unit, ic.force_unit, ic.speed_unit)))
    };
    let run = |rod: &Rod, drive: &Drive, u: (f64, f64, f64)| -> (Impact, f64, [f64; 3]) {
        let t0 = std::time::Instant::now();
        let mut r = simulate::<f64>(rod, drive, None, None);
        let mut reps = 1;
        while t0.elapsed().as_secs_f64() < 0.2 {
            r = simulate::<f64>(rod, drive, None, None);
            reps += 1;
        }
        (r, t0.elapsed().as_secs_f64() / reps as f64, [r.time * u.0 * 1e3, r.peak_force * u.1, r.tip_speed * u.2])
    };
    println!("| design (BT, CS, TT) | N | courant | steps | ms per case | time to impact (ms) | error | peak force (N) | error | tip speed (m/s) | error |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for d in designs {
        let (rod, drive, u) = case(d, 256)?;
        let (_, _, refv) = run(&rod, &drive, u);
        let mut last: Option<f64> = None;
        for n in [8, 16, 32, 64, 128] {
            let (rod, drive, u) = case(d, n)?;
            let (r, secs, v) = run(&rod, &drive, u);
            let e: Vec<f64> = v.iter().zip(&refv).map(|(a, b)| (a - b).abs() / b.abs()).collect();
            let order = last.map(|l| format!(" (order {:.1})", (l / e[0]).log2())).unwrap_or_default();
            last = Some(e[0]);
            println!("| {d:?} | {n} | 0.7 | {} | {:.3} | {:.3} | {:.1e}{order} | {:.2} | {:.1e} | {:.3} | {:.1e} |", r.steps, secs * 1e3, v[0], e[0], v[1], e[1], v[2], e[2]);
        }
        println!("| {d:?} | 256 | 0.7 | reference | | {:.4} | | {:.2} | | {:.3} | |", refv[0], refv[1], refv[2]);
        let (rod, drive, u) = case(d, 32)?;
        for c in [0.35, 0.175] {
            let (r, secs, v) = run(&rod, &Drive { courant: c, ..drive }, u);
            let e: Vec<f64> = v.iter().zip(&refv).map(|(a, b)| (a - b).abs() / b.abs()).collect();
            println!("| {d:?} | 32 | {c} | {} | {:.3} | {:.3} | {:.1e} | {:.2} | {:.1e} | {:.3} | {:.1e} |", r.steps, secs * 1e3, v[0], e[0], v[1], e[1], v[2], e[2]);
        }
    }
    Ok(())
}
