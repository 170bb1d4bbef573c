//! `planarm export` read back by readers that are not its writer: the
//! URScript's statements, the CSV's rows, the ROS YAML (by PyYAML when the
//! Python in `KINOPLAN_PYTHON` or `python3` has it — `.ci/run` installs it —
//! and always by a line reader), and the JSON; each against the document's
//! own trajectory, its move time and the robot's speed limits.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use kinoplan_plan::arm::trajectory::TimedPath;
use kinoplan_testkit::ScratchDir;
use kinoplan_ur5::{JOINT_NAMES, Robot};
use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn planarm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_planarm"))
        .current_dir(root())
        .args(args)
        .output()
        .unwrap()
}

fn stdout(o: &Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout.clone()).unwrap()
}

/// A prune document for branch 8 by optimize and rrtconnect, and its path.
fn prune_document(dir: &Path) -> (PathBuf, Value) {
    let doc = dir.join("prune.json");
    let o = planarm(&[
        "prune",
        "--branches",
        "8",
        "--trials",
        "1",
        "--method",
        "optimize,rrtconnect",
        "--output",
        doc.to_str().unwrap(),
    ]);
    stdout(&o);
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&doc).unwrap()).unwrap();
    (doc, v)
}

/// A tour document of `branches`, and its path.
fn tour_document(dir: &Path, branches: &str) -> (PathBuf, Value) {
    let doc = dir.join("tour.json");
    stdout(&planarm(&[
        "tour",
        "--branches",
        branches,
        "--output",
        doc.to_str().unwrap(),
    ]));
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&doc).unwrap()).unwrap();
    (doc, v)
}

fn timed(v: &Value) -> TimedPath {
    let pts = v["trajectory"]["points"].as_array().unwrap();
    TimedPath {
        points: pts
            .iter()
            .map(|p| serde_json::from_value(p["positions"].clone()).unwrap())
            .collect(),
        times: pts.iter().map(|p| p["t_s"].as_f64().unwrap()).collect(),
    }
}

fn scratch(tag: &str) -> ScratchDir {
    ScratchDir::new(&format!("export-{tag}"))
}

#[test]
fn the_document_trajectory_is_the_joint_path_timed() {
    let d = scratch("doc");
    let (_, v) = prune_document(&d);
    for name in ["optimize", "rrtconnect"] {
        let m = &v["branches"][0]["methods"][name];
        let jp: Vec<[f64; 6]> = serde_json::from_value(m["joint_path"].clone()).unwrap();
        let t = timed(m);
        // The joint path with the cut listed twice (arrival, departure).
        let cut = jp.len() / 2;
        let mut want = jp.clone();
        want.insert(cut, jp[cut]);
        assert_eq!(t.points, want, "{name}");
        assert!(t.times.windows(2).all(|w| w[1] >= w[0]));
        let dwell = v["dwell_s"].as_f64().unwrap();
        assert!((t.times[cut + 1] - t.times[cut] - dwell).abs() < 1e-12);
        let total = m["move_time_s"].as_f64().unwrap();
        assert!(
            (t.duration() - total).abs() < 1e-9,
            "{name}: {} vs {total}",
            t.duration()
        );
        let names: Vec<String> =
            serde_json::from_value(m["trajectory"]["joint_names"].clone()).unwrap();
        assert_eq!(names, JOINT_NAMES);
    }
}

#[test]
fn urscript_has_one_movej_per_motion_and_the_documents_timing() {
    let d = scratch("ur");
    let (doc, v) = prune_document(&d);
    let m = &v["branches"][0]["methods"]["optimize"];
    let t = timed(m);
    let text = stdout(&planarm(&[
        "export",
        "--document",
        doc.to_str().unwrap(),
        "--method",
        "optimize",
        "--format",
        "urscript",
    ]));
    let lines: Vec<&str> = text.lines().map(str::trim).collect();
    assert!(lines.contains(&"def kinoplan_path():") && lines.contains(&"kinoplan_path()"));
    let movej: Vec<&str> = lines
        .iter()
        .copied()
        .filter(|l| l.starts_with("movej("))
        .collect();
    let sleeps: Vec<f64> = lines
        .iter()
        .filter_map(|l| l.strip_prefix("sleep(")?.strip_suffix(')')?.parse().ok())
        .collect();
    let motions = t.points.windows(2).filter(|w| w[0] != w[1]).count();
    assert_eq!(
        movej.len(),
        1 + motions,
        "the first move and one per motion"
    );
    assert_eq!(sleeps, vec![v["dwell_s"].as_f64().unwrap()]);
    let times: Vec<f64> = movej[1..]
        .iter()
        .map(|l| {
            let t = l.split("t=").nth(1).unwrap();
            t[..t.find(',').unwrap()].parse().unwrap()
        })
        .collect();
    // Each motion's time is its duration in the document rounded up to
    // the microsecond: never less than the time the document allows.
    let durations: Vec<f64> = t
        .points
        .windows(2)
        .zip(t.times.windows(2))
        .filter(|(w, _)| w[0] != w[1])
        .map(|(_, d)| d[1] - d[0])
        .collect();
    assert_eq!(durations.len(), times.len());
    for (written, d) in times.iter().zip(&durations) {
        assert!(
            *written >= d - 1e-12 && *written < d + 1e-6 + 1e-12,
            "t={written} for a motion of {d} s"
        );
    }
    let sum: f64 = times.iter().sum::<f64>() + sleeps.iter().sum::<f64>();
    let total = m["move_time_s"].as_f64().unwrap();
    assert!((sum - total).abs() < 1e-4, "{sum} vs {total}");
    // Each target is the document's configuration, exactly.
    let targets: Vec<&[f64; 6]> = t
        .points
        .windows(2)
        .filter(|w| w[0] != w[1])
        .map(|w| &w[1])
        .collect();
    for (l, q) in movej[1..].iter().zip(targets) {
        let inner = &l[l.find('[').unwrap() + 1..l.find(']').unwrap()];
        let got: Vec<f64> = inner
            .split(',')
            .map(|x| x.trim().parse().unwrap())
            .collect();
        assert_eq!(&got[..], &q[..], "{l}");
    }
}

#[test]
fn csv_rows_follow_the_cubic_within_the_speed_limits() {
    let d = scratch("csv");
    let (doc, v) = prune_document(&d);
    let m = &v["branches"][0]["methods"]["rrtconnect"];
    let t = timed(m);
    let text = stdout(&planarm(&[
        "export",
        "--document",
        doc.to_str().unwrap(),
        "--method",
        "rrtconnect",
        "--format",
        "csv",
        "--rate",
        "250",
    ]));
    let mut rows = text.lines();
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 13);
    assert_eq!(header[0], "t_s");
    assert_eq!(&header[1..7], &JOINT_NAMES);
    let robot = Robot::load(&root().join("configs/ur5e.toml")).unwrap();
    let rows: Vec<Vec<f64>> = rows
        .map(|r| r.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let total = m["move_time_s"].as_f64().unwrap();
    assert!(
        (rows.last().unwrap()[0] - total).abs() < 1e-6,
        "ends at the move time"
    );
    assert_eq!(rows.len(), (total * 250.0).floor() as usize + 2);
    for (k, r) in rows.iter().enumerate() {
        if k + 1 < rows.len() {
            assert!(
                (r[0] - k as f64 / 250.0).abs() < 1e-6,
                "row {k} at 4 ms steps"
            );
        }
        let (q, _) = t.sample(r[0]);
        for j in 0..6 {
            assert!((r[1 + j] - q[j]).abs() < 1e-6, "row {k} joint {j}");
            assert!(
                r[7 + j].abs() <= robot.max_velocity[j] * (1.0 + 1e-9),
                "row {k}: joint {j} at {} rad/s",
                r[7 + j]
            );
        }
    }
    // The velocities are the positions' derivative (central differences,
    // over windows inside one motion).
    let inside = |a: f64, b: f64| t.times.iter().all(|&x| x <= a || x >= b);
    let mut compared = 0;
    for w in rows
        .windows(3)
        .filter(|w| w[2][0] - w[0][0] > 1e-4 && inside(w[0][0], w[2][0]))
    {
        compared += 1;
        for j in 0..6 {
            let fd = (w[2][1 + j] - w[0][1 + j]) / (w[2][0] - w[0][0]);
            assert!(
                (fd - w[1][7 + j]).abs() < 0.05 * robot.max_velocity[j],
                "at {} s",
                w[1][0]
            );
        }
    }
    assert!(compared > rows.len() / 2, "{compared} windows compared");
    let first = &rows[0];
    let home: Vec<f64> = serde_json::from_value(v["home"].clone()).unwrap();
    assert!(
        first[1..7]
            .iter()
            .zip(&home)
            .all(|(a, b)| (a - b).abs() < 1e-9)
    );
}

/// A `trajectory_msgs/JointTrajectory` YAML read line by line:
/// (joint names, [(positions, velocities, seconds)]).
type Points = Vec<(Vec<f64>, Vec<f64>, f64)>;

fn read_ros_yaml(text: &str) -> (Vec<String>, Points) {
    let list = |s: &str| -> Vec<f64> {
        let s = s.trim().trim_start_matches('[').trim_end_matches(']');
        s.split(',').map(|x| x.trim().parse().unwrap()).collect()
    };
    let mut names = Vec::new();
    let mut points: Points = Vec::new();
    for line in text.lines() {
        let l = line.trim();
        if let Some(n) = l.strip_prefix("joint_names:") {
            names = n
                .trim()
                .trim_matches(|c| c == '[' || c == ']')
                .split(',')
                .map(|s| s.trim().to_string())
                .collect();
        } else if let Some(p) = l.strip_prefix("- positions:") {
            points.push((list(p), Vec::new(), f64::NAN));
        } else if let Some(v) = l.strip_prefix("velocities:") {
            points.last_mut().unwrap().1 = list(v);
        } else if let Some(t) = l.strip_prefix("time_from_start:") {
            let t = t.trim().trim_matches(|c| c == '{' || c == '}');
            let mut sec = 0.0;
            let mut nsec = 0.0;
            for kv in t.split(',') {
                let (k, v) = kv.split_once(':').unwrap();
                match k.trim() {
                    "sec" => sec = v.trim().parse().unwrap(),
                    "nanosec" => nsec = v.trim().parse().unwrap(),
                    other => panic!("{other}"),
                }
            }
            points.last_mut().unwrap().2 = sec + nsec * 1e-9;
        }
    }
    (names, points)
}

#[test]
fn the_ros_trajectory_reads_back() {
    let d = scratch("ros");
    let (tour, v) = tour_document(&d, "8,3");
    let t = timed(&v);
    let yaml = d.join("tour.yaml");
    stdout(&planarm(&[
        "export",
        "--document",
        tour.to_str().unwrap(),
        "--format",
        "ros-joint-trajectory",
        "--output",
        yaml.to_str().unwrap(),
    ]));
    let text = std::fs::read_to_string(&yaml).unwrap();
    let (names, points) = read_ros_yaml(&text);
    assert_eq!(names, JOINT_NAMES);
    assert_eq!(points.len(), t.points.len(), "every point, a stop as two");
    assert!(
        points.windows(2).all(|w| w[1].2 > w[0].2),
        "time_from_start increases"
    );
    for ((p, vel, s), (q, ts)) in points.iter().zip(t.points.iter().zip(&t.times)) {
        assert_eq!(p, q, "the positions written are the document's, exactly");
        assert!(vel.iter().all(|x| *x == 0.0));
        assert!((s - ts).abs() < 1e-9);
    }
    let total = v["total_move_time_s"].as_f64().unwrap();
    assert!(
        (points.last().unwrap().2 - total).abs() < 1e-6,
        "the tour's move time"
    );
    // And by PyYAML, where the Python has it.
    let python = std::env::var("KINOPLAN_PYTHON").unwrap_or_else(|_| "python3".into());
    let check = format!(
        "import sys, yaml\nd = yaml.safe_load(open(sys.argv[1]))\nassert d['joint_names'] == {:?}\nts = [p['time_from_start']['sec'] + p['time_from_start']['nanosec'] * 1e-9 for p in d['points']]\nassert all(b > a for a, b in zip(ts, ts[1:]))\nassert abs(ts[-1] - {total}) < 1e-6\nassert all(len(p['positions']) == 6 for p in d['points'])\nassert all(isinstance(x, float) for p in d['points'] for x in p['positions'] + p['velocities'])\nprint(len(d['points']))",
        JOINT_NAMES
    );
    let has_yaml = Command::new(&python)
        .args(["-c", "import yaml"])
        .output()
        .is_ok_and(|o| o.status.success());
    if std::env::var("KINOPLAN_PYTHON").is_ok() {
        assert!(has_yaml, "KINOPLAN_PYTHON={python} has PyYAML");
    }
    if has_yaml {
        let o = Command::new(&python)
            .arg("-c")
            .arg(&check)
            .arg(&yaml)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "PyYAML: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_eq!(
            String::from_utf8_lossy(&o.stdout).trim(),
            points.len().to_string()
        );
    }
    // The JSON export is the document's trajectory.
    let json = stdout(&planarm(&[
        "export",
        "--document",
        tour.to_str().unwrap(),
        "--format",
        "json",
    ]));
    let back: Value = serde_json::from_str(&json).unwrap();
    assert_eq!(back, v["trajectory"]);
}

#[test]
fn export_needs_a_choice_when_the_document_has_several() {
    let d = scratch("choice");
    let (doc, _) = prune_document(&d);
    let e = refused(&doc, &["--format", "csv"]);
    assert!(e.contains("--method") && e.contains("optimize"), "{e}");
    refused(&doc, &["--format", "csv", "--method", "rrt"]);
    // A negative rate is the program's own error, not the argument
    // parser's "unexpected argument '-1'".
    assert_eq!(
        refused(
            &doc,
            &["--format", "csv", "--method", "optimize", "--rate", "-1"]
        ),
        "planarm: error: --rate: must be in (0, 10000] Hz, got -1"
    );
}

/// A document written before the methods reported their work (no
/// `configurations`, in the method or its trial statistics) still exports,
/// to the same program.
#[test]
fn a_document_without_the_work_counts_still_exports() {
    let d = scratch("older");
    let (doc, mut v) = prune_document(&d);
    for (_, m) in v["branches"][0]["methods"].as_object_mut().unwrap() {
        let m = m.as_object_mut().unwrap();
        assert!(m.remove("configurations").is_some());
        let trials = m["trials"].as_object_mut().unwrap();
        assert!(trials.remove("configurations").is_some());
    }
    let older = d.join("older.json");
    std::fs::write(&older, serde_json::to_string(&v).unwrap()).unwrap();
    let export = |f: &Path| {
        stdout(&planarm(&[
            "export",
            "--document",
            f.to_str().unwrap(),
            "--method",
            "rrtconnect",
            "--format",
            "urscript",
        ]))
    };
    let (new, old) = (export(&doc), export(&older));
    // The header names the document; the program is the same.
    let body = |s: &str| s.lines().skip(2).collect::<Vec<_>>().join("\n");
    assert_eq!(body(&old), body(&new));
    assert!(body(&new).contains("movej"));
}

/// In `holder` (a prune document's method, or a tour document), the
/// configurations `ks` of `joint_path`, and the trajectory's points at
/// them, replaced by `q`: an edit that the re-check must judge as a path,
/// not as a mismatch between the path and the trajectory.
fn replace_configurations(holder: &mut Value, ks: &[usize], q: [f64; 6]) {
    for &k in ks {
        holder["joint_path"][k] = serde_json::json!(q);
    }
    // The trajectory lists the path's configurations in order, a stop
    // twice: point i is configuration j, j advancing where it moves.
    let mut j = 0;
    let mut last = Value::Null;
    for p in holder["trajectory"]["points"].as_array_mut().unwrap() {
        if !last.is_null() && p["positions"] != last {
            j += 1;
        }
        last = p["positions"].clone();
        if ks.contains(&j) {
            p["positions"] = serde_json::json!(q);
        }
    }
}

/// `export --document doc --output doc.out` and `args`: exit 2, one line of
/// standard error, nothing written; the line.
fn refused(doc: &Path, args: &[&str]) -> String {
    let out = doc.with_extension("out");
    let mut all = vec![
        "export",
        "--document",
        doc.to_str().unwrap(),
        "--output",
        out.to_str().unwrap(),
    ];
    all.extend_from_slice(args);
    let o = planarm(&all);
    let e = String::from_utf8_lossy(&o.stderr).trim_end().to_owned();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
    assert_eq!(e.lines().count(), 1, "{args:?}: {e}");
    assert!(!out.exists(), "{args:?}: nothing written");
    e
}

/// [`refused`] of the document `v`, written into `d` as `name`, as
/// URScript.
fn export_refused(d: &Path, name: &str, v: &Value, more: &[&str]) -> String {
    let doc = d.join(name);
    std::fs::write(&doc, serde_json::to_string(v).unwrap()).unwrap();
    let mut args = vec!["--format", "urscript"];
    args.extend_from_slice(more);
    refused(&doc, &args)
}

/// The cut's configuration of `path` (a prune method's, out and back) with
/// the wrist turned by 1.5 rad: the blades cross the branch.
fn crossing(path: &[[f64; 6]], cut: usize) -> [f64; 6] {
    let mut q = path[cut];
    q[5] += 1.5;
    q
}

/// What is written for a controller is first re-checked in the scene by the
/// tests' own dense re-check: the documents the planners write pass (every
/// other test here exports them); a path edited so that the cutter crosses
/// the branch before the insertion, a trajectory that is not the path
/// checked, a document of another scene, and a configuration outside the
/// limits are each refused, naming what failed, with nothing written.
#[test]
fn export_refuses_a_path_that_fails_the_recheck() {
    let d = scratch("recheck");
    let (_, v) = prune_document(&d);
    let m = &v["branches"][0]["methods"]["optimize"];
    let path: Vec<[f64; 6]> = serde_json::from_value(m["joint_path"].clone()).unwrap();
    let pre = m["pre_cut_index"].as_u64().unwrap() as usize;
    let n = path.len();
    // Just before the pre-cut pose, out and back.
    let mut crossed = v.clone();
    replace_configurations(
        &mut crossed["branches"][0]["methods"]["optimize"],
        &[pre - 1, n - pre],
        crossing(&path, n / 2),
    );
    let e = export_refused(&d, "crossed.json", &crossed, &["--method", "optimize"]);
    assert!(
        e.contains("fails the re-check") && e.contains("collision"),
        "{e}"
    );
    // The trajectory alone edited.
    let mut moved = v.clone();
    let p =
        &mut moved["branches"][0]["methods"]["optimize"]["trajectory"]["points"][3]["positions"];
    p[0] = serde_json::json!(p[0].as_f64().unwrap() + 0.01);
    let e = export_refused(&d, "moved.json", &moved, &["--method", "optimize"]);
    assert!(e.contains("not joint_path's"), "{e}");
    // Another scene's document.
    let mut other = v.clone();
    other["scene"] = "another-tree".into();
    let e = export_refused(&d, "other.json", &other, &["--method", "optimize"]);
    assert!(
        e.contains("\"another-tree\"") && e.contains("--scene"),
        "{e}"
    );
    // Outside the joint limits (and far beyond any walk's reach).
    let mut far = v.clone();
    far["branches"][0]["methods"]["rrtconnect"]["joint_path"][1][0] = 1e300.into();
    let e = export_refused(&d, "far.json", &far, &["--method", "rrtconnect"]);
    assert!(e.contains("outside the robot's joint limits"), "{e}");
}

/// A tour is re-checked leg by leg and cut by cut: one whose way home is
/// edited to cross the branch it cut is refused.
#[test]
fn export_refuses_a_tour_that_fails_the_recheck() {
    let d = scratch("tour-recheck");
    let (_, v) = tour_document(&d, "8");
    let path: Vec<[f64; 6]> = serde_json::from_value(v["joint_path"].clone()).unwrap();
    let cut = v["cuts"][0]["cut_index"].as_u64().unwrap() as usize;
    let mut crossed = v.clone();
    replace_configurations(&mut crossed, &[path.len() - 2], crossing(&path, cut));
    let e = export_refused(&d, "tour-crossed.json", &crossed, &[]);
    assert!(e.contains("(tour)") && e.contains("legs[1] (home)"), "{e}");
}

/// `holder`'s trajectory with every point from `from` on moved by `dt` s.
fn shifted(holder: &mut Value, from: usize, dt: f64) {
    for p in &mut holder["trajectory"]["points"].as_array_mut().unwrap()[from..] {
        p["t_s"] = serde_json::json!(p["t_s"].as_f64().unwrap() + dt);
    }
}

/// The optimize method of a prune document's first branch.
fn optimize_of(v: &mut Value) -> &mut Value {
    &mut v["branches"][0]["methods"]["optimize"]
}

/// The index of the first point of `holder`'s trajectory that ends a
/// motion (its position differs from the point before), after point `after`.
fn motion_end(holder: &Value, after: usize) -> usize {
    let pts = holder["trajectory"]["points"].as_array().unwrap();
    (after + 1..pts.len())
        .find(|&i| pts[i]["positions"] != pts[i - 1]["positions"])
        .unwrap()
}

/// The times are derived again from the robot's limits: a trajectory slowed
/// down exports; one motion sped up, a velocity that is not zero, a cut's
/// stop shorter than the scene's dwell, and times out of order are each
/// refused, naming the point, with nothing written; so is a tour with one
/// motion sped up.
#[test]
fn export_refuses_a_trajectory_faster_than_the_limits() {
    let d = scratch("times");
    let (_, v) = prune_document(&d);
    let m = &v["branches"][0]["methods"]["optimize"];
    let pts = m["trajectory"]["points"].as_array().unwrap().clone();
    // Twice as slow throughout: within the limits.
    let mut slow = v.clone();
    for p in optimize_of(&mut slow)["trajectory"]["points"]
        .as_array_mut()
        .unwrap()
    {
        p["t_s"] = serde_json::json!(2.0 * p["t_s"].as_f64().unwrap());
    }
    let slow_doc = d.join("slow.json");
    std::fs::write(&slow_doc, serde_json::to_string(&slow).unwrap()).unwrap();
    let text = stdout(&planarm(&[
        "export",
        "--document",
        slow_doc.to_str().unwrap(),
        "--method",
        "optimize",
        "--format",
        "urscript",
    ]));
    assert!(text.contains("movej"), "{text}");
    // The motion ending at point 3 in half its time.
    let k = motion_end(m, 2);
    let half = 0.5 * (pts[k]["t_s"].as_f64().unwrap() - pts[k - 1]["t_s"].as_f64().unwrap());
    let mut fast = v.clone();
    shifted(optimize_of(&mut fast), k, -half);
    let e = export_refused(&d, "fast.json", &fast, &["--method", "optimize"]);
    assert!(
        e.contains(&format!("trajectory.points[{k}].t_s"))
            && e.contains("faster than the robot's joint and tool speed limits"),
        "{e}"
    );
    // A velocity that is not zero.
    let mut moving = v.clone();
    optimize_of(&mut moving)["trajectory"]["points"][4]["velocities"][2] = 0.5.into();
    let e = export_refused(&d, "moving.json", &moving, &["--method", "optimize"]);
    assert!(
        e.contains("trajectory.points[4].velocities: not zero"),
        "{e}"
    );
    // The cut's stop a tenth of a second short.
    let stop = (1..pts.len())
        .find(|&i| pts[i]["positions"] == pts[i - 1]["positions"])
        .unwrap();
    let mut hasty = v.clone();
    shifted(optimize_of(&mut hasty), stop, -0.1);
    let e = export_refused(&d, "hasty.json", &hasty, &["--method", "optimize"]);
    assert!(e.contains("shorter than the scene's dwell"), "{e}");
    // A point before the one before it.
    let mut back = v.clone();
    shifted(optimize_of(&mut back), 5, -1e3);
    let e = export_refused(&d, "back.json", &back, &["--method", "optimize"]);
    assert!(
        e.contains("trajectory.points[5].t_s") && e.contains("before the point before it"),
        "{e}"
    );
    // A tour's motion home sped up.
    let (_, tour) = tour_document(&d, "8");
    let n = tour["trajectory"]["points"].as_array().unwrap().len();
    let t = |i: usize| tour["trajectory"]["points"][i]["t_s"].as_f64().unwrap();
    let mut fast = tour.clone();
    shifted(&mut fast, n - 1, -0.5 * (t(n - 1) - t(n - 2)));
    let e = export_refused(&d, "tour-fast.json", &fast, &[]);
    assert!(e.contains("(tour)") && e.contains("faster than"), "{e}");
}

/// Every leaf of a prune document and of a tour document, in turn (a fixed
/// stride of them per case), set to an odd value or deleted: the re-check of
/// `planarm export` answers (passes or names a problem) and never panics;
/// the documents as written pass.
#[test]
fn the_recheck_answers_every_edited_document() {
    use kinoplan_cli::armcheck::Scene;
    let d = scratch("recheck-fuzz");
    let (_, prune) = prune_document(&d);
    let (_, tour) = tour_document(&d, "8");
    let robot = Robot::load(&root().join("configs/ur5e.toml")).unwrap();
    let orchard =
        kinoplan_study::orchard::Orchard::load(&root().join("configs/orchard.toml")).unwrap();
    let scene = Scene {
        robot: &robot,
        orchard: &orchard,
    };
    // As `planarm export` reads them: the trajectory first, then the check.
    let trajectory = |v: &Value| -> anyhow::Result<kinoplan_cli::armdoc::TrajectoryDoc> {
        Ok(serde_json::from_value(v["trajectory"].clone())?)
    };
    let check_prune = |v: &Value| {
        scene.check_names(v)?;
        let m = &v["branches"][0]["methods"]["optimize"];
        scene.check_prune_method(&v["branches"][0], m, &trajectory(m)?)
    };
    let check_tour = |v: &Value| {
        scene.check_names(v)?;
        scene.check_tour(v, &trajectory(v)?)
    };
    assert!(check_prune(&prune).is_ok() && check_tour(&tour).is_ok());
    // The paths to every leaf (object keys, array indices).
    fn leaves(v: &Value, at: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
        match v {
            Value::Object(m) => m.iter().for_each(|(k, x)| {
                at.push(k.clone());
                leaves(x, at, out);
                at.pop();
            }),
            Value::Array(a) => a.iter().enumerate().for_each(|(i, x)| {
                at.push(i.to_string());
                leaves(x, at, out);
                at.pop();
            }),
            _ => out.push(at.clone()),
        }
    }
    fn edited(v: &Value, path: &[String], to: Option<&Value>) -> Value {
        let mut v = v.clone();
        let (last, parent) = path.split_last().unwrap();
        let holder = parent.iter().fold(&mut v, |x, k| match x {
            Value::Array(a) => &mut a[k.parse::<usize>().unwrap()],
            x => &mut x[k.as_str()],
        });
        match (holder, to) {
            (Value::Object(m), Some(t)) => {
                m.insert(last.clone(), t.clone());
            }
            (Value::Object(m), None) => {
                m.remove(last);
            }
            (Value::Array(a), to) => {
                let i = last.parse::<usize>().unwrap();
                match to {
                    Some(t) => a[i] = t.clone(),
                    None => {
                        a.remove(i);
                    }
                }
            }
            _ => unreachable!("a leaf's parent is an object or an array"),
        }
        v
    }
    // A huge number, the largest index (whose successor overflowed in a
    // first version of the tour's check), a value of another type.
    let odd = [
        serde_json::json!(1e300),
        serde_json::json!(18446744073709551615u64),
        serde_json::json!("x"),
    ];
    for (doc, check) in [
        (
            &prune,
            &check_prune as &dyn Fn(&Value) -> anyhow::Result<()>,
        ),
        (&tour, &check_tour),
    ] {
        let mut all = Vec::new();
        leaves(doc, &mut Vec::new(), &mut all);
        // Every leaf outside the long lists (the joint paths, the TCP
        // paths, the trajectories' points) and outside what the re-check
        // does not read (the other method, the pose search's and the
        // trials' reports), and every 50th inside the lists; each value and
        // the deletion.
        let long = ["joint_path", "tcp_path_mm", "points"];
        let unread = [
            "rrtconnect",
            "goal_checks",
            "trials",
            "unreachable",
            "requested",
        ];
        let (inside, outside): (Vec<_>, Vec<_>) = all
            .iter()
            .filter(|p| !p.iter().any(|k| unread.contains(&k.as_str())))
            .partition(|p| p.iter().any(|k| long.contains(&k.as_str())));
        for path in outside.into_iter().chain(inside.into_iter().step_by(50)) {
            for to in odd.iter().map(Some).chain([None]) {
                let v = edited(doc, path, to);
                let _ = check(&v);
            }
        }
    }
}
