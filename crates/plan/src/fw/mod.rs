//! Fixed-wing planners. Each takes a validated [`kinoplan_fixedwing::Scenario`]
//! and returns waypoints from the start to the destination, every motion
//! checked by the one motion validator of [`space`].
//!
//! * [`space`]: the state validity checker and motion validator;
//! * [`fpp`]: the paper's planner, Algorithms 1–3;
//! * [`rrtstar`]: the paper's baseline, a turn-constrained 3D RRT*;
//! * [`shortcut`]: turn-feasible shortcutting, usable on any planner's path;
//! * [`thin`]: waypoint thinning (only the turning points kept).

pub mod fpp;
pub mod rrtstar;
pub mod shortcut;
pub mod space;
pub mod thin;
