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
    turn: TurnCosines,
}

/// The turn test's decision thresholds as cosines, a margin [`TURN_MARGIN`]
/// either side of each limit (with its tolerance): a turn whose cosines
/// fall outside the band is decided without `atan2`; inside it, by the
/// vehicle's own test.
#[derive(Debug, Clone, Copy)]
struct TurnCosines {
    yaw_surely_in: f64,
    yaw_surely_out: f64,
    pitch_surely_in: f64,
    pitch_surely_out: f64,
    /// Whether the fast test applies at all (limits well inside (0, π)).
    usable: bool,
}

/// Half-width of the undecided band around each turn limit, radians: far
/// above the rounding of the cosines (~1e-16) and of `atan2`.
pub const TURN_MARGIN: f64 = 1e-7;

/// Within the limit (`Some(true)`) when the cosine is at least `surely_in`,
/// beyond it (`Some(false)`) when at most `surely_out`, undecided between.
#[inline]
fn decided(cos: f64, surely_in: f64, surely_out: f64) -> Option<bool> {
    if cos >= surely_in {
        Some(true)
    } else if cos <= surely_out {
        Some(false)
    } else {
        None
    }
}

impl TurnCosines {
    fn of(v: &Vehicle) -> Self {
        let (yaw, pitch) = (v.theta_max(), v.phi_max());
        let t = kinoplan_fixedwing::ANGLE_TOLERANCE;
        let ok = |a: f64| a > 1e-3 && a + t + TURN_MARGIN < std::f64::consts::PI - 1e-3;
        Self {
            yaw_surely_in: (yaw - TURN_MARGIN).cos(),
            yaw_surely_out: (yaw + t + TURN_MARGIN).cos(),
            pitch_surely_in: (pitch - TURN_MARGIN).cos(),
            pitch_surely_out: (pitch + t + TURN_MARGIN).cos(),
            usable: ok(yaw) && ok(pitch),
        }
    }
}

impl<'a> FwSpace<'a> {
    /// The space of scenario `s`.
    pub fn new(s: &'a Scenario) -> Self {
        Self {
            s,
            turn: TurnCosines::of(&s.vehicle),
        }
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

    /// Into `near` (cleared first), the obstacles a segment lying in the
    /// ball of `radius` around `p` may come within the safety radius of
    /// (`ObstacleSet::near_ball`): with [`Self::segment_is_clear_among`],
    /// the tests of many segments near one point (FPP's candidate steps
    /// from a node) against the few obstacles near it. (RRT*'s motions to
    /// and from a new node gain nothing from it: most new positions are
    /// rejected by their first test, and the rest have few neighbours.)
    pub fn near(&self, p: &Vec3, radius: f64, near: &mut Vec<usize>) {
        self.s
            .obstacles()
            .near_ball(p, radius, self.s.vehicle.safety_radius, near);
    }

    /// [`Self::segment_is_clear`] for a segment inside the ball (to
    /// rounding) that [`Self::near`] gave `near` for: the same answer,
    /// testing only the obstacles near it.
    pub fn segment_is_clear_among(&self, a: &Vec3, b: &Vec3, near: &[usize]) -> bool {
        self.s
            .obstacles()
            .segment_is_clear_among(a, b, self.s.vehicle.safety_radius, near)
    }

    /// Is the turn from direction `from` into direction `to` admissible?
    ///
    /// The same answer as [`Vehicle::turn_is_admissible`] (the validator's
    /// test), mostly without its four `atan2`: the yaw change is compared by
    /// the cosine of the angle between the horizontal parts, the pitch change
    /// by the cosine of the angle between the (horizontal, vertical) pairs,
    /// against the limits' cosines; turns within [`TURN_MARGIN`] of a limit,
    /// and vertical directions, go to the vehicle's own test.
    pub fn turn_is_admissible(&self, from: &Vec3, to: &Vec3) -> bool {
        let c = &self.turn;
        if c.usable {
            // Plain square roots (libm's hypot is several times slower): a
            // square that overflows or underflows fails the guard below and
            // falls back to the vehicle's own test, and an ulp here is far
            // inside TURN_MARGIN.
            let hf = (from.x * from.x + from.y * from.y).sqrt();
            let ht = (to.x * to.x + to.y * to.y).sqrt();
            let nf = (hf * hf + from.z * from.z).sqrt();
            let nt = (ht * ht + to.z * to.z).sqrt();
            if hf > 1e-150 && ht > 1e-150 && nf.is_finite() && nt.is_finite() {
                let cos_yaw = (from.x * to.x + from.y * to.y) / (hf * ht);
                let cos_pitch = (hf * ht + from.z * to.z) / (nf * nt);
                let yaw = decided(cos_yaw, c.yaw_surely_in, c.yaw_surely_out);
                let pitch = decided(cos_pitch, c.pitch_surely_in, c.pitch_surely_out);
                match (yaw, pitch) {
                    (Some(false), _) | (_, Some(false)) => return false,
                    (Some(true), Some(true)) => return true,
                    _ => {}
                }
            }
        }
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
            && self.turn_is_admissible(incoming, &d)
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

    /// The cosine turn test gives the vehicle's answer on random turns, on
    /// turns placed at the limits to within 1e-12 rad either side, and on
    /// vertical and degenerate directions.
    #[test]
    fn fast_turn_test_is_the_vehicles() {
        use kinoplan_fixedwing::direction;
        use rand::{RngExt, SeedableRng};
        let s = crate::fw::open_box(
            Vec3::repeat(100.0),
            Vehicle::paper(),
            Vec3::repeat(10.0),
            Vec3::repeat(90.0),
        );
        let space = FwSpace::new(&s);
        let v = s.vehicle;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (theta, phi) = (v.theta_max(), v.phi_max());
        let mut decided = 0;
        for k in 0..200_000 {
            let yaw0: f64 = rng.random_range(-3.2..3.2);
            let pitch0: f64 = rng.random_range(-1.5..1.5);
            let (dyaw, dpitch): (f64, f64) = match k % 4 {
                0 => (rng.random_range(-0.6..0.6), rng.random_range(-0.2..0.2)),
                // At the yaw limit, within 1e-12 (or the tolerance) of it.
                1 => (
                    (theta + rng.random_range(-2e-9..2e-9)) * if k % 8 == 1 { 1.0 } else { -1.0 },
                    rng.random_range(-0.1..0.1),
                ),
                2 => (
                    rng.random_range(-0.3..0.3),
                    (phi + rng.random_range(-2e-9..2e-9)) * if k % 8 == 2 { 1.0 } else { -1.0 },
                ),
                _ => (rng.random_range(-3.2..3.2), rng.random_range(-3.0..3.0)),
            };
            let scale: f64 = rng.random_range(0.1..1e3);
            let from = direction(yaw0, pitch0) * scale;
            let to = direction(yaw0 + dyaw, (pitch0 + dpitch).clamp(-1.57, 1.57)) * 15.0;
            let want = v.turn_is_admissible(&from, &to);
            assert_eq!(
                space.turn_is_admissible(&from, &to),
                want,
                "{from:?} → {to:?}"
            );
            decided += usize::from(want);
        }
        assert!(decided > 10_000);
        for (a, b) in [
            (Vec3::z(), Vec3::x()),
            (Vec3::x(), Vec3::z()),
            (Vec3::zeros(), Vec3::x()),
            (Vec3::x(), -Vec3::x()),
            (Vec3::new(1e-200, 0.0, 1.0), Vec3::x()),
        ] {
            assert_eq!(
                space.turn_is_admissible(&a, &b),
                v.turn_is_admissible(&a, &b)
            );
        }
    }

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
