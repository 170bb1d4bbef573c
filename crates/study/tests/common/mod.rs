//! The shipped robot and tree, shared by the study's tests.
#![allow(dead_code)]

use kinoplan_plan::Termination;
use kinoplan_plan::arm::ArmSpace;
use kinoplan_plan::arm::rrtconnect::{self, RrtConnectSettings};
use kinoplan_study::orchard::Orchard;
use kinoplan_study::prune::goal_configurations;
use kinoplan_testkit::config;
use kinoplan_ur5::{Joints, Robot};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The UR5e and the paper's tree, as shipped.
pub struct World {
    pub robot: Robot,
    pub scene: Orchard,
}

impl World {
    pub fn new() -> Self {
        Self {
            robot: Robot::load(&config("ur5e.toml")).unwrap(),
            scene: Orchard::load(&config("orchard.toml")).unwrap(),
        }
    }

    /// The space for cutting branch `id`, with the scene's contact margin.
    pub fn space(&self, id: u32) -> ArmSpace<'_> {
        ArmSpace::new(
            &self.robot,
            self.scene.obstacles(),
            self.scene.obstacle_index(id),
            self.scene.planner.contact_margin,
        )
    }

    /// The valid goal configurations of branch `id`'s cutting pose.
    pub fn goals(&self, space: &ArmSpace, id: u32) -> Vec<Joints> {
        let pose = self.scene.cutting_pose(self.scene.branch(id).unwrap());
        goal_configurations(space, &self.robot.home, &pose).valid
    }

    /// A path home → one of branch `id`'s goals by RRT-Connect with the
    /// default settings, seeded with `seed`, if it finds one.
    pub fn connect(&self, space: &ArmSpace, id: u32, seed: u64) -> Option<Vec<Joints>> {
        let goals = self.goals(space, id);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rrtconnect::solve(
            space,
            &self.robot.home,
            &goals,
            &RrtConnectSettings::default(),
            &mut rng,
            &Termination::none(),
        )
        .ok()
        .map(|r| r.path)
    }
}
