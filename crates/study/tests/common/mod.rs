//! The shipped robot and tree, shared by the study's tests.
#![allow(dead_code)]

use kinoplan_plan::Termination;
use kinoplan_plan::arm::ArmSpace;
use kinoplan_plan::arm::rrtconnect::{self, RrtConnectSettings};
use kinoplan_plan::arm::space::Contact;
use kinoplan_study::cut::{Approach, CutContext, CutSpaces, PoseEval};
use kinoplan_study::orchard::Orchard;
use kinoplan_study::prune::{StudyOptions, prepare_branch};
use kinoplan_testkit::config;
use kinoplan_ur5::{Joints, Robot};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The UR5e and the paper's tree, as shipped, from the scene's home.
pub struct World {
    pub robot: Robot,
    pub scene: Orchard,
    pub home: Joints,
}

impl World {
    pub fn new() -> Self {
        let robot = Robot::load(&config("ur5e.toml")).unwrap();
        let scene = Orchard::load(&config("orchard.toml")).unwrap();
        let home = scene.home_for(&robot, None).unwrap().1;
        Self { robot, scene, home }
    }

    /// The space of the way to branch `id`'s pre-cut pose: the branch an
    /// obstacle for every part, the scene's contact margin.
    pub fn space(&self, id: u32) -> ArmSpace<'_> {
        ArmSpace::new(
            &self.robot,
            self.scene.obstacles(),
            self.scene.obstacle_index(id),
            self.scene.planner.contact_margin,
        )
        .with_contact(Contact::Obstacle)
    }

    /// As [`Self::space`], the other obstacles kept at the optimiser's clearance.
    pub fn clear_space(&self, id: u32) -> ArmSpace<'_> {
        self.space(id).with_clearance(self.scene.planner.clearance)
    }

    /// Branch `id`'s cutting pose as the study chooses it.
    pub fn pose(&self, id: u32) -> PoseEval {
        let options = StudyOptions::defaults(&self.scene, &self.robot);
        prepare_branch(&self.scene, &self.robot, id, &options)
            .pose
            .chosen
            .expect("a feasible pose")
    }

    /// The pre-cut configurations of branch `id`'s chosen pose.
    pub fn goals(&self, id: u32) -> Vec<Joints> {
        self.pose(id)
            .approaches
            .iter()
            .map(Approach::pre_cut)
            .collect()
    }

    /// A path home → one of branch `id`'s pre-cut poses by RRT-Connect with
    /// the default settings, seeded with `seed`, if it finds one.
    pub fn connect(&self, space: &ArmSpace, id: u32, seed: u64) -> Option<Vec<Joints>> {
        let goals = self.goals(id);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rrtconnect::solve(
            space,
            &self.home,
            &goals,
            &RrtConnectSettings::default(),
            &mut rng,
            &Termination::none(),
        )
        .ok()
        .map(|r| r.path)
    }
}

/// The cut context of branch `id` from the scene's home (the study's).
pub fn context(w: &World, id: u32) -> CutContext<'_> {
    let cfg = &w.scene.planner;
    CutContext {
        robot: &w.robot,
        branch: w.scene.branch(id).unwrap(),
        spaces: CutSpaces {
            cut: ArmSpace::new(
                &w.robot,
                w.scene.obstacles(),
                w.scene.obstacle_index(id),
                cfg.contact_margin,
            ),
            approach: w.space(id),
            clear: w.clear_space(id),
        },
        home: w.home,
        standard_retreat: cfg.approach,
        max_retreat: cfg.max_retreat,
        clear_slack: 0.0,
    }
}
