//! Path-length optimisation under a clearance constraint: the pruning paper's
//! fmincon step, with COBYLA (Powell's constrained optimisation by linear
//! approximations, the `cobyla` crate's port of NLopt's).
//!
//! Start from a (smoothed) path home → goal, resampled to `waypoints` interior
//! configurations evenly along it in joint space. Variables: those interior
//! configurations (6 per waypoint, within the joint limits); home and the goal
//! stay fixed. Objective: the length of the TCP polyline through the
//! waypoints. Constraints: at every interior waypoint the arm's distance to
//! the obstacles is at least `clearance` (the
//! paper's 60 mm between path/links and obstacles), and no joint moves more
//! than `max_joint_step` between consecutive waypoints (so the arm's motion
//! stays close to that polyline). The home and goal configurations themselves
//! cannot keep 60 mm (the cut is 50 mm from the trunk), which is why the
//! constraint is on the interior.
//!
//! With a pre-cut configuration (the cutting pose backed off along the
//! approach, computed by the caller), the path ends pre-cut → goal and the
//! free waypoints run from home to the pre-cut pose. A further constraint
//! keeps the midpoint of every free motion clear by the contact margin plus
//! 10 mm, a cheap guard; the motions themselves are proved afterwards.
//!
//! The result is accepted only when the clearance constraint holds at every
//! interior waypoint when re-measured and every motion of the path is proved
//! collision-free with the contact margin; otherwise the failure says which.
//!
//! The caller's [`Termination`] is polled at every objective evaluation; when
//! it expires the solver is abandoned at once (the `cobyla` crate has no stop
//! callback, so the evaluation unwinds out of it with a private payload,
//! without the panic hook) and the failure reports the time limit.

use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};

use cobyla::{Func, RhoBeg, StopTols, minimize};
use kinoplan_ur5::Joints;
use kinoplan_ur5::ik::displacement;

use crate::arm::{ArmSpace, lerp};
use crate::{Budget, Termination};

/// Settings of [`optimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeSettings {
    /// Minimum clearance at the interior waypoints, m.
    pub clearance: f64,
    /// Interior waypoints.
    pub waypoints: usize,
    /// COBYLA's evaluation budget.
    pub max_evals: usize,
    /// Largest change of any joint between consecutive waypoints, rad.
    pub max_joint_step: f64,
}

impl Default for OptimizeSettings {
    fn default() -> Self {
        Self {
            clearance: 0.06,
            waypoints: 4,
            max_evals: 4000,
            max_joint_step: 0.6,
        }
    }
}

/// Why optimisation produced no path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptimizeFailure {
    /// The clearance constraint could not be met.
    #[error(
        "the {required_mm:.0} mm clearance cannot be met: waypoint {waypoint} keeps {clearance_mm:.1} mm"
    )]
    ClearanceUnmet {
        /// Interior waypoint (1-based).
        waypoint: usize,
        /// Its clearance, mm.
        clearance_mm: f64,
        /// Required, mm.
        required_mm: f64,
    },
    /// A motion of the optimised path is not collision-free.
    #[error("motion {edge} of the optimised path is not collision-free")]
    EdgeInvalid {
        /// Motion index (0 = from home).
        edge: usize,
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

/// The unwinding payload that abandons COBYLA when the time limit expires.
struct Expired;

/// An optimised path.
#[derive(Debug, Clone, PartialEq)]
pub struct Optimized {
    /// home → waypoints → goal.
    pub path: Vec<Joints>,
    /// Objective evaluations used.
    pub evaluations: usize,
    /// Smallest clearance over the interior waypoints, m.
    pub min_waypoint_clearance: f64,
}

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

/// Minimise the TCP path length of `path` (home → goal) subject to the
/// clearance constraint; see the module documentation.
///
/// `approach` is an optional fixed pre-cut configuration (the cutting pose
/// backed off along the approach): when given, the free waypoints run from
/// home to it and the path ends approach → goal; the 60 mm constraint cannot
/// hold that close to the tree, so the approach motion is only required to be
/// collision-free.
pub fn optimize(
    space: &ArmSpace,
    path: &[Joints],
    approach: Option<Joints>,
    settings: &OptimizeSettings,
    term: &Termination,
) -> Result<Optimized, OptimizeFailure> {
    let home = path[0];
    let tail: Vec<Joints> = match approach {
        Some(a) => vec![a, path[path.len() - 1]],
        None => vec![path[path.len() - 1]],
    };
    let end = tail[0];
    let n = settings.waypoints;
    // The initial guess: the given path up to the end of the free part.
    let mut guess = path.to_vec();
    if approach.is_some() {
        *guess.last_mut().expect("non-empty") = end;
    }
    let interior = resample(&guess, n);
    let x0: Vec<f64> = interior.iter().flatten().copied().collect();
    let limits = &space.robot.limits;
    let bounds: Vec<(f64, f64)> = (0..6 * n).map(|k| limits[k % 6]).collect();
    let free = |x: &[f64], k: usize| -> Joints {
        if k == 0 {
            home
        } else if k == n + 1 {
            end
        } else {
            std::array::from_fn(|j| x[6 * (k - 1) + j])
        }
    };
    let unpack = |x: &[f64]| -> Vec<Joints> {
        let mut all: Vec<Joints> = (0..=n + 1).map(|k| free(x, k)).collect();
        all.extend(tail.iter().skip(1));
        all
    };
    let evals = std::cell::Cell::new(0usize);
    let objective = |x: &[f64], _: &mut ()| -> f64 {
        if term.expired() {
            resume_unwind(Box::new(Expired));
        }
        evals.set(evals.get() + 1);
        let p = unpack(x);
        p.windows(2)
            .map(|w| (space.tcp(&w[1]) - space.tcp(&w[0])).norm())
            .sum()
    };
    // COBYLA ends within its tolerance of the constraint boundary, on either
    // side: aim 0.5 mm above the requirement so the re-measured clearance
    // meets it.
    let aim = settings.clearance + 5e-4;
    let cap = aim + 0.02;
    // Midpoints of the free motions only need to stay clear by the contact
    // margin plus 10 mm (a cheap guard; the motions are proved afterwards).
    let mid_aim = space.margin + 0.01;
    let mut constraints: Vec<Box<dyn Func<()> + '_>> = Vec::new();
    for i in 1..=n {
        constraints.push(Box::new(move |x: &[f64], _: &mut ()| {
            space.obstacle_clearance(&free(x, i), cap) - aim
        }));
    }
    for s in 0..=n {
        constraints.push(Box::new(move |x: &[f64], _: &mut ()| {
            let (a, b) = (free(x, s), free(x, s + 1));
            settings.max_joint_step - (0..6).map(|j| (b[j] - a[j]).abs()).fold(0.0, f64::max)
        }));
        constraints.push(Box::new(move |x: &[f64], _: &mut ()| {
            let m = lerp(&free(x, s), &free(x, s + 1), 0.5);
            space.certificate_value(&m, mid_aim + 0.01) - mid_aim
        }));
    }
    let cons: Vec<&dyn Func<()>> = constraints.iter().map(|c| c.as_ref()).collect();
    let stop = StopTols {
        ftol_rel: 1e-6,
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
    let x = match run {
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
    let out = unpack(&x);
    let mut min_clear = f64::INFINITY;
    for (i, q) in out[1..=n].iter().enumerate() {
        let c = space.obstacle_clearance(q, f64::INFINITY);
        min_clear = min_clear.min(c);
        if c < settings.clearance || !space.robot.within_limits(q) {
            return Err(OptimizeFailure::ClearanceUnmet {
                waypoint: i + 1,
                clearance_mm: c * 1000.0,
                required_mm: settings.clearance * 1000.0,
            });
        }
    }
    if let Some(edge) = out
        .windows(2)
        .position(|w| !space.edge_is_valid(&w[0], &w[1]))
    {
        return Err(OptimizeFailure::EdgeInvalid { edge });
    }
    Ok(Optimized {
        path: out,
        evaluations: evals.get(),
        min_waypoint_clearance: min_clear,
    })
}
