//! The apple-pruning study for one branch: goal configurations (or why there
//! are none), then each method, each trial, each result timed and measured.
//!
//! `planarm prune` and `cargo xtask montecarlo --suite arm` both call
//! [`study_branch`], so any run of the study is replayed by `planarm prune
//! --seed`.
//!
//! Each method of each trial runs under its own [`Termination`](kinoplan_plan::Termination) built from
//! the scene's `[planner] time_limit_s` (the paper's chain RRT → smoothing →
//! optimisation shares one, as its computation time is cumulative).

use std::time::Instant;

use kinoplan_geom::Vec3;
use kinoplan_plan::PlanError;
use kinoplan_plan::arm::optimize::{OptimizeFailure, optimize};
use kinoplan_plan::arm::rrt;
use kinoplan_plan::arm::rrtconnect::{self, RrtConnectSettings};
use kinoplan_plan::arm::smooth::{node_elimination, shortcut};
use kinoplan_plan::arm::space::{ArmSpace, Blocker};
use kinoplan_plan::arm::trajectory::{Timing, time_path};
use kinoplan_ur5::ik::{displacement, nearest_representative};
use kinoplan_ur5::{BranchFailure, IkBranch, Joints, Pose, Robot};

use crate::orchard::Orchard;
use crate::streams::{Stream, rng_for};

/// The methods of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Method {
    /// The paper's RRT over the TCP position.
    Rrt,
    /// RRT, then the paper's node elimination.
    Smooth,
    /// RRT, node elimination, then length optimisation under the clearance.
    Optimize,
    /// RRT-Connect in joint space, then shortcutting and node elimination.
    RrtConnect,
}

impl Method {
    /// Every method, in report order.
    pub const ALL: [Method; 4] = [
        Method::Rrt,
        Method::Smooth,
        Method::Optimize,
        Method::RrtConnect,
    ];

    /// The name used on command lines and in documents.
    pub fn name(self) -> &'static str {
        match self {
            Method::Rrt => "rrt",
            Method::Smooth => "smooth",
            Method::Optimize => "optimize",
            Method::RrtConnect => "rrtconnect",
        }
    }

    /// Parse a name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == s)
    }
}

/// What rules an IK solution of the cutting pose out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GoalBlock {
    /// Inverse kinematics has no solution on this branch.
    Ik(BranchFailure),
    /// The solution is not a valid configuration.
    Config(Blocker),
}

/// One IK solution of the cutting pose and what, if anything, rules it out.
#[derive(Debug, Clone, PartialEq)]
pub struct GoalCheck {
    /// The IK branch (shoulder ± wrist ± elbow ±).
    pub ik_branch: IkBranch,
    /// The configuration, if IK gave one.
    pub joints: Option<Joints>,
    /// Why it cannot be used.
    pub blocked: Option<GoalBlock>,
}

/// The goal configurations of one target.
#[derive(Debug, Clone, PartialEq)]
pub struct Goals {
    /// The usable ones.
    pub valid: Vec<Joints>,
    /// All eight IK branches.
    pub checks: Vec<GoalCheck>,
}

/// Every IK branch of the cutting pose `pose` (a TCP pose), each as the
/// representative nearest to home, checked for limits, self-collision and
/// collision (the jaws may touch the target branch, nothing else may come
/// within the contact margin).
pub fn goal_configurations(space: &ArmSpace, home: &Joints, pose: &Pose) -> Goals {
    let robot = space.robot;
    let ik = robot.ik_tcp(pose, home[5]);
    let mut goals = Goals {
        valid: Vec::new(),
        checks: Vec::new(),
    };
    for (b, res) in IkBranch::all().into_iter().zip(&ik.branches) {
        let (joints, blocked) = match res {
            Err(e) => (None, Some(GoalBlock::Ik(*e))),
            Ok(q) => {
                let q = nearest_representative(q, home, &robot.limits).unwrap_or(*q);
                (Some(q), space.blocker(&q).map(GoalBlock::Config))
            }
        };
        if let (Some(q), None) = (joints, &blocked)
            && !goals.valid.iter().any(|g| displacement(g, &q) < 1e-9)
        {
            goals.valid.push(q);
        }
        goals.checks.push(GoalCheck {
            ik_branch: b,
            joints,
            blocked,
        });
    }
    goals
}

/// Why a method produced no path in a trial.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MethodFailure {
    /// The branch has no valid goal configuration.
    #[error("the branch is unreachable in the ideal cutting pose")]
    Unreachable,
    /// The paper's RRT found no path (smoothing and optimisation need one).
    #[error("RRT: {0}")]
    Rrt(PlanError),
    /// Node elimination did not finish.
    #[error("smoothing: {0}")]
    Smooth(PlanError),
    /// The optimiser produced no acceptable path.
    #[error("{0}")]
    Optimize(OptimizeFailure),
    /// RRT-Connect (or its shortcutting) found no path.
    #[error("RRT-Connect: {0}")]
    RrtConnect(PlanError),
}

/// One method's result in one trial.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodOutcome {
    /// The method.
    pub method: Method,
    /// Did it produce a valid path?
    pub success: bool,
    /// Why not.
    pub failure: Option<MethodFailure>,
    /// home → goal configuration (empty on failure).
    pub path: Vec<Joints>,
    /// Length of the TCP curve home → target, mm.
    pub path_length_mm: f64,
    /// Wall-clock planning time, ms (cumulative along the chain: smooth
    /// includes its RRT, optimize its RRT and smoothing).
    pub compute_time_ms: f64,
    /// Home → target, 2 s dwell, back home, s.
    pub move_time_s: f64,
    /// The timing.
    pub timing: Option<Timing>,
    /// Smallest clearance along the path (sampled every 2 mm of arm motion), mm.
    pub min_clearance_mm: f64,
}

impl MethodOutcome {
    fn failed(method: Method, failure: MethodFailure, compute_time_ms: f64) -> Self {
        Self {
            method,
            success: false,
            failure: Some(failure),
            path: Vec::new(),
            path_length_mm: f64::NAN,
            compute_time_ms,
            move_time_s: f64::NAN,
            timing: None,
            min_clearance_mm: f64::NAN,
        }
    }
}

/// One branch's study.
#[derive(Debug, Clone, PartialEq)]
pub struct BranchStudy {
    /// Branch number.
    pub branch: u32,
    /// Cut point, m.
    pub target: Vec3,
    /// Is there at least one usable goal configuration?
    pub reachable: bool,
    /// The goal configurations and the checks of every IK branch (when the
    /// branch is unreachable, every check says what blocks it).
    pub goals: Goals,
    /// Per trial (seed, seed + 1, …), per requested method.
    pub trials: Vec<Vec<MethodOutcome>>,
}

/// Study branch `id` with `methods`, `trials` trials from `seed`.
pub fn study_branch(
    orchard: &Orchard,
    robot: &Robot,
    id: u32,
    methods: &[Method],
    trials: usize,
    seed: u64,
) -> BranchStudy {
    let b = orchard
        .branch(id)
        .expect("the caller checks branch numbers");
    let target_index = orchard.obstacle_index(id).expect("branch exists");
    let space = ArmSpace::new(
        robot,
        orchard.obstacles(),
        Some(target_index),
        orchard.planner.contact_margin,
    );
    let pose = orchard.cutting_pose(b);
    let t0 = Instant::now();
    let goals = goal_configurations(&space, &robot.home, &pose);
    let goal_ms = t0.elapsed().as_secs_f64() * 1e3;
    let reachable = !goals.valid.is_empty();
    let trials = (0..trials as u64)
        .map(|t| {
            if reachable {
                run_methods(
                    orchard,
                    &space,
                    &pose,
                    b.target,
                    &goals.valid,
                    methods,
                    seed + t,
                    goal_ms,
                )
            } else {
                methods
                    .iter()
                    .map(|&m| MethodOutcome::failed(m, MethodFailure::Unreachable, goal_ms))
                    .collect()
            }
        })
        .collect();
    BranchStudy {
        branch: id,
        target: b.target,
        reachable,
        goals,
        trials,
    }
}

/// The cutting pose backed off by `distance` along the approach (tool −z),
/// as the IK solution nearest to the goal configuration, if that
/// configuration and the motion from it to the goal are valid.
pub fn pre_cut(space: &ArmSpace, pose: &Pose, goal: &Joints, distance: f64) -> Option<Joints> {
    if distance <= 0.0 {
        return None;
    }
    let back = pose.rotation.matrix().column(2) * -distance;
    let p = Pose::from_parts(
        nalgebra::Translation3::from(pose.translation.vector + back),
        pose.rotation,
    );
    let q = space
        .robot
        .ik_tcp(&p, goal[5])
        .nearest(goal, &space.robot.limits)?;
    (space.is_valid(&q) && space.edge_is_valid(&q, goal)).then_some(q)
}

#[allow(clippy::too_many_arguments)]
fn run_methods(
    orchard: &Orchard,
    space: &ArmSpace,
    pose: &Pose,
    target: Vec3,
    goals: &[Joints],
    methods: &[Method],
    seed: u64,
    goal_ms: f64,
) -> Vec<MethodOutcome> {
    let cfg = &orchard.planner;
    let home = space.robot.home;
    let rrt_settings = cfg.rrt(&space.tcp(&home), &target);
    let finish = |m: Method, path: Vec<Joints>, ms: f64| -> MethodOutcome {
        let timing = time_path(space, &path, orchard.dwell);
        MethodOutcome {
            method: m,
            success: true,
            failure: None,
            path_length_mm: space.tcp_length(&path) * 1000.0,
            compute_time_ms: ms,
            move_time_s: timing.total,
            min_clearance_mm: space.min_clearance_along(&path) * 1000.0,
            timing: Some(timing),
            path,
        }
    };
    let wants = |m: Method| methods.contains(&m);
    let mut out = Vec::new();
    // The paper's chain: RRT → node elimination → optimisation.
    if wants(Method::Rrt) || wants(Method::Smooth) || wants(Method::Optimize) {
        let mut rng = rng_for(seed, Stream::ArmPaperChain);
        let term = cfg.termination();
        let t = Instant::now();
        let found = rrt::solve(
            space,
            &home,
            &pose.rotation,
            &target,
            goals,
            &rrt_settings,
            &mut rng,
            &term,
        );
        let rrt_ms = goal_ms + t.elapsed().as_secs_f64() * 1e3;
        match found {
            Err(e) => {
                for m in [Method::Rrt, Method::Smooth, Method::Optimize] {
                    if wants(m) {
                        out.push(MethodOutcome::failed(
                            m,
                            MethodFailure::Rrt(e.clone()),
                            rrt_ms,
                        ));
                    }
                }
            }
            Ok(r) => {
                if wants(Method::Rrt) {
                    out.push(finish(Method::Rrt, r.path.clone(), rrt_ms));
                }
                let t = Instant::now();
                // Smoothing only when a method needs it.
                let smoothed = if wants(Method::Smooth) || wants(Method::Optimize) {
                    node_elimination(space, &r.path, &term)
                } else {
                    Ok(Vec::new())
                };
                let smooth_ms = rrt_ms + t.elapsed().as_secs_f64() * 1e3;
                match smoothed {
                    Err(e) => {
                        for m in [Method::Smooth, Method::Optimize] {
                            if wants(m) {
                                out.push(MethodOutcome::failed(
                                    m,
                                    MethodFailure::Smooth(e.clone()),
                                    smooth_ms,
                                ));
                            }
                        }
                    }
                    Ok(smoothed) => {
                        if wants(Method::Smooth) {
                            out.push(finish(Method::Smooth, smoothed.clone(), smooth_ms));
                        }
                        if wants(Method::Optimize) {
                            let t = Instant::now();
                            let approach = pre_cut(
                                space,
                                pose,
                                smoothed.last().expect("a goal"),
                                cfg.approach,
                            );
                            let res = optimize(space, &smoothed, approach, &cfg.optimize(), &term);
                            let ms = smooth_ms + t.elapsed().as_secs_f64() * 1e3;
                            out.push(match res {
                                Ok(o) => finish(Method::Optimize, o.path, ms),
                                Err(e) => MethodOutcome::failed(
                                    Method::Optimize,
                                    MethodFailure::Optimize(e),
                                    ms,
                                ),
                            });
                        }
                    }
                }
            }
        }
    }
    if wants(Method::RrtConnect) {
        let settings = cfg.rrt_connect();
        let mut rng = rng_for(seed, Stream::ArmRrtConnect);
        let term = cfg.termination();
        let t = Instant::now();
        // First towards the goal configuration nearest home (a short route
        // when there is one) with half the budget, then towards all of them.
        let nearest = goals
            .iter()
            .min_by(|a, b| displacement(a, &home).total_cmp(&displacement(b, &home)))
            .copied()
            .expect("reachable branches have goals");
        // The two calls share the iteration budget.
        let first = RrtConnectSettings {
            max_iterations: settings.max_iterations / 2,
            ..settings.clone()
        };
        let rest = RrtConnectSettings {
            max_iterations: settings.max_iterations - first.max_iterations,
            ..settings.clone()
        };
        let res = rrtconnect::solve(space, &home, &[nearest], &first, &mut rng, &term)
            .or_else(|_| rrtconnect::solve(space, &home, goals, &rest, &mut rng, &term))
            .and_then(|r| shortcut(space, &r.path, cfg.shortcut_attempts, &mut rng, &term));
        let ms = goal_ms + t.elapsed().as_secs_f64() * 1e3;
        out.push(match res {
            Ok(path) => finish(Method::RrtConnect, path, ms),
            Err(e) => MethodOutcome::failed(Method::RrtConnect, MethodFailure::RrtConnect(e), ms),
        });
    }
    out.sort_by_key(|o| methods.iter().position(|m| *m == o.method));
    out
}
