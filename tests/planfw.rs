//! End-to-end tests of `planfw` on the shipped scenarios and on bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use kinoplan_testkit::ScratchDir;
use serde_json::Value;

fn planfw() -> Command {
    Command::new(env!("CARGO_BIN_EXE_planfw"))
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn config(name: &str) -> PathBuf {
    root().join("configs").join(name)
}

fn tmpdir(tag: &str) -> ScratchDir {
    ScratchDir::new(&format!("planfw-{tag}"))
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("planfw runs")
}

/// `planfw check --config <config> --path <path>`.
fn check(config: impl AsRef<Path>, path: impl AsRef<Path>) -> Output {
    run(planfw()
        .args(["check", "--config"])
        .arg(config.as_ref())
        .arg("--path")
        .arg(path.as_ref()))
}

/// The plan document at `doc` edited by `edit`, written beside it as
/// `bad.json`; returns that file.
fn doctored(doc: &Path, edit: impl FnOnce(&mut Value)) -> PathBuf {
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(doc).unwrap()).unwrap();
    edit(&mut v);
    let bad = doc.with_file_name("bad.json");
    std::fs::write(&bad, serde_json::to_string(&v).unwrap()).unwrap();
    bad
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The document with its one timing field blanked: everything else must be
/// byte-identical between runs with the same seed.
fn without_timing(json: &str) -> String {
    json.lines()
        .map(|l| {
            if l.trim_start().starts_with("\"plan_time_ms\"")
                || l.trim_start().starts_with("\"simplify_time_ms\"")
            {
                "<timing>"
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn shipped_scenarios_plan_and_check() {
    let dir = tmpdir("shipped");
    for name in ["scenario1.toml", "scenario2.toml"] {
        let out = dir.join(format!("{name}.json"));
        let svg = dir.join(format!("{name}.svg"));
        let o = run(planfw()
            .args(["plan", "--config"])
            .arg(config(name))
            .arg("--output")
            .arg(&out)
            .arg("--svg")
            .arg(&svg)
            .arg("--json"));
        assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
        let stdout = String::from_utf8(o.stdout).unwrap();
        let file = std::fs::read_to_string(&out).unwrap();
        assert_eq!(stdout, file, "--json prints exactly the document");
        let doc: Value = serde_json::from_str(&file).unwrap();
        assert_eq!(doc["schema"], "kinoplan.fixedwing.plan/1");
        assert_eq!(doc["success"], true);
        assert_eq!(doc["planner"], "fpp");
        assert_eq!(doc["seed"], 1);
        let wps = doc["waypoints"].as_array().unwrap();
        assert_eq!(wps.first().unwrap(), &serde_json::json!([30.0, 30.0, 30.0]));
        assert_eq!(
            wps.last().unwrap(),
            &serde_json::json!([1700.0, 1700.0, 30.0])
        );
        assert!(doc["min_clearance_m"].as_f64().unwrap() >= 10.0);
        assert!(doc["max_yaw_step_deg"].as_f64().unwrap() <= (1.0f64 / 3.0).to_degrees() + 1e-6);
        assert!(doc["max_pitch_step_deg"].as_f64().unwrap() <= (1.0f64 / 9.0).to_degrees() + 1e-6);
        let straight = (1670.0f64 * 1670.0 * 2.0).sqrt();
        assert!(doc["length_m"].as_f64().unwrap() > straight);
        let svg_text = std::fs::read_to_string(&svg).unwrap();
        assert!(svg_text.starts_with("<svg") && svg_text.contains("top view"));

        let c = check(config(name), &out);
        assert_eq!(
            c.status.code(),
            Some(0),
            "{name}: check: {}",
            String::from_utf8_lossy(&c.stdout)
        );
        assert!(String::from_utf8_lossy(&c.stdout).contains("flyable: yes"));
    }
}

#[test]
fn same_seed_same_document() {
    for planner in ["fpp", "fpp-exact"] {
        let docs: Vec<String> = (0..2)
            .map(|_| {
                let o = run(planfw()
                    .args([
                        "plan",
                        "--json",
                        "--seed",
                        "7",
                        "--planner",
                        planner,
                        "--config",
                    ])
                    .arg(config("scenario2.toml")));
                assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
                String::from_utf8(o.stdout).unwrap()
            })
            .collect();
        assert_eq!(
            without_timing(&docs[0]),
            without_timing(&docs[1]),
            "{planner}"
        );
        let other = run(planfw()
            .args([
                "plan",
                "--json",
                "--seed",
                "8",
                "--planner",
                planner,
                "--config",
            ])
            .arg(config("scenario2.toml")));
        assert_ne!(
            without_timing(&docs[0]),
            without_timing(&String::from_utf8(other.stdout).unwrap()),
            "a different seed gives a different path"
        );
    }
}

#[test]
fn rrtstar_with_shortcutting_on_both_scenarios() {
    let dir = tmpdir("rrtstar");
    for name in ["scenario1.toml", "scenario2.toml"] {
        let out = dir.join(format!("{name}.json"));
        let o = run(planfw()
            .args([
                "plan",
                "--planner",
                "rrtstar",
                "--simplify",
                "--seed",
                "3",
                "--config",
            ])
            .arg(config(name))
            .arg("--output")
            .arg(&out));
        assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
        let summary = String::from_utf8_lossy(&o.stdout);
        assert!(summary.contains("shortcutting:"), "{summary}");
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        assert_eq!(doc["planner"], "rrtstar");
        let simp = &doc["simplify"];
        let (before, after) = (
            simp["length_before_m"].as_f64().unwrap(),
            simp["length_after_m"].as_f64().unwrap(),
        );
        assert!(after <= before, "shortcutting never lengthens");
        assert_eq!(
            doc["length_m"].as_f64().unwrap(),
            after,
            "the document carries the shortcut path"
        );
        assert!(doc["restarts"].as_u64().unwrap() <= 100);
        let c = check(config(name), &out);
        assert_eq!(
            c.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&c.stdout)
        );
    }
}

/// The Monte Carlo study and `planfw` share one entry point: run i of the
/// study is `planfw plan --seed i`.
#[test]
fn planfw_replays_the_study_entry_point() {
    let s = kinoplan_study::fw::FwScenario::load(&config("scenario2.toml")).unwrap();
    for (planner, name) in [
        (kinoplan_study::fw::FwPlanner::Fpp, "fpp"),
        (kinoplan_study::fw::FwPlanner::RrtStar, "rrtstar"),
    ] {
        let expected = kinoplan_study::fw::run(&s, planner, 4, false)
            .unwrap()
            .plan
            .path;
        let o = run(planfw()
            .args([
                "plan",
                "--json",
                "--seed",
                "4",
                "--planner",
                name,
                "--config",
            ])
            .arg(config("scenario2.toml")));
        let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
        let got: Vec<[f64; 3]> = serde_json::from_value(doc["waypoints"].clone()).unwrap();
        let want: Vec<[f64; 3]> = expected.iter().map(|p| [p.x, p.y, p.z]).collect();
        assert_eq!(got, want, "{name}");
    }
}

#[test]
fn check_rejects_a_tampered_document() {
    let dir = tmpdir("tamper");
    let out = dir.join("p.json");
    let o = run(planfw()
        .args(["plan", "--config"])
        .arg(config("scenario1.toml"))
        .arg("--output")
        .arg(&out));
    assert_eq!(o.status.code(), Some(0));
    // Move an interior waypoint 40 m sideways: turns break and the claimed length no longer matches.
    let bad = doctored(&out, |doc| {
        let w = &mut doc["waypoints"][5];
        w[1] = Value::from(w[1].as_f64().unwrap() + 40.0);
    });
    let c = check(config("scenario1.toml"), &bad);
    assert_eq!(c.status.code(), Some(1));
    let text = String::from_utf8_lossy(&c.stdout);
    assert!(
        text.contains("flyable: no") && text.contains("yaw change"),
        "{text}"
    );
}

/// `planfw check` recomputes a document's curve from its waypoints: the
/// untouched document passes, a doctored curve length does not.
#[test]
fn check_recomputes_the_curve() {
    let dir = tmpdir("curvecheck");
    let out = dir.join("p.json");
    let o = run(planfw()
        .args(["plan", "--simplify", "--curve", "--config"])
        .arg(config("scenario2.toml"))
        .arg("--output")
        .arg(&out));
    assert_eq!(o.status.code(), Some(0));
    let c = check(config("scenario2.toml"), &out);
    assert_eq!(
        c.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&c.stdout)
    );
    let bad = doctored(&out, |doc| {
        let l = doc["curve"]["length_m"].as_f64().unwrap();
        doc["curve"]["length_m"] = Value::from(l - 50.0);
    });
    let c = check(config("scenario2.toml"), &bad);
    assert_eq!(c.status.code(), Some(1));
    let text = String::from_utf8_lossy(&c.stdout);
    assert!(
        text.contains("flyable: no") && text.contains("curve.length_m"),
        "{text}"
    );
}

/// A scenario file: the paper's vehicle in a workspace `[0, max]`, from
/// `start` heading +x to `goal`, then `extra` (tables, obstacles).
fn scenario_text(
    name: &str,
    max: [f64; 3],
    start: [f64; 3],
    goal: [f64; 3],
    extra: &str,
) -> String {
    format!(
        r#"name = "{name}"
[workspace]
min = [0.0, 0.0, 0.0]
max = {max:?}
[vehicle]
speed = 15.0
sample_time = 1.0
min_turn_radius = 45.0
vertical_turn_divisor = 3.0
safety_radius = 10.0
[start]
position = {start:?}
heading = [1.0, 0.0, 0.0]
[goal]
position = {goal:?}
{extra}"#
    )
}

/// A valid scenario with one sphere, for the bad-input mutations.
fn good() -> String {
    scenario_text(
        "t",
        [1000.0, 1000.0, 200.0],
        [30.0, 30.0, 30.0],
        [900.0, 900.0, 30.0],
        "[[obstacles]]\nkind = \"sphere\"\ncenter = [500.0, 500.0, 30.0]\nradius = 80.0\n",
    )
}

/// Run `plan` on `text`; expect exit 2, one stderr line naming the file and
/// `key`, no output file.
fn expect_bad(tag: &str, text: Option<&str>, key: &str) {
    let dir = tmpdir(tag);
    let cfg = dir.join("bad.toml");
    if let Some(t) = text {
        std::fs::write(&cfg, t).unwrap();
    }
    let out = dir.join("out.json");
    let svg = dir.join("out.svg");
    let o = run(planfw()
        .args(["plan", "--config"])
        .arg(&cfg)
        .arg("--output")
        .arg(&out)
        .arg("--svg")
        .arg(&svg));
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{tag}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{tag}: one line: {err}");
    assert!(err.contains("bad.toml"), "{tag}: names the file: {err}");
    assert!(err.contains(key), "{tag}: names {key}: {err}");
    assert!(!err.contains("panicked"), "{tag}: {err}");
    assert!(o.stdout.is_empty(), "{tag}: nothing on stdout");
    assert!(!out.exists() && !svg.exists(), "{tag}: no output file");
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(
        leftovers.len() <= 1,
        "{tag}: no temporary files left: {leftovers:?}"
    );
}

#[test]
fn bad_input_is_one_line_exit_2() {
    let d = tmpdir("good");
    let good_file = d.join("good.toml");
    std::fs::write(&good_file, good()).unwrap();
    assert!(
        run(planfw().args(["plan", "--config"]).arg(&good_file))
            .status
            .success()
    );
    expect_bad("empty", Some(""), "file is empty");
    expect_bad("syntax", Some("name = \"t\"\n[workspace\n"), "line 2");
    expect_bad(
        "unknown",
        Some(&good().replace(
            "safety_radius = 10.0",
            "safety_radius = 10.0\nwingspan = 3.0",
        )),
        "vehicle.wingspan",
    );
    let no_goal = good().replace("[goal]\nposition = [900.0, 900.0, 30.0]\n", "");
    expect_bad("nogoal", Some(&no_goal), "goal");
    expect_bad(
        "nan",
        Some(&good().replace("speed = 15.0", "speed = nan")),
        "vehicle.speed",
    );
    expect_bad(
        "inf",
        Some(&good().replace("[900.0, 900.0, 30.0]", "[900.0, inf, 30.0]")),
        "goal.position[1]",
    );
    expect_bad(
        "negradius",
        Some(&good().replace("radius = 80.0", "radius = -5.0")),
        "obstacles[0].radius",
    );
    expect_bad(
        "zerospeed",
        Some(&good().replace("speed = 15.0", "speed = 0.0")),
        "vehicle.speed",
    );
    expect_bad(
        "startinside",
        Some(&good().replace(
            "center = [500.0, 500.0, 30.0]",
            "center = [40.0, 40.0, 30.0]",
        )),
        "start.position",
    );
    expect_bad(
        "goaloutside",
        Some(&good().replace("[900.0, 900.0, 30.0]", "[1900.0, 900.0, 30.0]")),
        "goal.position",
    );
    expect_bad(
        "zeroheading",
        Some(&good().replace("heading = [1.0, 0.0, 0.0]", "heading = [0.0, 0.0, 0.0]")),
        "start.heading",
    );
    expect_bad("missing", None, "cannot read");
    expect_bad(
        "wrongtype",
        Some(&good().replace("speed = 15.0", "speed = \"fast\"")),
        "vehicle.speed",
    );
}

/// A limit that has passed before the first check ends each planner with
/// the time limit as its reason (exit 1).
#[test]
fn a_tiny_time_limit_ends_each_planner_with_its_reason() {
    let text = std::fs::read_to_string(config("scenario2.toml")).unwrap();
    let text = text
        .replace("time_limit_s = 10.0", "time_limit_s = 0.000001")
        .replace(
            "max_reruns = 100",
            "max_reruns = 100\ntime_limit_s = 0.000001",
        );
    let dir = tmpdir("limit");
    let cfg = dir.join("limit.toml");
    std::fs::write(&cfg, text).unwrap();
    for planner in ["fpp", "fpp-exact", "rrtstar"] {
        let o = run(planfw()
            .args(["plan", "--json", "--planner", planner, "--config"])
            .arg(&cfg));
        assert_eq!(o.status.code(), Some(1), "{planner}: {}", stderr(&o));
        let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(doc["success"], false);
        let reason = doc["reason"].as_str().unwrap();
        assert!(
            reason.contains("time limit of 0.000 s reached"),
            "{planner}: {reason}"
        );
    }
}

#[test]
fn unwritable_output_is_bad_input() {
    let o = run(planfw()
        .args(["plan", "--config"])
        .arg(config("scenario1.toml"))
        .args(["--output", "/nonexistent-dir/x.json"]));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/nonexistent-dir"));
}

/// A destination inside a closed shell of spheres: no path exists, and the
/// planner must stop at its node budget with exit 1 and a reason.
#[test]
fn enclosed_destination_fails_within_budget() {
    let mut text = scenario_text(
        "enclosed",
        [800.0, 800.0, 400.0],
        [40.0, 40.0, 200.0],
        [500.0, 500.0, 200.0],
        "[fpp]\nmax_nodes = 20000\n",
    );
    // 150 spheres of radius 30 on a Fibonacci lattice of radius 90 around the goal:
    // neighbours are about 26 m apart, so the shell is closed.
    let n = 150;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    for i in 0..n {
        let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
        let r = (1.0 - z * z).sqrt();
        let a = golden * i as f64;
        let c = [
            500.0 + 90.0 * r * a.cos(),
            500.0 + 90.0 * r * a.sin(),
            200.0 + 90.0 * z,
        ];
        text += &format!(
            "[[obstacles]]\nkind = \"sphere\"\ncenter = [{}, {}, {}]\nradius = 30.0\n",
            c[0], c[1], c[2]
        );
    }
    let dir = tmpdir("enclosed");
    let cfg = dir.join("enclosed.toml");
    std::fs::write(&cfg, text).unwrap();
    let out = dir.join("out.json");
    let o = run(planfw()
        .args(["plan", "--config"])
        .arg(&cfg)
        .arg("--output")
        .arg(&out));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("node budget of 20000"),
        "{}",
        stderr(&o)
    );
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(doc["success"], false);
    assert!(doc["reason"].as_str().unwrap().contains("node budget"));
    assert!(doc["nodes"].as_u64().unwrap() <= 20000);
    assert!(doc["waypoints"].as_array().unwrap().is_empty());
}

#[test]
fn check_takes_another_tools_minimal_document_and_warns_on_another_scenario() {
    let d = tmpdir("minimal");
    let full = d.join("plan.json");
    let o = run(planfw()
        .args(["plan", "--config"])
        .arg(config("scenario1.toml"))
        .arg("--output")
        .arg(&full));
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&full).unwrap()).unwrap();
    assert!(
        v["scenario_fnv1a64"]
            .as_str()
            .is_some_and(|h| h.len() == 16)
    );
    // Only the schema and the waypoints: flyability alone is checked.
    let minimal = d.join("minimal.json");
    let doc = serde_json::json!({"schema": v["schema"], "waypoints": v["waypoints"]});
    std::fs::write(&minimal, doc.to_string()).unwrap();
    let o = check(config("scenario1.toml"), &minimal);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("flyable: yes") && out.contains("minimal document"),
        "{out}"
    );
    // The same path is not flyable in scenario 2, and the warning says why
    // that may be.
    let o = check(config("scenario2.toml"), &full);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("planned for scenario \"scenario1\""),
        "{}",
        stderr(&o)
    );
    // An edited copy of scenario 1 (same name): a different version.
    let edited = d.join("s1.toml");
    let text = std::fs::read_to_string(config("scenario1.toml")).unwrap();
    std::fs::write(
        &edited,
        text.replace("safety_radius = 10.0", "safety_radius = 9.0"),
    )
    .unwrap();
    let o = check(&edited, &full);
    assert!(stderr(&o).contains("a different version"), "{}", stderr(&o));
}

/// A negative number given to a numeric flag is the program's own one-line
/// error (exit 2), not the argument parser's "unexpected argument '-1'".
#[test]
fn negative_flag_values_get_the_programs_message() {
    for (args, expected) in [
        (
            &["plan", "--config", "configs/scenario2.toml", "--thin", "-1"][..],
            "planfw: error: --thin: must be a distance in metres, 0 to 1e9, got -1",
        ),
        (
            &[
                "export",
                "--config",
                "configs/scenario2.toml",
                "--path",
                "plan.json",
                "--format",
                "csv",
                "--curve-spacing",
                "-1",
            ][..],
            "planfw: error: --curve-spacing: must be a distance in metres, 0.01 to 1e9, got -1",
        ),
    ] {
        let o = run(planfw().current_dir(root()).args(args));
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert_eq!(stderr(&o).trim_end(), expected, "{args:?}");
        assert!(o.stdout.is_empty(), "{args:?}");
    }
}
