//! End-to-end test of `cargo xtask montecarlo` on the fixed-wing suite.

use std::path::{Path, PathBuf};
use std::process::Command;

use kinoplan_testkit::ScratchDir;

/// A scratch directory (removed when dropped) and the path in it, not yet
/// existing, of the output directory a study is to write.
fn out_dir(tag: &str) -> (ScratchDir, PathBuf) {
    let d = ScratchDir::new(&format!("xtask-{tag}"));
    let out = d.join("out");
    (d, out)
}

fn study(jobs: &str, out: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args([
            "montecarlo",
            "--runs",
            "5",
            "--suite",
            "fixedwing",
            "--jobs",
            jobs,
            "--out",
        ])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The CSV with its timing columns blanked.
fn without_timing(csv: &str) -> Vec<Vec<String>> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let timing: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.ends_with("_time_ms"))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(timing.len(), 2, "plan_time_ms and shortcut_time_ms");
    lines
        .map(|l| {
            l.split(',')
                .enumerate()
                .map(|(i, c)| {
                    if timing.contains(&i) {
                        String::new()
                    } else {
                        c.to_string()
                    }
                })
                .collect()
        })
        .collect()
}

#[test]
fn fixedwing_study_writes_outputs_and_is_deterministic() {
    let ((_da, a), (_db, b)) = (out_dir("j1"), out_dir("j2"));
    study("1", &a);
    study("2", &b);
    for d in [&a, &b] {
        let summary = std::fs::read_to_string(d.join("summary.md")).unwrap();
        for needle in [
            "The curve flown through each shortcut path",
            "scenario1",
            "scenario2",
            "| fpp |",
            "| fpp + shortcut |",
            "| rrtstar |",
            "| rrtstar + shortcut |",
            "mean re-runs",
            "var L",
        ] {
            assert!(summary.contains(needle), "summary.md lacks {needle:?}");
        }
        for f in [
            "fw_scenario1_length.svg",
            "fw_scenario1_time.svg",
            "fw_scenario2_length.svg",
            "fw_scenario2_time.svg",
        ] {
            let svg = std::fs::read_to_string(d.join(f)).unwrap();
            assert!(svg.starts_with("<svg"), "{f}");
        }
    }
    let csv = std::fs::read_to_string(a.join("runs.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "suite,case,method,seed,success,valid,plan_time_ms,length_m,nodes,reruns,min_clearance_m,max_yaw_step_deg,max_pitch_step_deg,shortcut_length_m,shortcut_time_ms,move_time_s,configurations,curve_length_m,curve_rates_ok,curve_max_turn_rate_ratio,curve_min_radius_m,curve_kept_corners,curve_moved_waypoints,curve_min_clearance_m"
    );
    let rows = without_timing(&csv);
    assert_eq!(
        rows.len(),
        2 * 2 * 5,
        "two scenarios, two planners, five seeds"
    );
    for r in &rows {
        assert_eq!(r.len(), 24);
        assert_eq!(r[0], "fixedwing");
        assert_eq!(r[4], "true", "every run found a path: {r:?}");
        assert_eq!(r[5], "true", "every path is flyable: {r:?}");
        let len: f64 = r[7].parse().unwrap();
        let short: f64 = r[13].parse().unwrap();
        assert!(short <= len + 1e-9, "shortcutting never lengthens: {r:?}");
        assert!(
            r[10].parse::<f64>().unwrap() >= 10.0,
            "clearance ≥ safety radius: {r:?}"
        );
        // The curve flown through the shortcut path: certified clear of the
        // safety radius, within the rates exactly when its largest ratio
        // is (to the curve's 1e-9), about as long as the path it rounds.
        let num = |i: usize| r[i].parse::<f64>().unwrap();
        assert!(num(23) >= 10.0 - 1e-9, "curve clearance: {r:?}");
        assert_eq!(r[18] == "true", num(19) <= 1.0 + 1e-9, "{r:?}");
        assert!(num(20) > 0.0 && num(19) > 0.0, "{r:?}");
        assert!(
            (num(17) - short).abs() < 0.01 * short,
            "curve length: {r:?}"
        );
    }
    let seeds: Vec<&str> = rows.iter().take(5).map(|r| r[3].as_str()).collect();
    assert_eq!(seeds, ["1", "2", "3", "4", "5"]);
    let csv_b = std::fs::read_to_string(b.join("runs.csv")).unwrap();
    assert_eq!(
        rows,
        without_timing(&csv_b),
        "--jobs 1 and --jobs 2 give the same runs"
    );
    // --first-seed 4 --runs 2 runs seeds 4 and 5: the same runs as those
    // seeds of the study above.
    let (_dc, c) = out_dir("first-seed");
    let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["montecarlo", "--runs", "2", "--first-seed", "4"])
        .args(["--suite", "fixedwing", "--out"])
        .arg(&c)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let shifted = without_timing(&std::fs::read_to_string(c.join("runs.csv")).unwrap());
    let want: Vec<Vec<String>> = rows
        .iter()
        .filter(|r| r[3] == "4" || r[3] == "5")
        .cloned()
        .collect();
    assert_eq!(shifted, want);
    let summary = std::fs::read_to_string(c.join("summary.md")).unwrap();
    assert!(summary.contains("seeds 4–5"), "{summary}");
}

#[test]
fn bad_arguments_exit_2() {
    let (_d, bad) = out_dir("bad");
    let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args([
            "montecarlo",
            "--runs",
            "1",
            "--suite",
            "fixedwing",
            "--planners",
            "dijkstra",
            "--out",
        ])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown planner \"dijkstra\""));
    let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args([
            "montecarlo",
            "--runs",
            "2",
            "--first-seed",
            &u64::MAX.to_string(),
        ])
        .args(["--suite", "fixedwing", "--out"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("the last seed is beyond"));
}

#[test]
fn arm_study_writes_table_4_for_every_branch() {
    let (_d, d) = out_dir("arm");
    let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args([
            "montecarlo",
            "--runs",
            "2",
            "--suite",
            "arm",
            "--jobs",
            "2",
            "--out",
        ])
        .arg(&d)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = std::fs::read_to_string(d.join("summary.md")).unwrap();
    assert!(
        summary.contains("Table 4")
            && summary.contains("| 8 | rrt |")
            && summary.contains("unreachable")
            && summary.contains("### Planning work")
    );
    let csv = std::fs::read_to_string(d.join("runs.csv")).unwrap();
    let rows = without_timing(&csv);
    assert_eq!(rows.len(), 12 * 4 * 2, "12 branches, 4 methods, 2 seeds");
    for r in &rows {
        assert_eq!(r[0], "arm");
        assert_eq!(r.len(), 24, "the shared header's columns: {r:?}");
        if r[4] == "true" {
            let len: f64 = r[7].parse().unwrap();
            assert!(len > 0.0 && r[15].parse::<f64>().unwrap() > 2.0, "{r:?}");
            // A found path's planning evaluated configurations.
            assert!(r[16].parse::<u64>().unwrap() > 0, "{r:?}");
        }
    }
    assert!(
        rows.iter().any(|r| r[4] == "true"),
        "some branch is reached"
    );
    assert!(
        std::fs::read_to_string(d.join("arm_branch8_length.svg"))
            .unwrap()
            .starts_with("<svg")
    );
}

/// `--jobs 0` is one thread per core, as for `planarm`: the same runs
/// again. Above the cap it is a one-line error, exit 2, before any output.
#[test]
fn jobs_zero_is_one_per_core_and_too_many_is_refused() {
    let ((_d1, one), (_d0, all)) = (out_dir("jobs1"), out_dir("jobs0"));
    study("1", &one);
    study("0", &all);
    let read = |d: &Path| without_timing(&std::fs::read_to_string(d.join("runs.csv")).unwrap());
    assert_eq!(read(&one), read(&all));
    let (_dn, none) = out_dir("jobs-too-many");
    for cmd in [
        vec![
            "montecarlo",
            "--runs",
            "1",
            "--suite",
            "fixedwing",
            "--jobs",
            "5000",
            "--out",
        ],
        vec!["stress", "--scenarios", "1", "--jobs", "5000"],
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args(&cmd)
            .args(cmd[0].eq("montecarlo").then_some(&none))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{cmd:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("--jobs: at most 1024"), "{err}");
        assert!(o.stdout.is_empty(), "{cmd:?}");
    }
    assert!(!none.exists(), "nothing written");
}
