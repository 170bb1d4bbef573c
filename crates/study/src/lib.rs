//! kinoplan's studies: what a run is, between the programs and the planners.
//!
//! * [`fw`]: the fixed-wing scenario file with its planner tables
//!   ([`fw::FwScenario`]), the planners by name, and [`fw::run`], the one
//!   entry point of `planfw plan` and the Monte Carlo study, and
//!   [`fw::fly`], the thinning and the flyable curve both make of a path;
//! * [`orchard`]: the pruning scene file (tree, targets, cutting pose,
//!   planner settings converted to SI once);
//! * [`prune`]: the per-branch pruning study ([`prune::study_branch`]), the
//!   one entry point of `planarm prune` and the arm Monte Carlo study;
//! * [`streams`]: the named random streams of a run;
//! * [`stats`]: the summary statistics of the tables;
//! * [`paper`]: the pruning paper's own Table 4;
//! * [`names`]: names of parts and obstacles for rendering failures;
//! * [`cut`]: cutting poses, the approach line and the pose search;
//! * [`verify`]: the dense re-check of a planned cut;
//! * [`tour`]: one trajectory through every reachable cut (Held–Karp order).
//!
//! Architecture invariant: this crate decides *what* is run (files, seeds,
//! streams, budgets, which planner with which settings) and returns data:
//! typed outcomes and failures. It draws no figure and writes no document or
//! sentence; the programs (`kinoplan-cli`, `xtask`) render its data. The
//! planners themselves, and every validity rule, live below it in
//! `kinoplan-plan` and the domain crates.
//!
//! ```
//! use kinoplan_fixedwing::validate;
//! use kinoplan_study::fw::{FwPlanner, FwScenario, run};
//!
//! let file = FwScenario::load(&kinoplan_testkit::config("scenario1.toml")).unwrap();
//! let out = run(&file, FwPlanner::Fpp, 1, true).unwrap();
//! assert!(validate(&file.scenario, &out.plan.path).flyable());
//! let short = out.simplified.unwrap().path;
//! assert!(validate(&file.scenario, &short).length <= out.plan.cost);
//! ```

pub mod cut;
pub mod fw;
pub mod home;
pub mod jobs;
pub mod names;
pub mod orchard;
pub mod paper;
pub mod prune;
pub mod stats;
pub mod streams;
pub mod stress;
pub mod tour;
pub mod verify;
