//! Path-length optimisation under a clearance constraint along the whole
//! motion: the pruning paper's fmincon step, with COBYLA (Powell's
//! constrained optimisation by linear approximations, the `cobyla` crate's
//! port of NLopt's).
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
//! COBYLA's iterate is not trusted: every evaluation whose samples all meet
//! the constraint is remembered, and the result is the shortest of those
//! (and of COBYLA's final point) that the motion validator then *proves*
//! valid along every motion, by bisection on the motion bound
//! ([`ArmSpace::path_is_valid`]). So the clearance holds along the whole
//! path, not only where it was sampled. When nothing evaluated is proved
//! valid the failure says which motion fell short, and by how much.
//!
//! The caller's [`Termination`] is polled at every objective evaluation; when
//! it expires the solver is abandoned at once (the `cobyla` crate has no stop
//! callback, so the evaluation unwinds out of it with a private payload,
//! without the panic hook) and the failure reports the time limit.

use std::cell::RefCell;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};

use cobyla::{Func, RhoBeg, StopTols, minimize};
use kinoplan_ur5::Joints;
use kinoplan_ur5::ik::displacement;

use crate::arm::{ArmSpace, lerp};
use crate::{Budget, Termination};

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
    /// COBYLA's evaluation budget.
    pub max_evals: usize,
    /// Largest change of any joint between consecutive waypoints, rad.
    pub max_joint_step: f64,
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
    /// Objective evaluations used.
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
}

impl Evaluation {
    fn feasible(&self) -> bool {
        self.constraints.iter().all(|&c| c >= 0.0)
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
    let limits = &space.robot.limits;
    let bounds: Vec<(f64, f64)> = (0..6 * n).map(|k| limits[k % 6]).collect();
    let config = |x: &[f64], k: usize| -> Joints {
        if k == 0 {
            start
        } else if k == n + 1 {
            end
        } else {
            std::array::from_fn(|j| x[6 * (k - 1) + j])
        }
    };
    let unpack = |x: &[f64]| -> Vec<Joints> { (0..=n + 1).map(|k| config(x, k)).collect() };
    // Constraint layout: per motion, `ns` interior samples (the first motion
    // also checks its end point, a waypoint; the fixed ends need no check),
    // then per motion the joint-step bound.
    let cap = 0.05;
    let evaluate = |x: &[f64]| -> Evaluation {
        let p = unpack(x);
        let mut objective = 0.0;
        let mut prev = space.tcp(&p[0]);
        let mut constraints = Vec::with_capacity((n + 1) * (ns + 2));
        for (i, w) in p.windows(2).enumerate() {
            for k in 1..=ns {
                let s = k as f64 / (ns + 1) as f64;
                let q = lerp(&w[0], &w[1], s);
                let tcp = space.tcp(&q);
                objective += (tcp - prev).norm();
                prev = tcp;
                // Towards the fixed end (a pre-cut pose that may just keep the
                // clearance) the aim tapers to nothing.
                let aim = if i == n {
                    settings.aim * (1.0 - s)
                } else {
                    settings.aim
                };
                constraints.push(space.certificate_value(&q, cap) - aim);
            }
            let tcp = space.tcp(&w[1]);
            objective += (tcp - prev).norm();
            prev = tcp;
            if i < n {
                constraints.push(space.certificate_value(&w[1], cap) - settings.aim);
            }
        }
        for w in p.windows(2) {
            constraints.push(
                settings.max_joint_step
                    - (0..6)
                        .map(|j| (w[1][j] - w[0][j]).abs())
                        .fold(0.0, f64::max),
            );
        }
        Evaluation {
            x: x.to_vec(),
            objective,
            constraints,
        }
    };
    let m = evaluate(&x0).constraints.len();
    // COBYLA asks for the objective, then every constraint, at the same x:
    // evaluate once, serve the constraints from the cache.
    let last: RefCell<Option<Evaluation>> = RefCell::new(None);
    let feasible: RefCell<Vec<Evaluation>> = RefCell::new(Vec::new());
    let evals = std::cell::Cell::new(0usize);
    let at = |x: &[f64]| -> Evaluation {
        if let Some(e) = last.borrow().as_ref()
            && e.x.as_slice() == x
        {
            return e.clone();
        }
        let e = evaluate(x);
        *last.borrow_mut() = Some(e.clone());
        e
    };
    let objective = |x: &[f64], _: &mut ()| -> f64 {
        if term.expired() {
            resume_unwind(Box::new(Expired));
        }
        evals.set(evals.get() + 1);
        let e = at(x);
        if e.feasible() {
            let mut f = feasible.borrow_mut();
            // Keep the few shortest feasible evaluations.
            f.push(e.clone());
            f.sort_by(|a, b| a.objective.total_cmp(&b.objective));
            f.truncate(8);
        }
        e.objective
    };
    let constraint_fns: Vec<Box<dyn Func<()> + '_>> = (0..m)
        .map(|j| Box::new(move |x: &[f64], _: &mut ()| at(x).constraints[j]) as Box<dyn Func<()>>)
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
            &x0,
            &bounds,
            &cons,
            (),
            settings.max_evals,
            RhoBeg::All(0.03),
            Some(stop),
        )
    }));
    let final_x = match run {
        Err(payload) if payload.is::<Expired>() => {
            return Err(OptimizeFailure::Budget(term.budget()));
        }
        Err(payload) => resume_unwind(payload),
        Ok(Ok((_, x, _))) => x,
        Ok(Err((cobyla::FailStatus::RoundoffLimited, x, _))) => x,
        Ok(Err((status, _, _))) => {
            return Err(OptimizeFailure::Solver(match status {
                cobyla::FailStatus::Failure => SolverFailure::Failure,
                cobyla::FailStatus::InvalidArgs => SolverFailure::InvalidArgs,
                cobyla::FailStatus::OutOfMemory => SolverFailure::OutOfMemory,
                cobyla::FailStatus::ForcedStop => SolverFailure::ForcedStop,
                _ => SolverFailure::UnexpectedError,
            }));
        }
    };
    // Candidates, shortest first: COBYLA's final point and the shortest
    // feasible evaluations; the first the validator proves valid wins.
    let mut candidates = feasible.into_inner();
    let fin = evaluate(&final_x);
    candidates.push(fin.clone());
    candidates.sort_by(|a, b| a.objective.total_cmp(&b.objective));
    for c in &candidates {
        let path = unpack(&c.x);
        if path.iter().all(|q| space.robot.within_limits(q)) && space.path_is_valid(&path) {
            let min_sampled_clearance = path
                .windows(2)
                .flat_map(|w| {
                    (0..=ns + 1).map(move |k| lerp(&w[0], &w[1], k as f64 / (ns + 1) as f64))
                })
                .map(|q| space.clearance_to_others(&q, f64::INFINITY))
                .fold(f64::INFINITY, f64::min);
            return Ok(Optimized {
                path,
                evaluations: evals.get(),
                polyline_length: c.objective,
                min_sampled_clearance,
            });
        }
    }
    // Nothing proved valid: where COBYLA's final path falls shortest.
    let path = unpack(&fin.x);
    let (motion, clearance) = path
        .windows(2)
        .enumerate()
        .map(|(i, w)| {
            let worst = (0..=ns + 1)
                .map(|k| lerp(&w[0], &w[1], k as f64 / (ns + 1) as f64))
                .map(|q| space.clearance_to_others(&q, f64::INFINITY))
                .fold(f64::INFINITY, f64::min);
            (i, worst)
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("a motion");
    Err(OptimizeFailure::ClearanceUnmet {
        motion,
        clearance_mm: clearance * 1000.0,
        required_mm: space.clearance * 1000.0,
    })
}
