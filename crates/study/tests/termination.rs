//! Every arm planner and simplifier honours the termination condition: on a
//! case that would run far longer (budgets of a billion), a 250 ms limit ends
//! it within twice the limit, with the time limit as its reason.

use std::time::{Duration, Instant};

mod common;

use common::World;
use kinoplan_plan::arm::configurations_evaluated;
use kinoplan_plan::arm::optimize::{OptimizeFailure, OptimizeSettings, optimize};
use kinoplan_plan::arm::rrt;
use kinoplan_plan::arm::rrtconnect::{self, RrtConnectSettings};
use kinoplan_plan::arm::smooth::{densify, greedy_shortcut, node_elimination, shortcut};
use kinoplan_plan::{Budget, PlanError, Termination};
use kinoplan_ur5::Joints;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const LIMIT: Duration = Duration::from_millis(250);

/// Run `f` under a fresh 250 ms termination; check it ended within twice
/// that, and return its result.
fn timed<T>(what: &str, f: impl FnOnce(&Termination) -> T) -> T {
    let term = Termination::after(LIMIT);
    let t = Instant::now();
    let out = f(&term);
    let took = t.elapsed();
    assert!(took < 2 * LIMIT, "{what} ran {took:?} on a {LIMIT:?} limit");
    out
}

fn assert_time_limit(what: &str, e: &PlanError) {
    match e {
        PlanError::NoPath {
            budget: Budget::Time(d),
            ..
        } => assert_eq!(*d, LIMIT, "{what}"),
        other => panic!("{what}: expected the time limit, got {other}"),
    }
    assert!(e.to_string().contains("time limit"), "{what}: {e}");
}

#[test]
fn rrt_stops_at_the_time_limit() {
    let w = World::new();
    // The paper's RRT, orientation held from home, cannot reach branch 3.
    // The paper's RRT holding the cut's orientation from home on cannot
    // reach branch 7's pre-cut pose.
    let space = w.space(7);
    let goals = w.goals(7);
    let pre_cut = w.robot.tcp_pose(&goals[0]);
    let target = pre_cut.translation.vector;
    let settings = rrt::RrtSettings {
        max_iterations: 1_000_000_000,
        orientation: rrt::Orientation::Hold,
        ..w.scene.planner.rrt(&space.tcp(&w.home), &target)
    };
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let r = timed("rrt", |term| {
        rrt::solve(
            &space,
            &w.home,
            &pre_cut.rotation,
            &target,
            &goals,
            &settings,
            &mut rng,
            term,
        )
    });
    assert_time_limit("rrt", &r.unwrap_err());
}

#[test]
fn rrtconnect_stops_at_the_time_limit() {
    let w = World::new();
    let space = w.space(8);
    let goals = w.goals(8);
    // A tiny step: each connect crawls, and the budget is a billion.
    let settings = RrtConnectSettings {
        step: 1e-5,
        max_iterations: 1_000_000_000,
        ..RrtConnectSettings::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let r = timed("rrtconnect", |term| {
        rrtconnect::solve(&space, &w.home, &goals, &settings, &mut rng, term)
    });
    assert_time_limit("rrtconnect", &r.unwrap_err());
}

#[test]
fn simplifiers_stop_at_the_time_limit() {
    let w = World::new();
    let space = w.space(8);
    // Node elimination over a path cut into 10 µrad steps: hundreds of
    // thousands of triples.
    let long = densify(&w.connect(&space, 8, 1).unwrap(), 1e-5);
    assert!(long.len() > 100_000, "{}", long.len());
    let r = timed("node elimination", |term| {
        node_elimination(&space, &long, term)
    });
    assert_time_limit("node elimination", &r.unwrap_err());
    // Shortcutting measures every waypoint of that path before its first
    // attempt.
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let r = timed("shortcut of a long path", |term| {
        shortcut(&space, &long, 10, &mut rng, term)
    });
    assert_time_limit("shortcut of a long path", &r.unwrap_err());
    // Greedy shortcutting measures every waypoint too, then joins them in a
    // few long motions: on `long` it finishes in about the limit (252 ms
    // here, release build; in a first version of this test it finished
    // inside it on CI), so it is given a path ten times as dense, whose
    // measuring alone takes ten times the limit (2.58 s, release build).
    let longer = densify(&w.connect(&space, 8, 1).unwrap(), 1e-6);
    let r = timed("greedy shortcut of a long path", |term| {
        greedy_shortcut(&space, &longer, term)
    });
    assert_time_limit("greedy shortcut of a long path", &r.unwrap_err());
    // A billion random shortcut attempts.
    let path = w.connect(&space, 8, 1).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let r = timed("shortcut", |term| {
        shortcut(&space, &path, 1_000_000_000, &mut rng, term)
    });
    assert_time_limit("shortcut", &r.unwrap_err());
}

/// Branch 8's world, its RRT-Connect path and optimiser settings with
/// `waypoints` interior waypoints, `samples` per motion and ten million
/// evaluations (optimised in the world's `clear_space(8)`).
fn branch_8_problem(waypoints: usize, samples: usize) -> (World, Vec<Joints>, OptimizeSettings) {
    let w = World::new();
    let path = w.connect(&w.space(8), 8, 1).unwrap();
    let settings = OptimizeSettings {
        waypoints,
        samples,
        max_evals: 10_000_000,
        ..OptimizeSettings::default()
    };
    (w, path, settings)
}

/// The optimiser on [`branch_8_problem`] stops at the 250 ms limit, with
/// the time limit as its reason.
fn optimizer_stops_with(waypoints: usize, samples: usize) {
    let (w, path, settings) = branch_8_problem(waypoints, samples);
    let r = timed("optimize", |term| {
        optimize(&w.clear_space(8), &path, &settings, term)
    });
    match r {
        Err(OptimizeFailure::Budget(Budget::Time(d))) => assert_eq!(d, LIMIT),
        other => panic!("optimize: expected the time limit, got {other:?}"),
    }
}

/// 40 waypoints (240 variables), the default samples.
#[test]
fn optimizer_stops_at_the_time_limit() {
    optimizer_stops_with(40, OptimizeSettings::default().samples);
}

/// A large program (100 waypoints, the scene file's most, and 400 samples
/// per motion: 601 variables, ~4·10⁴ rows): one quadratic program runs
/// past the limit (0.64–0.73 s in all when the SQP did not pass the
/// termination into its solver), which now stops inside it.
#[test]
fn optimizer_stops_at_the_time_limit_inside_a_large_program() {
    optimizer_stops_with(100, 400);
}

/// The scene file's largest counts (100 waypoints × 1 000 samples, ~10⁵
/// certificates per evaluation of the path, ~0.2 s in a release build):
/// the evaluations, the linearisations, the program's factorisations and
/// the final proof's sampled clearance each ask the termination as they go.
/// Within twice the limit held here before they did too (the overrun, a
/// 1 s limit ending at 1.29 s in `planarm prune`, is below this test's
/// margin); the exact check of the first evaluation's questions is the
/// next test, by work.
#[test]
fn optimizer_stops_at_the_time_limit_at_the_largest_counts() {
    optimizer_stops_with(100, 1000);
}

/// The same counts with the time already up, measured in work rather than
/// time (so exactly): the optimiser stops within the first
/// `TERM_EVERY` = 256 certificates of its first evaluation, which it used to
/// finish (~10⁵ of them) before it first asked.
#[test]
fn an_expired_optimizer_stops_early_in_its_first_evaluation() {
    let (w, path, settings) = branch_8_problem(100, 1000);
    let clear = w.clear_space(8);
    let term = Termination::after(Duration::ZERO);
    let before = configurations_evaluated();
    let r = optimize(&clear, &path, &settings, &term);
    let work = configurations_evaluated() - before;
    assert!(
        matches!(r, Err(OptimizeFailure::Budget(Budget::Time(_)))),
        "{r:?}"
    );
    assert!(work <= 256, "{work} configurations after the limit");
}

#[test]
fn an_expired_termination_stops_everything_at_once() {
    let w = World::new();
    let space = w.space(8);
    let path = w.connect(&space, 8, 1).unwrap();
    let term = Termination::after(Duration::ZERO);
    assert!(term.expired());
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    assert_time_limit_zero(node_elimination(&space, &path, &term).unwrap_err());
    assert_time_limit_zero(shortcut(&space, &path, 10, &mut rng, &term).unwrap_err());
    assert_time_limit_zero(greedy_shortcut(&space, &path, &term).unwrap_err());
    let goals = w.goals(8);
    assert_time_limit_zero(
        rrtconnect::solve(
            &space,
            &w.home,
            &goals,
            &RrtConnectSettings::default(),
            &mut rng,
            &term,
        )
        .unwrap_err(),
    );
    assert!(matches!(
        optimize(&space, &path, &OptimizeSettings::default(), &term),
        Err(OptimizeFailure::Budget(Budget::Time(_)))
    ));
}

fn assert_time_limit_zero(e: PlanError) {
    assert!(
        matches!(
            e,
            PlanError::NoPath {
                budget: Budget::Time(Duration::ZERO),
                ..
            }
        ),
        "{e}"
    );
}
