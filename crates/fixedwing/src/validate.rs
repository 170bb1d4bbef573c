//! The path validator: one exact check used by every planner's tests, by
//! `planfw check`, and by every end-to-end test.
//!
//! A path is *flyable* (DESIGN.md) when:
//! * it starts at the scenario's start and ends at its destination;
//! * every segment keeps the vehicle sphere clear: the exact minimum distance
//!   from the segment to every obstacle boundary and wall is ≥ the safety radius;
//! * at the start and at every interior waypoint, |Δyaw| ≤ θ_max and
//!   |Δpitch| ≤ φ_max (the first against the initial heading);
//! * every segment but the last is at least r_s long;
//! * |pitch| ≤ max_climb on every segment, where a climb bound is set.
//!
//! Nothing is sampled: segment clearances come from the closed-form kernels of
//! `kinoplan-geom`. The turn, climb and length rules are the [`Vehicle`]'s
//! own predicates, the same ones the planners' motion validator calls.
//!
//! [`Vehicle`]: crate::Vehicle

use kinoplan_geom::{ObstacleId, Vec3};

use crate::heading::{TurnStep, yaw_pitch};
use crate::scenario::Scenario;
use crate::vehicle::LENGTH_TOLERANCE;

/// One segment of a checked path.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentCheck {
    /// Length, m.
    pub length: f64,
    /// Exact minimum distance from the segment to any obstacle boundary or wall, m.
    pub clearance: f64,
    /// The obstacle that distance was measured to.
    pub nearest: Option<ObstacleId>,
    /// Pitch of the segment, radians.
    pub pitch: f64,
}

/// One waypoint of a checked path where a turn happens (the start and every
/// interior waypoint).
#[derive(Debug, Clone, PartialEq)]
pub struct TurnCheck {
    /// Waypoint index.
    pub index: usize,
    /// The heading change into the outgoing segment.
    pub step: TurnStep,
}

/// Why a path is not flyable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Violation {
    /// Fewer than two waypoints.
    #[error("a path needs at least two waypoints, got {0}")]
    TooFewWaypoints(usize),
    /// A waypoint has a non-finite coordinate.
    #[error("waypoint {0} has a non-finite coordinate")]
    NonFinite(usize),
    /// The first waypoint is not the start.
    #[error("the first waypoint is {distance} m from the start")]
    StartMismatch {
        /// Distance from the start, m.
        distance: f64,
    },
    /// The last waypoint is not the destination.
    #[error("the last waypoint is {distance} m from the destination")]
    GoalMismatch {
        /// Distance from the destination, m.
        distance: f64,
    },
    /// A segment comes closer to an obstacle than the safety radius.
    #[error(
        "segment {segment} has clearance {clearance:.6} m, below the safety radius {safety_radius} m ({obstacle})"
    )]
    Collision {
        /// Segment index (from waypoint `segment` to `segment + 1`).
        segment: usize,
        /// Its clearance, m.
        clearance: f64,
        /// The safety radius, m.
        safety_radius: f64,
        /// Which obstacle.
        obstacle: String,
    },
    /// A yaw change exceeds θ_max.
    #[error("waypoint {index}: yaw change {deg:.6}° exceeds θ_max {max_deg:.6}°")]
    YawStep {
        /// Waypoint index.
        index: usize,
        /// |Δyaw|, degrees.
        deg: f64,
        /// θ_max, degrees.
        max_deg: f64,
    },
    /// A pitch change exceeds φ_max.
    #[error("waypoint {index}: pitch change {deg:.6}° exceeds φ_max {max_deg:.6}°")]
    PitchStep {
        /// Waypoint index.
        index: usize,
        /// |Δpitch|, degrees.
        deg: f64,
        /// φ_max, degrees.
        max_deg: f64,
    },
    /// A segment climbs or dives past the climb bound.
    #[error("segment {segment}: pitch {deg:.6}° exceeds the climb bound {max_deg:.6}°")]
    Climb {
        /// Segment index.
        segment: usize,
        /// |pitch|, degrees.
        deg: f64,
        /// Bound, degrees.
        max_deg: f64,
    },
    /// A segment other than the last is shorter than r_s.
    #[error("segment {segment} is {length:.9} m long, shorter than the step r_s = {step} m")]
    ShortSegment {
        /// Segment index.
        segment: usize,
        /// Its length, m.
        length: f64,
        /// r_s, m.
        step: f64,
    },
}

/// Everything the validator measured about a path.
#[derive(Debug, Clone, PartialEq)]
pub struct PathReport {
    /// Total length, m.
    pub length: f64,
    /// Per segment: length, clearance, pitch.
    pub segments: Vec<SegmentCheck>,
    /// Per turning waypoint (the start and the interior ones).
    pub turns: Vec<TurnCheck>,
    /// Per waypoint: distance to the nearest obstacle boundary or wall, m
    /// (the paper's Fig. 4).
    pub point_clearance: Vec<f64>,
    /// Every rule the path breaks; empty when flyable.
    pub violations: Vec<Violation>,
}

impl PathReport {
    /// Does the path satisfy every rule?
    pub fn flyable(&self) -> bool {
        self.violations.is_empty()
    }

    /// Minimum segment clearance, m (`+∞` for no segments).
    pub fn min_clearance(&self) -> f64 {
        self.segments
            .iter()
            .map(|s| s.clearance)
            .fold(f64::INFINITY, f64::min)
    }

    /// Largest |Δyaw| over the turning waypoints, radians.
    pub fn max_yaw_step(&self) -> f64 {
        self.turns
            .iter()
            .map(|t| t.step.yaw.abs())
            .fold(0.0, f64::max)
    }

    /// Largest |Δpitch| over the turning waypoints, radians.
    pub fn max_pitch_step(&self) -> f64 {
        self.turns
            .iter()
            .map(|t| t.step.pitch.abs())
            .fold(0.0, f64::max)
    }
}

fn describe(id: Option<ObstacleId>) -> String {
    match id {
        Some(ObstacleId::Shape(i)) => format!("obstacles[{i}]"),
        Some(ObstacleId::Walls) => "workspace wall".to_string(),
        None => "nothing".to_string(),
    }
}

/// Check `waypoints` against `scenario` exactly and report every measurement.
pub fn validate(scenario: &Scenario, waypoints: &[Vec3]) -> PathReport {
    let v = &scenario.vehicle;
    let mut report = PathReport {
        length: 0.0,
        segments: Vec::new(),
        turns: Vec::new(),
        point_clearance: Vec::new(),
        violations: Vec::new(),
    };
    if waypoints.len() < 2 {
        report
            .violations
            .push(Violation::TooFewWaypoints(waypoints.len()));
        return report;
    }
    if let Some(i) = waypoints
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        report.violations.push(Violation::NonFinite(i));
        return report;
    }
    let obstacles = scenario.obstacles();
    let d_start = (waypoints[0] - scenario.start).norm();
    if d_start > LENGTH_TOLERANCE {
        report
            .violations
            .push(Violation::StartMismatch { distance: d_start });
    }
    let d_goal = (waypoints[waypoints.len() - 1] - scenario.goal).norm();
    if d_goal > LENGTH_TOLERANCE {
        report
            .violations
            .push(Violation::GoalMismatch { distance: d_goal });
    }
    report.point_clearance = waypoints
        .iter()
        .map(|p| obstacles.point_clearance(p).distance)
        .collect();
    let step = v.step();
    let n_seg = waypoints.len() - 1;
    let mut incoming = scenario.start_heading;
    for (i, w) in waypoints.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let d = b - a;
        let length = d.norm();
        let near = obstacles.segment_clearance(&a, &b);
        let pitch = yaw_pitch(&d).1;
        report.length += length;
        if near.distance < v.safety_radius {
            report.violations.push(Violation::Collision {
                segment: i,
                clearance: near.distance,
                safety_radius: v.safety_radius,
                obstacle: describe(near.obstacle),
            });
        }
        if !v.length_is_admissible(length, i + 1 == n_seg) {
            report.violations.push(Violation::ShortSegment {
                segment: i,
                length,
                step,
            });
        }
        if let Some(climb) = v.max_climb
            && !v.pitch_is_admissible(pitch)
        {
            report.violations.push(Violation::Climb {
                segment: i,
                deg: pitch.abs().to_degrees(),
                max_deg: climb.to_degrees(),
            });
        }
        let t = TurnStep::between(&incoming, &d);
        if !v.yaw_step_is_admissible(t.yaw) {
            report.violations.push(Violation::YawStep {
                index: i,
                deg: t.yaw.abs().to_degrees(),
                max_deg: v.theta_max().to_degrees(),
            });
        }
        if !v.pitch_step_is_admissible(t.pitch) {
            report.violations.push(Violation::PitchStep {
                index: i,
                deg: t.pitch.abs().to_degrees(),
                max_deg: v.phi_max().to_degrees(),
            });
        }
        report.turns.push(TurnCheck { index: i, step: t });
        report.segments.push(SegmentCheck {
            length,
            clearance: near.distance,
            nearest: near.obstacle,
            pitch,
        });
        incoming = d;
    }
    report
}
