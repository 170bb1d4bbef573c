//! FPP's restarts beyond the paper (`fpp.resample_closed`): they leave the
//! first attempt, and so every shipped study, exactly as the paper's
//! algorithm; on generated stress scenarios every path found is flyable and
//! FPP solves at least as many as RRT*. (`cargo xtask stress --scenarios
//! 1000` is the full comparison.)

use kinoplan_fixedwing::validate;
use kinoplan_study::fw::{FwPlanner, FwScenario, run};
use kinoplan_study::stress::scenario;
use kinoplan_testkit::config;

#[test]
fn restarts_beyond_the_paper_leave_the_first_attempt_alone() {
    for name in ["scenario1.toml", "scenario2.toml"] {
        let f = FwScenario::load(&config(name)).unwrap();
        let mut plain = f.clone();
        plain.fpp.resample_closed = 0;
        for seed in 1..=20 {
            let a = run(&f, FwPlanner::Fpp, seed, false).unwrap().plan;
            let b = run(&plain, FwPlanner::Fpp, seed, false).unwrap().plan;
            assert_eq!(a.path, b.path, "{name} seed {seed}");
            assert_eq!(a.stats.restarts, 0);
        }
    }
}

#[test]
fn on_stress_scenarios_fpp_solves_what_rrtstar_solves() {
    let (mut fpp, mut rrt, mut restarted) = (0, 0, 0);
    for i in 0..60 {
        let (_, f) = scenario(i);
        let mut ok = [false; 2];
        for (k, p) in [FwPlanner::Fpp, FwPlanner::RrtStar].into_iter().enumerate() {
            if let Ok(out) = run(&f, p, 1, false) {
                let r = validate(&f.scenario, &out.plan.path);
                assert!(r.flyable(), "stress {i} {}: {}", p.name(), r.violations[0]);
                ok[k] = true;
                if k == 0 && out.plan.stats.restarts > 0 {
                    restarted += 1;
                }
            }
        }
        fpp += ok[0] as usize;
        rrt += ok[1] as usize;
    }
    assert!(fpp >= rrt, "FPP {fpp}, RRT* {rrt} of 60");
    assert!(restarted > 0, "some scenario needs the restarts");
}
