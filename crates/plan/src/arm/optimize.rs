//! Path-length optimisation under a clearance constraint along the whole
//! motion: the pruning paper's fmincon step. Two solvers ([`Solver`]): a
//! trust-region SQP (the default; fmincon is an SQP / interior-point method)
//! and COBYLA (Powell's constrained optimisation by linear approximations,
//! the `cobyla` crate's port of NLopt's), kept for comparison.
//!
//! The path runs from a fixed start (home) to a fixed end (the pre-cut pose)
//! through `waypoints` free interior configurations, joined by straight
//! joint-space motions. Variables: the interior configurations (6 each,
//! within the joint limits). Objective: the length of the TCP curve, as the
//! polyline through the TCP at the waypoints and at the sampled points of
//! every motion. Constraints: at `samples` evenly spaced interior points of
//! every motion, and at every waypoint, the validity slack of the space (its
//! `clearance` — the paper's 60 mm — from the obstacles other than the
//! branch being cut, its margin from that branch and between the arm's own
//! parts) is at least `aim` (tapering to 0 along the last motion, as the end
//! pose may just keep the clearance); no joint moves more than
//! `max_joint_step` between consecutive waypoints.
//!
//! The SQP (`sqp_solve`) models the length to second order (its
//! Gauss–Newton Hessian through the analytic TCP Jacobians), linearises the
//! constraints (the clearance by the gradient of the one distance that
//! sets it, from its nearest points or by forward differences, kept as a
//! bundle of linearisations per sample since the clearance is a minimum of
//! many distances), and takes steps of the
//! quadratic program solved by [`crate::qp`] within a trust region, judged
//! by an exact ℓ∞ penalty, until the model promises less than
//! [`OptimizeSettings::tolerance`].
//!
//! The solver's iterate is not trusted: every evaluation whose samples all
//! meet the constraint is remembered, and the result is the shortest of
//! those (and of the solver's final point) that the motion validator then
//! *proves* valid along every motion, by bisection on the motion bound
//! ([`ArmSpace::path_is_valid`]). So the clearance holds along the whole
//! path, not only where it was sampled. When nothing evaluated is proved
//! valid the failure says which motion fell short, and by how much.
//!
//! The caller's [`Termination`] is polled at every SQP iteration and every
//! COBYLA evaluation; when it expires the solver is abandoned at once (the
//! `cobyla` crate has no stop callback, so the evaluation unwinds out of it
//! with a private payload, without the panic hook) and the failure reports
//! the time limit.

use std::cell::RefCell;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};

use cobyla::{Func, RhoBeg, StopTols, minimize};
use kinoplan_ur5::Joints;
use kinoplan_ur5::ik::displacement;

use crate::arm::space::SlackTerm;
use crate::arm::{ArmSpace, lerp};
use crate::{Budget, Termination};
use kinoplan_geom::Vec3;

/// Settings of [`optimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeSettings {
    /// Interior waypoints, at least (more when the initial path has more,
    /// up to [`MAX_WAYPOINTS`]).
    pub waypoints: usize,
    /// Sampled interior points per motion where the constraint is imposed.
    pub samples: usize,
    /// The constraint asks for this much slack above the space's
    /// requirement at the samples, m (the proof afterwards asks for none).
    pub aim: f64,
    /// The evaluation budget: COBYLA's evaluations, or the SQP's (its trial
    /// points, and its gradients as the certificates they compute over one
    /// evaluation's).
    pub max_evals: usize,
    /// Largest change of any joint between consecutive waypoints, rad.
    pub max_joint_step: f64,
    /// The solver.
    pub solver: Solver,
    /// The SQP stops when its model promises to shorten the path by less
    /// than this, m (COBYLA keeps its own tolerances).
    pub tolerance: f64,
}

/// The solver [`optimize`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Solver {
    /// COBYLA (Powell's derivative-free linear approximations, the `cobyla`
    /// crate): the first solver, kept for comparison.
    Cobyla,
    /// A trust-region SQP with an exact penalty, forward-difference
    /// gradients and a Gauss–Newton model of the length (see `sqp_solve`):
    /// the paper's fmincon is an SQP / interior-point method.
    Sqp,
}

impl Solver {
    /// The solver's name in scene files and documents.
    pub fn name(self) -> &'static str {
        match self {
            Self::Cobyla => "cobyla",
            Self::Sqp => "sqp",
        }
    }

    /// The solver called `s`, if any.
    pub fn from_name(s: &str) -> Option<Self> {
        [Self::Sqp, Self::Cobyla]
            .into_iter()
            .find(|v| v.name() == s)
    }
}

impl OptimizeSettings {
    /// The same with twice the samples per motion and four times the aim:
    /// a second attempt when the proof of a result finds a motion short of
    /// the clearance between the samples.
    pub fn stricter(&self) -> Self {
        Self {
            samples: self.samples * 2,
            aim: self.aim * 4.0,
            ..self.clone()
        }
    }
}

impl Default for OptimizeSettings {
    fn default() -> Self {
        Self {
            waypoints: 3,
            samples: 8,
            aim: 0.002,
            max_evals: 1500,
            max_joint_step: 0.6,
            solver: Solver::Sqp,
            tolerance: 1e-4,
        }
    }
}

/// Why optimisation produced no path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptimizeFailure {
    /// The clearance constraint could not be met: no evaluated path was
    /// proved valid. The best sample of the shortest candidate is reported.
    #[error(
        "the {required_mm:.0} mm clearance cannot be met: motion {motion} keeps {clearance_mm:.1} mm at best"
    )]
    ClearanceUnmet {
        /// The motion (0 = from the start) where the clearance falls short.
        motion: usize,
        /// The clearance reached there, mm (to the obstacles other than the
        /// branch being cut).
        clearance_mm: f64,
        /// Required, mm.
        required_mm: f64,
    },
    /// COBYLA failed outright.
    #[error("COBYLA failed: {0:?}")]
    Solver(SolverFailure),
    /// A budget (the time limit) ran out.
    #[error("{0}")]
    Budget(Budget),
}

/// How COBYLA failed (its own status, by name).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverFailure {
    /// Generic failure.
    Failure,
    /// Invalid arguments.
    InvalidArgs,
    /// Out of memory.
    OutOfMemory,
    /// Stopped by request.
    ForcedStop,
    /// Any other status.
    UnexpectedError,
}

/// An optimised path.
#[derive(Debug, Clone, PartialEq)]
pub struct Optimized {
    /// start → waypoints → end, every motion proved valid.
    pub path: Vec<Joints>,
    /// Evaluations used (the SQP counts its gradients as the certificates
    /// they compute over one evaluation's, see [`OptimizeSettings::max_evals`]).
    pub evaluations: usize,
    /// The objective: the TCP polyline through the waypoints and the
    /// sampled points, m.
    pub polyline_length: f64,
    /// Smallest sampled clearance to the obstacles other than the branch
    /// being cut along the path, m.
    pub min_sampled_clearance: f64,
}

/// The most free waypoints [`optimize`] takes from an initial path.
pub const MAX_WAYPOINTS: usize = 8;

/// The unwinding payload that abandons COBYLA when the time limit expires.
struct Expired;

/// `n` configurations spread evenly (by joint-space arc length) strictly
/// inside `path`.
pub(crate) fn resample(path: &[Joints], n: usize) -> Vec<Joints> {
    let lengths: Vec<f64> = path
        .windows(2)
        .map(|w| displacement(&w[0], &w[1]))
        .collect();
    let total: f64 = lengths.iter().sum();
    (1..=n)
        .map(|k| {
            let mut s = total * k as f64 / (n + 1) as f64;
            for (i, &l) in lengths.iter().enumerate() {
                if s <= l || i + 1 == lengths.len() {
                    return lerp(
                        &path[i],
                        &path[i + 1],
                        if l > 0.0 { (s / l).min(1.0) } else { 0.0 },
                    );
                }
                s -= l;
            }
            path[path.len() - 1]
        })
        .collect()
}

/// What one evaluation found: the objective and every constraint value.
#[derive(Debug, Clone)]
struct Evaluation {
    x: Vec<f64>,
    objective: f64,
    constraints: Vec<f64>,
    /// The TCP at every point of [`Problem::points`].
    tcp: Vec<Vec3>,
    /// The term that sets each clearance constraint (in the order of
    /// `constraints`), where one does.
    terms: Vec<Option<SlackTerm>>,
}

impl Evaluation {
    fn feasible(&self) -> bool {
        self.constraints.iter().all(|&c| c >= 0.0)
    }
}

/// Clearance values above this much slack are not told apart (m): the
/// constraint only needs to know that a sample is well clear.
const CAP: f64 = 0.05;

/// The loops over a path's samples (evaluating it, its length model,
/// linearising, the final proof's sampled clearance) ask the termination
/// once per this many samples (about a millisecond of certificates). At the
/// scene file's largest counts (100 waypoints × 1 000 samples) a 1 s limit
/// then ends the method at 1.00–1.05 s (`planarm prune` with those counts
/// and `time_limit_s = 1`; 1.29 s when only the solver's steps asked): what
/// is left between two questions is building the program's rows.
const TERM_EVERY: usize = 256;

/// Has `term` expired, asked at the `k`-th sample (0-based) of such a loop:
/// once every [`TERM_EVERY`] samples, the first time at sample
/// `TERM_EVERY − 1`.
fn expired_at(term: &Termination, k: usize) -> bool {
    k % TERM_EVERY == TERM_EVERY - 1 && term.expired()
}

/// The optimiser's failure when `term` has expired.
fn out_of_time(term: &Termination) -> OptimizeFailure {
    OptimizeFailure::Budget(term.budget())
}

/// The optimisation problem both solvers see: variables, objective and
/// constraints (see the module documentation).
struct Problem<'a> {
    space: &'a ArmSpace<'a>,
    settings: &'a OptimizeSettings,
    start: Joints,
    end: Joints,
    /// Free waypoints.
    n: usize,
    /// Constrained samples per motion.
    ns: usize,
}

/// A point of the objective's TCP polyline: its configuration, how it
/// depends on the variables (up to two waypoints, by index and weight) and
/// its constraint's index in [`Evaluation::constraints`], if it has one.
struct Point {
    q: Joints,
    blocks: [Option<(usize, f64)>; 2],
    constraint: Option<usize>,
    aim: f64,
}

impl Problem<'_> {
    /// Configuration `k` of the path (0 = the start, n + 1 = the end).
    fn config(&self, x: &[f64], k: usize) -> Joints {
        if k == 0 {
            self.start
        } else if k == self.n + 1 {
            self.end
        } else {
            std::array::from_fn(|j| x[6 * (k - 1) + j])
        }
    }

    fn unpack(&self, x: &[f64]) -> Vec<Joints> {
        (0..=self.n + 1).map(|k| self.config(x, k)).collect()
    }

    /// The aim at sample `s` of motion `i`: it tapers to nothing along the
    /// last motion, towards the fixed end (a pre-cut pose that may just keep
    /// the clearance).
    fn aim(&self, i: usize, s: f64) -> f64 {
        if i == self.n {
            self.settings.aim * (1.0 - s)
        } else {
            self.settings.aim
        }
    }

    /// The objective and every constraint at `x`: the TCP polyline through
    /// [`Problem::points`], their constraints in order, then per motion the
    /// joint-step bound. `None` when `term` expires first (asked every
    /// [`TERM_EVERY`] certificates: at the scene file's largest counts one
    /// evaluation is ~10⁵ of them, ~0.2 s).
    fn evaluate(&self, x: &[f64], term: &Termination) -> Option<Evaluation> {
        let space = self.space;
        let points = self.points(x);
        let tcp: Vec<Vec3> = points.iter().map(|p| space.tcp(&p.q)).collect();
        let objective = tcp.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        let steps = self.unpack(x);
        let mut values: Vec<f64> = Vec::with_capacity(points.len());
        let mut terms: Vec<Option<SlackTerm>> = Vec::with_capacity(points.len());
        for p in points.iter().filter(|p| p.constraint.is_some()) {
            if expired_at(term, values.len()) {
                return None;
            }
            let (v, t) = space.certificate_term(&p.q, CAP);
            values.push(v - p.aim);
            terms.push(t);
        }
        let constraints = values
            .into_iter()
            .chain(steps.windows(2).map(|w| {
                self.settings.max_joint_step
                    - (0..6)
                        .map(|j| (w[1][j] - w[0][j]).abs())
                        .fold(0.0, f64::max)
            }))
            .collect();
        Some(Evaluation {
            x: x.to_vec(),
            objective,
            constraints,
            tcp,
            terms,
        })
    }

    /// The objective's polyline points at `x`, in order: the start, then per
    /// motion its `ns` interior samples and its end. Every sample and every
    /// waypoint has a constraint (indices in order); the fixed ends need
    /// none.
    fn points(&self, x: &[f64]) -> Vec<Point> {
        let (n, ns) = (self.n, self.ns);
        let p = self.unpack(x);
        let block = |k: usize, w: f64| (1..=n).contains(&k).then(|| (k - 1, w));
        let mut out = Vec::with_capacity((n + 1) * (ns + 1) + 1);
        out.push(Point {
            q: p[0],
            blocks: [None, None],
            constraint: None,
            aim: 0.0,
        });
        let mut c = 0;
        for (i, w) in p.windows(2).enumerate() {
            for k in 1..=ns {
                let s = k as f64 / (ns + 1) as f64;
                out.push(Point {
                    q: lerp(&w[0], &w[1], s),
                    blocks: [block(i, 1.0 - s), block(i + 1, s)],
                    constraint: Some(c),
                    aim: self.aim(i, s),
                });
                c += 1;
            }
            out.push(Point {
                q: w[1],
                blocks: [block(i + 1, 1.0), None],
                constraint: (i < n).then_some(c),
                aim: self.settings.aim,
            });
            if i < n {
                c += 1;
            }
        }
        out
    }
}

/// Minimise the TCP length of a path from `initial[0]` to the last
/// configuration of `initial` through `settings.waypoints` interior
/// configurations, every motion proved valid in `space`; `initial` (any
/// path between the two, valid or not) gives the initial values. See the
/// module documentation.
pub fn optimize(
    space: &ArmSpace,
    initial: &[Joints],
    settings: &OptimizeSettings,
    term: &Termination,
) -> Result<Optimized, OptimizeFailure> {
    let start = initial[0];
    let end = initial[initial.len() - 1];
    // As many free waypoints as the initial path has interior ones (so that
    // it is represented exactly), at least `waypoints`, at most
    // [`MAX_WAYPOINTS`] (then resampled).
    let inner = initial.len().saturating_sub(2);
    let n = settings
        .waypoints
        .max(inner)
        .min(MAX_WAYPOINTS.max(settings.waypoints));
    let ns = settings.samples.max(1);
    let interior = if inner == n {
        initial[1..initial.len() - 1].to_vec()
    } else {
        resample(initial, n)
    };
    let x0: Vec<f64> = interior.iter().flatten().copied().collect();
    let problem = Problem {
        space,
        settings,
        start,
        end,
        n,
        ns,
    };
    // The few shortest feasible evaluations, whichever solver made them.
    let mut feasible: Vec<Evaluation> = Vec::new();
    let mut keep = |e: &Evaluation| {
        if e.feasible() {
            feasible.push(e.clone());
            feasible.sort_by(|a, b| a.objective.total_cmp(&b.objective));
            feasible.truncate(8);
        }
    };
    let (final_x, evaluations) = match settings.solver {
        Solver::Cobyla => cobyla_solve(&problem, &x0, term, &mut keep)?,
        Solver::Sqp => sqp_solve(&problem, &x0, term, &mut keep)?,
    };
    // Candidates, shortest first: the solver's final point and the shortest
    // feasible evaluations; the first the validator proves valid wins.
    let mut candidates = feasible;
    let fin = problem
        .evaluate(&final_x, term)
        .ok_or_else(|| out_of_time(term))?;
    candidates.push(fin.clone());
    candidates.sort_by(|a, b| a.objective.total_cmp(&b.objective));
    // The smallest clearance to the other obstacles over the samples of
    // each motion, in order (`None` once `term` has expired).
    let sampled = |path: &[Joints]| -> Option<Vec<f64>> {
        let mut measured = 0usize;
        path.windows(2)
            .map(|w| {
                let mut worst = f64::INFINITY;
                for k in 0..=ns + 1 {
                    if expired_at(term, measured) {
                        return None;
                    }
                    measured += 1;
                    let q = lerp(&w[0], &w[1], k as f64 / (ns + 1) as f64);
                    worst = worst.min(space.clearance_to_others(&q, f64::INFINITY));
                }
                Some(worst)
            })
            .collect()
    };
    for c in &candidates {
        if term.expired() {
            return Err(out_of_time(term));
        }
        let path = problem.unpack(&c.x);
        if path.iter().all(|q| space.robot.within_limits(q)) && space.path_is_valid(&path) {
            let min_sampled_clearance = sampled(&path)
                .ok_or_else(|| out_of_time(term))?
                .into_iter()
                .fold(f64::INFINITY, f64::min);
            return Ok(Optimized {
                path,
                evaluations,
                polyline_length: c.objective,
                min_sampled_clearance,
            });
        }
    }
    // Nothing proved valid: where the solver's final path falls shortest.
    let path = problem.unpack(&fin.x);
    let (motion, clearance) = sampled(&path)
        .ok_or_else(|| out_of_time(term))?
        .into_iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("a motion");
    Err(OptimizeFailure::ClearanceUnmet {
        motion,
        clearance_mm: clearance * 1000.0,
        required_mm: space.clearance * 1000.0,
    })
}

/// COBYLA from `x0`: its final point and the evaluations used; `keep` sees
/// every evaluation.
fn cobyla_solve(
    problem: &Problem,
    x0: &[f64],
    term: &Termination,
    keep: &mut dyn FnMut(&Evaluation),
) -> Result<(Vec<f64>, usize), OptimizeFailure> {
    let limits = &problem.space.robot.limits;
    let bounds: Vec<(f64, f64)> = (0..x0.len()).map(|k| limits[k % 6]).collect();
    let m = problem
        .evaluate(x0, term)
        .ok_or_else(|| out_of_time(term))?
        .constraints
        .len();
    // COBYLA asks for the objective, then every constraint, at the same x:
    // evaluate once, serve the constraints from the cache.
    let last: RefCell<Option<Evaluation>> = RefCell::new(None);
    let keep = RefCell::new(keep);
    let evals = std::cell::Cell::new(0usize);
    // The cached evaluation at `x` (evaluated first when `x` is new), read
    // by `read` without copying it.
    let at = |x: &[f64], read: &mut dyn FnMut(&Evaluation)| {
        let mut cache = last.borrow_mut();
        if !cache.as_ref().is_some_and(|e| e.x.as_slice() == x) {
            let e = problem.evaluate(x, term);
            *cache = Some(e.unwrap_or_else(|| resume_unwind(Box::new(Expired))));
        }
        read(cache.as_ref().expect("evaluated"));
    };
    let objective = |x: &[f64], _: &mut ()| -> f64 {
        if term.expired() {
            resume_unwind(Box::new(Expired));
        }
        evals.set(evals.get() + 1);
        let mut objective = 0.0;
        at(x, &mut |e| {
            objective = e.objective;
            (keep.borrow_mut())(e);
        });
        objective
    };
    let constraint_fns: Vec<Box<dyn Func<()> + '_>> = (0..m)
        .map(|j| {
            Box::new(move |x: &[f64], _: &mut ()| {
                let mut c = 0.0;
                at(x, &mut |e| c = e.constraints[j]);
                c
            }) as Box<dyn Func<()>>
        })
        .collect();
    let cons: Vec<&dyn Func<()>> = constraint_fns.iter().map(|c| c.as_ref()).collect();
    // Stop when an iteration gains less than 0.1 mm (or 1e-6 relative).
    let stop = StopTols {
        ftol_rel: 1e-6,
        ftol_abs: 1e-4,
        ..StopTols::default()
    };
    let run = catch_unwind(AssertUnwindSafe(|| {
        minimize(
            objective,
            x0,
            &bounds,
            &cons,
            (),
            problem.settings.max_evals,
            RhoBeg::All(0.03),
            Some(stop),
        )
    }));
    match run {
        Err(payload) if payload.is::<Expired>() => Err(out_of_time(term)),
        Err(payload) => resume_unwind(payload),
        Ok(Ok((_, x, _))) => Ok((x, evals.get())),
        Ok(Err((cobyla::FailStatus::RoundoffLimited, x, _))) => Ok((x, evals.get())),
        Ok(Err((status, _, _))) => Err(OptimizeFailure::Solver(match status {
            cobyla::FailStatus::Failure => SolverFailure::Failure,
            cobyla::FailStatus::InvalidArgs => SolverFailure::InvalidArgs,
            cobyla::FailStatus::OutOfMemory => SolverFailure::OutOfMemory,
            cobyla::FailStatus::ForcedStop => SolverFailure::ForcedStop,
            _ => SolverFailure::UnexpectedError,
        })),
    }
}

/// Forward-difference step of the clearance gradients, rad (the exact
/// distances are accurate to 1e-10 m, so the gradients to ~1e-4).
const FD_CLEARANCE: f64 = 1e-6;
/// The cap of the forward differences' certificates above the value they
/// differ from, m (see [`linearise`]).
const FD_CAP: f64 = 1e-3;
/// The SQP's first trust-region radius (largest joint change per step), rad.
const SQP_RADIUS: f64 = 0.05;
/// Its largest trust-region radius, rad.
const SQP_MAX_RADIUS: f64 = 0.5;
/// Linearisations kept per sample (the newest), see [`Cut`].
const CUTS_PER_POINT: usize = 4;
/// A linearisation is dropped when its sample has moved this far from
/// where it was taken, rad.
const CUT_REACH: f64 = 0.2;

/// The violation of an evaluation: the largest shortfall of a constraint.
fn violation(e: &Evaluation) -> f64 {
    e.constraints.iter().fold(0.0, |v: f64, &c| v.max(-c))
}

/// A linearisation of a sample's clearance constraint, taken at the
/// sample's configuration `at`: c(q) ≈ value + gradᵀ(q − at).
///
/// The clearance is the smallest of many distances (every part against
/// every obstacle, every self-collision pair), smooth each but not their
/// minimum: one gradient describes only the distance that is smallest where
/// it was taken. Where a step makes another one the smallest, the sample is
/// linearised again there, and both linearisations constrain the next steps
/// (a cutting-plane bundle): together they model the minimum.
#[derive(Debug, Clone)]
struct Cut {
    point: usize,
    at: Joints,
    value: f64,
    grad: [f64; 6],
}

/// The SQP's model at a point: the length's regularised Gauss–Newton
/// Hessian (row-major), its gradient, and the polyline points.
struct Model {
    hessian: Vec<f64>,
    gradient: Vec<f64>,
    points: Vec<Point>,
}

/// A trust-region SQP from `x0` with an exact ℓ∞ penalty (Fletcher's Sℓ∞QP):
/// its final point and the evaluations used (a sample's gradient counts as
/// six, its forward differences, whether or not its nearest points gave it
/// instead: the budget is the same number of iterations either way); `keep`
/// sees every evaluation.
///
/// Each iteration models the length by its Gauss–Newton Hessian through the
/// TCP Jacobians (each polyline piece's |v| has Hessian (I − ûûᵀ)/|v|) and
/// its gradient, linearises the clearance at every sample below the cap
/// ([`linearise`], with the bundle of [`Cut`]) and the joint steps
/// (exactly), and solves the quadratic program for the step (d, ζ)
/// minimising the model of length + μ·(largest violation), ζ the elastic
/// violation, within a box trust region and the joint limits
/// ([`crate::qp`]). The step is taken when the merit function falls by at
/// least a tenth of what the model promised.
fn sqp_solve(
    problem: &Problem,
    x0: &[f64],
    term: &Termination,
    keep: &mut dyn FnMut(&Evaluation),
) -> Result<(Vec<f64>, usize), OptimizeFailure> {
    use crate::qp::{Inequality, QpError, solve_until};
    let space = problem.space;
    let nv = x0.len();
    if nv == 0 {
        return Ok((Vec::new(), 0));
    }
    let limits = &space.robot.limits;
    let step = problem.settings.max_joint_step;
    let nz = nv + 1;
    let mut mu = 100.0;
    let mut x = x0.to_vec();
    let mut e = problem
        .evaluate(&x, term)
        .ok_or_else(|| out_of_time(term))?;
    keep(&e);
    // Certificates computed, in units of one evaluation's.
    let per_eval = e.constraints.len().max(1);
    let mut certificates = per_eval;
    let mut radius = SQP_RADIUS;
    let mut model: Option<Model> = None;
    let mut cuts: Vec<Cut> = Vec::new();
    while certificates / per_eval < problem.settings.max_evals {
        if term.expired() {
            return Err(out_of_time(term));
        }
        let phi = e.objective + mu * violation(&e);
        if model.is_none() {
            let m = sqp_model(problem, &x, &e.tcp, term).ok_or_else(|| out_of_time(term))?;
            // The samples' own linearisations at x.
            for (t, p) in m.points.iter().enumerate() {
                if expired_at(term, t) {
                    return Err(out_of_time(term));
                }
                if let Some(ci) = p.constraint {
                    let value = e.constraints[ci] + p.aim;
                    if value < CAP {
                        cuts.push(linearise(space, t, p, e.constraints[ci], e.terms[ci]));
                        certificates += 6;
                    }
                }
            }
            // The bundle: the newest few per sample, near where it is now.
            let mut seen = vec![0usize; m.points.len()];
            let mut kept: Vec<Cut> = Vec::new();
            for c in cuts.drain(..).rev() {
                let q = &m.points[c.point].q;
                let far = (0..6).any(|j| (q[j] - c.at[j]).abs() > CUT_REACH);
                if !far && seen[c.point] < CUTS_PER_POINT {
                    seen[c.point] += 1;
                    kept.push(c);
                }
            }
            kept.reverse();
            cuts = kept;
            model = Some(m);
        }
        let m = model.as_ref().expect("built");
        // The program in (d, ζ): G = [B 0; 0 1], a = [∇f, μ].
        let mut gq = vec![0.0; nz * nz];
        for i in 0..nv {
            gq[i * nz..i * nz + nv].copy_from_slice(&m.hessian[i * nv..(i + 1) * nv]);
        }
        gq[nz * nz - 1] = 1.0;
        let mut a = m.gradient.clone();
        a.push(mu);
        let cut_rows: Vec<Inequality> = cuts
            .iter()
            .map(|c| {
                let p = &m.points[c.point];
                let mut blocks: Vec<(usize, f64)> = p.blocks.iter().flatten().copied().collect();
                blocks.sort_by_key(|b| b.0);
                // Six per block and ζ's, allocated once.
                let mut terms: Vec<(usize, f64)> = Vec::with_capacity(6 * blocks.len() + 1);
                terms.extend(
                    blocks
                        .iter()
                        .flat_map(|&(b, w)| (0..6).map(move |j| (6 * b + j, w * c.grad[j]))),
                );
                terms.push((nv, 1.0));
                let here = c.value + (0..6).map(|j| c.grad[j] * (p.q[j] - c.at[j])).sum::<f64>();
                Inequality {
                    terms,
                    bound: -here,
                }
            })
            .collect();
        // A cut the trust region implies (its sample's linearisation cannot
        // fall below 0 within it: here − radius·‖normal‖₁ > 0) is left out:
        // the same program, fewer rows for the solver to visit.
        let mut cons: Vec<Inequality> = cut_rows
            .iter()
            .filter(|row| !implied_within(row, nv, radius))
            .cloned()
            .collect();
        let n_cuts = cons.len();
        let single = |i: usize, sign: f64, bound: f64| Inequality {
            terms: vec![(i, sign)],
            bound,
        };
        cons.push(single(nv, 1.0, 0.0));
        for i in 0..nv {
            let (lo, hi) = limits[i % 6];
            cons.push(single(i, 1.0, (-radius).max(lo - x[i])));
            cons.push(single(i, -1.0, -radius.min(hi - x[i])));
        }
        // Joint steps: |Δw + Δd| ≤ step for every motion and joint, where
        // the trust region does not already imply it (each end moves at
        // most `radius`).
        let p = problem.unpack(&x);
        for (k, w) in p.windows(2).enumerate() {
            for (j, (after, before)) in w[1].iter().zip(&w[0]).enumerate() {
                let dw = after - before;
                if dw.abs() + 2.0 * radius <= step {
                    continue;
                }
                let mut up = Vec::with_capacity(3);
                if k >= 1 {
                    up.push((6 * (k - 1) + j, -1.0));
                }
                if k < problem.n {
                    up.push((6 * k + j, 1.0));
                }
                let mut down: Vec<(usize, f64)> = up.iter().map(|&(i, v)| (i, -v)).collect();
                up.push((nv, 1.0));
                down.push((nv, 1.0));
                cons.push(Inequality {
                    terms: up,
                    bound: -step - dw,
                });
                cons.push(Inequality {
                    terms: down,
                    bound: dw - step,
                });
            }
        }
        let sol = match solve_until(&gq, &a, &cons, &|| term.expired()) {
            Ok(s) => s,
            Err(QpError::Stopped) => return Err(out_of_time(term)),
            Err(_) => {
                radius *= 0.25;
                if radius < 1e-7 {
                    break;
                }
                continue;
            }
        };
        let d = &sol.x[..nv];
        let zeta = sol.x[nv].max(0.0);
        let quad: f64 = (0..nv)
            .map(|i| d[i] * (0..nv).map(|k| m.hessian[i * nv + k] * d[k]).sum::<f64>())
            .sum();
        let lin_f: f64 = m.gradient.iter().zip(d).map(|(a, b)| a * b).sum();
        let predicted = phi - (e.objective + lin_f + 0.5 * quad + mu * zeta);
        let lagrange: f64 = sol.multipliers[..n_cuts].iter().sum();
        if zeta <= 1e-12 && lagrange > 0.5 * mu {
            mu = 2.0 * lagrange;
        }
        if predicted < problem.settings.tolerance {
            // A cut taken at another point may claim more violation here
            // than x has (the clearance is not convex, so a linearisation
            // is no bound elsewhere): the model is then wrong at its own
            // centre, ζ above x's violation, and what it promises says
            // nothing about x. Keep only the cuts taken at x and solve
            // again; stop only when the model that agrees with x promises
            // too little.
            let stale = zeta > violation(&e) + 1e-9;
            let before = cuts.len();
            if stale {
                cuts.retain(|c| c.at == m.points[c.point].q);
            }
            if cuts.len() == before {
                break;
            }
            continue;
        }
        let trial: Vec<f64> = x.iter().zip(d).map(|(a, b)| a + b).collect();
        let et = problem
            .evaluate(&trial, term)
            .ok_or_else(|| out_of_time(term))?;
        certificates += per_eval;
        keep(&et);
        let actual = phi - (et.objective + mu * violation(&et));
        let rho = actual / predicted;
        let longest = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if rho >= 0.1 {
            x = trial;
            e = et;
            model = None;
        } else {
            // Where the trial fell short of its linearisations, linearise
            // again at the trial point (another distance became the
            // smallest there).
            let trial_points = problem.points(&trial);
            for (t, tp) in trial_points.iter().enumerate() {
                if expired_at(term, t) {
                    return Err(out_of_time(term));
                }
                let Some(ci) = tp.constraint else { continue };
                let c = et.constraints[ci];
                if c + tp.aim >= CAP {
                    continue;
                }
                let predicted_c = cut_rows
                    .iter()
                    .zip(&cuts)
                    .filter(|(_, cut)| cut.point == t)
                    .map(|(row, _)| {
                        row.terms
                            .iter()
                            .filter(|t| t.0 < nv)
                            .map(|&(i, v)| v * d[i])
                            .sum::<f64>()
                            - row.bound
                    })
                    .fold(f64::INFINITY, f64::min);
                if c < predicted_c - 1e-7 && c < 0.01 {
                    cuts.push(linearise(space, t, tp, c, et.terms[ci]));
                    certificates += 6;
                }
            }
        }
        if rho < 0.25 {
            radius = 0.25 * longest;
        } else if rho > 0.75 && longest >= 0.9 * radius {
            radius = (2.0 * radius).min(SQP_MAX_RADIUS);
        }
        if radius < 1e-7 {
            break;
        }
    }
    Ok((x, certificates / per_eval))
}

/// Does every step d with |dᵢ| ≤ `radius` for the first `nv` variables
/// (and any ζ ≥ 0 after them, with a nonnegative coefficient) meet `row`?
/// The smallest value of its left side over that box is
/// Σ −radius·|cᵢ| (at the corner against the normal), so it is implied when
/// that is still ≥ its bound.
fn implied_within(row: &crate::qp::Inequality, nv: usize, radius: f64) -> bool {
    let reach: f64 = row
        .terms
        .iter()
        .filter(|t| t.0 < nv)
        .map(|t| t.1.abs())
        .sum();
    -radius * reach > row.bound
}

/// The linearisation of point `t`'s constraint (value `c`, set by `term`)
/// at its configuration: the gradient of the term alone when it is known
/// (the clearance's smooth piece that is smallest there), from its nearest
/// points where they have a closed form
/// ([`ArmSpace::term_slack_gradient`]) and otherwise by forward differences
/// of that term (one distance kernel each); of the whole certificate by
/// forward differences when no term is known.
fn linearise(space: &ArmSpace, t: usize, p: &Point, c: f64, term: Option<SlackTerm>) -> Cut {
    let value = c + p.aim;
    let exact = term.and_then(|term| space.term_slack_gradient(&p.q, &term));
    let grad = match (exact, term) {
        (Some(grad), _) => grad,
        (None, Some(term)) => {
            let base = space.term_slack(&p.q, &term);
            std::array::from_fn(|j| {
                let mut q = p.q;
                q[j] += FD_CLEARANCE;
                (space.term_slack(&q, &term) - base) / FD_CLEARANCE
            })
        }
        (None, None) => std::array::from_fn(|j| {
            let mut q = p.q;
            q[j] += FD_CLEARANCE;
            // A step of FD_CLEARANCE moves no point of the arm by more than
            // ~1e-5 m, so the value stays far below this cap, which lets the
            // distance queries prune more.
            (space.certificate_value(&q, value + FD_CAP) - value) / FD_CLEARANCE
        }),
    };
    Cut {
        point: t,
        at: p.q,
        value: c,
        grad,
    }
}

/// The filler of [`sqp_model`]'s fixed array of parts (never read).
static ZERO_JACOBIAN: [Vec3; 6] = [Vec3::new(0.0, 0.0, 0.0); 6];

/// The SQP's model of the length at `x`, whose evaluation found the TCP
/// at `tcp` (see [`Model`]); `None` when `term` expires first (asked every
/// [`TERM_EVERY`] points).
fn sqp_model(problem: &Problem, x: &[f64], tcp: &[Vec3], term: &Termination) -> Option<Model> {
    let space = problem.space;
    let nv = x.len();
    let points = problem.points(x);
    // TCP Jacobians (3 × 6, by column) at the points that move.
    let mut jac: Vec<Option<[Vec3; 6]>> = Vec::with_capacity(points.len());
    for (t, p) in points.iter().enumerate() {
        if expired_at(term, t) {
            return None;
        }
        jac.push(
            p.blocks
                .iter()
                .any(Option::is_some)
                .then(|| space.robot.tcp_jacobian(&p.q).1),
        );
    }
    let mut gradient = vec![0.0; nv];
    let mut hessian = vec![0.0; nv * nv];
    // The blocks point t moves with, each with its weight and the TCP
    // Jacobian there (at most two; no allocation per point).
    let (points_ref, jac_ref) = (&points, &jac);
    let moves = move |t: usize| {
        jac_ref[t].as_ref().into_iter().flat_map(move |jt| {
            points_ref[t]
                .blocks
                .iter()
                .flatten()
                .map(move |&(b, w)| (b, w, jt))
        })
    };
    for k in 0..points.len() - 1 {
        if expired_at(term, k) {
            return None;
        }
        let v = tcp[k + 1] - tcp[k];
        let len = v.norm();
        if len < 1e-9 {
            continue;
        }
        let u = v / len;
        // ∂|v|/∂p_{k+1} = û, ∂|v|/∂p_k = −û; ∂²|v| = (I − ûûᵀ)/|v|.
        // Point k + 1's blocks, then point k's (negated): at most four.
        let mut parts: [(usize, f64, &[Vec3; 6]); 4] = [(0, 0.0, &ZERO_JACOBIAN); 4];
        let mut np = 0;
        for part in moves(k + 1).chain(moves(k).map(|(b, w, j)| (b, -w, j))) {
            parts[np] = part;
            np += 1;
        }
        let parts = &parts[..np];
        let m = (nalgebra::Matrix3::identity() - u * u.transpose()) / len;
        for &(b, w, j) in parts {
            for c in 0..6 {
                gradient[6 * b + c] += w * u.dot(&j[c]);
            }
        }
        for &(ba, wa, ja) in parts {
            let mj: [Vec3; 6] = std::array::from_fn(|c| m * ja[c]);
            for &(bb, wb, jb) in parts {
                for r in 0..6 {
                    for c in 0..6 {
                        hessian[(6 * ba + r) * nv + 6 * bb + c] += wa * wb * mj[r].dot(&jb[c]);
                    }
                }
            }
        }
    }
    let mean = (0..nv).map(|i| hessian[i * nv + i]).sum::<f64>() / nv as f64;
    let reg = 1e-3 * mean.max(1e-6);
    for i in 0..nv {
        hessian[i * nv + i] += reg;
    }
    Some(Model {
        hessian,
        gradient,
        points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinoplan_geom::{ObstacleSet, Shape, Sphere};
    use proptest::prelude::*;

    use crate::arm::test_robot as robot;

    /// A start, an end and three waypoints within ±0.5 rad of the robot's
    /// home, and a finite-difference direction.
    fn case() -> impl Strategy<Value = ([f64; 6], [f64; 6], Vec<f64>, usize)> {
        (
            proptest::array::uniform6(-0.5..0.5f64),
            proptest::array::uniform6(-0.5..0.5f64),
            proptest::collection::vec(-0.5..0.5f64, 18),
            0usize..18,
        )
    }

    proptest! {
        #![proptest_config(kinoplan_testkit::proptest_config(64))]

        /// A row `implied_within` a box holds at every corner of the box
        /// (where a linear function takes its smallest value), and a row it
        /// keeps fails at one (so nothing needed is left out, and nothing
        /// implied is kept).
        #[test]
        fn implied_rows_hold_over_the_whole_box(
            coeffs in proptest::collection::vec(-2.0..2.0f64, 1..8),
            bound in -1.0..1.0f64,
            radius in 0.0..0.5f64,
        ) {
            let nv = coeffs.len();
            let mut terms: Vec<(usize, f64)> = coeffs.iter().copied().enumerate().collect();
            terms.push((nv, 1.0));
            let row = crate::qp::Inequality { terms, bound };
            let corner: Vec<f64> = coeffs
                .iter()
                .map(|c| if *c > 0.0 { -radius } else { radius })
                .chain([0.0])
                .collect();
            let worst = row.dot(&corner);
            if implied_within(&row, nv, radius) {
                prop_assert!(worst >= bound, "{worst} < {bound}");
            } else {
                prop_assert!(worst <= bound + 1e-12, "kept, though {worst} > {bound}");
            }
        }

        /// The SQP's length gradient (through the TCP Jacobians at every
        /// polyline point) equals central differences of the objective, and
        /// its Gauss–Newton Hessian is symmetric with a positive diagonal.
        /// Fails when a point's Jacobian is missing (the first motion's
        /// samples hang on the second configuration only) or a sign is off.
        #[test]
        fn the_length_model_matches_the_objective((s, t, dx, k) in case()) {
            let robot = robot();
            let obstacles = ObstacleSet::new(
                vec![Shape::Sphere(Sphere { center: Vec3::new(0.5, 0.5, 0.5), radius: 0.05 })],
                None,
            );
            let space = ArmSpace::new(&robot, &obstacles, None, 0.005);
            let settings = OptimizeSettings::default();
            let home = robot.home;
            let start: Joints = std::array::from_fn(|j| home[j] + s[j]);
            let end: Joints = std::array::from_fn(|j| home[j] + t[j]);
            let problem = Problem { space: &space, settings: &settings, start, end, n: 3, ns: 5 };
            let x: Vec<f64> = (0..18).map(|i| home[i % 6] + dx[i]).collect();
            let none = Termination::none();
            let tcp = problem.evaluate(&x, &none).unwrap().tcp;
            let model = sqp_model(&problem, &x, &tcp, &none).unwrap();
            let h = 1e-6;
            let mut up = x.clone();
            up[k] += h;
            let mut down = x.clone();
            down[k] -= h;
            let at = |x: &[f64]| problem.evaluate(x, &none).unwrap().objective;
            let fd = (at(&up) - at(&down)) / (2.0 * h);
            prop_assert!((model.gradient[k] - fd).abs() <= 1e-5 * (1.0 + fd.abs()),
                "gradient {} against {}", model.gradient[k], fd);
            for i in 0..18 {
                prop_assert!(model.hessian[i * 18 + i] > 0.0);
                for j in 0..18 {
                    let (a, b) = (model.hessian[i * 18 + j], model.hessian[j * 18 + i]);
                    prop_assert!((a - b).abs() <= 1e-9 * (1.0 + a.abs()));
                }
            }
        }
    }
}
