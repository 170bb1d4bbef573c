//! The study's RRT-Connect schedule (`kinoplan_study::prune::connect`): the
//! goal nearest home alone first, for a share of the budget, then all goals.

mod common;

use common::World;
use kinoplan_plan::Termination;
use kinoplan_study::prune::{NEAREST_GOAL_SHARE, connect};
use kinoplan_ur5::Joints;
use kinoplan_ur5::ik::displacement;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn nearest(goals: &[Joints], home: &Joints) -> Joints {
    *goals
        .iter()
        .min_by(|a, b| displacement(a, home).total_cmp(&displacement(b, home)))
        .unwrap()
}

/// Branch 8's nearest pre-cut pose is reachable (within 366 iterations in
/// 40 seeds): the path ends there, found by the first attempt.
#[test]
fn a_reachable_nearest_goal_is_the_one_reached() {
    let w = World::new();
    let goals = w.goals(8);
    assert!(goals.len() > 1);
    let space = w.space(8);
    let settings = w.scene.planner.rrt_connect();
    for seed in 1..=3 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let r = connect(
            settings.clone(),
            &space,
            &w.home,
            &goals,
            &mut rng,
            &Termination::none(),
        )
        .unwrap();
        assert_eq!(
            *r.path.last().unwrap(),
            nearest(&goals, &w.home),
            "seed {seed}"
        );
        assert_eq!(r.stats.restarts, 0, "seed {seed}");
        assert!(space.path_is_valid(&r.path));
    }
}

/// Branch 3's nearest pre-cut pose lies beyond a shoulder flip the branches
/// block: the first attempt gives up after its share of the budget and the
/// second reaches another goal, well within the rest (the old schedule spent
/// half the budget on the first attempt).
#[test]
fn an_unreachable_nearest_goal_holds_only_its_share() {
    let w = World::new();
    let goals = w.goals(3);
    let near = nearest(&goals, &w.home);
    let space = w.space(3);
    let settings = w.scene.planner.rrt_connect();
    let share = (settings.max_iterations as f64 * NEAREST_GOAL_SHARE) as usize;
    for seed in 1..=3 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let r = connect(
            settings.clone(),
            &space,
            &w.home,
            &goals,
            &mut rng,
            &Termination::none(),
        )
        .unwrap();
        assert_ne!(*r.path.last().unwrap(), near, "seed {seed}");
        assert!(goals.contains(r.path.last().unwrap()));
        assert_eq!(r.stats.restarts, 1, "seed {seed}");
        assert!(r.stats.iterations > share, "seed {seed}: {:?}", r.stats);
        assert!(
            r.stats.iterations < settings.max_iterations / 2,
            "seed {seed}: {:?}",
            r.stats
        );
        assert!(space.path_is_valid(&r.path));
    }
}
