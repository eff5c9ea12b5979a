//! Locomotion per cycle from the extender's kinematics (seed 000 Sec. II-A and Fig. 2; the
//! extender's wrap angles are Table II's 80 / -80 deg).
//!
//! The gait of Fig. 2: in the forward window [t_B, t_C] the front anchor (Act 1) holds and the
//! extender (Act 2) pushes the free end ahead; in the reverse window [t_E, t_F] the rear anchor
//! holds and the contracting extender pulls the other end after it. The extender is a
//! two-fiber FREE, so its axial stretch lambda1(V) follows from the fiber constraint and
//! V = lambda1 lambda2^2 (eq. 12 and 14, solved by [`crate::models::free::kinematics::solve`]); for
//! alpha = -beta this is V = lambda1 (1 - lambda1^2 cos^2 a) / sin^2 a. The strokes are
//!
//!   s_fwd = L (lambda1(V_2(t_C)) - lambda1(V_2(t_B))),
//!   s_rev = L (lambda1(V_2(t_E)) - lambda1(V_2(t_F))),
//!
//! with L the extender's rest length; a window that is missing or ends before it starts gives
//! 0, as in eq. 22-23. Per cycle the robot advances by `locomotion_mm = min(s_fwd, s_rev)`:
//! in the cyclic steady state both ends advance equally far per cycle, and with rigid anchors
//! the shorter stroke is what both can travel; the rest of the longer stroke is taken up while
//! neither anchor holds (a reading of ours: the seed predicts 28 mm per cycle without saying
//! how, see docs/MODEL.md).

use crate::models::free::kinematics::{self as free, Fiber, Status as FreeStatus};

/// The extender's kinematics: wrap angles and rest length.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Extender {
    /// Fiber angle alpha in degrees.
    pub alpha_deg: f64,
    /// Fiber angle beta in degrees.
    pub beta_deg: f64,
    /// Rest length in m.
    pub length: f64,
}

/// What became of a case's locomotion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LocoStatus {
    /// Both strokes computed.
    Ok,
    /// The extender's volume at an event lies beyond the volume its fibers allow.
    Locked,
    /// The case has no objective (its integration failed), so no strokes either.
    NoObjective,
}

impl LocoStatus {
    /// Name as written in results.csv.
    pub fn as_str(&self) -> &'static str {
        match self {
            LocoStatus::Ok => "ok",
            LocoStatus::Locked => "locked",
            LocoStatus::NoObjective => "no_objective",
        }
    }
}

/// Locomotion of one case.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Locomotion {
    /// Forward stroke s_fwd in mm.
    pub fwd_mm: f64,
    /// Reverse stroke s_rev in mm.
    pub rev_mm: f64,
    /// Advance per cycle, min(s_fwd, s_rev), in mm.
    pub mm: f64,
    /// Status.
    pub status: LocoStatus,
}

impl Locomotion {
    /// No locomotion (NaN strokes) with a status saying why.
    pub fn failed(status: LocoStatus) -> Self {
        Locomotion { fwd_mm: f64::NAN, rev_mm: f64::NAN, mm: f64::NAN, status }
    }
}

/// Table II's extender wrap angles (deg).
pub const TABLE_II_ANGLES: (f64, f64) = (80.0, -80.0);

/// A scene's extender as written: wrap angles and, optionally, its rest length (None: the
/// extender accumulator's length).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ExtenderSpec {
    /// alpha in deg.
    pub alpha_deg: f64,
    /// beta in deg.
    pub beta_deg: f64,
    /// Rest length in m.
    pub length: Option<f64>,
}

impl Default for ExtenderSpec {
    fn default() -> Self {
        ExtenderSpec { alpha_deg: TABLE_II_ANGLES.0, beta_deg: TABLE_II_ANGLES.1, length: None }
    }
}

impl Extender {
    /// The seed's extender (Table II) with rest length `length` (m).
    pub fn paper(length: f64) -> Self {
        Extender { alpha_deg: TABLE_II_ANGLES.0, beta_deg: TABLE_II_ANGLES.1, length }
    }

    /// Whether the angles give an extender whose length moves with its volume at rest
    /// (not degenerate, not the 54.7 deg angle where dV/dlambda1 = 0).
    pub fn check(&self) -> Result<(), String> {
        let (a, b) = (Fiber::from_deg(self.alpha_deg), Fiber::from_deg(self.beta_deg));
        if free::degenerate_pair(&a, &b) {
            return Err(format!("wrap angles {} / {} deg are degenerate (equal, or a fiber at 0 deg)", self.alpha_deg, self.beta_deg));
        }
        if free::solve(&a, &b, 1.001).status != FreeStatus::Ok {
            return Err(format!("wrap angles {} / {} deg: the volume does not change with the length at rest", self.alpha_deg, self.beta_deg));
        }
        Ok(())
    }

    /// Axial stretch lambda1 at volume coefficient `v` (None beyond the reachable volume).
    pub fn stretch(&self, v: f64) -> Option<f64> {
        free::axial_stretch(self.alpha_deg, self.beta_deg, v)
    }

    /// Strokes of a cycle from its events: (time, extender x = V - 1) at t_B, t_C, t_E, t_F.
    pub fn per_cycle(&self, events: &[Option<(f64, f64)>; 4]) -> Locomotion {
        let [tb, tc, te, tf] = *events;
        let stroke = |from: Option<(f64, f64)>, to: Option<(f64, f64)>, forward: bool| -> Option<f64> {
            match (from, to) {
                (Some(a), Some(b)) if b.0 > a.0 => {
                    let (la, lb) = (self.stretch(1.0 + a.1)?, self.stretch(1.0 + b.1)?);
                    // Forward: extension from t_B to t_C; reverse: contraction from t_E to t_F.
                    Some(1e3 * self.length * if forward { lb - la } else { la - lb })
                }
                _ => Some(0.0),
            }
        };
        match (stroke(tb, tc, true), stroke(te, tf, false)) {
            (Some(f), Some(r)) => Locomotion { fwd_mm: f, rev_mm: r, mm: f.min(r), status: LocoStatus::Ok },
            _ => Locomotion::failed(LocoStatus::Locked),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strokes_follow_the_closed_form_of_the_symmetric_extender() {
        let e = Extender::paper(0.1);
        let (c2, s2) = (80f64.to_radians().cos().powi(2), 80f64.to_radians().sin().powi(2));
        let vol = |l: f64| l * (1.0 - l * l * c2) / s2;
        // Events: x at B, C, E, F = 0.05, 0.30, 0.28, 0.02.
        let ev = [Some((0.03, 0.05)), Some((0.13, 0.30)), Some((1.01, 0.28)), Some((1.2, 0.02))];
        let m = e.per_cycle(&ev);
        assert_eq!(m.status, LocoStatus::Ok);
        let l = |x: f64| e.stretch(1.0 + x).unwrap();
        for x in [0.05, 0.30, 0.28, 0.02] {
            assert!((vol(l(x)) - (1.0 + x)).abs() < 1e-12);
        }
        assert!((m.fwd_mm - 100.0 * (l(0.30) - l(0.05))).abs() < 1e-9, "{m:?}");
        assert!((m.rev_mm - 100.0 * (l(0.28) - l(0.02))).abs() < 1e-9, "{m:?}");
        assert_eq!(m.mm, m.fwd_mm.min(m.rev_mm));
        // Near rest dV/dlambda1 = (1 - 3 cos^2 a) / sin^2 a, so s ~ L dV sin^2 a / (1 - 3 cos^2 a).
        let small = e.per_cycle(&[Some((0.0, 0.0)), Some((0.1, 1e-6)), None, None]);
        assert!((small.fwd_mm / (100.0 * 1e-6 * s2 / (1.0 - 3.0 * c2)) - 1.0).abs() < 1e-5, "{small:?}");
        // A missing or reversed window contributes 0.
        assert_eq!(small.rev_mm, 0.0);
        assert_eq!(e.per_cycle(&[Some((0.2, 0.0)), Some((0.1, 0.3)), None, None]).fwd_mm, 0.0);
        // Beyond the reachable volume (max V ~ 2.28 at 80 deg): locked, NaN strokes.
        let locked = e.per_cycle(&[Some((0.0, 0.0)), Some((0.1, 2.0)), None, None]);
        assert_eq!(locked.status, LocoStatus::Locked);
        assert!(locked.mm.is_nan());
    }

    #[test]
    fn degenerate_and_stationary_angles_are_refused() {
        assert!(Extender::paper(0.3).check().is_ok());
        assert!(Extender { alpha_deg: 30.0, beta_deg: 30.0, length: 0.3 }.check().is_err());
        let magic = 2f64.sqrt().atan().to_degrees();
        assert!(Extender { alpha_deg: magic, beta_deg: -magic, length: 0.3 }.check().is_err());
    }
}
