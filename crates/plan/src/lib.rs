//! kinoplan's planners, in OMPL's vocabulary: algorithms only.
//!
//! A planner is a function `solve(problem, settings, rng, termination)` that
//! returns a [`PlanResult`] or a [`PlanError`]. Settings are plain structs with
//! defaults, passed explicitly; randomness is a caller-seeded generator (use
//! `rand_chacha::ChaCha8Rng`), never a thread or global one; the one
//! [`Termination`] a caller builds bounds wall-clock time on top of each
//! planner's own count budgets, and every planner and simplifier honours it.
//!
//! Fixed wing ([`fw`]), on a [`fw::space::FwSpace`] (the one state validity
//! checker and motion validator of the aircraft):
//! * [`fw::fpp`]: the fixed-wing paper's planner (Algorithms 1–3);
//! * [`fw::rrtstar`]: its baseline, a turn-constrained 3D RRT*;
//! * [`fw::shortcut`]: turn-feasible shortcutting for any fixed-wing path.
//!
//! Arm ([`arm`]), on an [`arm::space::ArmSpace`] (validity of configurations
//! and certified motions of the UR5e among obstacles):
//! * [`arm::rrt`]: the pruning paper's RRT over the TCP position (§3.1);
//! * [`arm::smooth`]: its node elimination (§3.2), and random shortcutting;
//! * [`arm::optimize`]: length optimisation under a clearance (its fmincon step);
//! * [`arm::rrtconnect`]: RRT-Connect in joint space;
//! * [`arm::trajectory`]: cubic time scaling under joint and tool speed limits.
//!
//! Shared: [`nn`] (the k-d tree the tree planners search), [`tree`] (reading a
//! path back from a tree), [`sampling`].
//!
//! Architecture invariant: this crate holds algorithms only. It reads no
//! file and knows no scene format, study, random-stream layout or report
//! text beyond its own error messages: those live in `kinoplan-study` and
//! the programs. Every path a planner returns is valid for the same motion
//! validator the domain's checker uses (`kinoplan_fixedwing::validate`, the
//! arm's dense re-check in the tests).
//!
//! ```
//! use kinoplan_fixedwing::{Scenario, Vec3, Vehicle, validate};
//! use kinoplan_geom::WorkspaceBox;
//! use kinoplan_plan::Termination;
//! use kinoplan_plan::fw::fpp::{FppSettings, solve};
//! use rand::SeedableRng;
//!
//! let s = Scenario::from_parts(
//!     "open field",
//!     WorkspaceBox { min: Vec3::zeros(), max: Vec3::new(600.0, 600.0, 100.0) },
//!     Vehicle::paper(),
//!     Vec3::new(30.0, 30.0, 50.0),
//!     Vec3::x(),
//!     Vec3::new(500.0, 450.0, 50.0),
//!     vec![],
//! )
//! .unwrap();
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
//! let plan = solve(&s, &FppSettings::default(), &mut rng, &Termination::none()).unwrap();
//! assert!(validate(&s, &plan.path).flyable());
//! ```

pub mod arm;
pub mod fw;
pub mod nn;
pub mod qp;
pub mod sampling;
pub mod termination;
pub mod tree;

use std::fmt;
use std::time::Duration;

pub use termination::Termination;

/// What a planner did, whether or not it found a path.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlanStats {
    /// Main-loop iterations (planner-specific: moves, samples).
    pub iterations: usize,
    /// Nodes created, over all restarts.
    pub nodes: usize,
    /// Restarts (FPP) or re-runs (RRT*) after the first attempt.
    pub restarts: usize,
    /// Wall-clock time spent.
    pub elapsed: Duration,
}

/// The counts only: a failure's text stays the same from run to run (the
/// elapsed time is reported in the documents' timing fields).
impl fmt::Display for PlanStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} iterations, {} nodes, {} restarts",
            self.iterations, self.nodes, self.restarts
        )
    }
}

/// A path found by a planner.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanResult<S> {
    /// States from the start to the goal.
    pub path: Vec<S>,
    /// Path cost (length, in the space's units).
    pub cost: f64,
    /// What the search did.
    pub stats: PlanStats,
}

/// Which budget ran out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Budget {
    /// The node budget.
    Nodes(usize),
    /// The restart (or re-run) budget.
    Restarts(usize),
    /// The iteration or sample budget.
    Iterations(usize),
    /// The wall-clock limit.
    Time(Duration),
}

impl fmt::Display for Budget {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Budget::Nodes(n) => write!(f, "node budget of {n} exhausted"),
            Budget::Restarts(n) => write!(f, "{n} restarts exhausted"),
            Budget::Iterations(n) => write!(f, "iteration budget of {n} exhausted"),
            Budget::Time(d) => write!(f, "time limit of {:.3} s reached", d.as_secs_f64()),
        }
    }
}

/// Why a planner returned no path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The start state is not valid.
    #[error("invalid start: clearance {clearance} below the required {required}")]
    InvalidStart {
        /// Its clearance.
        clearance: f64,
        /// The clearance required.
        required: f64,
    },
    /// The goal state is not valid.
    #[error("invalid goal: clearance {clearance} below the required {required}")]
    InvalidGoal {
        /// Its clearance.
        clearance: f64,
        /// The clearance required.
        required: f64,
    },
    /// A budget ran out before a path was found.
    #[error("no path found: {budget} ({stats})")]
    NoPath {
        /// The budget that ran out.
        budget: Budget,
        /// What the search did.
        stats: PlanStats,
    },
    /// No valid goal state exists.
    #[error("infeasible goal: {0}")]
    InfeasibleGoal(GoalFailure),
}

/// Why a query's goal cannot be used at all.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum GoalFailure {
    /// The query names no valid goal configuration.
    #[error("no valid goal configuration")]
    NoValidGoal,
}
