//! The study's RRT-Connect schedule (`kinoplan_study::prune::connect`): the
//! goal nearest home alone first, for a share of the budget, then all goals.

mod common;

use common::World;
use kinoplan_plan::{PlanResult, Termination};
use kinoplan_study::prune::{NEAREST_GOAL_SHARE, connect};
use kinoplan_ur5::Joints;
use kinoplan_ur5::ik::displacement;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The study's RRT-Connect on branch `id`, scene settings, seeded `seed`;
/// it must succeed.
fn plan(w: &World, id: u32, seed: u64) -> PlanResult<Joints> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    connect(
        w.scene.planner.rrt_connect(),
        &w.space(id),
        &w.home,
        &w.goals(id),
        &mut rng,
        &Termination::none(),
    )
    .unwrap()
}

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
    let (w, id) = (World::new(), 8);
    let goals = w.goals(id);
    assert!(goals.len() > 1);
    let space = w.space(id);
    for seed in 1..=3 {
        let r = plan(&w, id, seed);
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
    let (w, id) = (World::new(), 3);
    let goals = w.goals(id);
    let near = nearest(&goals, &w.home);
    let space = w.space(id);
    let settings = w.scene.planner.rrt_connect();
    let share = (settings.max_iterations as f64 * NEAREST_GOAL_SHARE) as usize;
    for seed in 1..=3 {
        let r = plan(&w, id, seed);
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
