//! End-to-end tests of `planarm` on the shipped robot and orchard files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use kinoplan_testkit::ScratchDir;
use kinoplan_ur5::fk::{from_rotation_vector, pose_error};
use kinoplan_ur5::{Robot, Vec3};
use serde_json::Value;

/// planarm run from the repository's root, as the README runs it.
fn planarm() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_planarm"));
    c.current_dir(config(".."));
    c
}

fn config(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../configs")
        .join(name)
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("planarm runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn robot() -> Robot {
    Robot::load(&config("ur5e.toml")).unwrap()
}

#[test]
fn fk_prints_flange_and_tcp() {
    let o = run(planarm()
        .args(["fk", "--joints", "0,0,0,0,0,0", "--json", "--robot"])
        .arg(config("ur5e.toml")));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["schema"], "kinoplan.arm.fk/1");
    // UR's published zero pose of the UR5e: (−817.2, −232.9, 62.8) mm.
    let f = &doc["flange"];
    for (i, want) in [-0.8172, -0.2329, 0.0628].iter().enumerate() {
        assert!((f[i][3].as_f64().unwrap() - want).abs() < 1e-12);
    }
    assert_eq!(f[3], serde_json::json!([0.0, 0.0, 0.0, 1.0]));
    // TCP 175 mm along the flange z axis (which is −y at zero).
    assert!((doc["tcp"][1][3].as_f64().unwrap() - (-0.2329 - 0.175)).abs() < 1e-12);
    assert_eq!(doc["frames"].as_array().unwrap().len(), 7);
}

#[test]
fn ik_solutions_reproduce_the_pose() {
    let r = robot();
    for (args, tcp) in [
        (vec!["-0.45,0.2,0.5,0.3,2.9,0.1"], false),
        (vec!["-0.45,0.2,0.5,0.3,2.9,0.1"], true),
    ] {
        let mut cmd = planarm();
        cmd.args(["ik", "--json", "--pose", args[0]]);
        if tcp {
            cmd.arg("--tcp");
        }
        let o = run(&mut cmd);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(doc["schema"], "kinoplan.arm.ik/1");
        assert_eq!(doc["target"], if tcp { "tcp" } else { "flange" });
        let target = from_rotation_vector(Vec3::new(-0.45, 0.2, 0.5), Vec3::new(0.3, 2.9, 0.1));
        let sols: Vec<[f64; 6]> = serde_json::from_value(doc["solutions"].clone()).unwrap();
        assert!(!sols.is_empty());
        assert_eq!(doc["branches"].as_array().unwrap().len(), 8);
        for q in sols {
            let reached = if tcp { r.tcp_pose(&q) } else { r.flange(&q) };
            let (dp, dr) = pose_error(&reached, &target);
            assert!(dp < 1e-9 && dr < 1e-9, "{q:?}: {dp:e} {dr:e}");
        }
    }
}

#[test]
fn unreachable_pose_exits_1_with_reasons() {
    let o = run(planarm().args(["ik", "--pose", "2.0,0,0.3,0,0,0"]));
    assert_eq!(o.status.code(), Some(1));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("0 solution(s)") && text.contains("out of reach at the elbow"),
        "{text}"
    );
}

fn expect_bad(args: &[&str], needle: &str) {
    let o = run(planarm().args(args));
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: one line: {err}"
    );
    assert!(err.contains(needle), "{args:?}: {err}");
    assert!(!err.contains("panicked"));
    assert!(o.stdout.is_empty());
}

#[test]
fn bad_kinematics_input_is_one_line_exit_2() {
    expect_bad(&["fk", "--joints", "0,0,0,0,0"], "--joints: expected 6");
    expect_bad(&["fk", "--joints", "0,0,zero,0,0,0"], "--joints: value 3");
    expect_bad(&["fk", "--joints", "0,0,0,NaN,0,0"], "not a finite number");
    expect_bad(
        &["ik", "--pose", "1e300,0.1,0.3,0,0,0"],
        "--pose: value 1 must be at most 1e9 in magnitude, got 1e300",
    );
    expect_bad(&["ik", "--pose", "0.4,0.1,0.3,0,0"], "--pose: expected 6");
    expect_bad(
        &[
            "ik",
            "--pose",
            "0.4,0.1,0.3,0,0,0",
            "--prefer-theta6",
            "-1e300",
        ],
        "--prefer-theta6: must be at most 1e9 in magnitude, got -1e300",
    );
    expect_bad(
        &["ik", "--matrix", "1,0,0,0.4, 0,1,0,0.1, 0,0.5,1,0.5"],
        "not orthonormal",
    );
    expect_bad(
        &["ik", "--matrix", "1,0,0,0.4, 0,1,0,0.1, 0,0,1,0.5, 0,0,0,2"],
        "last row",
    );
    expect_bad(
        &[
            "fk",
            "--joints",
            "0,0,0,0,0,0",
            "--robot",
            "/nonexistent/ur5e.toml",
        ],
        "cannot read",
    );
}

use kinoplan_study::orchard::Orchard;
use kinoplan_study::verify::{check_cut, check_transit};

fn orchard() -> Orchard {
    Orchard::load(&config("orchard.toml")).unwrap()
}

/// Every successful method's `joint_path` re-checked densely by
/// [`check_cut`] (the branch never in the jaws before the insertion, only
/// through their mouth during it, collision-free everywhere, 60 mm from the
/// other obstacles before the insertion for `optimize`); the path starts and
/// ends at home and returns by the way it came; `tcp_path_mm` is FK of
/// `joint_path`. Returns the number of paths checked.
fn check_document(doc: &Value) -> usize {
    let r = robot();
    let scene = orchard();
    assert_eq!(doc["schema"], "kinoplan.arm.prune/1");
    let home: [f64; 6] = serde_json::from_value(doc["home"].clone()).unwrap();
    let name = doc["home_name"].as_str().unwrap();
    assert_eq!(home, scene.home_for(&r, Some(name)).unwrap().1);
    let mut paths = 0;
    for b in doc["branches"].as_array().unwrap() {
        let id = b["branch"].as_u64().unwrap() as u32;
        if !b["reachable"].as_bool().unwrap() {
            assert!(b["reason"].is_string(), "{id}: says why it is unreachable");
            assert!(
                b["goal_checks"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .all(|c| c["blocked"].is_string() && c["blocker"].is_object())
            );
            continue;
        }
        let pose = pose_used(&scene, id, &b["pose"]);
        for (name, m) in b["methods"].as_object().unwrap() {
            if !m["success"].as_bool().unwrap() {
                assert!(m["reason"].is_string(), "{id} {name}: a failure says why");
                assert!(m["failure"].is_object(), "{id} {name}: and as data");
                assert!(m["joint_path"].as_array().unwrap().is_empty());
                continue;
            }
            paths += 1;
            let jp: Vec<[f64; 6]> = serde_json::from_value(m["joint_path"].clone()).unwrap();
            let tcp: Vec<[f64; 3]> = serde_json::from_value(m["tcp_path_mm"].clone()).unwrap();
            assert_eq!(jp.first(), Some(&home), "{id} {name}: starts at home");
            assert_eq!(jp.last(), Some(&home), "{id} {name}: ends at home");
            assert_eq!(jp.len(), tcp.len());
            assert_eq!(jp.len() % 2, 1, "{id} {name}: out, the cut once, back");
            let cut = jp.len() / 2;
            for k in 0..cut {
                assert_eq!(
                    jp[k],
                    jp[jp.len() - 1 - k],
                    "{id} {name}: back the way it came"
                );
            }
            for (q, p) in jp.iter().zip(&tcp) {
                let f = r.tcp_pose(q).translation.vector * 1000.0;
                assert!(
                    (f - Vec3::new(p[0], p[1], p[2])).norm() < 1e-9,
                    "{id} {name}: tcp_path_mm is FK"
                );
            }
            let pre = m["pre_cut_index"].as_u64().unwrap() as usize;
            let clearance = (name == "optimize").then_some(scene.planner.clearance);
            if let Err(e) = check_cut(&r, &scene, id, &pose, &jp[..=cut], pre, clearance) {
                panic!("branch {id} {name}: {e}");
            }
            let len = m["path_length_mm"].as_f64().unwrap();
            assert!(len > 0.0 && m["move_time_s"].as_f64().unwrap() > 2.0);
            // A path needs its motions proved: at least its waypoints were
            // evaluated.
            let work = m["configurations"].as_u64().unwrap();
            assert!(work as usize > pre, "{id} {name}: {work} configurations");
        }
        // The paper's chain counts its earlier steps' work: smooth includes
        // its RRT, the optimiser from the smoothed path includes both.
        let work = |k: &str| b["methods"][k]["configurations"].as_u64();
        let done = |k: &str| b["methods"][k]["success"].as_bool() == Some(true);
        if done("rrt") && done("smooth") {
            assert!(work("smooth") > work("rrt"), "{id}: smooth counts its RRT");
        }
        if done("smooth") && b["methods"]["optimize"]["optimize_start"] == "smoothed" {
            assert!(
                work("optimize") > work("smooth"),
                "{id}: optimize counts its start"
            );
        }
    }
    assert!(paths > 0, "some method found some path");
    paths
}

#[test]
fn prune_the_papers_branches() {
    let o = run(planarm().args(["prune", "--branches", "2,6,8", "--json", "--trials", "2"]));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(doc["trials"], 2);
    let b: Vec<u64> = doc["branches"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["branch"].as_u64().unwrap())
        .collect();
    assert_eq!(b, [2, 6, 8]);
    for m in ["rrt", "smooth", "optimize", "rrtconnect"] {
        assert!(doc["branches"][2]["methods"].get(m).is_some(), "{m}");
    }
    check_document(&doc);
}

#[test]
fn prune_every_reachable_branch_by_rrtconnect() {
    let o = run(planarm().args([
        "prune",
        "--branches",
        "3,4,7,8",
        "--method",
        "rrtconnect",
        "--json",
        "--trials",
        "1",
        "--seed",
        "5",
    ]));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    check_document(&serde_json::from_slice(&o.stdout).unwrap());
}

/// The same document, apart from its measured times, on every run and for
/// any number of worker threads (`--jobs`: the trials run out of order).
#[test]
fn prune_is_deterministic_apart_from_timing() {
    let strip = |o: Output| -> Value {
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let mut v: Value = serde_json::from_slice(&o.stdout).unwrap();
        for b in v["branches"].as_array_mut().unwrap() {
            b["pose"]["search_time_ms"] = Value::Null;
            for (_, m) in b["methods"].as_object_mut().unwrap() {
                m["compute_time_ms"] = Value::Null;
                m["trials"]["compute_time_ms"] = Value::Null;
            }
        }
        v
    };
    let prune = |jobs: &str| {
        strip(run(planarm().args([
            "prune",
            "--branches",
            "8,2",
            "--json",
            "--trials",
            "2",
            "--seed",
            "3",
            "--jobs",
            jobs,
        ])))
    };
    let one = prune("1");
    assert_eq!(one["branches"].as_array().unwrap().len(), 2);
    assert_eq!(prune("1"), one);
    assert_eq!(prune("2"), one);
    assert_eq!(prune("0"), one);
}

/// The shipped scene with `from` replaced by `to`, written to a file named
/// after `tag` in a scratch directory: the directory (removed when dropped)
/// and the file's path.
fn edited_scene(tag: &str, from: &str, to: &str) -> (ScratchDir, PathBuf) {
    let text = std::fs::read_to_string(config("orchard.toml")).unwrap();
    assert!(text.contains(from), "{tag}: {from:?}");
    let dir = ScratchDir::new(&format!("planarm-{tag}"));
    let scene = dir.join(format!("{tag}.toml"));
    std::fs::write(&scene, text.replace(from, to)).unwrap();
    (dir, scene)
}

#[test]
fn a_swallowed_target_is_unreachable_with_a_reason() {
    // Branch 7 made 300 mm thick: branch 8's cut now lies inside it.
    let (_dir, scene) = edited_scene(
        "swallow",
        "id = 7\ndiameter_mm = 17.0",
        "id = 7\ndiameter_mm = 300.0",
    );
    let o = run(planarm()
        .args(["prune", "--branches", "8", "--json", "--scene"])
        .arg(&scene));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
    let b = &doc["branches"][0];
    assert_eq!(b["reachable"], false);
    assert!(
        b["reason"].as_str().unwrap().contains("branch 7"),
        "{}",
        b["reason"]
    );
}

/// A scene whose time limit has passed before any method starts: every
/// method reports the time limit, and the run exits 1.
#[test]
fn a_tiny_time_limit_ends_every_method_with_its_reason() {
    let (_dir, scene) = edited_scene("limit", "time_limit_s = 10.0 ", "time_limit_s = 0.000001 ");
    let o = run(planarm()
        .args([
            "prune",
            "--branches",
            "7,8",
            "--json",
            "--trials",
            "1",
            "--scene",
        ])
        .arg(&scene));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
    for b in doc["branches"].as_array().unwrap() {
        assert_eq!(b["reachable"], true);
        for (name, m) in b["methods"].as_object().unwrap() {
            assert_eq!(m["success"], false, "{name}");
            let reason = m["reason"].as_str().unwrap();
            assert!(
                reason.contains("time limit of 0.000 s reached"),
                "{name}: {reason}"
            );
            assert_eq!(m["failure"]["cause"]["budget"], "time", "{name}");
        }
    }
}

#[test]
fn bad_prune_input_is_one_line_exit_2() {
    for (branches, why) in [
        ("0", "does not exist"),
        ("13", "does not exist"),
        ("2,,6", "empty"),
        ("abc", "not a branch number"),
        ("2,6,2", "twice"),
    ] {
        for cmd in ["prune", "tour"] {
            expect_bad(&[cmd, "--branches", branches], why);
        }
    }
    expect_bad(&["tour", "--home", "nowhere"], "--home");
    expect_bad(
        &["prune", "--branches", "8", "--method", "rrt,astar"],
        "--method",
    );
    for cmd in ["prune", "tour"] {
        expect_bad(&[cmd, "--branches", "8", "--jobs", "5000"], "--jobs");
    }
    for (tag, from, to, key) in [
        (
            "zero",
            "start_mm = [-363.0, 440.0, 712.0]\nend_mm = [-282.0, -42.0, 715.0]",
            "start_mm = [-363.0, 440.0, 712.0]\nend_mm = [-363.0, 440.0, 712.0]",
            "branches[6].end_mm",
        ),
        (
            "negdia",
            "id = 7\ndiameter_mm = 17.0",
            "id = 7\ndiameter_mm = -17.0",
            "branches[6].diameter_mm",
        ),
        (
            "unknown",
            "trials = 10",
            "trials = 10\nturbo = true",
            "planner.turbo",
        ),
    ] {
        let (_dir, scene) = edited_scene(tag, from, to);
        let scene = scene.display().to_string();
        expect_bad(&["prune", "--branches", "8", "--scene", &scene], key);
    }
}

/// The cutting pose a document entry says was used.
fn pose_used(scene: &Orchard, id: u32, pose: &Value) -> kinoplan_study::cut::CutPose {
    let used: kinoplan_cli::armdoc::AnglesDoc =
        serde_json::from_value(pose["used"].clone()).unwrap();
    scene.cutting_pose_at(scene.branch(id).unwrap(), used.angles().unwrap())
}

fn joint_path(v: &Value) -> Vec<[f64; 6]> {
    serde_json::from_value(v.clone()).unwrap()
}

/// A tour document re-checked: the legs and cuts tile `joint_path` from home
/// to home; each leg and the insertion after it pass [`check_cut`], the last
/// leg [`check_transit`]; each retreat is its insertion reversed; the total
/// move time is the sum of its parts and no more than the one-by-one way.
fn check_tour(doc: &Value) {
    let r = robot();
    let scene = orchard();
    assert_eq!(doc["schema"], "kinoplan.arm.tour/1");
    assert_eq!(doc["success"], true);
    let home: [f64; 6] = serde_json::from_value(doc["home"].clone()).unwrap();
    let jp = joint_path(&doc["joint_path"]);
    let tcp: Vec<[f64; 3]> = serde_json::from_value(doc["tcp_path_mm"].clone()).unwrap();
    assert_eq!(jp.len(), tcp.len());
    assert_eq!(jp.first(), Some(&home));
    assert_eq!(jp.last(), Some(&home));
    for (q, p) in jp.iter().zip(&tcp) {
        let f = r.tcp_pose(q).translation.vector * 1000.0;
        assert!((f - Vec3::new(p[0], p[1], p[2])).norm() < 1e-9);
    }
    let cuts = doc["cuts"].as_array().unwrap();
    let legs = doc["legs"].as_array().unwrap();
    assert_eq!(legs.len(), cuts.len() + 1);
    let order: Vec<u64> = doc["order"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    let ix = |v: &Value| v.as_u64().unwrap() as usize;
    let dwell = doc["dwell_s"].as_f64().unwrap();
    let mut total = 0.0;
    let mut start = 0;
    for (k, leg) in legs.iter().enumerate() {
        assert_eq!(
            ix(&leg["start_index"]),
            start,
            "leg {k} starts where the last ended"
        );
        total += leg["move_time_s"].as_f64().unwrap();
        assert!(leg["path_length_mm"].as_f64().unwrap() > 0.0);
        let Some(c) = cuts.get(k) else {
            assert_eq!(
                ix(&leg["end_index"]),
                jp.len() - 1,
                "the last leg ends at home"
            );
            assert_eq!(leg["to"], "home");
            if let Err(e) = check_transit(&r, &scene, &jp[start..]) {
                panic!("the way home: {e}");
            }
            continue;
        };
        let id = c["branch"].as_u64().unwrap() as u32;
        assert_eq!(u64::from(id), order[k]);
        assert_eq!(leg["to"], format!("branch {id}"));
        let (pre, cut) = (ix(&c["pre_cut_index"]), ix(&c["cut_index"]));
        assert_eq!(ix(&leg["end_index"]), pre);
        let pose = pose_used(&scene, id, &c["pose"]);
        if let Err(e) = check_cut(&r, &scene, id, &pose, &jp[start..=cut], pre - start, None) {
            panic!("leg {k} and the cut of branch {id}: {e}");
        }
        for i in 0..=cut - pre {
            assert_eq!(
                jp[cut + i],
                jp[cut - i],
                "branch {id}: out the way it came in"
            );
        }
        total += 2.0 * c["insertion_time_s"].as_f64().unwrap() + dwell;
        start = 2 * cut - pre;
    }
    let claimed = doc["total_move_time_s"].as_f64().unwrap();
    assert!((claimed - total).abs() < 1e-9, "{claimed} vs {total}");
    // Every transit planned evaluated at least its two ends.
    let work = doc["configurations"].as_u64().unwrap();
    let transits = doc["transits_planned"].as_u64().unwrap();
    assert!(
        work >= 2 * transits,
        "{work} configurations for {transits} transits"
    );
    assert!(claimed <= doc["one_by_one_move_time_s"].as_f64().unwrap() + 1e-9);
}

#[test]
fn tour_cuts_every_reachable_branch() {
    let o = run(planarm().args(["tour", "--branches", "all", "--json"]));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
    check_tour(&doc);
    // Every branch either cut once or left out with its reason.
    let mut seen: Vec<u64> = doc["order"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    for u in doc["unreachable"].as_array().unwrap() {
        assert!(!u["reason"].as_str().unwrap().is_empty());
        seen.push(u["branch"].as_u64().unwrap());
    }
    seen.sort();
    assert_eq!(seen, (1..=12).collect::<Vec<u64>>());
    // The per-branch study's rrtconnect reaches these ten (see
    // prune_every_reachable_branch_by_rrtconnect and the README).
    assert_eq!(doc["cuts"].as_array().unwrap().len(), 10);
}

/// The tour document of `branches` (seed 4) planned on `jobs` threads, its
/// measured times blanked.
fn tour_on(branches: &str, jobs: &str) -> Value {
    let o = run(planarm().args([
        "tour",
        "--branches",
        branches,
        "--json",
        "--seed",
        "4",
        "--jobs",
        jobs,
    ]));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let mut v: Value = serde_json::from_slice(&o.stdout).unwrap();
    v["compute_time_ms"] = Value::Null;
    for c in v["cuts"].as_array_mut().unwrap() {
        c["pose"]["search_time_ms"] = Value::Null;
    }
    v
}

#[test]
fn a_tours_transits_do_not_depend_on_the_other_branches() {
    let tour = |branches: &str| tour_on(branches, "1");
    let (alone, pair, reversed) = (tour("2"), tour("2,6"), tour("6,2"));
    check_tour(&alone);
    check_tour(&pair);
    assert!(pair == reversed, "the order asked for changes nothing");
    assert!(
        tour_on("6,2", "2") == pair,
        "the transits planned on two threads change nothing"
    );
    // The motion between home and branch 2's pre-cut pose, as a list of
    // configurations from home (a tour of two cuts begins or ends with it).
    let home_and_2 = |doc: &Value| -> Vec<[f64; 6]> {
        let jp = joint_path(&doc["joint_path"]);
        let leg = doc["legs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|l| {
                (l["from"] == "home" && l["to"] == "branch 2")
                    || (l["from"] == "branch 2" && l["to"] == "home")
            })
            .expect("2 is first or last");
        let ix = |v: &Value| v.as_u64().unwrap() as usize;
        let mut seg = jp[ix(&leg["start_index"])..=ix(&leg["end_index"])].to_vec();
        if leg["to"] == "home" {
            seg.reverse();
        }
        seg
    };
    assert!(
        home_and_2(&alone) == home_and_2(&pair),
        "home ↔ 2 is drawn from its own stream, whatever else is cut"
    );
}

#[test]
fn tour_writes_its_document_and_figure() {
    let dir = ScratchDir::new("tour");
    let (json, svg) = (dir.join("tour.json"), dir.join("tour.svg"));
    let o = run(planarm()
        .args(["tour", "--branches", "8,3", "--output"])
        .arg(&json)
        .arg("--svg")
        .arg(&svg));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("home → branch"), "{text}");
    let doc: Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    check_tour(&doc);
    let figure = std::fs::read_to_string(&svg).unwrap();
    assert!(figure.starts_with("<svg") && figure.contains("polyline"));
    for leg in doc["legs"].as_array().unwrap() {
        let label = format!(
            "{} → {}",
            leg["from"].as_str().unwrap(),
            leg["to"].as_str().unwrap()
        );
        assert!(figure.contains(&label), "the figure labels {label}");
    }
}

#[test]
fn the_strict_ideal_pose_leaves_2_and_6_unreachable_with_the_reason() {
    let o = run(planarm().args([
        "prune",
        "--branches",
        "2,6",
        "--pose",
        "ideal",
        "--json",
        "--trials",
        "1",
    ]));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
    for (b, neighbour) in doc["branches"]
        .as_array()
        .unwrap()
        .iter()
        .zip(["branch 3", "branch 7"])
    {
        assert_eq!(b["reachable"], false);
        assert_eq!(b["pose"]["mode"], "ideal");
        let why = b["reason"].as_str().unwrap();
        assert!(
            why.contains("ideal cutting pose") && why.contains(neighbour),
            "{why}"
        );
        for (_, m) in b["methods"].as_object().unwrap() {
            assert_eq!(m["success"], false);
            assert_eq!(m["failure"]["stage"], "unreachable");
        }
    }
}

#[test]
fn fk_prints_urs_pose_form_and_ik_near_returns_that_configuration() {
    let q = [0.1, -1.2, 1.3, -0.4, 1.1, 0.2];
    let joints = q.map(|v| v.to_string()).join(",");
    let o = run(planarm().args(["fk", "--joints", &joints, "--json"]));
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
    for (key, tcp) in [("flange_pose", false), ("tcp_pose", true)] {
        let pose: Vec<f64> = serde_json::from_value(doc[key].clone()).unwrap();
        let arg = pose
            .iter()
            .map(|v| format!("{v:.12}"))
            .collect::<Vec<_>>()
            .join(",");
        let mut cmd = planarm();
        cmd.args(["ik", "--pose", &arg, "--near", &joints, "--json"]);
        if tcp {
            cmd.arg("--tcp");
        }
        let o = run(&mut cmd);
        assert!(o.status.success(), "{}", stderr(&o));
        let back: Value = serde_json::from_slice(&o.stdout).unwrap();
        let near: [f64; 6] = serde_json::from_value(back["nearest"].clone()).unwrap();
        assert!(
            near.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9),
            "{key}: {near:?}"
        );
    }
    // Degrees and millimetres are flagged on standard error.
    let o = run(planarm().args(["fk", "--joints", "90,0,0,0,0,0"]));
    assert!(stderr(&o).contains("radians, not degrees"));
    let o = run(planarm().args(["ik", "--pose", "300,200,400,0,3.14,0"]));
    assert!(stderr(&o).contains("metres, not millimetres"));
}

#[test]
fn without_a_configs_directory_the_built_in_copies_are_used_and_said() {
    let elsewhere = ScratchDir::new("elsewhere");
    let fk = |dir: &std::path::Path| {
        Command::new(env!("CARGO_BIN_EXE_planarm"))
            .current_dir(dir)
            .args(["fk", "--joints", "0.1,-1.2,1.3,-0.4,1.1,0.2", "--json"])
            .output()
            .unwrap()
    };
    let here = fk(&elsewhere);
    assert!(here.status.success(), "{}", stderr(&here));
    assert!(stderr(&here).contains("built-in copy of kinoplan's ur5e.toml"));
    let at_root = fk(&config("..").canonicalize().unwrap());
    assert_eq!(
        here.stdout, at_root.stdout,
        "the built-in robot is the shipped one"
    );
    assert!(at_root.stderr.is_empty());
}
