//! The aircraft's space: its one state validity checker and motion validator
//! (OMPL's `StateValidityChecker` and `MotionValidator`), used by FPP, RRT*
//! and the shortcutter alike.
//!
//! A state is a position; a motion is a straight segment flown after arriving
//! at its start with a given unit direction (the initial heading at the
//! start). The rules are the [`Vehicle`]'s own predicates, the same ones the
//! path validator (`kinoplan_fixedwing::validate`) applies, so a path built
//! from valid motions is flyable by construction:
//!
//! * a state is valid when the vehicle sphere there is clear of every
//!   obstacle and wall by the safety radius;
//! * a motion `a → b` after incoming direction `v` is valid when it is at
//!   least r_s long (unless it is the last, reaching the destination), the
//!   turn from `v` to `b − a` is within θ_max / φ_max, its pitch is within the
//!   climb bound, and the segment keeps the vehicle sphere clear (exactly,
//!   by the closed-form segment kernels).
//!
//! The space borrows the scenario immutably and holds no scratch state, so
//! it is `Sync`: threads may share one.

use kinoplan_fixedwing::{Scenario, Vec3, Vehicle};

/// Pitch bound used when the vehicle has no climb bound, radians (85°): it
/// keeps yaw defined for every sampled direction.
pub const DEFAULT_PITCH_CAP: f64 = 85.0 * std::f64::consts::PI / 180.0;

/// The aircraft among a scenario's obstacles.
#[derive(Debug, Clone, Copy)]
pub struct FwSpace<'a> {
    s: &'a Scenario,
}

impl<'a> FwSpace<'a> {
    /// The space of scenario `s`.
    pub fn new(s: &'a Scenario) -> Self {
        Self { s }
    }

    /// The scenario.
    pub fn scenario(&self) -> &'a Scenario {
        self.s
    }

    /// The airframe.
    pub fn vehicle(&self) -> &'a Vehicle {
        &self.s.vehicle
    }

    /// The largest |pitch| a planner may sample, radians: the climb bound, or
    /// [`DEFAULT_PITCH_CAP`] without one.
    pub fn pitch_cap(&self) -> f64 {
        self.s.vehicle.max_climb.unwrap_or(DEFAULT_PITCH_CAP)
    }

    /// Signed distance from `p` to the nearest obstacle boundary or wall, m.
    pub fn clearance(&self, p: &Vec3) -> f64 {
        self.s.obstacles().point_clearance(p).distance
    }

    /// State validity: is the vehicle sphere at `p` clear by the safety radius?
    pub fn state_is_valid(&self, p: &Vec3) -> bool {
        self.clearance(p) >= self.s.vehicle.safety_radius
    }

    /// Does the segment `a → b` keep the vehicle sphere clear (exactly)?
    pub fn segment_is_clear(&self, a: &Vec3, b: &Vec3) -> bool {
        self.s
            .obstacles()
            .segment_is_clear(a, b, self.s.vehicle.safety_radius)
    }

    /// Is the turn from direction `from` into direction `to` admissible?
    pub fn turn_is_admissible(&self, from: &Vec3, to: &Vec3) -> bool {
        self.s.vehicle.turn_is_admissible(from, to)
    }

    /// Motion validity: may the aircraft, having arrived at `from` with
    /// direction `incoming` (any length), fly straight to `to`? `is_last`
    /// marks the final segment of a path, which may be shorter than r_s.
    ///
    /// Preconditions: none (any finite vectors). The cheap angular and length
    /// tests run first; the segment's clearance only when they pass.
    pub fn motion_is_valid(&self, incoming: &Vec3, from: &Vec3, to: &Vec3, is_last: bool) -> bool {
        let v = &self.s.vehicle;
        let d = to - from;
        v.length_is_admissible(d.norm(), is_last)
            && v.turn_is_admissible(incoming, &d)
            && v.climb_is_admissible(&d)
            && self.segment_is_clear(from, to)
    }

    /// Can an aircraft at `pos` with direction `incoming` fly straight to the
    /// destination (the last motion of a path)?
    pub fn reaches_goal(&self, pos: &Vec3, incoming: &Vec3) -> bool {
        self.motion_is_valid(incoming, pos, &self.s.goal, true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinoplan_geom::{Shape, Sphere, WorkspaceBox};

    #[test]
    fn motions_follow_the_vehicle_rules() {
        let s = Scenario::from_parts(
            "t",
            WorkspaceBox {
                min: Vec3::zeros(),
                max: Vec3::new(500.0, 500.0, 100.0),
            },
            Vehicle::paper(),
            Vec3::new(50.0, 50.0, 50.0),
            Vec3::x(),
            Vec3::new(400.0, 50.0, 50.0),
            vec![Shape::Sphere(Sphere {
                center: Vec3::new(200.0, 50.0, 50.0),
                radius: 20.0,
            })],
        )
        .unwrap();
        let sp = FwSpace::new(&s);
        let a = Vec3::new(50.0, 50.0, 50.0);
        assert!(sp.motion_is_valid(&Vec3::x(), &a, &(a + Vec3::x() * 15.0), false));
        // Too short unless last; too sharp a turn; through the sphere.
        assert!(!sp.motion_is_valid(&Vec3::x(), &a, &(a + Vec3::x() * 10.0), false));
        assert!(sp.motion_is_valid(&Vec3::x(), &a, &(a + Vec3::x() * 10.0), true));
        assert!(!sp.motion_is_valid(&Vec3::x(), &a, &(a + Vec3::y() * 15.0), false));
        assert!(!sp.reaches_goal(&a, &Vec3::x()));
        assert!(sp.state_is_valid(&a) && !sp.state_is_valid(&Vec3::new(200.0, 50.0, 75.0)));
    }
}
