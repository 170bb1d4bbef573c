//! Property tests of turn-constrained RRT* and of turn-feasible shortcutting.

mod common;

use common::random_scenario;
use kinoplan_fixedwing::validate;
use kinoplan_plan::fw::fpp::{self, FppSettings};
use kinoplan_plan::fw::rrtstar::{self, RrtStarSettings};
use kinoplan_plan::fw::shortcut::{ShortcutSettings, shortcut};
use kinoplan_plan::{PlanError, Termination};
use kinoplan_testkit::check_counting;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn small(radius_factor: f64) -> RrtStarSettings {
    RrtStarSettings {
        max_nodes: 400,
        max_reruns: 3,
        max_samples: 8000,
        neighbor_radius: 15.0 * radius_factor,
        ..RrtStarSettings::default()
    }
}

/// After growth every edge of the tree is still a valid motion of the space
/// (rewiring never broke a turn into a child) and costs match the parent
/// links; every RRT* path is flyable, and a failure has used every re-run.
#[test]
fn rrtstar_paths_and_trees_are_flyable() {
    let cases = 64;
    let solved = check_counting(
        file!(),
        cases,
        (
            random_scenario(),
            0u64..1000,
            prop::sample::select(vec![1.0, 2.5, 4.0]),
        ),
        |(rs, seed, radius_factor)| {
            let s = rs.build();
            prop_assume!(s.is_some(), "start and goal coincide");
            let s = s.unwrap();
            let set = small(radius_factor);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let (tree, _) = rrtstar::grow(&s, &set, &mut rng, &Termination::none());
            let nodes = tree.nodes();
            for (i, n) in nodes.iter().enumerate().skip(1) {
                let p = &nodes[n.parent.unwrap() as usize];
                prop_assert!(
                    tree.space()
                        .motion_is_valid(&p.incoming, &p.pos, &n.pos, false),
                    "edge into node {i}"
                );
                prop_assert!(((n.pos - p.pos).normalize() - n.incoming).norm() < 1e-9);
                prop_assert!((n.cost - p.cost - (n.pos - p.pos).norm()).abs() < 1e-6);
            }
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            match rrtstar::solve(&s, &set, &mut rng, &Termination::none()) {
                Ok(r) => {
                    let rep = validate(&s, &r.path);
                    prop_assert!(rep.flyable(), "{:?}", rep.violations);
                    prop_assert!((rep.length - r.cost).abs() < 1e-6);
                    prop_assert!(r.stats.restarts <= set.max_reruns);
                    Ok(true)
                }
                Err(PlanError::NoPath { stats, .. }) => {
                    prop_assert_eq!(stats.restarts, set.max_reruns);
                    Ok(false)
                }
                Err(e) => Err(TestCaseError::fail(format!("unexpected failure {e}"))),
            }
        },
    );
    assert!(solved >= 50, "only {solved} of {cases} solved");
}

/// Shortcutting keeps FPP and RRT* paths flyable and never lengthens them.
#[test]
fn shortcut_keeps_paths_flyable_and_never_longer() {
    let cases = 64;
    let shortened = check_counting(
        file!(),
        cases,
        (random_scenario(), 0u64..1000, any::<bool>()),
        |(rs, seed, use_rrt)| {
            let s = rs.build();
            prop_assume!(s.is_some(), "start and goal coincide");
            let s = s.unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let found = if use_rrt {
                rrtstar::solve(&s, &small(2.0), &mut rng, &Termination::none())
            } else {
                let set = FppSettings {
                    max_nodes: 20_000,
                    ..FppSettings::default()
                };
                fpp::solve(&s, &set, &mut rng, &Termination::none())
            };
            let Ok(r) = found else { return Ok(false) };
            let before = validate(&s, &r.path);
            prop_assert!(before.flyable());
            let short = shortcut(
                &s,
                &r.path,
                &ShortcutSettings::default(),
                &mut rng,
                &Termination::none(),
            );
            let after = validate(&s, &short);
            prop_assert!(after.flyable(), "{:?}", after.violations);
            prop_assert!(
                after.length <= before.length + 1e-9,
                "{} > {}",
                after.length,
                before.length
            );
            prop_assert!(short.len() <= r.path.len());
            Ok(true)
        },
    );
    assert!(shortened >= 55, "only {shortened} of {cases} paths");
}
