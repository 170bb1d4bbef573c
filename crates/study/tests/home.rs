//! The shipped home is what its derivation (`kinoplan_study::home`, run by
//! `cargo xtask home`) finds, and meets the criteria it is derived from.

mod common;

use common::World;
use kinoplan_study::home::{HomeCriteria, HomeGrid, HomeReject, assess, rounded_degrees, search};

#[test]
fn the_shipped_home_meets_its_criteria() {
    let w = World::new();
    let c = assess(&w.robot, &w.scene, &HomeCriteria::default(), &w.home).unwrap();
    assert!(c.clearance >= 0.065 && c.self_clearance >= 0.02);
    let d = |id: u32| c.to_cuts.iter().find(|t| t.0 == id).unwrap().1;
    assert!(
        d(2) < 0.257 && d(6) < 0.382,
        "nearer than the paper's smoothed paths"
    );
    assert!(d(6) > d(2) && d(6) > d(8), "branch 6 the farthest");
    // The earlier home, in front of the tree, is farther from branch 2's cut
    // than the paper's whole smoothed path.
    let front = w.scene.home_for(&w.robot, Some("front")).unwrap().1;
    assert!(matches!(
        assess(&w.robot, &w.scene, &HomeCriteria::default(), &front),
        Err(HomeReject::Distances(m)) if m < 0.0
    ));
}

#[test]
fn the_search_finds_the_shipped_home() {
    let w = World::new();
    let found = search(
        &w.robot,
        &w.scene,
        &HomeCriteria::default(),
        &HomeGrid::default(),
    );
    let best = found.first().expect("some home meets the criteria");
    assert_eq!(rounded_degrees(&best.q), rounded_degrees(&w.home));
    assert!(found.windows(2).all(|p| p[0].score >= p[1].score));
}
