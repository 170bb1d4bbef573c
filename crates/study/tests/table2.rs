//! The paper's Table 2 under our model: why its pattern (branches 2 and 6
//! reachable in the ideal pose, 8 blocked by branch 7) does not come out,
//! checked on the shipped tree. README, "What the paper's Table 2 allows".

mod common;

use common::World;
use kinoplan_geom::ObstacleId;
use kinoplan_plan::arm::space::Blocker;
use kinoplan_study::cut::{CutPose, GoalBlock, PoseAngles, Side, evaluate_pose};
use kinoplan_study::prune::{StudyOptions, prepare_branch};
use kinoplan_ur5::Body;

fn box_to_branch(w: &World, pose: &CutPose, id: u32) -> f64 {
    let i = w.scene.obstacle_index(id).unwrap();
    w.scene.obstacles().shapes()[i].obb_distance(&pose.cutter_box(&w.robot))
}

fn ideal(w: &World, id: u32) -> CutPose {
    w.scene.cutting_pose_at(
        w.scene.branch(id).unwrap(),
        PoseAngles {
            elevation: 0.0,
            roll: 0.0,
            side: Side::Away,
        },
    )
}

/// Branch 6's ideal pose is blocked by the cutter itself: the box reaches
/// into branch 7, so no arm model (no link radii, no IK solution) frees it.
#[test]
fn the_cutter_box_itself_blocks_branch_6s_ideal_pose() {
    let w = World::new();
    let d = box_to_branch(&w, &ideal(&w, 6), 7);
    assert!(d < -0.01, "the box is {d} m from branch 7");
    // Every IK solution is ruled out.
    let options = StudyOptions {
        pose: kinoplan_study::cut::PoseMode::Ideal,
        ..StudyOptions::defaults(&w.scene, &w.robot)
    };
    let p = prepare_branch(&w.scene, &w.robot, 6, &options);
    assert!(p.pose.chosen.is_none());
    assert!(p.pose.requested.checks.iter().all(|c| c.blocked.is_some()));
    // And the pose says so: the box's own obstacle, at the box's distance.
    let b7 = w.scene.obstacle_index(7).unwrap();
    let c = p
        .pose
        .requested
        .cutter
        .expect("the cutter box blocks the pose");
    assert_eq!(c.obstacle, ObstacleId::Shape(b7));
    assert!((c.distance - d).abs() < 1e-12, "{c:?} against {d}");
}

/// Wherever the cutter box alone is said to block a pose, no IK solution of
/// it is usable, on every branch over a scan of poses around it (so the
/// margin the box is held to is never more than the cut space asks of
/// every part); and the scan meets poses of both kinds.
#[test]
fn a_pose_the_cutter_box_blocks_has_no_usable_ik_solution() {
    let w = World::new();
    let (mut boxed, mut usable) = (0, 0);
    for b in &w.scene.branches {
        let ctx = common::context(&w, b.id);
        for k in 0..24 {
            for roll in [-10.0f64, 0.0, 10.0] {
                let angles = PoseAngles {
                    elevation: f64::to_radians(-180.0 + 15.0 * k as f64),
                    roll: roll.to_radians(),
                    side: Side::Away,
                };
                let e = evaluate_pose(&ctx, w.scene.cut_depth, angles);
                if e.cutter.is_some() {
                    boxed += 1;
                    assert!(
                        e.checks.iter().all(|c| c.blocked.is_some()),
                        "branch {} at {:.0}°, roll {roll}°: {:?}",
                        b.id,
                        angles.elevation.to_degrees(),
                        e.cutter
                    );
                } else if !e.approaches.is_empty() {
                    usable += 1;
                }
            }
        }
    }
    assert!(
        boxed > 50 && usable > 50,
        "{boxed} boxed, {usable} usable poses"
    );
}

/// Branch 2's ideal pose: the box clears branch 3 by a few millimetres, but
/// the wrist (its real size) hits branch 3 in every IK solution IK gives.
#[test]
fn the_wrist_hits_branch_3_in_branch_2s_ideal_pose() {
    let w = World::new();
    let d = box_to_branch(&w, &ideal(&w, 2), 3);
    assert!(d > 0.0 && d < 0.01, "the box is {d} m from branch 3");
    let options = StudyOptions {
        pose: kinoplan_study::cut::PoseMode::Ideal,
        ..StudyOptions::defaults(&w.scene, &w.robot)
    };
    let p = prepare_branch(&w.scene, &w.robot, 2, &options);
    assert!(p.pose.chosen.is_none());
    assert_eq!(
        p.pose.requested.cutter, None,
        "the box alone does not block it"
    );
    let b3 = w.scene.obstacle_index(3).unwrap();
    for c in &p.pose.requested.checks {
        match c.blocked {
            Some(GoalBlock::Config(Blocker::Obstacle {
                body: Body::Link(_),
                obstacle: Some(ObstacleId::Shape(o)),
                distance,
                ..
            })) => assert!(o == b3 && distance < 0.0, "{c:?}"),
            Some(GoalBlock::Ik(_)) => {}
            other => panic!("{}: {other:?}", c.ik_branch.label()),
        }
    }
}

/// Branch 8: the ideal pose is collision-free (the paper found it blocked by
/// branch 7), and branch 7 blocks no IK solution of any approach around the
/// branch (every 5° of elevation).
#[test]
fn branch_7_never_blocks_branch_8() {
    let w = World::new();
    let b7 = w.scene.obstacle_index(7).unwrap();
    let options = StudyOptions::defaults(&w.scene, &w.robot);
    let p = prepare_branch(&w.scene, &w.robot, 8, &options);
    let chosen = p.pose.chosen.expect("branch 8 is reachable");
    assert_eq!(chosen.pose.angles, ideal(&w, 8).angles, "in the ideal pose");
    let ctx = common::context(&w, 8);
    let mut solutions = 0;
    for k in 0..72 {
        let angles = PoseAngles {
            elevation: f64::to_radians(-180.0 + 5.0 * k as f64),
            roll: 0.0,
            side: Side::Away,
        };
        let e = evaluate_pose(&ctx, w.scene.cut_depth, angles);
        for c in &e.checks {
            if c.joints.is_some() {
                solutions += 1;
            }
            if let Some(GoalBlock::Config(Blocker::Obstacle { obstacle, .. })) = c.blocked {
                assert_ne!(
                    obstacle,
                    Some(ObstacleId::Shape(b7)),
                    "{} at {:.0}°",
                    c.ik_branch.label(),
                    angles.elevation.to_degrees()
                );
            }
        }
    }
    assert!(solutions > 300, "{solutions} IK solutions checked");
    // And the box is far from branch 7 at the ideal pose.
    let d = box_to_branch(&w, &ideal(&w, 8), 7);
    assert!(d > 0.03, "the box is {d} m from branch 7");
}
