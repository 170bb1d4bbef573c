//! Fixed-wing planners. Each takes a validated [`kinoplan_fixedwing::Scenario`]
//! and returns waypoints from the start to the destination, every motion
//! checked by the one motion validator of [`space`].
//!
//! * [`space`]: the state validity checker and motion validator;
//! * [`fpp`]: the paper's planner, Algorithms 1–3;
//! * [`rrtstar`]: the paper's baseline, a turn-constrained 3D RRT*;
//! * [`shortcut`]: turn-feasible shortcutting, usable on any planner's path;
//! * [`thin`]: waypoint thinning (only the turning points kept);
//! * [`fit`]: corners moved so that the flyable curve's fillets clear.

pub mod fit;
pub mod fpp;
pub mod rrtstar;
pub mod shortcut;
pub mod space;
pub mod thin;

/// Test fixture: an obstacle-free box from the origin to `max` (its walls
/// the only obstacles), the start heading +x.
#[cfg(test)]
pub(crate) fn open_box(
    max: kinoplan_fixedwing::Vec3,
    vehicle: kinoplan_fixedwing::Vehicle,
    start: kinoplan_fixedwing::Vec3,
    goal: kinoplan_fixedwing::Vec3,
) -> kinoplan_fixedwing::Scenario {
    use kinoplan_fixedwing::Vec3;
    kinoplan_fixedwing::Scenario::from_parts(
        "open",
        kinoplan_geom::WorkspaceBox {
            min: Vec3::zeros(),
            max,
        },
        vehicle,
        start,
        Vec3::x(),
        goal,
        Vec::new(),
    )
    .unwrap()
}
