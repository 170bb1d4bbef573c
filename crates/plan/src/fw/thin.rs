//! Waypoint thinning: keep only the turning points of a flyable path.
//!
//! A planner's path has a waypoint every r_s (15 m for the paper's
//! airframe), far closer than an autopilot's waypoint acceptance radius.
//! Thinning replaces runs of waypoints by one straight segment when every
//! removed waypoint lies within [`ThinSettings::tolerance`] of it and the new
//! segment is a valid motion (turn, length, climb and exact clearance, by the
//! one motion validator of [`FwSpace`]). The result is again a flyable path;
//! callers re-validate it with `kinoplan_fixedwing::validate` all the same.

use kinoplan_fixedwing::Vec3;
use kinoplan_geom::kernels::point_segment_distance;

use crate::fw::space::FwSpace;

/// Settings of [`thin`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThinSettings {
    /// Largest distance, m, from a removed waypoint to the segment that
    /// replaces it.
    pub tolerance: f64,
}

impl Default for ThinSettings {
    fn default() -> Self {
        Self { tolerance: 1.0 }
    }
}

/// What [`thin`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Thinned {
    /// The kept waypoints, from the start to the destination.
    pub path: Vec<Vec3>,
    /// Largest distance, m, from a removed waypoint to its replacing segment.
    pub max_deviation: f64,
}

/// Thin the flyable `path` (start to destination) in `space`.
///
/// Greedy from the start: from each kept waypoint, the farthest later
/// waypoint whose straight segment passes within the tolerance of every
/// waypoint in between, is a valid motion from the current heading, and from
/// which the original next segment is still an admissible turn. That last
/// condition keeps the original continuation valid, so the pass never paints
/// itself into a corner: at worst it keeps every waypoint. Deterministic; no
/// random choice.
pub fn thin(space: &FwSpace, path: &[Vec3], settings: &ThinSettings) -> Thinned {
    let n = path.len();
    if n <= 2 {
        return Thinned {
            path: path.to_vec(),
            max_deviation: 0.0,
        };
    }
    let mut kept = vec![path[0]];
    let mut incoming = space.scenario().start_heading;
    let mut max_deviation = 0.0f64;
    let mut i = 0;
    while i + 1 < n {
        let mut best = i + 1;
        let mut best_dev = 0.0;
        for j in i + 2..n {
            let dev = (i + 1..j)
                .map(|k| point_segment_distance(&path[k], &path[i], &path[j]))
                .fold(0.0, f64::max);
            if dev > settings.tolerance {
                break;
            }
            let last = j + 1 == n;
            let d = path[j] - path[i];
            let continues = last || space.turn_is_admissible(&d, &(path[j + 1] - path[j]));
            if continues && space.motion_is_valid(&incoming, &path[i], &path[j], last) {
                best = j;
                best_dev = dev;
            }
        }
        max_deviation = max_deviation.max(best_dev);
        incoming = path[best] - path[i];
        kept.push(path[best]);
        i = best;
    }
    Thinned {
        path: kept,
        max_deviation,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinoplan_fixedwing::{Scenario, validate};

    fn open() -> Scenario {
        Scenario::from_toml_str(
            "t.toml",
            r#"
            name = "t"
            [workspace]
            min = [0.0, 0.0, 0.0]
            max = [1000.0, 1000.0, 200.0]
            [vehicle]
            speed = 15.0
            sample_time = 1.0
            min_turn_radius = 45.0
            vertical_turn_divisor = 3.0
            safety_radius = 10.0
            [start]
            position = [100.0, 100.0, 100.0]
            heading = [1.0, 0.0, 0.0]
            [goal]
            position = [400.0, 190.0, 100.0]
            "#,
        )
        .unwrap()
    }

    #[test]
    fn straight_runs_collapse_and_turns_stay() {
        let s = open();
        // 10 steps east, a 3-step turn of θ_max each, then straight on.
        let theta = s.vehicle.theta_max();
        let mut path = vec![s.start];
        let mut p = s.start;
        let mut yaw = 0.0f64;
        for k in 0..30 {
            if (10..13).contains(&k) {
                yaw += theta;
            }
            p += 15.0 * Vec3::new(yaw.cos(), yaw.sin(), 0.0);
            path.push(p);
        }
        let s = Scenario::from_parts(
            "t",
            s.workspace,
            s.vehicle,
            s.start,
            s.start_heading,
            p,
            Vec::new(),
        )
        .unwrap();
        assert!(validate(&s, &path).flyable());
        let space = FwSpace::new(&s);
        let t = thin(&space, &path, &ThinSettings::default());
        assert!(validate(&s, &t.path).flyable());
        // Start, the turn's corners, the destination.
        assert_eq!(t.path.len(), 5, "{:?}", t.path);
        assert!(t.max_deviation < 1e-9, "{}", t.max_deviation);
        // A zero tolerance still merges exactly collinear points.
        let zero = thin(&space, &path, &ThinSettings { tolerance: 0.0 });
        assert!(zero.path.len() <= t.path.len() + 2);
    }
}
