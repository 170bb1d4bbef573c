//! `cargo xtask`: kinoplan's batch studies.
//!
//! ```text
//! cargo xtask montecarlo --runs 100 [--first-seed S] [--suite fixedwing|arm|all] [--scenario FILE]...
//!                        [--planners fpp,rrtstar] [--jobs N] [--out DIR]
//!                        [--scene ORCHARD.toml] [--robot ROBOT.toml]
//! cargo xtask peers --scenario FILE [--runs N] [--time-limit S]
//! cargo xtask home [--top N]
//! cargo xtask stress [--scenarios N] [--first I] [--jobs N] [--fpp-resample K] [--fpp-refine R] [--seed S]
//! ```

mod arm;
mod bigscene;
mod fixedwing;
mod home;
mod peers;
mod plots;
mod stats;
mod stress;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use kinoplan_study::fw::{FwPlanner, FwScenario};

#[derive(Parser)]
#[command(name = "xtask", version, about = "kinoplan batch studies")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Suite {
    Fixedwing,
    Arm,
    All,
}

#[derive(Subcommand)]
enum Cmd {
    /// Seeded Monte Carlo runs: summary.md, runs.csv and SVG plots in --out.
    Montecarlo {
        /// Runs per scenario and planner (seeds S..=S+N-1, S the first seed).
        #[arg(long, default_value_t = 100)]
        runs: u64,
        /// The first run's seed (the runs' seeds follow it): other seeds
        /// than the shipped study's 1..=N, as a held-out check.
        #[arg(long, default_value_t = 1)]
        first_seed: u64,
        /// Which study.
        #[arg(long, value_enum, default_value = "all")]
        suite: Suite,
        /// Fixed-wing scenario files (default: the two shipped ones).
        #[arg(long)]
        scenario: Vec<PathBuf>,
        /// Fixed-wing planners, comma-separated (fpp, fpp-exact, rrtstar).
        #[arg(long, value_delimiter = ',', default_value = "fpp,rrtstar")]
        planners: Vec<String>,
        /// Worker threads (0 or absent: one per core). The results are the same
        /// for any number; the measured times are taken while the threads
        /// share the machine.
        #[arg(long)]
        jobs: Option<usize>,
        /// Output directory.
        #[arg(long, default_value = "target/montecarlo")]
        out: PathBuf,
        /// Orchard scene of the arm suite (default configs/orchard.toml).
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Robot of the arm suite (default configs/ur5e.toml).
        #[arg(long)]
        robot: Option<PathBuf>,
    },
    /// Compare with OMPL (Python wheels) on one scenario's obstacles.
    Peers {
        /// Fixed-wing scenario file.
        #[arg(long)]
        scenario: PathBuf,
        /// Runs per planner (seeds 1..=N).
        #[arg(long, default_value_t = 10)]
        runs: u64,
        /// OMPL's time limit per run, s.
        #[arg(long, default_value_t = 10.0)]
        time_limit: f64,
    },
    /// FPP against RRT* on generated stress scenarios (markdown report).
    Stress {
        /// How many scenarios.
        #[arg(long, default_value_t = 1000)]
        scenarios: u64,
        /// Index of the first.
        #[arg(long, default_value_t = 0)]
        first: u64,
        /// Worker threads (0 or absent: one per core). The results are the same
        /// for any number (the planners run on count budgets only); the
        /// measured times are taken while the threads share the machine.
        #[arg(long)]
        jobs: Option<usize>,
        /// Override `fpp.resample_closed` (0: FPP as before its restarts
        /// explored beyond the paper).
        #[arg(long)]
        fpp_resample: Option<usize>,
        /// Override `fpp.refine_merge_from` (0: no merge refinement).
        #[arg(long)]
        fpp_refine: Option<usize>,
        /// The planners' seed (default 1).
        #[arg(long)]
        seed: Option<u64>,
    },
    /// Reconstruct the pruning paper's home configuration (markdown report).
    Home {
        /// Candidates listed.
        #[arg(long, default_value_t = 5)]
        top: usize,
    },
    /// Write a large seeded fixed-wing scenario (the size limits).
    Bigscene {
        /// Spheres.
        #[arg(long, default_value_t = 100_000)]
        obstacles: usize,
        /// Side of the square, km.
        #[arg(long, default_value_t = 140.0)]
        extent_km: f64,
        /// RRT* tree size per attempt written into the file.
        #[arg(long, default_value_t = 100_000)]
        rrt_nodes: usize,
        /// Seed of the ChaCha8 generator.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The scenario file to write.
        #[arg(long, default_value = "target/big.toml")]
        out: PathBuf,
    },
    /// Write the result documents' JSON Schemas (generated from the Rust
    /// types) to docs/schemas/.
    Schemas {
        /// Only compare: fail if a published schema differs.
        #[arg(long)]
        check: bool,
    },
}

/// The repository root (this crate lives in `xtask/`).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.cmd {
        Cmd::Montecarlo {
            runs,
            first_seed,
            suite,
            scenario,
            planners,
            jobs,
            out,
            scene,
            robot,
        } => montecarlo(
            runs, first_seed, suite, scenario, planners, jobs, out, scene, robot,
        ),
        Cmd::Peers {
            scenario,
            runs,
            time_limit,
        } => peers::peers(&scenario, runs, time_limit),
        Cmd::Home { top } => home::home(top),
        Cmd::Schemas { check } => schemas(check),
        Cmd::Bigscene {
            obstacles,
            extent_km,
            rrt_nodes,
            seed,
            out,
        } => bigscene::bigscene(obstacles, extent_km * 1000.0, rrt_nodes, seed, &out),
        Cmd::Stress {
            scenarios,
            first,
            jobs,
            fpp_resample,
            fpp_refine,
            seed,
        } => stress::stress(
            scenarios,
            first,
            jobs,
            stress::Overrides {
                resample: fpp_resample,
                refine: fpp_refine,
                seed,
            },
        ),
    }
}

/// `cargo xtask schemas`: write (or, with `check`, compare) docs/schemas/.
fn schemas(check: bool) -> Result<()> {
    let dir = repo_root().join("docs/schemas");
    std::fs::create_dir_all(&dir)?;
    let mut stale = Vec::new();
    for (file, _, text) in kinoplan_cli::schemas::all() {
        let path = dir.join(file);
        if check {
            if std::fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
                stale.push(file);
            }
        } else {
            std::fs::write(&path, text)?;
            println!("wrote docs/schemas/{file}");
        }
    }
    if !stale.is_empty() {
        anyhow::bail!(
            "docs/schemas: {} differ from the Rust types; run `cargo xtask schemas`",
            stale.join(", ")
        );
    }
    Ok(())
}

fn progress(total: u64, label: &str) -> ProgressBar {
    let pb = ProgressBar::new(total);
    pb.set_style(
        ProgressStyle::with_template(
            "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} runs ({eta})",
        )
        .expect("valid template"),
    );
    pb.set_prefix(label.to_string());
    pb
}

/// The threads `--jobs` asks for (absent or 0: one per core), at most
/// [`kinoplan_study::jobs::MAX_THREADS`].
pub fn worker_threads(jobs: Option<usize>) -> Result<usize> {
    kinoplan_study::jobs::checked_threads(jobs.unwrap_or(0)).context("--jobs")
}

#[allow(clippy::too_many_arguments)]
fn montecarlo(
    runs: u64,
    first_seed: u64,
    suite: Suite,
    scenario: Vec<PathBuf>,
    planners: Vec<String>,
    jobs: Option<usize>,
    out: PathBuf,
    scene: Option<PathBuf>,
    robot: Option<PathBuf>,
) -> Result<()> {
    if runs == 0 {
        bail!("--runs must be at least 1");
    }
    let Some(last_seed) = first_seed.checked_add(runs - 1) else {
        bail!("--first-seed {first_seed} with --runs {runs}: the last seed is beyond 2^64 - 1");
    };
    let seeds = first_seed..=last_seed;
    let jobs = worker_threads(jobs)?;
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let command = std::env::args().skip(1).collect::<Vec<_>>().join(" ");
    let mut recheck_failures = 0;
    let mut md = format!(
        "# Monte Carlo study\n\nCommand: `cargo xtask {command}`  \nRuns: seeds {first_seed}–{last_seed} per scenario and planner, {jobs} worker thread(s). \
         Any run is replayed by the matching `planfw`/`planarm` command with `--seed`.\n\n"
    );
    let mut csv = String::from(fixedwing::CSV_HEADER) + "\n";
    let mut figures = Vec::new();
    let started = Instant::now();

    if matches!(suite, Suite::Fixedwing | Suite::All) {
        let files = if scenario.is_empty() {
            vec![
                repo_root().join("configs/scenario1.toml"),
                repo_root().join("configs/scenario2.toml"),
            ]
        } else {
            scenario
        };
        let scenarios: Vec<FwScenario> = files
            .iter()
            .map(|f| FwScenario::load(f))
            .collect::<Result<_, _>>()?;
        let planners: Vec<FwPlanner> = planners
            .iter()
            .map(|n| {
                FwPlanner::from_name(n.trim()).with_context(|| {
                    format!("--planners: unknown planner {n:?} ({})", FwPlanner::names())
                })
            })
            .collect::<Result<_>>()?;
        let total = scenarios.len() as u64 * planners.len() as u64 * runs;
        let pb = progress(total, "fixed-wing");
        let t = Instant::now();
        let rows = fixedwing::study(&scenarios, &planners, seeds.clone(), jobs, &pb);
        pb.finish_and_clear();
        let wall = t.elapsed();
        md += "## Fixed-wing planners (the FPP paper's Tables 1 and 2)\n\n";
        md += &format!(
            "Wall time of this part: {:.2} s. Times are per run, on one core each; lengths in m, variance is the sample variance (n − 1). \
             \"+ shortcut\" rows add turn-feasible shortcutting to the same runs (time = planning + shortcutting). \
             \"flyable\" counts the runs whose raw and shortcut paths both pass the exact validator.\n\n",
            wall.as_secs_f64()
        );
        md += &fixedwing::summary(&rows, &scenarios, &planners);
        csv += &fixedwing::csv(&rows);
        figures.extend(fixedwing::plots(&rows, &scenarios, &planners, &out)?);
        let unflyable = rows.iter().filter(|r| r.success && !r.flyable).count();
        if unflyable > 0 {
            bail!(
                "{unflyable} runs returned paths the validator rejects: see {}",
                out.join("runs.csv").display()
            );
        }
        eprintln!(
            "fixed-wing: {} runs in {:.2} s",
            rows.len(),
            wall.as_secs_f64()
        );
    }
    if matches!(suite, Suite::Arm | Suite::All) {
        let scene = kinoplan_study::orchard::Orchard::load(
            &scene.unwrap_or_else(|| repo_root().join("configs/orchard.toml")),
        )?;
        let robot = kinoplan_ur5::Robot::load(
            &robot.unwrap_or_else(|| repo_root().join("configs/ur5e.toml")),
        )?;
        let options = kinoplan_study::prune::StudyOptions::defaults(&scene, &robot);
        let t = Instant::now();
        let access = arm::accessibility(&scene, &robot, &options, jobs);
        let pose_wall = t.elapsed();
        md += &format!(
            "## UR5e pruning: which branches can be cut, and how\n\n\
             From home {:?}. The ideal pose is the paper's (approach horizontal and perpendicular to \
             the branch, away from the robot); the search takes it when every method can use it, and \
             otherwise the pose nearest to it that every method can use (a valid cut, a certified \
             insertion through the jaws' mouth, and a pre-cut pose on the approach line that keeps \
             the 60 mm from the other branches and the trunk, on home's IK branch), else one that is \
             merely reachable. Choosing all poses took {:.2} s.\n\n",
            options.home.0,
            pose_wall.as_secs_f64()
        );
        md += &arm::accessibility_table(&access, &scene, &robot);
        md += "\n### The paper's Table 2 under our model\n\n\
               The paper reaches 2 and 6 in the ideal pose and finds 8 blocked by branch 7. The cutter box \
               alone (200 × 50 × 50 mm) is fixed by the pose whatever the arm does; where it reaches into a \
               branch (negative) no arm model and no IK solution frees the pose. For 2 the box clears branch 3 \
               by millimetres and the wrist hits it (the table above); for 8 branch 7 is well clear of the box \
               and blocks no IK solution of any approach around the branch (`cargo test -p kinoplan-study --test table2`).\n\n";
        md += &arm::table2_section(&access, &scene, &robot);
        md.push('\n');
        let total = scene.branches.len() as u64 * runs;
        let pb = progress(total, "arm");
        let t = Instant::now();
        let rows = arm::study(&scene, &robot, &access, &options, seeds.clone(), jobs, &pb);
        pb.finish_and_clear();
        let wall = t.elapsed();
        md += "## UR5e pruning (the pruning paper's Table 4, every branch)\n\n";
        md += &format!(
            "Wall time of this part: {:.2} s. Each run plans every method once with its seed; path = TCP path home → cut (mm, \
             the straight insertion included), compute = planning time (ms; smooth includes its RRT, optimize the RRT and \
             smoothing of its first start), move = out + 2 s cut + back (s), std is the sample standard deviation, \
             cv = std/mean, min others = the smallest distance to the other branches and the trunk before the insertion \
             over the runs (mm; the optimiser keeps 60). The paper's figures (MATLAB, 10 trials) are in the last column.\n\n",
            wall.as_secs_f64()
        );
        md += &arm::summary(&rows, &scene, &robot);
        md += "\n### Planning work\n\n\
               Configurations evaluated against the scene per successful run (every validity check, \
               motion-proof certificate, clearance or slack value counts one, over the span of the compute \
               time): median (largest). Unlike the times these are the same on every machine and in every \
               run.\n\n";
        md += &arm::work_table(&rows, &scene);
        md.push('\n');
        recheck_failures += arm::recheck_failures(&rows);
        csv += &arm::csv(&rows);
        figures.extend(arm::plots(&rows, &scene, &out)?);
        eprintln!("arm: {} runs in {:.2} s", rows.len(), wall.as_secs_f64());
    }

    md += "## Figures\n\n";
    for f in &figures {
        md += &format!("- [{f}]({f})\n");
    }
    md += &format!(
        "\nTotal wall time: {:.2} s.\n",
        started.elapsed().as_secs_f64()
    );
    std::fs::write(out.join("summary.md"), &md)
        .with_context(|| format!("cannot write {}", out.display()))?;
    std::fs::write(out.join("runs.csv"), &csv)
        .with_context(|| format!("cannot write {}", out.display()))?;
    kinoplan_cli::outln!("{md}")?;
    eprintln!(
        "wrote {}/summary.md, runs.csv and {} SVG plots",
        out.display(),
        figures.len()
    );
    if recheck_failures > 0 {
        bail!(
            "{recheck_failures} planned path(s) failed the dense re-check (listed in summary.md)"
        );
    }
    Ok(())
}
