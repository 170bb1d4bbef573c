//! The programs against what a hostile or careless user gives them: closed
//! pipes, devices, links, FIFOs, huge files, standard input and output, and
//! headings whose components overflow a naive normalisation.

use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use kinoplan_testkit::ScratchDir;
use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn planfw() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_planfw"));
    c.current_dir(root());
    c
}

fn planarm() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_planarm"));
    c.current_dir(root());
    c
}

fn scratch(tag: &str) -> ScratchDir {
    ScratchDir::new(&format!("hostile-{tag}"))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn one_line_error(o: &Output, needle: &str) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    assert!(e.contains(needle), "{e:?} should say {needle:?}");
}

/// Standard output whose reader is gone before anything is written.
fn closed_pipe() -> Stdio {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    Stdio::from(writer)
}

#[test]
fn a_closed_pipe_ends_every_program_quietly() {
    let d = scratch("pipe");
    let runs: Vec<(&str, Command)> = vec![
        ("planarm ik", {
            let mut c = planarm();
            c.args(["ik", "--pose", "0.3,0.2,0.4,0,3.14,0"]);
            c
        }),
        ("planarm fk", {
            let mut c = planarm();
            c.args(["fk", "--joints", "0,-1,1,0,1,0"]);
            c
        }),
        ("planfw plan", {
            let mut c = planfw();
            c.args(["plan", "--config", "configs/scenario1.toml"]);
            c
        }),
        ("planfw check", {
            let doc = d.join("p.json");
            let o = planfw()
                .args(["plan", "--config", "configs/scenario1.toml", "--output"])
                .arg(&doc)
                .output()
                .unwrap();
            assert!(o.status.success());
            let mut c = planfw();
            c.args(["check", "--config", "configs/scenario1.toml", "--path"])
                .arg(&doc);
            c
        }),
    ];
    for (name, mut cmd) in runs {
        let o = cmd.stdout(closed_pipe()).output().unwrap();
        assert_eq!(o.status.code(), Some(141), "{name}: {}", stderr(&o));
        assert!(o.stderr.is_empty(), "{name} says nothing: {}", stderr(&o));
    }
}

#[test]
fn a_device_given_as_output_is_written_not_replaced() {
    let o = planfw()
        .args([
            "plan",
            "--config",
            "configs/scenario1.toml",
            "--output",
            "/dev/null",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
    if Path::new("/dev/full").exists() {
        let o = planfw()
            .args([
                "plan",
                "--config",
                "configs/scenario1.toml",
                "--output",
                "/dev/full",
            ])
            .output()
            .unwrap();
        one_line_error(&o, "/dev/full");
        assert!(
            std::fs::metadata("/dev/full")
                .unwrap()
                .file_type()
                .is_char_device()
        );
    }
}

#[test]
fn a_link_given_as_output_stays_a_link() {
    let d = scratch("link");
    let target = d.join("real.json");
    std::fs::write(&target, "old").unwrap();
    let link = d.join("plan.json");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let o = planfw()
        .args(["plan", "--config", "configs/scenario1.toml", "--output"])
        .arg(&link)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&target).unwrap()).unwrap();
    assert_eq!(doc["schema"], "kinoplan.fixedwing.plan/1");
}

#[test]
fn an_unwritable_figure_leaves_no_document_behind() {
    let d = scratch("svg");
    let doc = d.join("plan.json");
    for bad in ["/proc/kinoplan.svg", d.to_str().unwrap()] {
        if bad.starts_with("/proc") && !Path::new("/proc").is_dir() {
            continue;
        }
        let o = planfw()
            .args(["plan", "--config", "configs/scenario1.toml", "--output"])
            .arg(&doc)
            .args(["--svg", bad])
            .output()
            .unwrap();
        one_line_error(&o, "--svg");
        assert!(
            !doc.exists(),
            "no document when the figure cannot be written"
        );
        assert!(o.stdout.is_empty());
    }
    let o = planarm()
        .args(["prune", "--branches", "8", "--trials", "1", "--output"])
        .arg(&doc)
        .args(["--svg", d.to_str().unwrap()])
        .output()
        .unwrap();
    one_line_error(&o, "--svg");
    assert!(!doc.exists());
    assert_eq!(
        std::fs::read_dir(&d).unwrap().count(),
        0,
        "no temporary file left"
    );
}

#[test]
fn dash_is_standard_input_and_output() {
    let text = std::fs::read(root().join("configs/scenario1.toml")).unwrap();
    let run = |args: &[&str], input: &[u8]| -> Output {
        use std::io::Write;
        let mut child = planfw()
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        child.stdin.take().unwrap().write_all(input).unwrap();
        child.wait_with_output().unwrap()
    };
    let o = run(&["plan", "--config", "-", "--output", "-"], &text);
    assert!(o.status.success(), "{}", stderr(&o));
    let doc: Value = serde_json::from_slice(&o.stdout).expect("stdout holds the document only");
    assert_eq!(doc["scenario"], "scenario1");
    assert!(!root().join("-").exists(), "no file named -");
    // The document back through standard input.
    let o = run(
        &["check", "--config", "configs/scenario1.toml", "--path", "-"],
        &o.stdout,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("flyable: yes"));
    // Two things cannot both have standard output.
    let o = run(
        &[
            "plan",
            "--config",
            "configs/scenario1.toml",
            "--json",
            "--output",
            "-",
        ],
        b"",
    );
    one_line_error(&o, "standard output");
}

#[test]
fn devices_fifos_and_huge_files_are_refused_without_reading_them() {
    let d = scratch("input");
    let fifo = d.join("config.fifo");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let huge = d.join("huge.toml");
    std::fs::File::create(&huge)
        .unwrap()
        .set_len(129 << 20)
        .unwrap();
    for (input, needle) in [
        (PathBuf::from("/dev/zero"), "not a regular file"),
        (fifo.clone(), "not a regular file"),
        (d.to_path_buf(), "a directory"),
        (huge.clone(), "128 MiB"),
    ] {
        let t = std::time::Instant::now();
        let o = planfw()
            .args(["plan", "--config"])
            .arg(&input)
            .output()
            .unwrap();
        one_line_error(&o, needle);
        assert!(
            t.elapsed().as_secs() < 10,
            "{} did not hang",
            input.display()
        );
    }
    let o = planarm()
        .args(["fk", "--joints", "0,0,0,0,0,0", "--robot", "/dev/zero"])
        .output()
        .unwrap();
    one_line_error(&o, "not a regular file");
}

/// The scenario with `heading` and its plan document (`None` when rejected).
fn plan_with_heading(tag: &str, heading: &str) -> (Output, Option<Value>) {
    let d = scratch(tag);
    let text = std::fs::read_to_string(root().join("configs/scenario1.toml"))
        .unwrap()
        .replace("heading = [1.0, 0.0, 0.0]", &format!("heading = {heading}"));
    let cfg = d.join("s.toml");
    std::fs::write(&cfg, text).unwrap();
    let o = planfw()
        .args(["plan", "--json", "--config"])
        .arg(&cfg)
        .output()
        .unwrap();
    let doc = o
        .status
        .success()
        .then(|| serde_json::from_slice(&o.stdout).unwrap());
    (o, doc)
}

#[test]
fn headings_are_normalised_robustly_or_refused() {
    // Components that overflow (or underflow) a naive norm: refused beyond
    // 1e9, and otherwise the plan leaves along the heading given.
    let (o, _) = plan_with_heading("overflow", "[0.0, 1e200, 0.0]");
    one_line_error(&o, "start.heading[1]: must be at most 1e9 in magnitude");
    for (heading, yaw_deg) in [("[1e9, 1e9, 0.0]", 45.0), ("[0.0, 1e-200, 0.0]", 90.0)] {
        let (o, doc) = plan_with_heading("robust", heading);
        let doc = doc.unwrap_or_else(|| panic!("{heading}: {}", stderr(&o)));
        let w = &doc["waypoints"];
        let (dx, dy) = (
            w[1][0].as_f64().unwrap() - w[0][0].as_f64().unwrap(),
            w[1][1].as_f64().unwrap() - w[0][1].as_f64().unwrap(),
        );
        let first_turn = (dy.atan2(dx).to_degrees() - yaw_deg).abs();
        assert!(
            first_turn <= doc["max_yaw_step_deg"].as_f64().unwrap() + 1e-9 && first_turn < 19.2,
            "{heading}: the first segment turns {first_turn}° from the heading"
        );
    }
}

#[test]
fn the_same_seed_gives_the_same_document_apart_from_the_timing_fields() {
    // The contract (README, "Limits and reproducibility"): only these fields
    // may differ between runs with the same inputs and seed.
    let strip = |o: Output| -> Value {
        assert!(o.status.success(), "{}", stderr(&o));
        let mut v: Value = serde_json::from_slice(&o.stdout).unwrap();
        v["plan_time_ms"] = Value::Null;
        if v["simplify"].is_object() {
            v["simplify"]["simplify_time_ms"] = Value::Null;
        }
        v
    };
    for planner in ["fpp", "rrtstar"] {
        let run = || {
            planfw()
                .args([
                    "plan",
                    "--config",
                    "configs/scenario2.toml",
                    "--json",
                    "--simplify",
                ])
                .args(["--planner", planner, "--seed", "7"])
                .output()
                .unwrap()
        };
        assert!(strip(run()) == strip(run()), "{planner}");
    }
}
