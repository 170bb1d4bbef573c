//! Generated stress scenarios for the fixed-wing planners: the cases where a
//! greedy search dead-ends.
//!
//! Four families, drawn from [`Stream::StressScenario`] of the scenario's
//! index, so scenario `i` is the same everywhere:
//! * [`Family::WallStart`]: the start a few steps from a wall, heading into
//!   it (the first turns must already avoid it);
//! * [`Family::PocketGoal`]: the destination inside a three-sided box pocket
//!   whose opening faces away from the start;
//! * [`Family::DenseField`]: 60–250 spheres in a small workspace;
//! * [`Family::FewMotionPoints`]: a moderate field with q = 1–4 motion points.
//!
//! Every scenario is valid (start and destination clear by the safety
//! radius, the initial heading within the climb bound); `cargo xtask stress`
//! plans each with FPP and RRT* at their default budgets.

use kinoplan_fixedwing::{Scenario, Vec3, Vehicle};
use kinoplan_geom::{Aabb, Shape, Sphere, WorkspaceBox};
use rand::RngExt;

use crate::fw::{FppConfig, FwScenario, RrtStarConfig};
use crate::streams::{Stream, rng_for};

/// A family of stress scenarios.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// The start near a wall, heading into it.
    WallStart,
    /// The destination in a pocket opening away from the start.
    PocketGoal,
    /// A dense field of spheres.
    DenseField,
    /// A moderate field, q = 1–4.
    FewMotionPoints,
}

impl Family {
    /// Every family, in the order scenario indices cycle through them.
    pub const ALL: [Family; 4] = [
        Family::WallStart,
        Family::PocketGoal,
        Family::DenseField,
        Family::FewMotionPoints,
    ];

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Family::WallStart => "wall-start",
            Family::PocketGoal => "pocket-goal",
            Family::DenseField => "dense-field",
            Family::FewMotionPoints => "few-motion-points",
        }
    }
}

/// Stress scenario `index` (its family is `Family::ALL[index % 4]`), with
/// the default planner settings (q from the family). Draws again, from the
/// same stream, until the scenario is valid.
pub fn scenario(index: u64) -> (Family, FwScenario) {
    let family = Family::ALL[(index % 4) as usize];
    let mut rng = rng_for(index, Stream::StressScenario);
    let vehicle = Vehicle {
        max_climb: Some(20f64.to_radians()),
        ..Vehicle::paper()
    };
    let r = vehicle.safety_radius;
    loop {
        let (size, height) = match family {
            Family::DenseField => (rng.random_range(500.0..900.0), 150.0),
            _ => (rng.random_range(900.0..1800.0), 200.0),
        };
        let ws = WorkspaceBox {
            min: Vec3::zeros(),
            max: Vec3::new(size, size, height),
        };
        let z = rng.random_range(30.0..height - 30.0);
        let mut shapes = Vec::new();
        let (start, heading, goal) = match family {
            Family::WallStart => {
                // Near the x = 0 wall, heading into it within ±60°.
                let start = Vec3::new(
                    rng.random_range(r + 5.0..r + 45.0),
                    rng.random_range(100.0..size - 100.0),
                    z,
                );
                let yaw = std::f64::consts::PI + rng.random_range(-1.0..1.0f64);
                let heading = Vec3::new(yaw.cos(), yaw.sin(), 0.0);
                let goal = Vec3::new(size - 80.0, rng.random_range(80.0..size - 80.0), z);
                (start, heading, goal)
            }
            Family::PocketGoal => {
                let start = Vec3::new(80.0, rng.random_range(80.0..size - 80.0), z);
                let goal = Vec3::new(
                    size * rng.random_range(0.55..0.75),
                    rng.random_range(200.0..size - 200.0),
                    z,
                );
                // Walls on the start's side (−x) and both y sides; open to +x.
                let (w, d) = (rng.random_range(70.0..110.0), rng.random_range(60.0..120.0));
                let t = 20.0;
                let (lo_z, hi_z) = (0.0, height);
                shapes.push(Shape::Aabb(Aabb::new(
                    Vec3::new(goal.x - w / 2.0 - t, goal.y - w / 2.0 - t, lo_z),
                    Vec3::new(goal.x - w / 2.0, goal.y + w / 2.0 + t, hi_z),
                )));
                for side in [-1.0, 1.0] {
                    let y0 = goal.y + side * (w / 2.0 + t / 2.0);
                    shapes.push(Shape::Aabb(Aabb::new(
                        Vec3::new(goal.x - w / 2.0 - t, y0 - t / 2.0, lo_z),
                        Vec3::new(goal.x + d, y0 + t / 2.0, hi_z),
                    )));
                }
                (start, Vec3::x(), goal)
            }
            Family::DenseField | Family::FewMotionPoints => {
                let start = Vec3::new(60.0, rng.random_range(60.0..size - 60.0), z);
                let goal = Vec3::new(size - 60.0, rng.random_range(60.0..size - 60.0), z);
                (start, Vec3::x(), goal)
            }
        };
        let spheres = match family {
            Family::DenseField => rng.random_range(60..250),
            Family::FewMotionPoints => rng.random_range(10..40),
            _ => rng.random_range(5..25),
        };
        for _ in 0..spheres {
            let radius = rng.random_range(15.0..60.0);
            let center = Vec3::new(
                rng.random_range(0.0..size),
                rng.random_range(0.0..size),
                rng.random_range(0.0..height),
            );
            // Keep the start and the destination themselves free.
            if (center - start).norm() < radius + r + 25.0
                || (center - goal).norm() < radius + r + 25.0
            {
                continue;
            }
            shapes.push(Shape::Sphere(Sphere { center, radius }));
        }
        let name = format!("stress-{index}-{}", family.name());
        let Ok(s) = Scenario::from_parts(&name, ws, vehicle, start, heading, goal, shapes) else {
            continue;
        };
        let fpp = FppConfig {
            motion_points: match family {
                Family::FewMotionPoints => rng.random_range(1..=4),
                _ => FppConfig::default().motion_points,
            },
            ..FppConfig::default()
        };
        return (
            family,
            FwScenario {
                scenario: s,
                fpp,
                rrtstar: RrtStarConfig::default(),
            },
        );
    }
}

/// Is scenario `s`'s problem solvable at all by a first step? (Some heading
/// within the turn limit from the start keeps clear for one step.) A quick
/// filter for reports; planners decide the rest.
pub fn start_is_open(s: &Scenario) -> bool {
    let space = kinoplan_plan::fw::space::FwSpace::new(s);
    let v = &s.vehicle;
    let (yaw, pitch) = kinoplan_fixedwing::yaw_pitch(&s.start_heading);
    (0..=64).any(|k| {
        let dyaw = (k as f64 / 32.0 - 1.0) * v.theta_max();
        let p = s.start + kinoplan_fixedwing::direction(yaw + dyaw, pitch) * v.step();
        space.segment_is_clear(&s.start, &p)
    })
}
