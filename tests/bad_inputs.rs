//! The bad-input corpus: every file under `tests/bad_inputs/` (scenarios,
//! orchard scenes, robot files, plan documents) given to the program that
//! reads it must give exit 2, nothing on standard output, no output file,
//! and exactly one line on standard error: `PROGRAM: error: FILE: ` and the
//! expected `key: problem` of `tests/bad_inputs/EXPECTED.tsv`.

use kinoplan_testkit::ScratchDir;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn every_bad_input_gets_its_one_line_error() {
    let root = root();
    let corpus = root.join("tests/bad_inputs");
    let table = std::fs::read_to_string(corpus.join("EXPECTED.tsv")).unwrap();
    let out_dir = ScratchDir::new("bad");
    let output = out_dir.join("out.json");
    let mut listed = Vec::new();
    let mut failures = Vec::new();
    for line in table
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
    {
        let (file, expected) = line.split_once('\t').expect("file<TAB>error");
        listed.push(file.to_string());
        let path = format!("tests/bad_inputs/{file}");
        let kind = file.split('/').next().unwrap();
        let (program, args): (&str, Vec<&str>) = match kind {
            "scenario" => ("planfw", vec!["plan", "--config", &path, "--output"]),
            "plan" => (
                "planfw",
                vec![
                    "check",
                    "--config",
                    "configs/scenario1.toml",
                    "--path",
                    &path,
                ],
            ),
            "orchard" => (
                "planarm",
                vec![
                    "prune",
                    "--branches",
                    "8",
                    "--trials",
                    "1",
                    "--scene",
                    &path,
                    "--output",
                ],
            ),
            "robot" => (
                "planarm",
                vec!["fk", "--joints", "0,0,0,0,0,0", "--robot", &path],
            ),
            other => panic!("unknown corpus directory {other}"),
        };
        let exe = match program {
            "planfw" => env!("CARGO_BIN_EXE_planfw"),
            _ => env!("CARGO_BIN_EXE_planarm"),
        };
        let mut cmd = Command::new(exe);
        cmd.current_dir(&root).args(&args);
        if args.last() == Some(&"--output") {
            cmd.arg(&output);
        }
        let o = cmd.output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let want = format!("{program}: error: {path}: {expected}");
        let one_line = err.ends_with('\n') && err.trim_end().lines().count() == 1;
        if o.status.code() != Some(2)
            || !o.stdout.is_empty()
            || !one_line
            || !err.starts_with(&want)
            || output.exists()
        {
            failures.push(format!(
                "{file}: exit {:?}, stdout {} bytes, output file {}, stderr {err:?}, wanted {want:?}",
                o.status.code(),
                o.stdout.len(),
                output.exists()
            ));
            let _ = std::fs::remove_file(&output);
        }
    }
    // Every file of the corpus is listed, and the corpus is large.
    let mut present = Vec::new();
    for kind in ["scenario", "plan", "orchard", "robot"] {
        for e in std::fs::read_dir(corpus.join(kind)).unwrap() {
            present.push(format!(
                "{kind}/{}",
                e.unwrap().file_name().to_string_lossy()
            ));
        }
    }
    present.sort();
    listed.sort();
    assert_eq!(present, listed, "EXPECTED.tsv lists exactly the corpus");
    assert!(listed.len() >= 100, "{} bad inputs", listed.len());
    assert!(
        failures.is_empty(),
        "{} of {}:\n{}",
        failures.len(),
        listed.len(),
        failures.join("\n")
    );
}
