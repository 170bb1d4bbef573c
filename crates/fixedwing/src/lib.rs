//! The fixed-wing side of kinoplan: the airframe and its turn limits, headings
//! (the paper's eqs. 1–4 and 11–14), the scenario file, and the path validator.
//!
//! Frame: world x, y horizontal, z up (altitude), metres. The paper uses a
//! north-east-down frame; here pitch is positive *up*. Angles are radians.
//!
//! This crate knows no planner: planners live in `kinoplan-plan` and every path
//! they return goes through [`validate::validate`].

pub mod heading;
pub mod scenario;
pub mod validate;
pub mod vehicle;

pub use heading::{TurnStep, direction, wrap_angle, yaw_pitch};
pub use scenario::Scenario;
pub use validate::{PathReport, Violation, validate};
pub use vehicle::{ANGLE_TOLERANCE, LENGTH_TOLERANCE, Vehicle};

pub use kinoplan_geom::Vec3;
