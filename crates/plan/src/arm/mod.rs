//! Arm planning for the apple-pruning paper (`ur5-apple-pruning-rrt.txt`),
//! on a UR-structured arm among obstacles.
//!
//! * [`space`]: the state validity checker and the certified motion
//!   validator ([`ArmSpace`]), and why a configuration is invalid
//!   ([`space::Blocker`]);
//! * [`rrt`]: the paper's RRT over the TCP position (§3.1);
//! * [`smooth`]: the paper's node elimination (§3.2), and random shortcutting;
//! * [`optimize`]: length minimisation under the 60 mm clearance (the paper's
//!   fmincon step), by a trust-region SQP (COBYLA kept for comparison);
//! * [`rrtconnect`]: bidirectional RRT-Connect in joint space;
//! * [`trajectory`]: cubic time scaling under joint and tool speed limits.
//!
//! Scenes, targets, cutting poses and the per-branch study live in
//! `kinoplan-study`; this module only plans.

pub mod optimize;
pub mod rrt;
pub mod rrtconnect;
pub mod smooth;
pub mod space;
pub mod trajectory;

use kinoplan_ur5::Joints;

pub use space::{ArmSpace, Certificate, configurations_evaluated};

/// Straight joint-space interpolation: `a + s·(b − a)`.
#[inline]
pub fn lerp(a: &Joints, b: &Joints, s: f64) -> Joints {
    std::array::from_fn(|i| a[i] + s * (b[i] - a[i]))
}

/// The shipped UR5e robot file (`configs/ur5e.toml`), loaded: the arm of
/// this module's unit tests.
#[cfg(test)]
pub(crate) fn test_robot() -> kinoplan_ur5::Robot {
    kinoplan_ur5::Robot::load(&kinoplan_testkit::config("ur5e.toml")).unwrap()
}
