//! The cutting-pose search decides each pose it tries from only the IK
//! solutions that decide it (`kinoplan_study::cut::pose_meets`) and
//! evaluates whole only the pose it chooses; the search is the same as one
//! that evaluates every pose whole exactly when the two agree on every pose.

mod common;

use common::World;
use kinoplan_study::cut::{
    Feasibility, PoseAngles, PoseMode, PoseSearch, Side, evaluate_pose, pose_meets, search_pose,
};
use kinoplan_study::orchard::SearchSettings;

/// Every branch, elevations every 10°, three rolls, both sides: the quick
/// decision is the whole evaluation's, at both levels, and both answers
/// occur at each level (so neither decision can be constant).
#[test]
fn a_pose_is_decided_as_its_whole_evaluation_decides() {
    let w = World::new();
    let depth = w.scene.cut_depth;
    let mut seen = [[0usize; 2]; 2];
    for b in &w.scene.branches {
        let ctx = common::context(&w, b.id);
        for side in [Side::Away, Side::Towards] {
            for k in 0..36 {
                for roll in [-10.0f64, 0.0, 5.0] {
                    let angles = PoseAngles {
                        elevation: f64::to_radians(-180.0 + 10.0 * k as f64),
                        roll: roll.to_radians(),
                        side,
                    };
                    let e = evaluate_pose(&ctx, depth, angles);
                    for (i, (level, whole)) in [
                        (Feasibility::AllMethods, e.usable_by_all()),
                        (Feasibility::Reachable, e.feasible()),
                    ]
                    .into_iter()
                    .enumerate()
                    {
                        assert_eq!(
                            pose_meets(&ctx, depth, angles, level),
                            whole,
                            "branch {} {side:?} at {:.0}°, roll {roll}°, {level:?}",
                            b.id,
                            angles.elevation.to_degrees()
                        );
                        seen[i][usize::from(whole)] += 1;
                    }
                }
            }
        }
    }
    assert!(seen.iter().flatten().all(|&n| n > 0), "{seen:?}");
}

/// A bisection tolerance of 0 (the scene file refuses anything below
/// 1e-9°, but a library caller may pass one) still ends, within a minute:
/// the bisection stops where no float lies strictly inside its interval,
/// within 1e-12 rad of where a 1e-12 rad tolerance stops (both follow the
/// same midpoints), and tries more poses than it.
#[test]
fn a_zero_bisection_tolerance_ends_at_the_float_resolution() {
    let (send, receive) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let w = World::new();
        // Branch 7's requested pose is infeasible: the scan and its
        // bisection run.
        let ctx = common::context(&w, 7);
        let search = |tolerance: f64| {
            let settings = SearchSettings {
                tolerance,
                ..w.scene.search
            };
            let s: PoseSearch = search_pose(
                &ctx,
                w.scene.cut_depth,
                w.scene.pose,
                PoseMode::Search,
                &settings,
            );
            let chosen = s.chosen.expect("a pose").pose.angles.elevation;
            (chosen, s.candidates.len())
        };
        send.send((search(0.0), search(1e-12), w.scene.pose.elevation))
            .unwrap();
    });
    let (exact, fine, requested) = receive
        .recv_timeout(std::time::Duration::from_secs(60))
        .expect("the search ends");
    assert_ne!(fine.0, requested, "the search moved the pose");
    assert!((exact.0 - fine.0).abs() <= 1e-12, "{exact:?} {fine:?}");
    assert!(exact.1 > fine.1, "{exact:?} {fine:?}");
}
