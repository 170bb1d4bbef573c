//! Yaw and pitch of a velocity vector and the direction of a yaw/pitch pair.
//!
//! The paper's rotation R = Rz(ψ)·Ry(θ)·Rx(φ) with roll φ = 0 maps the body x
//! axis to the world direction d(ψ, θ) (its eqs. 1–4 and 10); eqs. 11–14 recover
//! ψ and θ from a velocity. In this crate's z-up frame:
//! d(ψ, θ) = (cos θ cos ψ, cos θ sin ψ, sin θ), ψ = atan2(y, x),
//! θ = atan2(z, √(x² + y²)).

use crate::Vec3;
use std::f64::consts::PI;

/// Wrap an angle to (−π, π].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let mut w = a.rem_euclid(2.0 * PI);
    if w > PI {
        w -= 2.0 * PI;
    }
    w
}

/// Yaw ψ ∈ (−π, π] and pitch θ ∈ [−π/2, π/2] (positive up) of `v`, radians.
///
/// Total: a zero vector gives (0, 0) and a vertical vector gives yaw 0 (the
/// paper's eq. 13/14 split); no NaN for finite input.
#[inline]
pub fn yaw_pitch(v: &Vec3) -> (f64, f64) {
    let horizontal = v.x.hypot(v.y);
    let yaw = if horizontal > 0.0 {
        v.y.atan2(v.x)
    } else {
        0.0
    };
    let pitch = v.z.atan2(horizontal);
    (yaw, pitch)
}

/// Unit world direction of yaw `yaw` and pitch `pitch` (radians).
#[inline]
pub fn direction(yaw: f64, pitch: f64) -> Vec3 {
    let (sy, cy) = yaw.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    Vec3::new(cp * cy, cp * sy, sp)
}

/// The change of heading from one direction to the next, radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnStep {
    /// Yaw change, wrapped to (−π, π].
    pub yaw: f64,
    /// Pitch change.
    pub pitch: f64,
    /// Angle between the two directions, in [0, π].
    pub angle: f64,
}

impl TurnStep {
    /// The heading change from direction `from` to direction `to` (any lengths).
    pub fn between(from: &Vec3, to: &Vec3) -> Self {
        let (y0, p0) = yaw_pitch(from);
        let (y1, p1) = yaw_pitch(to);
        let n = from.norm() * to.norm();
        let angle = if n > 0.0 {
            from.cross(to).norm().atan2(from.dot(to))
        } else {
            0.0
        };
        Self {
            yaw: wrap_angle(y1 - y0),
            pitch: p1 - p0,
            angle,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(kinoplan_testkit::proptest_config(256))]

        #[test]
        fn direction_round_trips(yaw in -3.1f64..3.1, pitch in -1.5f64..1.5, len in 0.1f64..100.0) {
            let d = direction(yaw, pitch);
            prop_assert!((d.norm() - 1.0).abs() < 1e-12);
            let (y, p) = yaw_pitch(&(d * len));
            prop_assert!(wrap_angle(y - yaw).abs() < 1e-12);
            prop_assert!((p - pitch).abs() < 1e-12);
        }

        #[test]
        fn wrap_is_in_range(a in -100.0f64..100.0) {
            let w = wrap_angle(a);
            prop_assert!(w > -PI && w <= PI);
            prop_assert!(((a - w) / (2.0 * PI)).fract().abs() < 1e-9 || ((a - w) / (2.0 * PI)).fract().abs() > 1.0 - 1e-9);
        }
    }

    #[test]
    fn degenerate_vectors() {
        assert_eq!(yaw_pitch(&Vec3::zeros()), (0.0, 0.0));
        assert_eq!(yaw_pitch(&Vec3::new(0.0, 0.0, 2.0)), (0.0, PI / 2.0));
        assert_eq!(yaw_pitch(&Vec3::new(0.0, 0.0, -2.0)), (0.0, -PI / 2.0));
        let t = TurnStep::between(&Vec3::zeros(), &Vec3::x());
        assert!(t.yaw.is_finite() && t.pitch.is_finite() && t.angle == 0.0);
        // Wrap across ±π.
        let t = TurnStep::between(&Vec3::new(-1.0, 0.01, 0.0), &Vec3::new(-1.0, -0.01, 0.0));
        assert!(t.yaw.abs() < 0.03, "{t:?}");
    }
}
