//! Planning on perturbed shipped inputs (run by `cargo test`, so by
//! `.ci/run`): the shipped scenario, orchard and robot files with a few of
//! their numbers moved — scaled, shifted or zeroed: obstacle and branch
//! geometry, start and goal, the vehicle, the cutting pose, link lengths,
//! capsules and the tool. `tests/fuzz.rs` feeds the loaders malformed text;
//! here what loads is planned — by every fixed-wing planner, with
//! shortcutting and the fitted fillets of `--curve`; by every arm method,
//! and as tours. Nothing may panic, and every path must pass the exact
//! checks every other test uses: the fixed-wing validator (`validate`:
//! clearance, turn and climb limits on every segment) and the arm's dense
//! re-checks (`verify::check_cut`: collisions, the branch only through the
//! jaws' mouth, the optimiser's clearance; `verify::check_transit`). IK
//! must invert FK on every robot that loads. Budgets are capped by counts,
//! so each case is bounded and the test is deterministic.

use kinoplan_fixedwing::curve::{CurveSettings, fillet};
use kinoplan_fixedwing::validate;
use kinoplan_plan::fw::fit::{FitSettings, fit_fillets};
use kinoplan_study::fw::{FwPlanner, FwScenario, run};
use kinoplan_study::orchard::Orchard;
use kinoplan_study::prune::{Method, StudyOptions, prepare_branch, study_branch};
use kinoplan_study::tour::plan_tour;
use kinoplan_study::verify::{check_cut, check_transit};
use kinoplan_testkit::check_counting;
use kinoplan_ur5::Robot;
use proptest::prelude::*;

fn read(name: &str) -> String {
    std::fs::read_to_string(kinoplan_testkit::configs_dir().join(name)).unwrap()
}

/// One perturbation: which numeric line (a fraction of them), which element
/// of an array (a fraction), how (0 scales, 1 shifts, 2 zeroes), and by how
/// much (a factor in [0.3, 2), or a shift of up to half the value's size
/// plus `unit` either way).
type Move = (f64, f64, u8, f64);

fn moves() -> impl Strategy<Value = Vec<Move>> {
    prop::collection::vec((0.0..1.0f64, 0.0..1.0f64, 0u8..3, 0.0..1.0f64), 1..4)
}

/// The lines of `text` that are `key = number` or `key = [numbers]` for a
/// key `keep` accepts, comments kept aside.
fn numeric_lines(text: &str, keep: impl Fn(&str) -> bool) -> Vec<usize> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| {
            let Some((key, value)) = l.split_once('=') else {
                return false;
            };
            let value = value.split('#').next().unwrap_or("").trim();
            !l.trim_start().starts_with('#')
                && keep(key.trim())
                && (value.parse::<f64>().is_ok()
                    || value.starts_with('[')
                        && value
                            .trim_matches(|c| c == '[' || c == ']')
                            .split(',')
                            .all(|t| t.trim().parse::<f64>().is_ok()))
        })
        .map(|(i, _)| i)
        .collect()
}

/// Apply `moves` to the numeric lines `lines` of `text`; `unit` sizes the
/// shifts. Integers stay non-negative integers.
fn perturb(text: &str, lines: &[usize], moves: &[Move], unit: f64) -> String {
    let mut out: Vec<String> = text.lines().map(str::to_string).collect();
    for &(which, element, op, amount) in moves {
        let i = lines[((lines.len() as f64 * which) as usize).min(lines.len() - 1)];
        let (key, rest) = out[i].split_once('=').expect("a key line");
        let value = rest.split('#').next().unwrap_or("").trim().to_string();
        let key = key.to_string();
        let new = |token: &str| -> String {
            let x: f64 = token.trim().parse().expect("numeric");
            let y = match op {
                0 => x * (0.3 + 1.7 * amount),
                1 => x + (amount - 0.5) * (x.abs() + unit),
                _ => 0.0,
            };
            if token.contains(['.', 'e']) {
                format!("{y:?}")
            } else {
                format!("{}", y.abs().round() as i64)
            }
        };
        let value = if value.starts_with('[') {
            let tokens: Vec<&str> = value
                .trim_matches(|c| c == '[' || c == ']')
                .split(',')
                .collect();
            let k = ((tokens.len() as f64 * element) as usize).min(tokens.len() - 1);
            let tokens: Vec<String> = tokens
                .iter()
                .enumerate()
                .map(|(j, t)| if j == k { new(t) } else { t.trim().to_string() })
                .collect();
            format!("[{}]", tokens.join(", "))
        } else {
            new(&value)
        };
        out[i] = format!("{key}= {value}");
    }
    out.join("\n")
}

/// Every planner on a perturbed scenario (its node, restart and re-run
/// budgets capped): no panic, and every path found is flyable.
#[test]
fn perturbed_scenarios_plan_only_flyable_paths() {
    for (file, cases) in [("scenario1.toml", 150), ("scenario2.toml", 150)] {
        let base = read(file);
        let lines = numeric_lines(&base, |_| true);
        let planned = check_counting(file!(), cases, moves(), |m| {
            let text = perturb(&base, &lines, &m, 10.0);
            let Ok(mut f) = FwScenario::from_toml_str("perturbed.toml", &text) else {
                return Ok(false);
            };
            f.fpp.max_nodes = f.fpp.max_nodes.min(20_000);
            f.fpp.max_restarts = f.fpp.max_restarts.min(5);
            f.rrtstar.max_nodes = f.rrtstar.max_nodes.min(1000);
            f.rrtstar.max_reruns = f.rrtstar.max_reruns.min(5);
            let mut found = false;
            for planner in [FwPlanner::Fpp, FwPlanner::FppExact, FwPlanner::RrtStar] {
                if let Ok(out) = run(&f, planner, 1, true) {
                    let raw = validate(&f.scenario, &out.plan.path);
                    prop_assert!(raw.flyable(), "{planner:?}: {:?}\n{text}", raw.violations);
                    if let Some(s) = &out.simplified {
                        let short = validate(&f.scenario, &s.path);
                        prop_assert!(
                            short.flyable(),
                            "{planner:?} shortcut: {:?}",
                            short.violations
                        );
                        // `planfw plan --simplify --curve`: the fillets
                        // fitted keep the polyline flyable and keep no
                        // corner the plain curve did not.
                        let plain = fillet(&f.scenario, &s.path, &CurveSettings::default());
                        let fitted = fit_fillets(&f.scenario, &s.path, &FitSettings::default());
                        let moved = validate(&f.scenario, &fitted.path);
                        prop_assert!(
                            moved.flyable(),
                            "{planner:?} fitted: {:?}",
                            moved.violations
                        );
                        let was: Vec<usize> = plain.kept().map(|k| k.index).collect();
                        prop_assert!(
                            fitted.curve.kept().all(|k| was.contains(&k.index)),
                            "{planner:?}: the fitted curve keeps a new corner"
                        );
                    }
                    found = true;
                }
            }
            Ok(found)
        });
        assert!(
            planned >= cases / 3,
            "{file}: {planned} perturbed scenarios planned"
        );
    }
}

/// Every method on one branch (one trial, seed `seed`): no panic, every
/// successful path keeps the contact margin at the report's samples (and
/// the optimiser's its clearance from the others) and passes the dense
/// re-check. `Ok(true)` when some method found a path.
fn arm_case(scene: &Orchard, robot: &Robot, branch: u32, seed: u64) -> Result<bool, TestCaseError> {
    let options = StudyOptions::defaults(scene, robot);
    let study = study_branch(scene, robot, branch, &Method::ALL, 1, seed, &options);
    let Some(eval) = &study.pose.chosen else {
        return Ok(false);
    };
    let mut any = false;
    for o in study.trials.iter().flatten().filter(|o| o.success) {
        let clearance = (o.method == Method::Optimize).then_some(scene.planner.clearance);
        let pre = o.pre_cut_index.unwrap_or(0);
        // What the certified motions promise, at the report's samples (a
        // sampled minimum is at least the true one).
        let margin_mm = scene.planner.contact_margin * 1000.0;
        prop_assert!(
            o.min_clearance_mm >= margin_mm - 1e-6,
            "branch {branch} {}: {} mm from the tree, the margin is {margin_mm} mm",
            o.method.name(),
            o.min_clearance_mm
        );
        if let Some(c) = clearance {
            prop_assert!(
                o.clearance_to_others_mm >= c * 1000.0 - 1e-6,
                "branch {branch} optimize: {} mm from the others",
                o.clearance_to_others_mm
            );
        }
        let checked = check_cut(robot, scene, branch, &eval.pose, &o.path, pre, clearance);
        prop_assert!(
            checked.is_ok(),
            "branch {branch} {}: {:?}",
            o.method.name(),
            checked.err()
        );
        any = true;
    }
    Ok(any)
}

/// Planning in perturbed trees: branch and trunk geometry, the cutting
/// pose, the planner's distances and steps.
#[test]
fn perturbed_orchards_give_only_paths_that_pass_the_dense_recheck() {
    let robot = Robot::load(&kinoplan_testkit::config("ur5e.toml")).unwrap();
    let planned = check_counting(file!(), 40, (moves(), 0.0..1.0f64), |(m, pick)| {
        let Some(scene) = perturbed_orchard(&m) else {
            return Ok(false);
        };
        let ids: Vec<u32> = scene.branches.iter().map(|b| b.id).collect();
        let branch = ids[((ids.len() as f64 * pick) as usize).min(ids.len() - 1)];
        arm_case(&scene, &robot, branch, 1)
    });
    assert!(planned >= 15, "{planned} perturbed orchards planned");
}

/// The shipped orchard with `moves` applied to the tree, the cutting pose
/// and the planner's distances and steps (not the pose search's grid,
/// whose size sets the cost of a case), its iteration budgets capped; `None`
/// when it does not load.
fn perturbed_orchard(moves: &[Move]) -> Option<Orchard> {
    let base = read("orchard.toml");
    let lines = numeric_lines(&base, |k| {
        k.ends_with("_mm") && k != "sample_margin_mm"
            || k.ends_with("_deg")
                && !k.starts_with("step")
                && !k.starts_with("tolerance")
                && !k.starts_with("max_roll")
            || k == "connect_step_rad"
    });
    let text = perturb(&base, &lines, moves, 50.0);
    let mut scene = Orchard::from_toml_str("perturbed.toml", &text).ok()?;
    scene.planner.max_iterations = scene.planner.max_iterations.min(4000);
    scene.planner.optimize_connect_iterations =
        scene.planner.optimize_connect_iterations.min(16_000);
    Some(scene)
}

/// Tours of four branches of perturbed trees: each leg and the insertion
/// after it pass the dense re-check, the way home passes the transit
/// re-check, the legs join home to home through every cut, and the tour is
/// never slower than cutting one branch at a time.
#[test]
fn perturbed_orchards_tour_with_every_leg_rechecked() {
    let robot = Robot::load(&kinoplan_testkit::config("ur5e.toml")).unwrap();
    let toured = check_counting(file!(), 10, (moves(), 0usize..12), |(m, first)| {
        let Some(scene) = perturbed_orchard(&m) else {
            return Ok(false);
        };
        let options = StudyOptions::defaults(&scene, &robot);
        let prepared: Vec<_> = (0..4)
            .map(|k| scene.branches[(first + k) % scene.branches.len()].id)
            .map(|id| prepare_branch(&scene, &robot, id, &options))
            .collect();
        let Ok(tour) = plan_tour(&scene, &robot, &prepared, 1, &options, 1) else {
            return Ok(false);
        };
        prop_assert_eq!(tour.legs.len(), tour.cuts.len() + 1);
        prop_assert_eq!(tour.path.first(), Some(&options.home.1));
        prop_assert_eq!(tour.path.last(), Some(&options.home.1));
        for (k, cut) in tour.cuts.iter().enumerate() {
            let leg = &tour.legs[k];
            prop_assert_eq!(leg.to, Some(cut.branch));
            prop_assert_eq!(leg.path.last(), cut.insertion.first());
            let mut path = leg.path.clone();
            path.extend(cut.insertion.iter().skip(1));
            let pre = leg.path.len() - 1;
            let checked = check_cut(&robot, &scene, cut.branch, &cut.pose.pose, &path, pre, None);
            prop_assert!(
                checked.is_ok(),
                "branch {}: {:?}",
                cut.branch,
                checked.err()
            );
        }
        let home = tour.legs.last().expect("the way home");
        prop_assert_eq!(home.to, None);
        let checked = check_transit(&robot, &scene, &home.path);
        prop_assert!(checked.is_ok(), "the way home: {:?}", checked.err());
        prop_assert!(tour.total_time <= tour.one_by_one_time + 1e-9);
        Ok(true)
    });
    assert!(toured >= 5, "{toured} perturbed orchards toured");
}

/// FK∘IK on 20 fixed configurations: every IK solution of a pose reached
/// by FK returns to it.
fn ik_inverts_fk(robot: &Robot, text: &str) -> Result<(), TestCaseError> {
    for k in 0..20 {
        let q: [f64; 6] = std::array::from_fn(|j| ((k * 6 + j) as f64 * 2.399).sin() * 3.0);
        let p = robot.flange(&q);
        let ik = robot.ik_flange(&p, 0.0);
        prop_assert!(
            ik.branches.iter().any(|b| b.is_ok()),
            "no IK solution of FK({q:?})\n{text}"
        );
        for s in ik.branches.iter().flatten() {
            let back = robot.flange(s);
            let err = (back.translation.vector - p.translation.vector).norm()
                + (back.rotation.matrix() - p.rotation.matrix()).norm();
            prop_assert!(err < 1e-6, "FK(IK) off by {err:e}\n{text}");
        }
    }
    Ok(())
}

/// The kinematics alone, on many robots: the DH lengths and the tool's
/// offset moved.
#[test]
fn perturbed_robots_invert_fk() {
    let base = read("ur5e.toml");
    let lines = numeric_lines(&base, |k| matches!(k, "d" | "a" | "flange_to_tcp_xyz"));
    let loaded = check_counting(file!(), 1000, moves(), |m| {
        let text = perturb(&base, &lines, &m, 0.05);
        let Ok(robot) = Robot::from_toml_str("perturbed.toml", &text) else {
            return Ok(false);
        };
        ik_inverts_fk(&robot, &text)?;
        Ok(true)
    });
    assert!(loaded >= 500, "{loaded} perturbed robots loaded");
}

/// Planning with robots moved anywhere: links, capsules, the tool, the
/// limits.
#[test]
fn perturbed_robots_give_only_paths_that_pass_the_dense_recheck() {
    let scene = Orchard::load(&kinoplan_testkit::config("orchard.toml")).unwrap();
    let base = read("ur5e.toml");
    let lines = numeric_lines(&base, |k| k != "frame");
    let planned = check_counting(file!(), 30, (moves(), 0.0..1.0f64), |(m, pick)| {
        let text = perturb(&base, &lines, &m, 0.05);
        let Ok(robot) = Robot::from_toml_str("perturbed.toml", &text) else {
            return Ok(false);
        };
        ik_inverts_fk(&robot, &text)?;
        let branch = [2, 6, 8][((3.0 * pick) as usize).min(2)];
        arm_case(&scene, &robot, branch, 1)
    });
    assert!(planned >= 10, "{planned} perturbed robots planned");
}

#[test]
fn the_perturbation_moves_the_number_it_names() {
    let text = "a = 2.0 # c\nb = [1.0, 3, 5.0]\nn = 7\nname = \"x\"";
    let lines = numeric_lines(text, |_| true);
    assert_eq!(lines, [0, 1, 2]);
    assert_eq!(
        perturb(text, &lines, &[(0.0, 0.0, 0, 0.0)], 1.0)
            .lines()
            .next(),
        Some("a = 0.6")
    );
    assert_eq!(
        perturb(text, &lines, &[(0.5, 0.9, 2, 0.0)], 1.0)
            .lines()
            .nth(1),
        Some("b = [1.0, 3, 0.0]")
    );
    assert_eq!(
        perturb(text, &lines, &[(0.9, 0.0, 0, 1.0)], 1.0)
            .lines()
            .nth(2),
        Some("n = 14")
    );
}
