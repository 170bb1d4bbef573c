//! Bounded fuzzing of every reader of user input (run by `cargo test`, so by
//! `.ci/run`): the scenario, orchard and robot loaders and the plan-document
//! reader, on the shipped files mutated by random edits (inserted, deleted
//! and replaced text, and values swapped for extreme ones: 1e308, NaN, ∞,
//! subnormals, huge integers, wrong types). Nothing may panic; an error is
//! one line naming the file; what loads is sound (finite derived limits, a
//! unit heading, finite kinematics).

use std::path::Path;

use kinoplan_cli::fwdoc::read_document;
use kinoplan_fixedwing::validate;
use kinoplan_study::fw::FwScenario;
use kinoplan_study::orchard::Orchard;
use kinoplan_ur5::Robot;
use proptest::prelude::*;

const CASES: u32 = 1500;

const TOKENS: &[&str] = &[
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "0",
    "-0.0",
    "5e-324",
    "1e-320",
    "18446744073709551616",
    "9223372036854775807",
    "-1",
    "1e9",
    "1.0000001e9",
    "1e10",
    "\"x\"",
    "true",
    "[]",
    "[0.0, 0.0, 0.0]",
    "[1e200, 1e200, 1e200]",
    "[nan, 0, 0]",
    "{}",
    "[",
    "]",
    "=",
    "\n",
    "#",
    ",",
    "[[obstacles]]\nkind = \"sphere\"\n",
    "\"",
    "[fpp]\n",
    "[rrtstar]\n",
    "1000000000000",
    "0.5",
    "90.0",
    "-90.0",
    "1e-300",
];

fn read(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(name),
    )
    .unwrap()
}

/// One edit: at a position (a fraction of the text), an operation, a token.
type Edit = (f64, u8, usize);

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    prop::collection::vec((0.0..1.0f64, 0u8..4, 0..TOKENS.len()), 1..4)
}

/// Apply the edits: 0 inserts the token, 1 deletes up to 8 characters, 2
/// replaces the value of the `key = value` line there by the token, 3
/// duplicates the line there.
fn mutate(text: &str, edits: &[Edit]) -> String {
    let mut t = text.to_string();
    for &(at, op, tok) in edits {
        let mut i = ((t.len() as f64) * at) as usize;
        while i > 0 && !t.is_char_boundary(i) {
            i -= 1;
        }
        let line_start = t[..i].rfind('\n').map_or(0, |k| k + 1);
        let line_end = t[i..].find('\n').map_or(t.len(), |k| i + k);
        match op {
            0 => t.insert_str(i, TOKENS[tok]),
            1 => {
                let mut j = (i + 1 + tok % 8).min(t.len());
                while !t.is_char_boundary(j) {
                    j += 1;
                }
                t.replace_range(i..j, "");
            }
            2 => {
                if let Some(eq) = t[line_start..line_end].find(" = ") {
                    let from = line_start + eq + 3;
                    let to = t[from..line_end].find(" #").map_or(line_end, |k| from + k);
                    t.replace_range(from..to, TOKENS[tok]);
                }
            }
            _ => {
                let line = t[line_start..line_end].to_string();
                t.insert_str(line_end, &format!("\n{line}"));
            }
        }
    }
    t
}

fn one_line(e: &str, file: &str) -> Result<(), TestCaseError> {
    prop_assert!(!e.contains('\n'), "{e:?}");
    prop_assert!(e.starts_with(&format!("{file}: ")), "{e:?}");
    Ok(())
}

#[test]
fn scenarios_never_panic_and_load_only_sound_problems() {
    let base = read("configs/scenario1.toml");
    let loaded = std::cell::Cell::new(0u32);
    let mut runner =
        proptest::test_runner::TestRunner::new(kinoplan_testkit::proptest_config(CASES));
    runner
        .run(&edits(), |e| {
            let text = mutate(&base, &e);
            match FwScenario::from_toml_str("fuzz.toml", &text) {
                Err(err) => one_line(&err.to_string(), "fuzz.toml")?,
                Ok(f) => {
                    let s = &f.scenario;
                    let v = &s.vehicle;
                    prop_assert!(v.step().is_finite() && v.step() > 0.0);
                    prop_assert!(v.theta_max() > 0.0 && v.theta_max() < std::f64::consts::PI);
                    prop_assert!(v.phi_max().is_finite() && v.phi_max() > 0.0);
                    prop_assert!((s.start_heading.norm() - 1.0).abs() < 1e-12);
                    let r = validate(s, &[s.start, s.goal]);
                    prop_assert!(r.length.is_finite());
                    loaded.set(loaded.get() + 1);
                }
            }
            Ok(())
        })
        .unwrap();
    assert!(
        loaded.get() > 50,
        "{} mutated scenarios loaded: the fuzz reaches the checks",
        loaded.get()
    );
}

#[test]
fn orchards_never_panic() {
    let base = read("configs/orchard.toml");
    let loaded = std::cell::Cell::new(0u32);
    let mut runner =
        proptest::test_runner::TestRunner::new(kinoplan_testkit::proptest_config(CASES));
    runner
        .run(&edits(), |e| {
            match Orchard::from_toml_str("fuzz.toml", &mutate(&base, &e)) {
                Err(err) => one_line(&err.to_string(), "fuzz.toml")?,
                Ok(o) => {
                    for b in &o.branches {
                        prop_assert!(b.target.iter().all(|c| c.is_finite()), "branch {}", b.id);
                    }
                    loaded.set(loaded.get() + 1);
                }
            }
            Ok(())
        })
        .unwrap();
    assert!(loaded.get() > 50, "{} mutated scenes loaded", loaded.get());
}

#[test]
fn robots_never_panic() {
    let base = read("configs/ur5e.toml");
    let loaded = std::cell::Cell::new(0u32);
    let mut runner =
        proptest::test_runner::TestRunner::new(kinoplan_testkit::proptest_config(CASES));
    runner
        .run(&edits(), |e| {
            match Robot::from_toml_str("fuzz.toml", &mutate(&base, &e)) {
                Err(err) => one_line(&err.to_string(), "fuzz.toml")?,
                Ok(r) => {
                    let p = r.tcp_pose(&r.home);
                    prop_assert!(p.translation.vector.iter().all(|c| c.is_finite()));
                    let _ = r.ik_tcp(&p, 0.0);
                    let _ = r.self_clearance(&r.home);
                    loaded.set(loaded.get() + 1);
                }
            }
            Ok(())
        })
        .unwrap();
    assert!(loaded.get() > 50, "{} mutated robots loaded", loaded.get());
}

#[test]
fn plan_documents_never_panic() {
    let scenario = FwScenario::from_toml_str("s.toml", &read("configs/scenario1.toml"))
        .unwrap()
        .scenario;
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_planfw"))
        .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."))
        .args(["plan", "--config", "configs/scenario1.toml", "--json"])
        .output()
        .unwrap();
    let base = String::from_utf8(o.stdout).unwrap();
    let json_tokens = [
        "1e308", "-1e400", "null", "\"x\"", "[]", "{}", "[1,2]", "-1", "true", "1e9",
    ];
    let loaded = std::cell::Cell::new(0u32);
    let mut runner =
        proptest::test_runner::TestRunner::new(kinoplan_testkit::proptest_config(CASES));
    runner
        .run(
            &prop::collection::vec((0.0..1.0f64, 0u8..3, 0..json_tokens.len()), 1..3),
            |e| {
                let mut t = base.clone();
                for (at, op, tok) in e {
                    let i = ((t.len() as f64) * at) as usize;
                    match op {
                        0 => t.insert_str(i, json_tokens[tok]),
                        1 => t.replace_range(i..(i + 1 + tok).min(t.len()), ""),
                        _ => {
                            // Replace the number starting at or after i.
                            if let Some(k) = t[i..].find(|c: char| c.is_ascii_digit()) {
                                let from = i + k;
                                let to = t[from..]
                                    .find(|c: char| !(c.is_ascii_digit() || ".eE+-".contains(c)))
                                    .map_or(t.len(), |n| from + n);
                                t.replace_range(from..to, json_tokens[tok]);
                            }
                        }
                    }
                }
                match read_document("doc.json", &t) {
                    Err(err) => one_line(&format!("{err:#}"), "doc.json")?,
                    Ok(doc) => {
                        let points: Vec<_> = doc.points();
                        let _ = validate(&scenario, &points);
                        loaded.set(loaded.get() + 1);
                    }
                }
                Ok(())
            },
        )
        .unwrap();
    assert!(loaded.get() > 50, "{} mutated documents read", loaded.get());
}
