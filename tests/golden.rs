//! Pinned documents: the same seeds give the same documents as when these
//! files were written, apart from the timing fields (which are blanked).
//!
//! A deliberate change of behaviour regenerates them with
//! `KINOPLAN_BLESS=1 cargo test -p kinoplan-cli --test golden`, in a commit
//! that says why; without that variable the test only compares.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Timing fields, the only ones allowed to differ between runs.
const TIMING: [&str; 4] = [
    "plan_time_ms",
    "simplify_time_ms",
    "compute_time_ms",
    "search_time_ms",
];

fn blank_timing(v: &mut Value) {
    match v {
        Value::Object(m) => {
            for (k, x) in m.iter_mut() {
                if TIMING.contains(&k.as_str()) {
                    *x = Value::Null;
                } else {
                    blank_timing(x);
                }
            }
        }
        Value::Array(a) => a.iter_mut().for_each(blank_timing),
        _ => {}
    }
}

fn check(name: &str, program: &str, args: &[&str]) {
    let o = Command::new(program)
        .current_dir(root())
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.code().is_some_and(|c| c <= 1),
        "{name}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut got: Value = serde_json::from_slice(&o.stdout).unwrap();
    blank_timing(&mut got);
    let file = root().join("tests/golden").join(format!("{name}.json"));
    if std::env::var_os("KINOPLAN_BLESS").is_some() {
        std::fs::write(&file, serde_json::to_string_pretty(&got).unwrap() + "\n").unwrap();
        return;
    }
    let want: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert!(
        got == want,
        "{name}: the document differs from {} (same seed, timing blanked)",
        file.display()
    );
}

#[test]
fn fixed_wing_documents_are_pinned() {
    let planfw = env!("CARGO_BIN_EXE_planfw");
    for (name, args) in [
        (
            "planfw_s1_fpp_seed1",
            &[
                "plan",
                "--json",
                "--config",
                "configs/scenario1.toml",
                "--simplify",
            ][..],
        ),
        (
            "planfw_s2_fpp-exact_seed2",
            &[
                "plan",
                "--json",
                "--config",
                "configs/scenario2.toml",
                "--planner",
                "fpp-exact",
                "--seed",
                "2",
            ][..],
        ),
        (
            "planfw_s2_rrtstar_seed3",
            &[
                "plan",
                "--json",
                "--config",
                "configs/scenario2.toml",
                "--planner",
                "rrtstar",
                "--seed",
                "3",
                "--simplify",
            ][..],
        ),
    ] {
        check(name, planfw, args);
    }
}

#[test]
fn prune_documents_are_pinned() {
    check(
        "planarm_prune_7_8_seed2",
        env!("CARGO_BIN_EXE_planarm"),
        &[
            "prune",
            "--branches",
            "7,8",
            "--json",
            "--trials",
            "1",
            "--seed",
            "2",
        ],
    );
}
