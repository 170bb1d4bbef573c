//! The apple-pruning study for one branch: the cutting pose (the one asked
//! for, or the nearest feasible one), then each method, each trial, each
//! result timed and measured.
//!
//! Every method plans from home to a *pre-cut* pose with the branch being cut
//! an obstacle for every part of the arm and tool, then follows the certified
//! straight insertion along the approach into the cut, the branch entering
//! the jaws through their mouth ([`crate::cut`]). The paper's RRT, its
//! smoothing and RRT-Connect stop at the standard pre-cut pose; the
//! optimiser's path keeps the 60 mm clearance from every other obstacle all
//! the way to its own pre-cut pose, farther back on the same approach line,
//! where that clearance holds.
//!
//! `planarm prune` and `cargo xtask montecarlo --suite arm` both call
//! [`study_branch`], so any run of the study is replayed by `planarm prune
//! --seed`. Each method of each trial runs under its own
//! [`Termination`](kinoplan_plan::Termination) built from the scene's
//! `[planner] time_limit_s` (the paper's chain RRT → smoothing shares one, as
//! its computation time is cumulative).

use std::time::Instant;

use kinoplan_geom::Vec3;
use kinoplan_plan::arm::optimize::{MAX_WAYPOINTS, OptimizeFailure, optimize};
use kinoplan_plan::arm::rrt;
use kinoplan_plan::arm::rrtconnect::{self, Progress, RrtConnectSettings};
use kinoplan_plan::arm::smooth::{densify, node_elimination_measured};
use kinoplan_plan::arm::space::{ArmSpace, Blocker, Contact};
use kinoplan_plan::arm::trajectory::{Timing, time_path};
use kinoplan_plan::{Budget, PlanError, PlanResult, PlanStats};
use kinoplan_ur5::ik::displacement;
use kinoplan_ur5::{Joints, Robot};

use crate::cut::{
    Approach, CutContext, CutSpaces, GoalCheck, PoseEval, PoseMode, PoseSearch, search_pose,
};
use crate::orchard::Orchard;
use crate::streams::{Stream, rng_for};

/// The methods of the study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Method {
    /// The paper's RRT over the TCP position.
    Rrt,
    /// RRT, then the paper's node elimination.
    Smooth,
    /// Length optimisation under the 60 mm clearance along the whole path.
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

/// Where the optimiser's initial values came from (the first of these whose
/// optimisation is proved valid is used).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OptimizeStart {
    /// The paper's chain: the smoothed RRT path, retargeted to the
    /// optimiser's pre-cut pose.
    Smoothed,
    /// The straight joint-space motion from home to the pre-cut pose.
    Straight,
    /// An RRT-Connect path planned with the 60 mm clearance, shortcut
    /// (itself valid: the optimisation can only shorten it).
    Connect,
}

impl OptimizeStart {
    /// The name used in documents.
    pub fn name(self) -> &'static str {
        match self {
            OptimizeStart::Smoothed => "smoothed",
            OptimizeStart::Straight => "straight",
            OptimizeStart::Connect => "rrtconnect",
        }
    }
}

/// Why the optimiser produced no path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptimizeBlock {
    /// No pose on the approach line keeps the clearance.
    #[error(
        "no pre-cut pose on the approach line keeps {required_mm:.0} mm from the other obstacles (best {best_mm:.1} mm, {at_mm:.0} mm back)"
    )]
    NoClearPreCut {
        /// Required, mm.
        required_mm: f64,
        /// The best clearance on the line, mm.
        best_mm: f64,
        /// Its retreat, mm.
        at_mm: f64,
    },
    /// Home itself does not keep the clearance.
    #[error("home does not keep the optimiser's clearance")]
    Home(Blocker),
    /// No start was proved valid and RRT-Connect found no path with the
    /// clearance either.
    #[error("no path keeps the clearance: {first}; RRT-Connect with the clearance: {connect}")]
    NoStart {
        /// Why the optimisation from the first start failed.
        first: OptimizeFailure,
        /// Why RRT-Connect failed.
        connect: PlanError,
    },
    /// The optimiser itself stopped (its budget).
    #[error("{0}")]
    Failed(OptimizeFailure),
}

/// Why a method produced no path in a trial.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MethodFailure {
    /// The branch has no feasible cutting pose.
    #[error("the branch is unreachable: no feasible cutting pose")]
    Unreachable,
    /// The paper's RRT found no path (smoothing needs one).
    #[error("RRT: {0}")]
    Rrt(PlanError),
    /// Node elimination did not finish.
    #[error("smoothing: {0}")]
    Smooth(PlanError),
    /// The optimiser produced no path.
    #[error("optimize: {0}")]
    Optimize(OptimizeBlock),
    /// RRT-Connect (or its shortcutting) found no path.
    #[error("RRT-Connect: {0}")]
    RrtConnect(PlanError),
    /// The path reaches a pre-cut pose with joints turned by whole turns
    /// (the paper's RRT follows IK continuously from home), and the
    /// insertion turned alike would leave the joint limits: that end is no
    /// usable pre-cut pose. The RRT meets a pre-cut pose only within the
    /// limits its insertion allows ([`Approach::representative_limits`]), so
    /// only rounding at a limit's end could lead here.
    #[error(
        "{}: the path ends at a pre-cut pose turned by whole turns, and the insertion \
         turned alike leaves the joint limits",
        .0.name()
    )]
    InsertionOutsideLimits(Method),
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
    /// home → pre-cut pose → (insertion) → cut (empty on failure).
    pub path: Vec<Joints>,
    /// The index in `path` of the pre-cut pose, where the insertion starts.
    pub pre_cut_index: Option<usize>,
    /// How far back along the approach the pre-cut pose is, m.
    pub retreat: f64,
    /// For the optimiser: where its initial values came from.
    pub optimize_start: Option<OptimizeStart>,
    /// Length of the TCP curve home → cut, mm.
    pub path_length_mm: f64,
    /// Wall-clock planning time, ms (smooth includes its RRT; the
    /// optimiser's includes the RRT and smoothing of its first start).
    pub compute_time_ms: f64,
    /// Configurations evaluated against the scene over the same span as
    /// `compute_time_ms` (see
    /// [`kinoplan_plan::arm::configurations_evaluated`]): the planning's
    /// work, the same from run to run for the same seed.
    pub configurations: u64,
    /// Home → cut, dwell, back home, s.
    pub move_time_s: f64,
    /// The timing.
    pub timing: Option<Timing>,
    /// Smallest distance to the tree along the path, the branch in the slot
    /// during the insertion (sampled every 2 mm of arm motion), mm.
    pub min_clearance_mm: f64,
    /// Smallest distance to the obstacles other than the branch being cut,
    /// home → pre-cut pose (sampled every 2 mm of arm motion), mm.
    pub clearance_to_others_mm: f64,
}

impl MethodOutcome {
    fn failed(method: Method, failure: MethodFailure, spent: Spent) -> Self {
        Self {
            method,
            success: false,
            failure: Some(failure),
            path: Vec::new(),
            pre_cut_index: None,
            retreat: f64::NAN,
            optimize_start: None,
            path_length_mm: f64::NAN,
            compute_time_ms: spent.ms,
            configurations: spent.configurations,
            move_time_s: f64::NAN,
            timing: None,
            min_clearance_mm: f64::NAN,
            clearance_to_others_mm: f64::NAN,
        }
    }
}

/// What planning spent: its wall-clock time and the configurations it
/// evaluated.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Spent {
    pub(crate) ms: f64,
    pub(crate) configurations: u64,
}

impl std::ops::Add for Spent {
    type Output = Spent;
    fn add(self, o: Spent) -> Spent {
        Spent {
            ms: self.ms + o.ms,
            configurations: self.configurations + o.configurations,
        }
    }
}

/// Measures [`Spent`] from its start, on the calling thread.
pub(crate) struct Meter {
    start: Instant,
    configurations: u64,
}

impl Meter {
    pub(crate) fn start() -> Self {
        Self {
            start: Instant::now(),
            configurations: kinoplan_plan::arm::configurations_evaluated(),
        }
    }

    pub(crate) fn spent(&self) -> Spent {
        Spent {
            ms: self.start.elapsed().as_secs_f64() * 1e3,
            configurations: kinoplan_plan::arm::configurations_evaluated() - self.configurations,
        }
    }
}

/// How a study chooses the cutting pose and where the arm starts.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyOptions {
    /// The cutting pose: strictly the one asked for, or searched.
    pub pose: PoseMode,
    /// The name of the home configuration and the configuration, rad.
    pub home: (String, Joints),
}

impl StudyOptions {
    /// The scene's defaults for `robot`: the pose searched, the scene's home.
    pub fn defaults(orchard: &Orchard, robot: &Robot) -> Self {
        Self {
            pose: PoseMode::Search,
            home: orchard
                .home_for(robot, None)
                .expect("the scene's own home exists"),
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
    /// Is there a feasible cutting pose?
    pub reachable: bool,
    /// How the pose was chosen.
    pub pose_mode: PoseMode,
    /// The pose asked for, the one used, and every pose tried.
    pub pose: PoseSearch,
    /// Time spent choosing the pose, ms (not in the methods' times).
    pub pose_time_ms: f64,
    /// Per trial (seed, seed + 1, …), per requested method.
    pub trials: Vec<Vec<MethodOutcome>>,
}

impl BranchStudy {
    /// The IK checks of the pose used (the one asked for when none is).
    pub fn goal_checks(&self) -> &[GoalCheck] {
        &self
            .pose
            .chosen
            .as_ref()
            .unwrap_or(&self.pose.requested)
            .checks
    }
}

/// The three spaces of a cut on obstacle `t`.
fn spaces<'a>(orchard: &'a Orchard, robot: &'a Robot, t: usize) -> CutSpaces<'a> {
    let cfg = &orchard.planner;
    let cut = ArmSpace::new(robot, orchard.obstacles(), Some(t), cfg.contact_margin);
    let approach = ArmSpace::new(robot, orchard.obstacles(), Some(t), cfg.contact_margin)
        .with_contact(Contact::Obstacle);
    let clear = ArmSpace::new(robot, orchard.obstacles(), Some(t), cfg.contact_margin)
        .with_contact(Contact::Obstacle)
        .with_clearance(cfg.clearance);
    CutSpaces {
        cut,
        approach,
        clear,
    }
}

/// Study branch `id` with `methods`, `trials` trials from `seed`: the
/// pose search, then the trials one by one ([`study_branches`] on one
/// thread).
pub fn study_branch(
    orchard: &Orchard,
    robot: &Robot,
    id: u32,
    methods: &[Method],
    trials: usize,
    seed: u64,
    options: &StudyOptions,
) -> BranchStudy {
    let mut one = study_branches(
        orchard,
        robot,
        &[id],
        methods,
        trials,
        seed,
        options,
        1,
        &|_, _| {},
    );
    one.pop().expect("one branch asked for")
}

/// A step of [`study_branches`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StudyStep {
    /// The cutting pose is chosen.
    Pose,
    /// Trial `k` (from 0) is done.
    Trial(usize),
}

/// Study each of the branches `ids` with `methods`, `trials` trials from
/// `seed`, on up to `threads` threads: first the pose searches (a branch
/// each), then every trial of every branch, each on the next free thread;
/// `observe` is called with the branch after each step (for a progress
/// display, from the thread that did it, so the trials' steps may come out
/// of order). The studies do not depend on `threads`: every trial draws
/// from its own seeded stream and the results are put back in branch and
/// trial order; only the measured times differ (the threads share the
/// machine).
#[allow(clippy::too_many_arguments)]
pub fn study_branches(
    orchard: &Orchard,
    robot: &Robot,
    ids: &[u32],
    methods: &[Method],
    trials: usize,
    seed: u64,
    options: &StudyOptions,
    threads: usize,
    observe: &(dyn Fn(u32, StudyStep) + Sync),
) -> Vec<BranchStudy> {
    let prepared = crate::jobs::map_in_order(ids, threads, |&id| {
        let p = prepare_branch(orchard, robot, id, options);
        observe(id, StudyStep::Pose);
        p
    });
    let jobs: Vec<(usize, usize)> = (0..prepared.len())
        .flat_map(|b| (0..trials).map(move |k| (b, k)))
        .collect();
    let mut done = crate::jobs::map_in_order(&jobs, threads, |&(b, k)| {
        let p = &prepared[b];
        let one = run_trials(orchard, robot, p, methods, 1, seed + k as u64, options);
        observe(p.id, StudyStep::Trial(k));
        one.trials
    })
    .into_iter();
    prepared
        .iter()
        .map(|p| {
            let mut study = run_trials(orchard, robot, p, methods, 0, seed, options);
            study.trials.extend(done.by_ref().take(trials).flatten());
            study
        })
        .collect()
}

/// A branch with its cutting pose chosen: what every trial of the branch
/// shares (the choice is deterministic, so a study may prepare a branch once
/// and run its seeds one by one; the result is the same as
/// [`study_branch`]'s).
#[derive(Debug, Clone, PartialEq)]
pub struct PreparedBranch {
    /// Branch number.
    pub id: u32,
    /// The pose search.
    pub pose: PoseSearch,
    /// Its time, ms.
    pub pose_time_ms: f64,
    /// The clearance along each insertion its trials' reports have
    /// measured, shared by every trial of the branch (on any thread).
    insertions: InsertionClearances,
}

/// Choose the cutting pose of branch `id`.
pub fn prepare_branch(
    orchard: &Orchard,
    robot: &Robot,
    id: u32,
    options: &StudyOptions,
) -> PreparedBranch {
    let ctx = context(orchard, robot, id, options);
    let t0 = Instant::now();
    let pose = search_pose(
        &ctx,
        orchard.cut_depth,
        orchard.pose,
        options.pose,
        &orchard.search,
    );
    PreparedBranch {
        id,
        pose,
        pose_time_ms: t0.elapsed().as_secs_f64() * 1e3,
        insertions: InsertionClearances::default(),
    }
}

fn context<'a>(
    orchard: &'a Orchard,
    robot: &'a Robot,
    id: u32,
    options: &StudyOptions,
) -> CutContext<'a> {
    let b = orchard
        .branch(id)
        .expect("the caller checks branch numbers");
    let t = orchard.obstacle_index(id).expect("branch exists");
    CutContext {
        robot,
        branch: b,
        spaces: spaces(orchard, robot, t),
        home: options.home.1,
        standard_retreat: orchard.planner.approach,
        max_retreat: orchard.planner.max_retreat,
        clear_slack: 0.0,
    }
}

/// Run `trials` trials of `methods` from `seed` on a prepared branch
/// (prepared by [`prepare_branch`] with the same orchard, robot and options:
/// its pose, and the measurements its trials share, are theirs).
pub fn run_trials(
    orchard: &Orchard,
    robot: &Robot,
    prepared: &PreparedBranch,
    methods: &[Method],
    trials: usize,
    seed: u64,
    options: &StudyOptions,
) -> BranchStudy {
    let ctx = context(orchard, robot, prepared.id, options);
    let trials = (0..trials as u64)
        .map(|k| match &prepared.pose.chosen {
            Some(eval) => run_methods(orchard, &ctx, eval, methods, seed + k, &prepared.insertions),
            None => methods
                .iter()
                .map(|&m| MethodOutcome::failed(m, MethodFailure::Unreachable, Spent::default()))
                .collect(),
        })
        .collect();
    BranchStudy {
        branch: prepared.id,
        target: ctx.branch.target,
        reachable: prepared.pose.chosen.is_some(),
        pose_mode: options.pose,
        pose: prepared.pose.clone(),
        pose_time_ms: prepared.pose_time_ms,
        trials,
    }
}

/// The approach whose pre-cut pose is `q`, turned by whole turns of its
/// joints when `q` is one of its pre-cut pose's other representatives (the
/// paper's RRT, which follows IK continuously, may arrive with a wrist
/// turned by 2π); `None` when the approach so turned leaves the joint
/// limits (the planners end at a pre-cut pose or one of its
/// representatives, so there is no other case).
pub(crate) fn approach_ending(
    approaches: &[Approach],
    q: &Joints,
    robot: &Robot,
) -> Option<Approach> {
    approaches
        .iter()
        .find(|a| displacement(&a.pre_cut(), q) < 1e-12)
        .cloned()
        .or_else(|| {
            approaches
                .iter()
                .find_map(|a| a.turned_to(q, &robot.limits))
        })
}

/// The sampled clearance along each insertion a branch's reports have
/// measured: its methods and trials end at a few pre-cut poses, each with
/// its one insertion, so each is measured once for all the branch's trials
/// (the study runs them one by one, on several threads). A path is looked
/// up by the bits of its configurations, so a value is the one the same
/// measurement would give again, whichever trial or thread measured it
/// first. A cache, not part of the branch's value: a clone starts empty,
/// and every two compare equal.
#[derive(Default)]
struct InsertionClearances(std::sync::Mutex<Vec<(Vec<Joints>, f64)>>);

impl InsertionClearances {
    /// [`ArmSpace::min_clearance_along`] of `insertion` in `space` (always
    /// the same cut space for one cache).
    fn along(&self, space: &ArmSpace, insertion: &[Joints]) -> f64 {
        let same = |p: &[Joints]| {
            p.len() == insertion.len()
                && p.iter()
                    .flatten()
                    .zip(insertion.iter().flatten())
                    .all(|(a, b)| a.to_bits() == b.to_bits())
        };
        let lock = || self.0.lock().unwrap_or_else(|e| e.into_inner());
        let known =
            |seen: &[(Vec<Joints>, f64)]| seen.iter().find(|(p, _)| same(p)).map(|(_, v)| *v);
        if let Some(v) = known(&lock()) {
            return v;
        }
        // Measured without the lock (another thread may measure the same
        // insertion meanwhile: the same value, kept once).
        let v = space.min_clearance_along(insertion);
        let mut seen = lock();
        if known(&seen).is_none() {
            seen.push((insertion.to_vec(), v));
        }
        v
    }
}

impl Clone for InsertionClearances {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl PartialEq for InsertionClearances {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for InsertionClearances {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("InsertionClearances")
    }
}

fn run_methods(
    orchard: &Orchard,
    ctx: &CutContext,
    eval: &PoseEval,
    methods: &[Method],
    seed: u64,
    insertions: &InsertionClearances,
) -> Vec<MethodOutcome> {
    let cfg = &orchard.planner;
    let sp = &ctx.spaces;
    let robot = ctx.robot;
    let home = ctx.home;
    let approaches = &eval.approaches;
    let goals: Vec<Joints> = approaches.iter().map(Approach::pre_cut).collect();
    let finish = |m: Method, to_pre_cut: Vec<Joints>, spent: Spent| -> MethodOutcome {
        let Some(a) = approach_ending(approaches, to_pre_cut.last().expect("a goal"), robot) else {
            return MethodOutcome::failed(m, MethodFailure::InsertionOutsideLimits(m), spent);
        };
        let pre_cut_index = to_pre_cut.len() - 1;
        let insertion = a.line.insertion(a.pre_cut_index());
        let mut path = to_pre_cut.clone();
        path.extend(insertion.iter().skip(1));
        let timing = time_path(&sp.cut, &path, orchard.dwell);
        // The clearances along the way to the pre-cut pose, to everything
        // and to the others (the clearance space's, which differs from the
        // approach's only in what it requires).
        let (approach_clearance, to_others) = sp.approach.min_clearances_along(&to_pre_cut);
        let min_clearance = approach_clearance.min(insertions.along(&sp.cut, &insertion));
        MethodOutcome {
            method: m,
            success: true,
            failure: None,
            pre_cut_index: Some(pre_cut_index),
            retreat: a.retreat(),
            optimize_start: None,
            path_length_mm: sp.cut.tcp_length(&path) * 1000.0,
            compute_time_ms: spent.ms,
            configurations: spent.configurations,
            move_time_s: timing.total,
            min_clearance_mm: min_clearance * 1000.0,
            clearance_to_others_mm: to_others * 1000.0,
            timing: Some(timing),
            path,
        }
    };
    let wants = |m: Method| methods.contains(&m);
    let mut out = Vec::new();
    // The paper's chain: RRT → node elimination (→ the optimiser's first start).
    let mut smoothed: Option<(Vec<Joints>, Spent)> = None;
    if wants(Method::Rrt) || wants(Method::Smooth) || wants(Method::Optimize) {
        let mut rng = rng_for(seed, Stream::ArmPaperChain);
        let term = cfg.termination();
        let meter = Meter::start();
        // The RRT follows IK continuously from home, so it aims at the
        // pre-cut pose of the approach on home's IK branch (the pose search
        // makes sure there is one that keeps the clearance, for a pose every
        // method can use); else at the first approach's.
        let aim = approaches
            .iter()
            .find(|a| Some(a.ik_branch) == eval.home_branch && a.line.clear.is_some())
            .or_else(|| {
                approaches
                    .iter()
                    .find(|a| Some(a.ik_branch) == eval.home_branch)
            })
            .unwrap_or(&approaches[0]);
        let pre_cut_tcp = robot.tcp_pose(&aim.pre_cut());
        let target = pre_cut_tcp.translation.vector;
        let settings = cfg.rrt(&sp.approach.tcp(&home), &target);
        // Each pre-cut pose met only where its insertion, turned alike,
        // stays within the joint limits.
        let goal_limits: Vec<_> = approaches
            .iter()
            .map(|a| a.representative_limits(&robot.limits))
            .collect();
        let found = rrt::solve_within(
            &sp.approach,
            &home,
            &pre_cut_tcp.rotation,
            &target,
            &goals,
            &goal_limits,
            &settings,
            &mut rng,
            &term,
        );
        let rrt_spent = meter.spent();
        match found {
            Err(e) => {
                for m in [Method::Rrt, Method::Smooth] {
                    if wants(m) {
                        out.push(MethodOutcome::failed(
                            m,
                            MethodFailure::Rrt(e.clone()),
                            rrt_spent,
                        ));
                    }
                }
            }
            Ok((r, measured)) => {
                if wants(Method::Rrt) {
                    out.push(finish(Method::Rrt, r.path, rrt_spent));
                }
                let meter = Meter::start();
                let res = node_elimination_measured(&sp.approach, &measured, &term);
                let smooth_spent = rrt_spent + meter.spent();
                match res {
                    Err(e) => {
                        if wants(Method::Smooth) {
                            out.push(MethodOutcome::failed(
                                Method::Smooth,
                                MethodFailure::Smooth(e),
                                smooth_spent,
                            ));
                        }
                    }
                    Ok(p) => {
                        if wants(Method::Smooth) {
                            out.push(finish(Method::Smooth, p.clone(), smooth_spent));
                        }
                        smoothed = Some((p, smooth_spent));
                    }
                }
            }
        }
    }
    if wants(Method::Optimize) {
        out.push(run_optimize(
            cfg,
            ctx,
            approaches,
            smoothed.as_ref(),
            seed,
            &finish,
        ));
    }
    if wants(Method::RrtConnect) {
        let mut rng = rng_for(seed, Stream::ArmRrtConnect);
        let term = cfg.termination();
        let meter = Meter::start();
        let res = connect(
            cfg.rrt_connect(),
            GoalSchedule::Race,
            &sp.approach,
            &home,
            &goals,
            &mut rng,
            &term,
        )
        .and_then(|r| cfg.shortcut.apply(&sp.approach, &r.path, &mut rng, &term));
        let spent = meter.spent();
        out.push(match res {
            Ok(path) => finish(Method::RrtConnect, path, spent),
            Err(e) => {
                MethodOutcome::failed(Method::RrtConnect, MethodFailure::RrtConnect(e), spent)
            }
        });
    }
    out.sort_by_key(|o| methods.iter().position(|m| *m == o.method));
    out
}

/// The share of RRT-Connect's budget the search towards the goal nearest
/// home alone may use when there are several goals (the all-goals search
/// beside it has the rest).
///
/// On the shipped orchard the nearest goal, when it is reached at all, is
/// reached within 366 iterations in 40 seeds (branch 8: median 150; 1, 2
/// and 4: at the first), and on branches 3, 9 and 11 it is never reached
/// (it lies beyond a shoulder flip). An eighth (500 of the default 4000)
/// keeps every nearest-goal path of those seeds.
pub const NEAREST_GOAL_SHARE: f64 = 0.125;

/// The random stream (of the caller's generator's seed) that the all-goals
/// search of [`connect`] draws from; the nearest-goal search draws from the
/// caller's generator itself.
pub const ALL_GOALS_STREAM: u64 = 1;

/// How [`connect`] shares RRT-Connect's budget between the goal nearest
/// home and all the goals, when there are several.
///
/// Both schedules run the same two searches (one towards the goal nearest
/// home alone, with [`NEAREST_GOAL_SHARE`] of the budget: a short route
/// when there is one, since a search grown towards all goals finds long,
/// winding routes to the others; one towards all of them with the rest,
/// for where the nearest goal cannot be reached); they differ in when the
/// second starts, and so in which goal a path ends at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GoalSchedule {
    /// Side by side, an iteration of each in turn, each with its own trees
    /// and random stream (the all-goals search draws from
    /// [`ALL_GOALS_STREAM`]); the first path found is the result, the
    /// nearest goal's in a round where both would find one. The all-goals
    /// search starts after the nearest-goal search's first iteration, so
    /// nothing more is spent where that iteration reaches it. A first path
    /// sooner where the nearest goal cannot be reached (branches 3, 9, 11
    /// of the shipped orchard), later where it is reached after a while
    /// (8): the `rrtconnect` method and the optimiser's restoration.
    Race,
    /// The nearest-goal search alone until it succeeds or its share is
    /// spent, then the all-goals search with fresh trees, from the same
    /// generator: the whole share is spent first where that goal cannot be
    /// reached. The tour's transits: over 20 seeds its move time is the same
    /// within its spread either way, and its legs from home (the one-by-one
    /// baseline's) fly a little quicker so.
    NearestFirst,
}

/// RRT-Connect from `home` to any of `goals`, as the study runs it (the
/// `rrtconnect` method, the optimiser's last resort and the tour's
/// transits), with the two searches of `schedule`. A single goal gets the
/// whole budget in one search. The statistics (and a failure's) count both
/// searches; `restarts` is 1 when [`GoalSchedule::NearestFirst`]'s second
/// search ran, else 0.
pub fn connect(
    settings: RrtConnectSettings,
    schedule: GoalSchedule,
    space: &ArmSpace,
    home: &Joints,
    goals: &[Joints],
    rng: &mut rand_chacha::ChaCha8Rng,
    term: &kinoplan_plan::Termination,
) -> Result<PlanResult<Joints>, PlanError> {
    let nearest = goals
        .iter()
        .min_by(|a, b| displacement(a, home).total_cmp(&displacement(b, home)))
        .copied()
        .ok_or(PlanError::InfeasibleGoal(
            kinoplan_plan::GoalFailure::NoValidGoal,
        ))?;
    if goals.len() == 1 {
        return rrtconnect::solve(space, home, goals, &settings, rng, term);
    }
    let first = RrtConnectSettings {
        max_iterations: (settings.max_iterations as f64 * NEAREST_GOAL_SHARE) as usize,
        ..settings.clone()
    };
    let rest = RrtConnectSettings {
        max_iterations: settings.max_iterations - first.max_iterations,
        ..settings.clone()
    };
    // A failure's budget is the whole budget, not the last search's share.
    let whole = |budget: Budget| match budget {
        Budget::Iterations(_) => Budget::Iterations(settings.max_iterations),
        other => other,
    };
    match schedule {
        GoalSchedule::Race => {
            race(space, home, nearest, goals, [first, rest], rng, term).map_err(|e| match e {
                PlanError::NoPath { budget, stats } => PlanError::NoPath {
                    budget: whole(budget),
                    stats,
                },
                e => e,
            })
        }
        GoalSchedule::NearestFirst => {
            let spent = match rrtconnect::solve(space, home, &[nearest], &first, rng, term) {
                Err(PlanError::NoPath { stats, .. }) => stats,
                done => return done,
            };
            let merge = |s: PlanStats| PlanStats {
                restarts: 1,
                ..add_stats(spent, s, term)
            };
            match rrtconnect::solve(space, home, goals, &rest, rng, term) {
                Ok(r) => Ok(PlanResult {
                    stats: merge(r.stats),
                    ..r
                }),
                Err(PlanError::NoPath { budget, stats }) => Err(PlanError::NoPath {
                    budget: whole(budget),
                    stats: merge(stats),
                }),
                Err(e) => Err(e),
            }
        }
    }
}

/// [`GoalSchedule::Race`]: the nearest-goal search (budget `first`, the
/// caller's generator) and the all-goals search (budget `rest`, the
/// generator's [`ALL_GOALS_STREAM`]), an iteration each in turn.
fn race(
    space: &ArmSpace,
    home: &Joints,
    nearest: Joints,
    goals: &[Joints],
    [first, rest]: [RrtConnectSettings; 2],
    rng: &mut rand_chacha::ChaCha8Rng,
    term: &kinoplan_plan::Termination,
) -> Result<PlanResult<Joints>, PlanError> {
    let mut all_rng = rng.clone();
    all_rng.set_stream(ALL_GOALS_STREAM);
    let mut near = Racer::new(rrtconnect::Search::new(space, home, &[nearest], &first)?);
    let mut all: Option<Racer> = None;
    loop {
        if let Some(r) = near.step(rng, term)? {
            return Ok(with_stats(r, &all, term));
        }
        if all.is_none() {
            all = Some(Racer::new(rrtconnect::Search::new(
                space, home, goals, &rest,
            )?));
        }
        let racer = all.as_mut().expect("made above");
        if let Some(r) = racer.step(&mut all_rng, term)? {
            return Ok(with_stats(r, &Some(near), term));
        }
        if let (Some(n), Some(a)) = (near.failed, racer.failed) {
            return Err(PlanError::NoPath {
                budget: a.0,
                stats: add_stats(n.1, a.1, term),
            });
        }
    }
}

/// One search of [`connect`]'s race and, once it has failed, its failure.
struct Racer<'s> {
    search: rrtconnect::Search<'s>,
    failed: Option<(Budget, PlanStats)>,
}

impl<'s> Racer<'s> {
    fn new(search: rrtconnect::Search<'s>) -> Self {
        Self {
            search,
            failed: None,
        }
    }

    /// One iteration, unless the search has failed: its path if it found
    /// one.
    fn step(
        &mut self,
        rng: &mut rand_chacha::ChaCha8Rng,
        term: &kinoplan_plan::Termination,
    ) -> Result<Option<PlanResult<Joints>>, PlanError> {
        if self.failed.is_some() {
            return Ok(None);
        }
        match self.search.step(rng, term) {
            Progress::Searching => Ok(None),
            Progress::Found(r) => Ok(Some(r)),
            Progress::Failed(PlanError::NoPath { budget, stats }) => {
                self.failed = Some((budget, stats));
                Ok(None)
            }
            Progress::Failed(e) => Err(e),
        }
    }

    fn stats(&self, term: &kinoplan_plan::Termination) -> PlanStats {
        self.search.stats_so_far(term)
    }
}

/// Two searches' statistics summed, timed now.
fn add_stats(a: PlanStats, b: PlanStats, term: &kinoplan_plan::Termination) -> PlanStats {
    PlanStats {
        iterations: a.iterations + b.iterations,
        nodes: a.nodes + b.nodes,
        restarts: 0,
        elapsed: term.elapsed(),
    }
}

/// The winner's result with the other search's work added (if it ran).
fn with_stats(
    r: PlanResult<Joints>,
    other: &Option<Racer>,
    term: &kinoplan_plan::Termination,
) -> PlanResult<Joints> {
    let other = other.as_ref().map(|o| o.stats(term)).unwrap_or_default();
    PlanResult {
        stats: add_stats(r.stats, other, term),
        ..r
    }
}

/// The optimiser: a path home → the clear pre-cut pose with the 60 mm
/// clearance along every motion, from the first start that optimises to a
/// proved-valid path (the smoothed RRT path, the straight motion, or an
/// RRT-Connect path planned with the clearance).
fn run_optimize(
    cfg: &crate::orchard::PlannerConfig,
    ctx: &CutContext,
    approaches: &[Approach],
    smoothed: Option<&(Vec<Joints>, Spent)>,
    seed: u64,
    finish: &dyn Fn(Method, Vec<Joints>, Spent) -> MethodOutcome,
) -> MethodOutcome {
    let sp = &ctx.spaces;
    let home = ctx.home;
    let term = cfg.termination();
    let t = Meter::start();
    let base = smoothed.map_or(Spent::default(), |s| s.1);
    let fail = |b: OptimizeBlock, t: &Meter| {
        MethodOutcome::failed(
            Method::Optimize,
            MethodFailure::Optimize(b),
            base + t.spent(),
        )
    };
    let clear_goals: Vec<Joints> = approaches
        .iter()
        .filter_map(Approach::clear_pre_cut)
        .collect();
    if clear_goals.is_empty() {
        let (best, at) = approaches
            .iter()
            .map(|a| a.line.best_clearance(&sp.clear))
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .expect("reachable branches have approaches");
        return fail(
            OptimizeBlock::NoClearPreCut {
                required_mm: cfg.clearance * 1000.0,
                best_mm: best * 1000.0,
                at_mm: at * 1000.0,
            },
            &t,
        );
    }
    if let Some(b) = sp.clear.blocker(&home) {
        return fail(OptimizeBlock::Home(b), &t);
    }
    let settings = cfg.optimize();
    // Starts, in order: the smoothed RRT path (the paper's chain), and the
    // straight motion to the nearest clear pre-cut pose.
    let mut starts: Vec<(OptimizeStart, Vec<Joints>)> = Vec::new();
    if let Some((p, _)) = smoothed {
        starts.push((OptimizeStart::Smoothed, p.clone()));
    }
    let nearest = *clear_goals
        .iter()
        .min_by(|a, b| displacement(a, &home).total_cmp(&displacement(b, &home)))
        .expect("non-empty");
    starts.push((OptimizeStart::Straight, vec![home, nearest]));
    let mut first_failure = None;
    for (start, initial) in starts {
        // Only from a collision-free start: COBYLA pushes a path out to the
        // clearance and shortens it well, but does not find a way around an
        // obstacle it goes through.
        if !sp.approach.path_is_valid(&initial) {
            let short_by = -sp.clear.min_slack_along(&initial);
            first_failure.get_or_insert(OptimizeFailure::ClearanceUnmet {
                motion: 0,
                clearance_mm: (cfg.clearance - short_by) * 1000.0,
                required_mm: cfg.clearance * 1000.0,
            });
            continue;
        }
        // When the proof finds a motion short of the clearance between the
        // constrained samples, once more with denser samples and a larger aim.
        let r = optimize(&sp.clear, &initial, &settings, &term).or_else(|e| match e {
            OptimizeFailure::ClearanceUnmet { .. } => {
                optimize(&sp.clear, &initial, &settings.stricter(), &term).map_err(|_| e)
            }
            e => Err(e),
        });
        match r {
            Ok(o) => {
                let mut m = finish(Method::Optimize, o.path, base + t.spent());
                m.optimize_start = Some(start);
                return m;
            }
            Err(e @ OptimizeFailure::Budget(_)) => return fail(OptimizeBlock::Failed(e), &t),
            Err(e) => {
                first_failure.get_or_insert(e);
            }
        }
    }
    // Feasibility restoration: RRT-Connect with the clearance, shortcut; its
    // path is valid, so the optimisation can only shorten it.
    let mut rng = rng_for(seed, Stream::ArmOptimize);
    let planned = connect(
        RrtConnectSettings {
            max_iterations: cfg.optimize_connect_iterations,
            ..cfg.rrt_connect()
        },
        GoalSchedule::Race,
        &sp.clear,
        &home,
        &clear_goals,
        &mut rng,
        &term,
    )
    .and_then(|r| cfg.shortcut.apply(&sp.clear, &r.path, &mut rng, &term));
    let path = match planned {
        Ok(p) => p,
        Err(connect) => {
            return fail(
                OptimizeBlock::NoStart {
                    first: first_failure.expect("a start was tried"),
                    connect,
                },
                &t,
            );
        }
    };
    // The same motions through more waypoints, where that brings every
    // joint step within the optimiser's bound: a start that meets every
    // constraint (the shortcut path's long motions would not).
    let dense = densify(&path, settings.max_joint_step);
    let start = if dense.len() <= MAX_WAYPOINTS + 2 {
        &dense
    } else {
        &path
    };
    let r = optimize(&sp.clear, start, &settings, &term);
    let optimized = match r {
        Ok(o) if sp.clear.tcp_length(&o.path) < sp.clear.tcp_length(&path) => o.path,
        Err(e @ OptimizeFailure::Budget(_)) => return fail(OptimizeBlock::Failed(e), &t),
        _ => path,
    };
    let mut m = finish(Method::Optimize, optimized, base + t.spent());
    m.optimize_start = Some(OptimizeStart::Connect);
    m
}
