//! Property tests of FPP and of the validator on random scenarios.

mod common;

use common::random_scenario;
use kinoplan_fixedwing::{Vec3, Violation, validate};
use kinoplan_geom::Shape;
use kinoplan_plan::fw::fpp::{FppSettings, solve};
use kinoplan_plan::{PlanError, Termination};
use kinoplan_testkit::check_counting;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn settings(exact: bool) -> FppSettings {
    let s = FppSettings {
        max_nodes: 20_000,
        max_restarts: 5,
        ..FppSettings::default()
    };
    if exact { s.paper_exact() } else { s }
}

fn rot_z(v: &Vec3, a: f64) -> Vec3 {
    let (s, c) = a.sin_cos();
    Vec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

/// Every path FPP returns is flyable; failures name a budget that ran out.
/// Most random scenarios are solved, so the flyability check is exercised.
#[test]
fn fpp_paths_pass_the_validator() {
    let cases = 96;
    let solved = check_counting(
        file!(),
        cases,
        (random_scenario(), 0u64..1000, any::<bool>()),
        |(rs, seed, exact)| {
            let s = rs.build();
            prop_assume!(s.is_some(), "start and goal coincide");
            let s = s.unwrap();
            let set = settings(exact);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            match solve(&s, &set, &mut rng, &Termination::none()) {
                Ok(r) => {
                    let rep = validate(&s, &r.path);
                    prop_assert!(rep.flyable(), "{:?}", rep.violations);
                    prop_assert!((rep.length - r.cost).abs() < 1e-6);
                    prop_assert!(r.stats.nodes <= set.max_nodes);
                    // Every turn within θ_max / φ_max, every segment clear by r.
                    let v = &s.vehicle;
                    prop_assert!(rep.max_yaw_step() <= v.theta_max() + 1e-9);
                    prop_assert!(rep.max_pitch_step() <= v.phi_max() + 1e-9);
                    prop_assert!(rep.min_clearance() >= v.safety_radius);
                    Ok(true)
                }
                Err(PlanError::NoPath { stats, .. }) => {
                    prop_assert!(stats.nodes <= set.max_nodes);
                    Ok(false)
                }
                Err(e) => Err(TestCaseError::fail(format!("unexpected failure {e}"))),
            }
        },
    );
    assert!(solved >= 80, "only {solved} of {cases} solved");
}

/// The validator rejects each kind of mutant of a valid path.
#[test]
fn validator_rejects_mutants() {
    let cases = 96;
    let mutated = check_counting(
        file!(),
        cases,
        (
            random_scenario(),
            0u64..1000,
            0.0..1.0f64,
            0.01..0.6f64,
            0.05..0.95f64,
        ),
        |(rs, seed, pick, delta, frac)| {
            let s = rs.build();
            prop_assume!(s.is_some(), "start and goal coincide");
            let s = s.unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let found = solve(&s, &settings(false), &mut rng, &Termination::none());
            // Mutants need a path with an interior waypoint whose outgoing
            // segment is not the last one.
            let Ok(r) = found else { return Ok(false) };
            let path = r.path;
            if path.len() < 4 {
                return Ok(false);
            }
            prop_assert!(validate(&s, &path).flyable());
            // An interior waypoint i with a non-final outgoing segment: 1 ≤ i ≤ len − 3.
            let i = 1 + ((path.len() - 3) as f64 * pick) as usize;

            // 1. A waypoint pushed into an obstacle.
            if let Some(Shape::Sphere(sp)) = s.obstacles().shapes().first() {
                let mut m = path.clone();
                m[i] = sp.center;
                let rep = validate(&s, &m);
                let hit = rep.violations.iter().any(|v| matches!(v, Violation::Collision { segment, .. } if *segment == i - 1 || *segment == i));
                prop_assert!(hit, "{:?}", rep.violations);
            }

            // 2. A turn sharpened past θ_max (yaw rotated about the vertical).
            let mut m = path.clone();
            let incoming = path[i] - path[i - 1];
            let len = (path[i + 1] - path[i]).norm();
            let sign = if pick < 0.5 { 1.0 } else { -1.0 };
            m[i + 1] = path[i]
                + rot_z(
                    &incoming.normalize(),
                    sign * (s.vehicle.theta_max() + delta),
                ) * len;
            let rep = validate(&s, &m);
            let hit = rep
                .violations
                .iter()
                .any(|v| matches!(v, Violation::YawStep { index, .. } if *index == i));
            prop_assert!(hit, "{:?}", rep.violations);

            // 3. A segment cut shorter than r_s.
            let mut m = path.clone();
            m[i + 1] = path[i] + (path[i + 1] - path[i]) * frac;
            let rep = validate(&s, &m);
            let hit = rep
                .violations
                .iter()
                .any(|v| matches!(v, Violation::ShortSegment { segment, .. } if *segment == i));
            prop_assert!(hit, "{:?}", rep.violations);

            // 4. A path that stops short of the destination.
            let rep = validate(&s, &path[..path.len() - 1]);
            let hit = rep
                .violations
                .iter()
                .any(|v| matches!(v, Violation::GoalMismatch { .. }));
            prop_assert!(hit, "{:?}", rep.violations);
            Ok(true)
        },
    );
    assert!(mutated >= 68, "only {mutated} of {cases} paths mutated");
}
