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
        // Count budgets only: the outcome must not depend on the machine's
        // load (the wall-clock limits are a safety net).
        let (_, mut f) = scenario(i);
        f.fpp.time_limit_s = None;
        f.rrtstar.time_limit_s = None;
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

/// The stress scenarios RRT* solved and FPP did not before the six hardest
/// turns and the refined merge grid (`cargo xtask stress --scenarios 1000`):
/// a wall start that escapes only by turning and climbing at both limits at
/// once (340), dense fields where the coarse merge joined the one state that
/// threads a gap (418, and 1978 of the second thousand) or the level
/// extremes were not enough (14, 398).
/// Count budgets only, so the outcome does not depend on the machine's load.
#[test]
fn fpp_solves_the_stress_scenarios_it_used_to_miss() {
    for i in [14, 340, 398, 418, 1978] {
        let (_, mut f) = scenario(i);
        f.fpp.time_limit_s = None;
        let out = run(&f, FwPlanner::Fpp, 1, false).unwrap_or_else(|e| panic!("stress {i}: {e}"));
        let r = validate(&f.scenario, &out.plan.path);
        assert!(r.flyable(), "stress {i}: {}", r.violations[0]);
        assert!(out.plan.stats.restarts > 0, "stress {i} needs the restarts");
        // Without the refinement, these are not solved within the restarts.
        if i == 418 || i == 1978 {
            f.fpp.refine_merge_from = 0;
            assert!(run(&f, FwPlanner::Fpp, 1, false).is_err());
        }
    }
}
