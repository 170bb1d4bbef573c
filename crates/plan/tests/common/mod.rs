//! Random fixed-wing scenarios for property tests.
#![allow(dead_code)]

use kinoplan_fixedwing::{Scenario, Vec3, Vehicle};
use kinoplan_geom::{Shape, SignedDistance, Sphere, WorkspaceBox};
use proptest::prelude::*;

/// The paper's airframe with a 20° climb bound.
pub fn paper_vehicle() -> Vehicle {
    Vehicle {
        max_climb: Some(20f64.to_radians()),
        ..Vehicle::paper()
    }
}

/// Raw ingredients of a random scenario.
#[derive(Debug, Clone)]
pub struct RandomScenario {
    pub spheres: Vec<(Vec3, f64)>,
    pub start: Vec3,
    pub yaw: f64,
    pub pitch: f64,
    pub goal: Vec3,
}

fn point(lo: Vec3, hi: Vec3) -> impl Strategy<Value = Vec3> {
    (lo.x..hi.x, lo.y..hi.y, lo.z..hi.z).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// A random sphere field in a 1000 × 1000 × 200 m workspace, a random start
/// and initial heading (any yaw, pitch within ±10°), a random destination.
pub fn random_scenario() -> impl Strategy<Value = RandomScenario> {
    (
        prop::collection::vec(
            (
                point(Vec3::new(0.0, 0.0, 0.0), Vec3::new(1000.0, 1000.0, 150.0)),
                15.0..90.0f64,
            ),
            0..30,
        ),
        point(Vec3::new(20.0, 20.0, 20.0), Vec3::new(980.0, 980.0, 180.0)),
        -std::f64::consts::PI..std::f64::consts::PI,
        -0.17..0.17f64,
        point(Vec3::new(20.0, 20.0, 20.0), Vec3::new(980.0, 980.0, 180.0)),
    )
        .prop_map(|(spheres, start, yaw, pitch, goal)| RandomScenario {
            spheres,
            start,
            yaw,
            pitch,
            goal,
        })
}

impl RandomScenario {
    /// The scenario, dropping spheres too close to the start or the goal
    /// (so that the problem is well posed); `None` if start and goal coincide.
    pub fn build(&self) -> Option<Scenario> {
        let ws = WorkspaceBox {
            min: Vec3::zeros(),
            max: Vec3::new(1000.0, 1000.0, 200.0),
        };
        let v = paper_vehicle();
        let shapes: Vec<Shape> = self
            .spheres
            .iter()
            .map(|(c, r)| Sphere {
                center: *c,
                radius: *r,
            })
            .filter(|s| {
                s.point_distance(&self.start) > v.safety_radius + 1.0
                    && s.point_distance(&self.goal) > v.safety_radius + 1.0
            })
            .map(Shape::Sphere)
            .collect();
        let heading = kinoplan_fixedwing::direction(self.yaw, self.pitch);
        Scenario::from_parts("random", ws, v, self.start, heading, self.goal, shapes).ok()
    }
}
