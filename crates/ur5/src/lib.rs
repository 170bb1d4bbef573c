//! UR5e kinematics and collision model for kinoplan.
//!
//! * [`robot`]: the robot file (`configs/ur5e.toml`): DH table, joint limits,
//!   home, velocity limits, flange→TCP transform, collision model;
//! * [`fk`]: forward kinematics in Universal Robots' standard-DH convention,
//!   T_i = Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i);
//! * [`ik`]: closed-form inverse kinematics, all eight branches, with the
//!   reason for every branch that has no solution;
//! * [`collision`]: capsules fixed to DH frames, the cutter box on the flange,
//!   clearance against a `kinoplan-geom` obstacle set, self-collision.
//!
//! Frames: the robot base at the origin, z up; lengths in metres, angles in
//! radians. A configuration is `[f64; 6]`, joint 1 (base) first.
//!
//! Architecture invariant: this crate is the arm's model only: kinematics,
//! limits and the collision model. It knows no planner, scene file or task;
//! the motion validator and the planners live in `kinoplan-plan`, the
//! pruning scene in `kinoplan-study`. IK never returns a solution it has not
//! been able to verify by FK near a singularity, and it says why a branch has
//! none.
//!
//! ```
//! use kinoplan_ur5::Robot;
//! use kinoplan_ur5::fk::pose_error;
//!
//! let robot = Robot::load(std::path::Path::new(concat!(
//!     env!("CARGO_MANIFEST_DIR"),
//!     "/../../configs/ur5e.toml"
//! )))
//! .unwrap();
//! let q = [0.3, -1.2, 1.4, -0.9, 1.1, 0.2];
//! let target = robot.tcp_pose(&q);
//! for solution in robot.ik_tcp(&target, 0.0).solutions() {
//!     let (dp, dr) = pose_error(&robot.tcp_pose(&solution), &target);
//!     assert!(dp < 1e-9 && dr < 1e-9);
//! }
//! ```

pub mod collision;
pub mod fk;
pub mod ik;
pub mod robot;

pub use collision::{Among, ArmClearance, Body, ClearanceTerm, CollisionModel};
pub use fk::{Frames, Pose};
pub use ik::{BranchFailure, IkBranch, IkSolutions};
pub use robot::{Axes, Robot};

/// The joint names of Universal Robots' controllers and ROS drivers, base
/// to wrist (the order of [`Joints`]).
pub const JOINT_NAMES: [&str; 6] = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
];

/// A joint configuration, radians, joint 1 first.
pub type Joints = [f64; 6];

pub use kinoplan_geom::Vec3;
