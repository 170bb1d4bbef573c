//! The fixed-wing side of kinoplan: the airframe and its turn limits, headings
//! (the paper's eqs. 1–4 and 11–14), the scenario file, and the path validator.
//!
//! Frame: world x, y horizontal, z up (altitude), metres. The paper uses a
//! north-east-down frame; here pitch is positive *up*. Angles are radians.
//!
//! Architecture invariant: this crate is the aircraft's model and the
//! definition of *flyable*. It knows no planner: planners live in
//! `kinoplan-plan` (their motion validator calls this crate's [`Vehicle`]
//! predicates) and their settings tables in `kinoplan-study`; every path they
//! return goes through [`validate::validate`], the one checker the tests and
//! `planfw check` use.
//!
//! ```
//! use kinoplan_fixedwing::{Scenario, Vec3, validate};
//!
//! let s = Scenario::from_toml_str("example.toml", r#"
//!     name = "example"
//!     [workspace]
//!     min = [0.0, 0.0, 0.0]
//!     max = [500.0, 500.0, 100.0]
//!     [vehicle]
//!     speed = 15.0
//!     sample_time = 1.0
//!     min_turn_radius = 45.0
//!     vertical_turn_divisor = 3.0
//!     safety_radius = 10.0
//!     [start]
//!     position = [50.0, 50.0, 50.0]
//!     heading = [1.0, 0.0, 0.0]
//!     [goal]
//!     position = [200.0, 50.0, 50.0]
//! "#).unwrap();
//! // Straight ahead in 10 steps of r_s = 15 m: flyable.
//! let path: Vec<Vec3> = (0..=10).map(|k| Vec3::new(50.0 + 15.0 * k as f64, 50.0, 50.0)).collect();
//! assert!(validate(&s, &path).flyable());
//! // A sharp first turn is not.
//! assert!(!validate(&s, &[s.start, Vec3::new(50.0, 65.0, 50.0), s.goal]).flyable());
//! ```

pub mod curve;
pub mod geodetic;
pub mod heading;
pub mod scenario;
pub mod validate;
pub mod vehicle;

pub use heading::{TurnStep, direction, wrap_angle, yaw_pitch};
pub use scenario::Scenario;
pub use validate::{PathReport, Violation, validate};
pub use vehicle::{ANGLE_TOLERANCE, LENGTH_TOLERANCE, Vehicle};

pub use kinoplan_geom::Vec3;
