//! Seed 002's channel cross-sections and winding as an axisymmetric tube sees them
//! (../shared/SEED-MODELS.md, "Channel shapes"; seed 002 eq. 14).
//!
//! A regular n-gon channel of area S (n = 3..=12; n = 0 is the circle) enters the tube model
//! through its equivalent bore radius A = sqrt(S / pi), which keeps the end-cap force P S and
//! the enclosed volume. The wall thickness t is the thinnest point of the section, which
//! leaves two readings of the outer surface:
//!
//! ```text
//! circumscribed (default):  a circle of radius R_c + t,  R_c = sqrt(2 S / (n sin(2 pi / n)))
//!                           (thinnest at the polygon's corners, thicker across its flats);
//! offset:                   the polygon offset by t (uniform thickness), as the annulus of
//!                           equal area, B = sqrt((S + perimeter t + n t^2 tan(pi / n)) / pi),
//!                           perimeter = 2 n R_c sin(pi / n);
//! ```
//!
//! both B = A + t for the circle. The fibre's pitch on the outer surface (reference state) is
//! 2 pi B tan(theta_w), theta_w the winding angle from the cross-section plane, and the gap
//! between turns relative to the wall is (pitch - d_f) / t: where it is large the wall bulges
//! between turns and a homogenised fibre is out of its range (a column, not a status).

use std::f64::consts::PI;

/// How the outer surface of a polygonal channel is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outer {
    /// A circle through the corners plus the wall (thinnest point at the corners).
    Circumscribed,
    /// The polygon offset by the wall, as the annulus of the same area.
    Offset,
}

impl Outer {
    /// Name as in a scene.
    pub fn as_str(&self) -> &'static str {
        match self {
            Outer::Circumscribed => "circumscribed",
            Outer::Offset => "offset",
        }
    }
}

/// Channel shapes by name and number of sides (0: circle).
pub const SHAPES: &[(&str, u32)] = &[("circle", 0), ("triangle", 3), ("square", 4), ("pentagon", 5), ("hexagon", 6)];

/// The most sides a polygonal channel may have.
pub const MAX_SIDES: u32 = 12;

/// The name of a channel with `n` sides ("circle", "triangle", ..., "12-gon").
pub fn shape_name(n: u32) -> String {
    SHAPES.iter().find(|(_, k)| *k == n).map(|(s, _)| s.to_string()).unwrap_or_else(|| format!("{n}-gon"))
}

/// The number of sides a shape name stands for.
pub fn sides_of(name: &str) -> Option<u32> {
    SHAPES.iter().find(|(s, _)| *s == name).map(|(_, k)| *k)
}

/// Circumradius of a regular n-gon of area `s` (the radius for the circle, n = 0).
pub fn circumradius(n: u32, s: f64) -> f64 {
    if n == 0 {
        (s / PI).sqrt()
    } else {
        (2.0 * s / (n as f64 * (2.0 * PI / n as f64).sin())).sqrt()
    }
}

/// The equivalent bore radius A and outer radius B of a channel of `n` sides, area `s` and
/// thinnest wall `t`, under reading `outer`.
pub fn radii(n: u32, s: f64, t: f64, outer: Outer) -> (f64, f64) {
    let a = (s / PI).sqrt();
    if n == 0 {
        return (a, a + t);
    }
    let rc = circumradius(n, s);
    let b = match outer {
        Outer::Circumscribed => rc + t,
        Outer::Offset => {
            let nf = n as f64;
            let perimeter = 2.0 * nf * rc * (PI / nf).sin();
            ((s + perimeter * t + nf * t * t * (PI / nf).tan()) / PI).sqrt()
        }
    };
    (a, b)
}

/// Axial pitch of one fibre family on the outer surface of radius `b`, winding angle
/// `theta_w` (rad) from the cross-section plane.
pub fn pitch(b: f64, theta_w: f64) -> f64 {
    2.0 * PI * b * theta_w.tan()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygon_areas_are_the_seeds_formulas() {
        // Seed 002 eq. 14: S = sqrt(3)/4 a^2, a^2, 1.7205 a^2, 3 sqrt(3)/2 a^2 with side a.
        let s = 132.665;
        for (n, k) in [(3, 3f64.sqrt() / 4.0), (4, 1.0), (5, 1.720_477_400_588_967), (6, 1.5 * 3f64.sqrt())] {
            let side = 2.0 * circumradius(n, s) * (PI / n as f64).sin();
            assert!((k * side * side - s).abs() < 1e-9 * s, "n {n}");
        }
        assert!((circumradius(0, PI * 6.5 * 6.5) - 6.5).abs() < 1e-12);
    }

    #[test]
    fn both_readings_agree_for_the_circle_and_order_for_polygons() {
        let s = PI * 6.5 * 6.5;
        for o in [Outer::Circumscribed, Outer::Offset] {
            let (a, b) = radii(0, s, 5.0, o);
            assert!((a - 6.5).abs() < 1e-12 && (b - 11.5).abs() < 1e-12);
        }
        for n in 3..=12 {
            let (a, bc) = radii(n, s, 5.0, Outer::Circumscribed);
            let (_, bo) = radii(n, s, 5.0, Outer::Offset);
            // The offset polygon lies inside the circle through its corners plus t, and
            // both tend to the circle's A + t as n grows.
            assert!(bo < bc && bo > a + 5.0 - 1e-9, "n {n}: {bo} {bc}");
        }
        let gap = |n| radii(n, s, 5.0, Outer::Circumscribed).1 - 11.5;
        assert!(gap(12) < gap(6) && gap(6) < gap(3));
    }
}
