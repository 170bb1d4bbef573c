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

pub mod collision;
pub mod fk;
pub mod ik;
pub mod robot;

pub use collision::{ArmClearance, Body, CollisionModel};
pub use fk::{Frames, Pose};
pub use ik::{BranchFailure, IkBranch, IkSolutions};
pub use robot::Robot;

/// A joint configuration, radians, joint 1 first.
pub type Joints = [f64; 6];

pub use kinoplan_geom::Vec3;
