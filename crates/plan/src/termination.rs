//! The wall-clock termination condition (OMPL's `PlannerTerminationCondition`).
//!
//! One [`Termination`] is built at the top of a run, from the user's time
//! limit, and passed down to every planner and simplifier of that run, which
//! poll [`Termination::expired`] in their loops (every few dozen iterations:
//! the check reads the clock) and report [`crate::Budget::Time`] when it has.

use std::time::{Duration, Instant};

/// The largest time limit a configuration file may set, s (about 11.6 days):
/// any longer is no limit in practice, and far below what a [`Duration`]
/// holds.
pub const MAX_TIME_LIMIT_S: f64 = 1.0e6;

/// When a planner must stop, on top of its own node and iteration budgets.
#[derive(Debug, Clone, Copy)]
pub struct Termination {
    start: Instant,
    limit: Option<Duration>,
}

impl Termination {
    /// No wall-clock limit (the planner's own budgets still apply).
    pub fn none() -> Self {
        Self {
            start: Instant::now(),
            limit: None,
        }
    }

    /// Stop once `limit` has passed since now.
    pub fn after(limit: Duration) -> Self {
        Self {
            start: Instant::now(),
            limit: Some(limit),
        }
    }

    /// From an optional limit in seconds; a limit that is not a finite
    /// number in [0, [`MAX_TIME_LIMIT_S`]] is clamped into that range (NaN:
    /// no limit). File readers reject such values before they get here.
    pub fn from_secs(limit: Option<f64>) -> Self {
        match limit {
            Some(s) if !s.is_nan() => {
                Self::after(Duration::from_secs_f64(s.clamp(0.0, MAX_TIME_LIMIT_S)))
            }
            _ => Self::none(),
        }
    }

    /// The limit, if any.
    pub fn limit(&self) -> Option<Duration> {
        self.limit
    }

    /// Time since this condition was created.
    pub fn elapsed(&self) -> Duration {
        self.start.elapsed()
    }

    /// Has the limit passed?
    pub fn expired(&self) -> bool {
        self.limit.is_some_and(|l| self.start.elapsed() >= l)
    }

    /// The budget to report when [`Self::expired`]: the time limit.
    pub fn budget(&self) -> crate::Budget {
        crate::Budget::Time(self.limit.unwrap_or_default())
    }
}
