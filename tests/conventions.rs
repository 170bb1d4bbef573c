//! Command-line conventions of both programs: shell completions, manual
//! pages, `-q/--quiet` and `-v/--verbose`.

use kinoplan_testkit::ScratchDir;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn run(bin: &str, args: &[&str]) -> Output {
    Command::new(bin)
        .current_dir(root())
        .args(args)
        .output()
        .unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

const FW: &str = env!("CARGO_BIN_EXE_planfw");
const ARM: &str = env!("CARGO_BIN_EXE_planarm");

#[test]
fn completions_and_manual_pages() {
    for (bin, name, subs) in [
        (FW, "planfw", &["plan", "check", "export"][..]),
        (ARM, "planarm", &["prune", "tour", "export", "fk", "ik"][..]),
    ] {
        let bash = run(bin, &["completions", "bash"]);
        assert!(bash.status.success());
        let bash = text(&bash.stdout);
        assert!(bash.contains(&format!("_{name}()")), "{name}: {bash:.200}");
        for s in subs {
            assert!(bash.contains(s), "{name} bash completion lacks {s}");
        }
        let fish = text(&run(bin, &["completions", "fish"]).stdout);
        assert!(fish.contains(&format!("complete -c {name}")));
        let zsh = text(&run(bin, &["completions", "zsh"]).stdout);
        assert!(zsh.starts_with(&format!("#compdef {name}")));
        let man = run(bin, &["man"]);
        assert!(man.status.success());
        let man = text(&man.stdout);
        assert!(man.contains(&format!(".TH {name} 1")), "{man:.200}");
        assert!(
            man.contains(".SH SUBCOMMANDS") || man.contains(".SH COMMANDS"),
            "{man:.400}"
        );
        // A shell it does not know: a clap usage error, exit 2.
        assert_eq!(run(bin, &["completions", "tcsh"]).status.code(), Some(2));
    }
}

#[test]
fn quiet_and_verbose() {
    let dir = ScratchDir::new("conv");
    let doc = dir.join("plan.json");
    // -q: no summary, the document still written.
    let o = run(
        FW,
        &[
            "-q",
            "plan",
            "--config",
            "configs/scenario1.toml",
            "--output",
            doc.to_str().unwrap(),
        ],
    );
    assert!(o.status.success());
    assert!(
        o.stdout.is_empty() && o.stderr.is_empty(),
        "{}",
        text(&o.stdout)
    );
    assert!(std::fs::metadata(&doc).unwrap().len() > 1000);
    // Without: the summary.
    let o = run(FW, &["plan", "--config", "configs/scenario1.toml"]);
    assert!(text(&o.stdout).contains("found a path"));
    // A warning (the document was planned for another scenario) is silenced
    // by -q; the verdict stays.
    let loud = run(
        FW,
        &[
            "check",
            "--config",
            "configs/scenario2.toml",
            "--path",
            doc.to_str().unwrap(),
        ],
    );
    assert!(
        text(&loud.stderr).contains("warning"),
        "{}",
        text(&loud.stderr)
    );
    let quiet = run(
        FW,
        &[
            "check",
            "-q",
            "--config",
            "configs/scenario2.toml",
            "--path",
            doc.to_str().unwrap(),
        ],
    );
    assert!(!text(&quiet.stderr).contains("warning"));
    assert_eq!(loud.status.code(), quiet.status.code());
    // -v: the derived quantities and the planner's settings.
    let o = run(FW, &["-v", "plan", "--config", "configs/scenario1.toml"]);
    let err = text(&o.stderr);
    assert!(
        err.contains("θ_max = 19.0986°") && err.contains("FppSettings"),
        "{err}"
    );
    // Both at once is a usage error.
    assert_eq!(
        run(
            FW,
            &["-q", "-v", "plan", "--config", "configs/scenario1.toml"]
        )
        .status
        .code(),
        Some(2)
    );
    // planarm: the notice of a built-in config is silenced by -q, and -v
    // names the files it loads.
    let o = Command::new(ARM)
        .current_dir(&dir)
        .args(["-q", "fk", "--joints", "0,0,0,0,0,0"])
        .output()
        .unwrap();
    assert!(
        o.status.success() && o.stderr.is_empty(),
        "{}",
        text(&o.stderr)
    );
    let o = Command::new(ARM)
        .current_dir(&dir)
        .args(["fk", "--joints", "0,0,0,0,0,0"])
        .output()
        .unwrap();
    assert!(text(&o.stderr).contains("built-in copy"));
    let o = run(ARM, &["-v", "fk", "--joints", "0,0,0,0,0,0"]);
    assert!(
        text(&o.stderr).contains("loading configs/ur5e.toml"),
        "{}",
        text(&o.stderr)
    );
}
