//! Typed failures in words and as machine-readable objects: the one place
//! where the study's data becomes text.

use kinoplan_geom::ObstacleId;
use kinoplan_plan::arm::optimize::OptimizeFailure;
use kinoplan_plan::arm::space::{Blocker, PartNames};
use kinoplan_plan::{Budget, PlanError};
use kinoplan_study::prune::{BranchStudy, GoalBlock, MethodFailure};
use kinoplan_ur5::BranchFailure;
use serde::{Deserialize, Serialize};

/// What rules a goal configuration out, in words.
pub fn goal_block(b: &GoalBlock, names: &dyn PartNames) -> String {
    match b {
        GoalBlock::Ik(e) => e.to_string(),
        GoalBlock::Config(c) => c.display(names).to_string(),
    }
}

/// Why an unreachable branch is unreachable, in words: every distinct
/// blocker, with the IK solutions it rules out. `None` when reachable.
pub fn unreachable_reason(s: &BranchStudy, names: &dyn PartNames) -> Option<String> {
    if s.reachable {
        return None;
    }
    let mut parts: Vec<(String, Vec<String>)> = Vec::new();
    for c in &s.goals.checks {
        let why = c
            .blocked
            .as_ref()
            .map_or_else(|| "?".to_string(), |b| goal_block(b, names));
        match parts.iter_mut().find(|(w, _)| *w == why) {
            Some((_, v)) => v.push(c.ik_branch.label()),
            None => parts.push((why, vec![c.ik_branch.label()])),
        }
    }
    let text: Vec<String> = parts
        .iter()
        .map(|(why, v)| {
            if v.len() == 1 {
                format!("{} ({})", why, v[0])
            } else {
                format!("{} ({} IK solutions)", why, v.len())
            }
        })
        .collect();
    Some(format!(
        "no collision-free configuration reaches the ideal cutting pose: {}",
        text.join("; ")
    ))
}

/// What blocks a goal configuration, as data (`"kind"` says which).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum BlockerDoc {
    /// IK: the wrist centre is inside the shoulder's unreachable cylinder.
    IkShoulder {
        /// Wrist centre's distance from the base axis, m.
        radius_m: f64,
        /// d4, m.
        d4_m: f64,
    },
    /// IK: the elbow cannot reach.
    IkElbow {
        /// The computed cos θ3 (|·| > 1).
        cos_theta3: f64,
    },
    /// IK: no representative of a joint lies within its limits.
    IkJointLimit {
        /// Joint number, 1-based.
        joint: usize,
        /// The joint value, rad.
        value_rad: f64,
    },
    /// IK: numerical breakdown.
    IkNumerical {
        /// Position error, m.
        position_m: f64,
        /// Rotation error, rad.
        rotation_rad: f64,
    },
    /// A joint of the solution is outside its limits.
    JointLimit {
        /// Joint number, 1-based.
        joint: usize,
        /// Its angle, degrees.
        angle_deg: f64,
    },
    /// Two parts of the arm overlap.
    SelfCollision {
        /// The parts.
        parts: [String; 2],
        /// Signed distance, mm (negative).
        distance_mm: f64,
    },
    /// A part of the arm is too close to (or inside) an obstacle.
    Collision {
        /// The part (`wrist3`, `tool`, `jaws`, …).
        part: String,
        /// The obstacle's name (`branch 7`, `the trunk`).
        obstacle: String,
        /// Its index in the scene (0 the trunk, k branch k's file position).
        obstacle_index: Option<usize>,
        /// Signed distance, mm (negative: penetration depth).
        distance_mm: f64,
        /// The margin required, mm.
        margin_mm: f64,
    },
    /// Two parts of the arm are closer than twice the margin.
    SelfClearance {
        /// The parts.
        parts: [String; 2],
        /// Their distance, mm.
        distance_mm: f64,
    },
}

impl BlockerDoc {
    /// The data of `b`, with parts and obstacles named by `names`.
    pub fn of(b: &GoalBlock, names: &dyn PartNames) -> Self {
        match *b {
            GoalBlock::Ik(BranchFailure::ShoulderUnreachable { radius, d4 }) => {
                BlockerDoc::IkShoulder {
                    radius_m: radius,
                    d4_m: d4,
                }
            }
            GoalBlock::Ik(BranchFailure::ElbowUnreachable { cos_theta3 }) => {
                BlockerDoc::IkElbow { cos_theta3 }
            }
            GoalBlock::Ik(BranchFailure::JointLimits { joint, value }) => {
                BlockerDoc::IkJointLimit {
                    joint,
                    value_rad: value,
                }
            }
            GoalBlock::Ik(BranchFailure::Numerical { position, rotation }) => {
                BlockerDoc::IkNumerical {
                    position_m: position,
                    rotation_rad: rotation,
                }
            }
            GoalBlock::Config(Blocker::JointLimit { joint, angle }) => BlockerDoc::JointLimit {
                joint,
                angle_deg: angle.to_degrees(),
            },
            GoalBlock::Config(Blocker::SelfCollision { a, b, distance }) => {
                BlockerDoc::SelfCollision {
                    parts: [names.part(a), names.part(b)],
                    distance_mm: distance * 1000.0,
                }
            }
            GoalBlock::Config(Blocker::Obstacle {
                body,
                obstacle,
                distance,
                margin,
            }) => BlockerDoc::Collision {
                part: names.part(body),
                obstacle: match obstacle {
                    Some(ObstacleId::Shape(i)) => names.obstacle(i),
                    Some(ObstacleId::Walls) => "the workspace walls".into(),
                    None => "nothing".into(),
                },
                obstacle_index: match obstacle {
                    Some(ObstacleId::Shape(i)) => Some(i),
                    _ => None,
                },
                distance_mm: distance * 1000.0,
                margin_mm: margin * 1000.0,
            },
            GoalBlock::Config(Blocker::SelfClearance { a, b, distance }) => {
                BlockerDoc::SelfClearance {
                    parts: [names.part(a), names.part(b)],
                    distance_mm: distance * 1000.0,
                }
            }
        }
    }
}

/// Why a method found no path, as data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailureDoc {
    /// Where it failed: `unreachable`, `rrt`, `smooth`, `optimize`, `rrtconnect`.
    pub stage: String,
    /// What failed there (`None` for an unreachable branch).
    pub cause: Option<CauseDoc>,
}

/// The cause of a method's failure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum CauseDoc {
    /// A budget ran out: `nodes`, `restarts`, `iterations` or `time` (s).
    Budget {
        /// Which budget.
        budget: String,
        /// Its size (a count, or seconds for `time`).
        limit: f64,
    },
    /// The query's start (home) is not valid.
    InvalidStart {
        /// Its certificate, m.
        clearance_m: f64,
    },
    /// The query's goal is not valid.
    InvalidGoal {
        /// Its clearance, m.
        clearance_m: f64,
    },
    /// No valid goal configuration.
    NoValidGoal,
    /// The optimiser could not keep the clearance at a waypoint.
    ClearanceUnmet {
        /// Interior waypoint, 1-based.
        waypoint: usize,
        /// Its clearance, mm.
        clearance_mm: f64,
        /// The clearance required, mm.
        required_mm: f64,
    },
    /// A motion of the optimised path is not collision-free.
    EdgeInvalid {
        /// The motion, 0 = from home.
        edge: usize,
    },
    /// The solver failed.
    Solver {
        /// Its status.
        status: String,
    },
}

fn budget(b: &Budget) -> CauseDoc {
    let (name, limit) = match *b {
        Budget::Nodes(n) => ("nodes", n as f64),
        Budget::Restarts(n) => ("restarts", n as f64),
        Budget::Iterations(n) => ("iterations", n as f64),
        Budget::Time(d) => ("time", d.as_secs_f64()),
    };
    CauseDoc::Budget {
        budget: name.into(),
        limit,
    }
}

fn plan_error(e: &PlanError) -> CauseDoc {
    match e {
        PlanError::InvalidStart { clearance, .. } => CauseDoc::InvalidStart {
            clearance_m: *clearance,
        },
        PlanError::InvalidGoal { clearance, .. } => CauseDoc::InvalidGoal {
            clearance_m: *clearance,
        },
        PlanError::NoPath { budget: b, .. } => budget(b),
        PlanError::InfeasibleGoal(_) => CauseDoc::NoValidGoal,
    }
}

impl FailureDoc {
    /// The data of `f`.
    pub fn of(f: &MethodFailure) -> Self {
        let (stage, cause) = match f {
            MethodFailure::Unreachable => ("unreachable", None),
            MethodFailure::Rrt(e) => ("rrt", Some(plan_error(e))),
            MethodFailure::Smooth(e) => ("smooth", Some(plan_error(e))),
            MethodFailure::RrtConnect(e) => ("rrtconnect", Some(plan_error(e))),
            MethodFailure::Optimize(o) => (
                "optimize",
                Some(match o {
                    OptimizeFailure::ClearanceUnmet {
                        waypoint,
                        clearance_mm,
                        required_mm,
                    } => CauseDoc::ClearanceUnmet {
                        waypoint: *waypoint,
                        clearance_mm: *clearance_mm,
                        required_mm: *required_mm,
                    },
                    OptimizeFailure::EdgeInvalid { edge } => CauseDoc::EdgeInvalid { edge: *edge },
                    OptimizeFailure::Solver(s) => CauseDoc::Solver {
                        status: format!("{s:?}"),
                    },
                    OptimizeFailure::Budget(b) => budget(b),
                }),
            ),
        };
        Self {
            stage: stage.into(),
            cause,
        }
    }
}
