//! The published JSON Schemas (`docs/schemas/`) are the Rust types' own
//! (`cargo xtask schemas` regenerates them), and every document the
//! programs write validates against its schema, read by an independent
//! JSON Schema validator (the `jsonschema` crate, draft 2020-12): the
//! golden documents, and fresh runs of `planfw plan` (with shortcutting,
//! thinning and the curve; RRT*; a failure), `planarm prune` (a reachable and
//! an unreachable branch) and `planarm tour`.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn schema(tag: &str) -> jsonschema::Validator {
    let (file, _, _) = kinoplan_cli::schemas::all()
        .into_iter()
        .find(|(_, t, _)| *t == tag)
        .unwrap_or_else(|| panic!("no schema for {tag}"));
    let text = std::fs::read_to_string(root().join("docs/schemas").join(file)).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    jsonschema::draft202012::new(&v).unwrap_or_else(|e| panic!("{file}: {e}"))
}

fn assert_valid(doc: &Value, what: &str) {
    let tag = doc["schema"]
        .as_str()
        .unwrap_or_else(|| panic!("{what}: no schema tag"));
    let v = schema(tag);
    let errors: Vec<String> = v
        .iter_errors(doc)
        .map(|e| format!("{} at {}", e, e.instance_path()))
        .collect();
    assert!(
        errors.is_empty(),
        "{what} against {tag}:\n{}",
        errors.join("\n")
    );
}

fn run(bin: &str, args: &[&str]) -> Value {
    let o = Command::new(bin)
        .current_dir(root())
        .args(args)
        .output()
        .unwrap();
    let code = o.status.code();
    assert!(
        code == Some(0) || code == Some(1),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{args:?}: {e}"))
}

#[test]
fn published_schemas_are_the_types_own() {
    for (file, tag, text) in kinoplan_cli::schemas::all() {
        let published = std::fs::read_to_string(root().join("docs/schemas").join(file))
            .unwrap_or_else(|e| panic!("docs/schemas/{file}: {e}; run `cargo xtask schemas`"));
        assert!(
            published == text,
            "docs/schemas/{file} ({tag}) is stale: run `cargo xtask schemas`"
        );
    }
}

/// Timing fields blanked to null by the golden test, as what they are: a
/// number, or under a method's `trials` a spread of numbers.
fn unblank(v: &mut Value, parent: &str) {
    match v {
        Value::Object(o) => {
            for (k, x) in o.iter_mut() {
                if x.is_null() && k.ends_with("_time_ms") {
                    *x = if parent == "trials" {
                        serde_json::json!({"mean": 0.0, "std": null, "cv": null})
                    } else {
                        Value::from(0.0)
                    };
                } else {
                    unblank(x, k);
                }
            }
        }
        Value::Array(a) => a.iter_mut().for_each(|x| unblank(x, parent)),
        _ => {}
    }
}

#[test]
fn golden_documents_validate() {
    let dir = root().join("tests/golden");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "json") {
            let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            // The golden files blank their timing fields (tests/golden.rs):
            // a real document has numbers there.
            unblank(&mut v, "");
            assert_valid(&v, &p.display().to_string());
            n += 1;
        }
    }
    assert!(n >= 4);
}

#[test]
fn fresh_documents_validate() {
    let fw = env!("CARGO_BIN_EXE_planfw");
    for s in ["configs/scenario1.toml", "configs/scenario2.toml"] {
        let d = run(
            fw,
            &[
                "plan",
                "--config",
                s,
                "--simplify",
                "--thin",
                "2",
                "--curve",
                "--json",
            ],
        );
        assert!(d["curve"]["pieces"].as_array().unwrap().len() > 3);
        assert_valid(&d, s);
        let d = run(
            fw,
            &["plan", "--config", s, "--planner", "rrtstar", "--json"],
        );
        assert_valid(&d, s);
    }
    // A failure: no path within a 1-node budget.
    let text = std::fs::read_to_string(root().join("configs/scenario1.toml")).unwrap();
    let tiny = std::env::temp_dir().join(format!("kinoplan-schema-{}.toml", std::process::id()));
    std::fs::write(&tiny, text.replace("max_nodes = 200000", "max_nodes = 1")).unwrap();
    let d = run(fw, &["plan", "--config", tiny.to_str().unwrap(), "--json"]);
    assert_eq!(d["success"], Value::Bool(false), "{d}");
    assert_valid(&d, "a failed plan");
    let _ = std::fs::remove_file(&tiny);

    let arm = env!("CARGO_BIN_EXE_planarm");
    let d = run(
        arm,
        &["prune", "--branches", "2,10", "--trials", "1", "--json"],
    );
    assert_valid(&d, "planarm prune --branches 2,10");
    let d = run(arm, &["tour", "--branches", "2,6,10", "--json"]);
    assert_valid(&d, "planarm tour --branches 2,6,10");
}
