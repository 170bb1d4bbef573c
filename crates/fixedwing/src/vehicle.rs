//! The airframe: constant speed, bounded turn rate (the paper's eqs. 5–8).

use crate::Vec3;
use crate::heading::{TurnStep, yaw_pitch};

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.80665;

/// Tolerance on turn and climb angles (radians) when checking a path: values
/// computed from the same waypoints by different code paths differ by ~1e-15.
pub const ANGLE_TOLERANCE: f64 = 1e-9;

/// Tolerance on segment lengths against r_s and on the start/goal match, m.
pub const LENGTH_TOLERANCE: f64 = 1e-9;

/// A constant-speed fixed-wing vehicle with a bounded turn rate.
///
/// Derived quantities: step r_s = v·Δt (eq. 8), horizontal turn per step
/// θ_max = r_s / R_min (eq. 6), vertical turn per step φ_max = θ_max / c (eq. 7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vehicle {
    /// Constant speed v, m/s.
    pub speed: f64,
    /// Sampling interval Δt, s.
    pub sample_time: f64,
    /// Minimum horizontal turn radius R_min, m.
    pub min_turn_radius: f64,
    /// Vertical divisor c ≥ 1: φ_max = θ_max / c.
    pub vertical_turn_divisor: f64,
    /// Optional bound on |pitch| of every segment, radians.
    pub max_climb: Option<f64>,
    /// Radius r of the vehicle's safety sphere, m.
    pub safety_radius: f64,
}

impl Vehicle {
    /// R_min = v² / (g · tan φ_bank) (eq. 5), for a bank angle in radians.
    pub fn turn_radius_from_bank(speed: f64, bank: f64) -> f64 {
        speed * speed / (GRAVITY * bank.tan())
    }

    /// Step length r_s = v·Δt, m: the radius of a node's sensing sphere.
    #[inline]
    pub fn step(&self) -> f64 {
        self.speed * self.sample_time
    }

    /// Maximum yaw change per step θ_max = r_s / R_min, radians.
    #[inline]
    pub fn theta_max(&self) -> f64 {
        self.step() / self.min_turn_radius
    }

    /// Maximum pitch change per step φ_max = θ_max / c, radians.
    #[inline]
    pub fn phi_max(&self) -> f64 {
        self.theta_max() / self.vertical_turn_divisor
    }

    /// Is a yaw change of `yaw` radians per step within θ_max (to
    /// [`ANGLE_TOLERANCE`])?
    #[inline]
    pub fn yaw_step_is_admissible(&self, yaw: f64) -> bool {
        yaw.abs() <= self.theta_max() + ANGLE_TOLERANCE
    }

    /// Is a pitch change of `pitch` radians per step within φ_max (to
    /// [`ANGLE_TOLERANCE`])?
    #[inline]
    pub fn pitch_step_is_admissible(&self, pitch: f64) -> bool {
        pitch.abs() <= self.phi_max() + ANGLE_TOLERANCE
    }

    /// Is the heading change from direction `from` to direction `to` within
    /// |Δψ| ≤ θ_max and |Δθ| ≤ φ_max (to [`ANGLE_TOLERANCE`])?
    #[inline]
    pub fn turn_is_admissible(&self, from: &Vec3, to: &Vec3) -> bool {
        let t = TurnStep::between(from, to);
        self.yaw_step_is_admissible(t.yaw) && self.pitch_step_is_admissible(t.pitch)
    }

    /// Is a segment of pitch `pitch` radians within the climb bound (always
    /// true without one)?
    #[inline]
    pub fn pitch_is_admissible(&self, pitch: f64) -> bool {
        self.max_climb
            .is_none_or(|c| pitch.abs() <= c + ANGLE_TOLERANCE)
    }

    /// Does direction `d` respect the climb bound (always true without one)?
    #[inline]
    pub fn climb_is_admissible(&self, d: &Vec3) -> bool {
        self.max_climb.is_none() || self.pitch_is_admissible(yaw_pitch(d).1)
    }

    /// May a segment of `length` metres be flown? Every segment but the last
    /// (`is_last`, the one that reaches the destination) must be at least one
    /// step r_s long (to [`LENGTH_TOLERANCE`]): the vehicle cannot turn
    /// again before it has flown a full step.
    #[inline]
    pub fn length_is_admissible(&self, length: f64, is_last: bool) -> bool {
        is_last || length >= self.step() - LENGTH_TOLERANCE
    }

    /// The paper's airframe: v·Δt = 15 m (v = 15 m/s, Δt = 1 s), R_min =
    /// 45 m (θ_max = 1/3 rad), c = 3, safety radius 10 m, no climb bound
    /// (`seeds/README.md`; c and the safety radius are the restored defaults).
    pub fn paper() -> Self {
        Self {
            speed: 15.0,
            sample_time: 1.0,
            min_turn_radius: 45.0,
            vertical_turn_divisor: 3.0,
            max_climb: None,
            safety_radius: 10.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_values() {
        let v = Vehicle::paper();
        assert_eq!(v.step(), 15.0);
        assert!((v.theta_max() - 1.0 / 3.0).abs() < 1e-15);
        assert!((v.theta_max().to_degrees() - 19.0986).abs() < 1e-3);
        assert!((v.phi_max() - 1.0 / 9.0).abs() < 1e-15);
        let bank = (15.0f64 * 15.0 / (GRAVITY * 45.0)).atan();
        assert!((Vehicle::turn_radius_from_bank(15.0, bank) - 45.0).abs() < 1e-9);
        let yaw = |deg: f64| Vec3::new(deg.to_radians().cos(), deg.to_radians().sin(), 0.0);
        assert!(v.turn_is_admissible(&yaw(0.0), &yaw(19.0)));
        assert!(!v.turn_is_admissible(&yaw(0.0), &yaw(19.2)));
        assert!(v.turn_is_admissible(&yaw(175.0), &yaw(-170.0)));
        assert!(v.length_is_admissible(15.0 - 1e-10, false));
        assert!(!v.length_is_admissible(14.9, false));
        assert!(v.length_is_admissible(0.5, true));
        let climbing = Vehicle {
            max_climb: Some(20f64.to_radians()),
            ..v
        };
        assert!(climbing.climb_is_admissible(&Vec3::new(1.0, 0.0, 0.36)));
        assert!(!climbing.climb_is_admissible(&Vec3::new(1.0, 0.0, 0.37)));
        assert!(v.climb_is_admissible(&Vec3::z()));
    }
}
