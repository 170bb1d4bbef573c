//! Typed failures in words and as machine-readable objects: the one place
//! where the study's data becomes text.

use kinoplan_geom::ObstacleId;
use kinoplan_plan::arm::optimize::OptimizeFailure;
use kinoplan_plan::arm::space::{Blocker, PartNames};
use kinoplan_plan::{Budget, PlanError};
use kinoplan_study::cut::{GoalBlock, GoalCheck, InsertionFailure, PoseEval};
use kinoplan_study::prune::{BranchStudy, MethodFailure, OptimizeBlock};
use kinoplan_ur5::BranchFailure;
use serde::{Deserialize, Serialize};

/// What rules a cut configuration out, in words.
pub fn goal_block(b: &GoalBlock, names: &dyn PartNames) -> String {
    match b {
        GoalBlock::Ik(e) => e.to_string(),
        GoalBlock::Config(c) => c.display(names).to_string(),
        GoalBlock::Insertion(f) => insertion(f, names),
    }
}

fn insertion(f: &InsertionFailure, names: &dyn PartNames) -> String {
    let mm = |s: f64| s * 1000.0;
    match f {
        InsertionFailure::NoIk { retreat } => {
            format!(
                "the insertion leaves the arm's reach {:.0} mm back",
                mm(*retreat)
            )
        }
        InsertionFailure::Jump { retreat } => format!(
            "the insertion meets a singularity {:.0} mm back (IK jumps)",
            mm(*retreat)
        ),
        InsertionFailure::Blocked { retreat, blocker } => match blocker {
            Some(b) => format!(
                "the insertion is blocked {:.0} mm back: {}",
                mm(*retreat),
                b.display(names)
            ),
            None => format!("the insertion is blocked {:.0} mm back", mm(*retreat)),
        },
    }
}

/// Every distinct blocker of `checks`, with the IK solutions it rules out.
pub fn blockers(checks: &[GoalCheck], names: &dyn PartNames) -> String {
    let mut parts: Vec<(String, Vec<String>)> = Vec::new();
    for c in checks {
        let why = c
            .blocked
            .as_ref()
            .map_or_else(|| "?".to_string(), |b| goal_block(b, names));
        match parts.iter_mut().find(|(w, _)| *w == why) {
            Some((_, v)) => v.push(c.ik_branch.label()),
            None => parts.push((why, vec![c.ik_branch.label()])),
        }
    }
    parts
        .iter()
        .map(|(why, v)| {
            if v.len() == 1 {
                format!("{} ({})", why, v[0])
            } else {
                format!("{} ({} IK solutions)", why, v.len())
            }
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// Why a cutting pose is blocked, in words: the cutter box's own obstacle
/// when the pose alone rules every IK solution out (the box is fixed by the
/// pose, whatever the arm does), otherwise each IK solution's blocker
/// ([`blockers`]).
pub fn pose_blockers(p: &PoseEval, names: &dyn PartNames) -> String {
    let Some(c) = &p.cutter else {
        return blockers(&p.checks, names);
    };
    let what = names.obstacle_of(c.obstacle);
    if c.distance < 0.0 {
        format!(
            "the cutter box, which the pose fixes whatever the arm does, reaches {:.0} mm into {what}",
            -c.distance * 1000.0
        )
    } else {
        format!(
            "the cutter box, which the pose fixes whatever the arm does, passes {:.1} mm from {what} (needs {:.0} mm)",
            c.distance * 1000.0,
            c.margin * 1000.0
        )
    }
}

/// Why the requested cutting pose was not used (or why the branch is
/// unreachable), in words; `None` when the requested pose was used as is.
pub fn requested_pose_blocked(s: &BranchStudy, names: &dyn PartNames) -> Option<String> {
    let used_requested = s
        .pose
        .chosen
        .as_ref()
        .is_some_and(|c| c.pose.angles == s.pose.requested.pose.angles);
    if used_requested {
        return None;
    }
    let r = &s.pose.requested;
    Some(if r.feasible() {
        "its insertion line does not reach the optimiser's clearance on home's IK branch".into()
    } else {
        pose_blockers(r, names)
    })
}

/// Why an unreachable branch is unreachable, in words. `None` when reachable.
pub fn unreachable_reason(s: &BranchStudy, names: &dyn PartNames) -> Option<String> {
    if s.reachable {
        return None;
    }
    let ideal = pose_blockers(&s.pose.requested, names);
    Some(match s.pose_mode {
        kinoplan_study::cut::PoseMode::Ideal => {
            format!("no collision-free configuration reaches the ideal cutting pose: {ideal}")
        }
        kinoplan_study::cut::PoseMode::Search => format!(
            "no feasible cutting pose among {} tried; the ideal one: {ideal}",
            s.pose.candidates.len()
        ),
    })
}

/// What blocks a goal configuration, as data (`"kind"` says which).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
    /// The straight insertion from the pre-cut pose cannot be followed.
    Insertion {
        /// `out_of_reach`, `singularity` or `blocked`.
        cause: String,
        /// How far back along the approach, mm.
        retreat_mm: f64,
        /// What blocks it there, if a configuration does.
        blocker: Option<Box<BlockerDoc>>,
    },
}

impl BlockerDoc {
    /// The data of `b`, with parts and obstacles named by `names`.
    pub fn of(b: &GoalBlock, names: &dyn PartNames) -> Self {
        match *b {
            GoalBlock::Insertion(f) => {
                let (cause, retreat, blocker) = match f {
                    InsertionFailure::NoIk { retreat } => ("out_of_reach", retreat, None),
                    InsertionFailure::Jump { retreat } => ("singularity", retreat, None),
                    InsertionFailure::Blocked { retreat, blocker } => ("blocked", retreat, blocker),
                };
                BlockerDoc::Insertion {
                    cause: cause.into(),
                    retreat_mm: retreat * 1000.0,
                    blocker: blocker
                        .map(|b| Box::new(BlockerDoc::of(&GoalBlock::Config(b), names))),
                }
            }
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
                obstacle: obstacle.map_or_else(|| "nothing".into(), |o| names.obstacle_of(o)),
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct FailureDoc {
    /// Where it failed: `unreachable`, `rrt`, `smooth`, `optimize`, `rrtconnect`.
    pub stage: String,
    /// What failed there (`None` for an unreachable branch).
    pub cause: Option<CauseDoc>,
}

/// The cause of a method's failure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
    /// The optimiser could not keep the clearance along a motion.
    ClearanceUnmet {
        /// The motion, 0 = from home.
        motion: usize,
        /// The clearance reached there, mm.
        clearance_mm: f64,
        /// The clearance required, mm.
        required_mm: f64,
    },
    /// No pre-cut pose on the approach line keeps the optimiser's clearance.
    NoClearPreCut {
        /// Required, mm.
        required_mm: f64,
        /// The best on the line, mm.
        best_mm: f64,
        /// Where, mm back along the approach.
        retreat_mm: f64,
    },
    /// Home itself does not keep the optimiser's clearance.
    HomeTooClose,
    /// The solver failed.
    Solver {
        /// Its status.
        status: String,
    },
    /// The path ends at a pre-cut pose turned by whole turns, and the
    /// insertion turned alike leaves the joint limits.
    InsertionOutsideLimits,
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

fn optimize_failure(f: &OptimizeFailure) -> CauseDoc {
    match f {
        OptimizeFailure::ClearanceUnmet {
            motion,
            clearance_mm,
            required_mm,
        } => CauseDoc::ClearanceUnmet {
            motion: *motion,
            clearance_mm: *clearance_mm,
            required_mm: *required_mm,
        },
        OptimizeFailure::Solver(s) => CauseDoc::Solver {
            status: format!("{s:?}"),
        },
        OptimizeFailure::Budget(b) => budget(b),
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
            MethodFailure::InsertionOutsideLimits(m) => {
                (m.name(), Some(CauseDoc::InsertionOutsideLimits))
            }
            MethodFailure::Optimize(o) => (
                "optimize",
                Some(match o {
                    OptimizeBlock::NoClearPreCut {
                        required_mm,
                        best_mm,
                        at_mm,
                    } => CauseDoc::NoClearPreCut {
                        required_mm: *required_mm,
                        best_mm: *best_mm,
                        retreat_mm: *at_mm,
                    },
                    OptimizeBlock::Home(_) => CauseDoc::HomeTooClose,
                    OptimizeBlock::NoStart {
                        connect: e @ PlanError::NoPath { .. },
                        ..
                    } => plan_error(e),
                    OptimizeBlock::NoStart { first, .. } | OptimizeBlock::Failed(first) => {
                        optimize_failure(first)
                    }
                }),
            ),
        };
        Self {
            stage: stage.into(),
            cause,
        }
    }
}
