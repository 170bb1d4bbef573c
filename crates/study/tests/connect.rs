//! The study's RRT-Connect schedules (`kinoplan_study::prune::connect`): a
//! search towards the goal nearest home alone and one towards all goals,
//! side by side with the first path found the result (`Race`), or one after
//! the other (`NearestFirst`, the tour's).

mod common;

use common::World;
use kinoplan_plan::arm::rrtconnect::{self, RrtConnectSettings};
use kinoplan_plan::{PlanResult, Termination};
use kinoplan_study::prune::{ALL_GOALS_STREAM, GoalSchedule, NEAREST_GOAL_SHARE, connect};
use kinoplan_ur5::Joints;
use kinoplan_ur5::ik::displacement;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The study's RRT-Connect on branch `id`, scene settings, seeded `seed`;
/// it must succeed.
fn plan(w: &World, id: u32, seed: u64, schedule: GoalSchedule) -> PlanResult<Joints> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    connect(
        w.scene.planner.rrt_connect(),
        schedule,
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

/// The two searches' budgets as `connect` splits the scene's.
fn budgets(w: &World) -> (RrtConnectSettings, RrtConnectSettings) {
    let s = w.scene.planner.rrt_connect();
    let share = (s.max_iterations as f64 * NEAREST_GOAL_SHARE) as usize;
    (
        RrtConnectSettings {
            max_iterations: share,
            ..s.clone()
        },
        RrtConnectSettings {
            max_iterations: s.max_iterations - share,
            ..s
        },
    )
}

/// The race is exactly its two searches run alone, each on its own stream:
/// the nearest-goal search's path when it finds one in as many iterations
/// as the all-goals search or fewer (it steps first in each round), else
/// the all-goals search's; the work counted is both searches' up to that
/// round. Branch 3's nearest goal is never reached (it lies beyond a
/// shoulder flip the branches block), branch 8's is within the race in
/// some seeds and not in others, branch 2's at the first iteration.
#[test]
fn the_race_is_its_two_searches_run_alone() {
    let w = World::new();
    let (first, rest) = budgets(&w);
    let none = Termination::none();
    let mut winners = [0usize; 2];
    for id in [2, 3, 8] {
        let goals = w.goals(id);
        assert!(goals.len() > 1, "branch {id}");
        let space = w.space(id);
        let near = nearest(&goals, &w.home);
        for seed in 1..=6 {
            let rng = ChaCha8Rng::seed_from_u64(seed);
            let alone_near =
                rrtconnect::solve(&space, &w.home, &[near], &first, &mut rng.clone(), &none);
            let mut all_rng = rng.clone();
            all_rng.set_stream(ALL_GOALS_STREAM);
            let alone_all = rrtconnect::solve(&space, &w.home, &goals, &rest, &mut all_rng, &none)
                .expect("the all-goals search reaches a goal");
            let m = alone_all.stats.iterations;
            let r = plan(&w, id, seed, GoalSchedule::Race);
            let (path, iterations) = match alone_near {
                Ok(a) if a.stats.iterations <= m => {
                    winners[0] += 1;
                    (a.path, 2 * a.stats.iterations - 1)
                }
                other => {
                    winners[1] += 1;
                    let near_ran = match other {
                        Ok(_) => m,
                        Err(_) => m.min(first.max_iterations),
                    };
                    (alone_all.path, near_ran + m)
                }
            };
            assert_eq!(r.path, path, "branch {id} seed {seed}");
            assert_eq!(r.stats.iterations, iterations, "branch {id} seed {seed}");
            assert!(space.path_is_valid(&r.path));
            if id == 2 {
                assert_eq!(r.stats.iterations, 1, "seed {seed}: reached at once");
            }
            if id == 3 {
                assert_ne!(*r.path.last().unwrap(), near, "seed {seed}");
                // Found well before the nearest-goal search's share ran out
                // (the old schedule spent all of it first).
                assert!(r.stats.iterations < first.max_iterations, "seed {seed}");
            }
        }
    }
    assert!(winners[0] > 0 && winners[1] > 0, "{winners:?}");
}

/// `NearestFirst` is the nearest-goal search alone, then, where it fails
/// within its share, the all-goals search continuing the same generator:
/// the same paths and work as the two run one after the other. Branch 3's
/// nearest goal is never reached, so every seed spends the whole share
/// there; branch 8's is reached in some seeds.
#[test]
fn nearest_first_is_its_two_searches_one_after_the_other() {
    let w = World::new();
    let (first, rest) = budgets(&w);
    let none = Termination::none();
    let mut second_ran = [0usize; 2];
    for id in [3, 8] {
        let goals = w.goals(id);
        let space = w.space(id);
        let near = nearest(&goals, &w.home);
        for seed in 1..=6 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let (path, iterations, restarts) =
                match rrtconnect::solve(&space, &w.home, &[near], &first, &mut rng, &none) {
                    Ok(a) => (a.path, a.stats.iterations, 0),
                    Err(_) => {
                        let b = rrtconnect::solve(&space, &w.home, &goals, &rest, &mut rng, &none)
                            .expect("the all-goals search reaches a goal");
                        (b.path, first.max_iterations + b.stats.iterations, 1)
                    }
                };
            second_ran[restarts] += 1;
            let r = plan(&w, id, seed, GoalSchedule::NearestFirst);
            assert_eq!(r.path, path, "branch {id} seed {seed}");
            assert_eq!(r.stats.iterations, iterations, "branch {id} seed {seed}");
            assert_eq!(r.stats.restarts, restarts, "branch {id} seed {seed}");
            assert!(space.path_is_valid(&r.path));
            if id == 3 {
                assert_eq!(restarts, 1, "seed {seed}: branch 3's nearest goal");
            }
        }
    }
    assert!(second_ran[0] > 0 && second_ran[1] > 0, "{second_ran:?}");
}

/// A reachable nearest goal at the first iteration (branches 1, 2, 4): the
/// path ends there and the all-goals search never runs, in either
/// schedule.
#[test]
fn a_nearest_goal_reached_at_once_is_the_one_reached() {
    let w = World::new();
    for schedule in [GoalSchedule::Race, GoalSchedule::NearestFirst] {
        for id in [1, 2, 4] {
            let goals = w.goals(id);
            for seed in 1..=3 {
                let r = plan(&w, id, seed, schedule);
                assert_eq!(
                    *r.path.last().unwrap(),
                    nearest(&goals, &w.home),
                    "{schedule:?} branch {id} seed {seed}"
                );
                assert_eq!(
                    r.stats.iterations, 1,
                    "{schedule:?} branch {id} seed {seed}"
                );
                assert_eq!(r.stats.restarts, 0, "{schedule:?} branch {id} seed {seed}");
            }
        }
    }
}
