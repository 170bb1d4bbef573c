//! Names of a scene's parts, for rendering typed failures in words.

use kinoplan_plan::arm::space::PartNames;
use kinoplan_ur5::{Body, Robot};

use crate::orchard::Orchard;

/// The arm's parts named by the robot file, the obstacles by the scene.
#[derive(Debug, Clone, Copy)]
pub struct SceneNames<'a> {
    /// The robot (its capsules' names).
    pub robot: &'a Robot,
    /// The scene (its branch numbers).
    pub orchard: &'a Orchard,
}

impl PartNames for SceneNames<'_> {
    fn part(&self, body: Body) -> String {
        self.robot.collision.body_name(body).to_string()
    }

    fn obstacle(&self, index: usize) -> String {
        self.orchard.obstacle_name(index)
    }
}
