//! The pruning paper's own results (its Table 4, MATLAB, 10 trials), to be
//! printed beside ours.

use crate::prune::Method;

/// One cell of the paper's Table 4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Table4 {
    /// A path was found: the means over 10 trials.
    Found {
        /// TCP path length, mm.
        length_mm: f64,
        /// Computation time, s.
        compute_s: f64,
        /// Move time, s.
        move_s: f64,
        /// Standard deviation of the length, mm.
        std_mm: f64,
        /// Coefficient of variation of the length.
        cv: f64,
    },
    /// No collision-free path (the paper: branch 7 blocks the wrist and tool).
    NoPath,
}

/// The paper's result for `branch` and `method` (`None` where the paper has
/// none: other branches, and RRT-Connect, which it did not run).
pub fn table4(branch: u32, method: Method) -> Option<Table4> {
    let f = |length_mm, compute_s, move_s, std_mm, cv| {
        Some(Table4::Found {
            length_mm,
            compute_s,
            move_s,
            std_mm,
            cv,
        })
    };
    match (branch, method) {
        (2, Method::Rrt) => f(390.0, 19.0, 9.0, 26.0, 0.066),
        (2, Method::Smooth) => f(257.0, 21.0, 7.0, 11.0, 0.042),
        (2, Method::Optimize) => f(278.0, 36.0, 8.0, 10.0, 0.037),
        (6, Method::Rrt) => f(496.0, 25.0, 14.0, 28.0, 0.058),
        (6, Method::Smooth) => f(382.0, 29.0, 12.0, 15.0, 0.039),
        (6, Method::Optimize) => f(397.0, 24.0, 13.0, 12.0, 0.031),
        (8, Method::Rrt | Method::Smooth | Method::Optimize) => Some(Table4::NoPath),
        _ => None,
    }
}
