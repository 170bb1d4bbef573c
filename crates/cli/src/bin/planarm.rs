//! `planarm`: UR5e kinematics and the apple-pruning study.
//!
//! Exit codes: 0 success, 1 no solution / no reachable branch, 2 bad input.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use kinoplan_cli::armargs::{branch_list, config_path, numbers};
use kinoplan_cli::armdoc;
use kinoplan_cli::io::{check_outputs, emit_outputs};
use kinoplan_cli::tourdoc;
use kinoplan_study::cut::PoseMode;
use kinoplan_study::names::SceneNames;
use kinoplan_study::orchard::Orchard;
use kinoplan_study::prune::{
    Method, StudyOptions, StudyStep, prepare_branch, run_trials, study_branches,
};
use kinoplan_study::tour::plan_tour;
use kinoplan_ur5::fk::{Pose, from_rotation_vector};
use kinoplan_ur5::{IkBranch, Robot, Vec3};
use nalgebra::{Matrix3, Rotation3, Translation3};
use serde_json::json;

#[derive(Parser)]
#[command(
    name = "planarm",
    version,
    about = "UR5e kinematics and collision-free pruning paths"
)]
struct Cli {
    /// No warnings, notices or summary on the terminal (errors and the
    /// reason of a failure are still printed; outputs are still written).
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    quiet: bool,
    /// Details on standard error: the files loaded, derived quantities and
    /// settings.
    #[arg(short, long, global = true)]
    verbose: bool,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    Completions {
        /// The shell.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
    /// Print the manual page (roff; `| man -l -`).
    Man,
    /// The pruning study: reach each branch's cut, by each method.
    Prune(PruneArgs),
    /// Prune a whole tree: one trajectory home → every reachable cut →
    /// home, in the order of least move time.
    Tour(TourArgs),
    /// A planned trajectory (from a `prune` or `tour` document), re-checked
    /// in the scene, as URScript, CSV, a ROS JointTrajectory or JSON.
    Export(ExportArgs),
    /// Forward kinematics: flange and TCP poses of a configuration.
    Fk {
        /// Six joint angles, radians, comma-separated.
        #[arg(long, allow_hyphen_values = true)]
        joints: String,
        /// Robot file (default configs/ur5e.toml).
        #[arg(long)]
        robot: Option<PathBuf>,
        /// Print the JSON document.
        #[arg(long)]
        json: bool,
    },
    /// Inverse kinematics: every solution for a flange (or TCP) pose.
    Ik {
        /// x,y,z (m) and a rotation vector rx,ry,rz (rad).
        #[arg(
            long,
            allow_hyphen_values = true,
            conflicts_with = "matrix",
            required_unless_present = "matrix"
        )]
        pose: Option<String>,
        /// Alternatively the pose as a matrix, row-major: 12 values (3×4) or 16 (4×4).
        #[arg(long, allow_hyphen_values = true)]
        matrix: Option<String>,
        /// The pose is the TCP's, not the flange's.
        #[arg(long)]
        tcp: bool,
        /// θ6 to use at a wrist singularity, rad.
        #[arg(long, allow_hyphen_values = true, default_value_t = 0.0)]
        prefer_theta6: f64,
        /// Only the solution nearest this configuration (six angles, rad),
        /// each joint turned by whole turns within the limits (URScript's
        /// `get_inverse_kin(pose, qnear)`).
        #[arg(long, allow_hyphen_values = true)]
        near: Option<String>,
        /// Robot file (default configs/ur5e.toml).
        #[arg(long)]
        robot: Option<PathBuf>,
        /// Print the JSON document.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    kinoplan_cli::log::set(cli.quiet, cli.verbose);
    let result = match cli.cmd {
        Cmd::Completions { shell } => {
            kinoplan_cli::log::print_completions_or_man::<Cli>(Some(shell))
        }
        Cmd::Man => kinoplan_cli::log::print_completions_or_man::<Cli>(None),
        Cmd::Prune(a) => prune(a),
        Cmd::Tour(a) => tour(a),
        Cmd::Export(a) => export(a),
        Cmd::Fk {
            joints,
            robot,
            json,
        } => fk(&joints, robot, json),
        Cmd::Ik {
            pose,
            matrix,
            tcp,
            prefer_theta6,
            near,
            robot,
            json,
        } => ik(pose, matrix, tcp, prefer_theta6, near, robot, json),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("planarm: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn load_robot(path: Option<PathBuf>) -> Result<Robot> {
    Ok(config_path(path.as_deref(), "ur5e.toml").load(Robot::load, Robot::from_toml_str)?)
}

fn rows(p: &Pose) -> Vec<Vec<f64>> {
    let m = p.to_homogeneous();
    (0..4)
        .map(|i| (0..4).map(|j| m[(i, j)]).collect())
        .collect()
}

fn print_matrix(label: &str, p: &Pose) -> Result<()> {
    kinoplan_cli::outln!("{label}:")?;
    for r in rows(p) {
        kinoplan_cli::outln!(
            "  [{:>10.6} {:>10.6} {:>10.6} {:>10.6}]",
            r[0],
            r[1],
            r[2],
            r[3]
        )?;
    }
    Ok(())
}

fn fk(joints: &str, robot: Option<PathBuf>, as_json: bool) -> Result<ExitCode> {
    let r = load_robot(robot)?;
    let q = numbers("--joints", joints, &[6])?;
    let q: [f64; 6] = q.try_into().expect("six values");
    warn_degrees(&q);
    let f = r.frames(&q);
    if as_json {
        let doc = json!({
            "schema": "kinoplan.arm.fk/1",
            "robot": r.name,
            "joints": q,
            "flange": rows(f.flange()),
            "tcp": rows(&f.tcp),
            "flange_pose": ur_pose(f.flange()),
            "tcp_pose": ur_pose(&f.tcp),
            "frames": f.joints.iter().map(rows).collect::<Vec<_>>(),
        });
        kinoplan_cli::outln!("{}", serde_json::to_string_pretty(&doc)?)?;
    } else {
        kinoplan_cli::outln!("{} at q = {q:?} rad", r.name)?;
        print_matrix("flange (m)", f.flange())?;
        print_matrix("tcp (m)", &f.tcp)?;
        let show = |p: &Pose| {
            ur_pose(p)
                .iter()
                .map(|v| format!("{v:.6}"))
                .collect::<Vec<_>>()
                .join(",")
        };
        kinoplan_cli::outln!(
            "flange pose (x,y,z m, rx,ry,rz rotation vector; for `planarm ik --pose`): {}",
            show(f.flange())
        )?;
        kinoplan_cli::outln!("tcp pose (for `planarm ik --tcp --pose`): {}", show(&f.tcp))?;
        if !r.within_limits(&q) {
            kinoplan_cli::outln!("note: the configuration is outside the joint limits")?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// UR's pose form of `p`: x, y, z (m) and the rotation vector (rad).
fn ur_pose(p: &Pose) -> [f64; 6] {
    let t = p.translation.vector;
    let r = p.rotation.scaled_axis();
    [t.x, t.y, t.z, r.x, r.y, r.z]
}

/// Joint angles beyond ±2π (the UR5e's limits are ±2π) are likely degrees.
fn warn_degrees(q: &[f64; 6]) {
    if q.iter().any(|v| v.abs() > std::f64::consts::TAU + 1e-9) {
        kinoplan_cli::log::warn(
            "planarm",
            "warning: joint values beyond ±2π: these are radians, not degrees",
        );
    }
}

fn parse_target(pose: Option<String>, matrix: Option<String>) -> Result<(Pose, serde_json::Value)> {
    if let Some(p) = pose {
        let v = numbers("--pose", &p, &[6])?;
        if v[..3].iter().any(|x| x.abs() > 5.0) {
            kinoplan_cli::log::warn(
                "planarm",
                "warning: a position beyond 5 m: these are metres, not millimetres",
            );
        }
        let t = from_rotation_vector(Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]));
        return Ok((t, json!(v)));
    }
    let raw = matrix.expect("clap requires --pose or --matrix");
    let v = numbers("--matrix", &raw, &[12, 16])?;
    if v.len() == 16
        && (v[12].abs() > 1e-9
            || v[13].abs() > 1e-9
            || v[14].abs() > 1e-9
            || (v[15] - 1.0).abs() > 1e-9)
    {
        bail!("--matrix: the last row must be 0, 0, 0, 1");
    }
    let r = Matrix3::new(v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10]);
    let err = (r.transpose() * r - Matrix3::identity()).norm();
    if err > 1e-6 || r.determinant() < 0.0 {
        bail!(
            "--matrix: the rotation is not orthonormal (‖RᵀR − I‖ = {err:.3e}, det = {})",
            kinoplan_config::show(r.determinant())
        );
    }
    let t = Pose::from_parts(
        Translation3::new(v[3], v[7], v[11]),
        Rotation3::from_matrix_unchecked(r),
    );
    Ok((t, json!(v)))
}

#[allow(clippy::too_many_arguments)]
fn ik(
    pose: Option<String>,
    matrix: Option<String>,
    tcp: bool,
    pref: f64,
    near: Option<String>,
    robot: Option<PathBuf>,
    as_json: bool,
) -> Result<ExitCode> {
    let r = load_robot(robot)?;
    if !pref.is_finite() {
        bail!("--prefer-theta6: must be a finite number");
    }
    if pref.abs() > kinoplan_config::MAX_MAGNITUDE {
        bail!(
            "--prefer-theta6: must be at most 1e9 in magnitude, got {}",
            kinoplan_config::show(pref)
        );
    }
    let near: Option<[f64; 6]> = match &near {
        Some(raw) => {
            let q: [f64; 6] = numbers("--near", raw, &[6])?
                .try_into()
                .expect("six values");
            warn_degrees(&q);
            Some(q)
        }
        None => None,
    };
    let (target, given) = parse_target(pose, matrix)?;
    let sols = if tcp {
        r.ik_tcp(&target, pref)
    } else {
        r.ik_flange(&target, pref)
    };
    if let Some(q0) = near {
        let best = sols.nearest(&q0, &r.limits);
        if as_json {
            let doc = json!({
                "schema": "kinoplan.arm.ik/1",
                "robot": r.name,
                "target": if tcp { "tcp" } else { "flange" },
                "pose": given,
                "near": q0,
                "nearest": best,
                "wrist_singular": sols.wrist_singular,
            });
            kinoplan_cli::outln!("{}", serde_json::to_string_pretty(&doc)?)?;
        } else {
            match &best {
                Some(q) => kinoplan_cli::outln!(
                    "{}: the solution nearest the given configuration: [{}]",
                    r.name,
                    q.iter()
                        .map(|v| format!("{v:.6}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )?,
                None => kinoplan_cli::outln!("{}: no solution within the joint limits", r.name)?,
            }
        }
        return Ok(if best.is_some() {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        });
    }
    let list = sols.solutions();
    if as_json {
        let branches: Vec<_> = IkBranch::all()
            .iter()
            .zip(&sols.branches)
            .map(|(b, res)| match res {
                Ok(q) => json!({"branch": b.label(), "solution": q, "reason": null}),
                Err(e) => json!({"branch": b.label(), "solution": null, "reason": e.to_string()}),
            })
            .collect();
        let doc = json!({
            "schema": "kinoplan.arm.ik/1",
            "robot": r.name,
            "target": if tcp { "tcp" } else { "flange" },
            "pose": given,
            "wrist_singular": sols.wrist_singular,
            "solutions": list,
            "branches": branches,
        });
        kinoplan_cli::outln!("{}", serde_json::to_string_pretty(&doc)?)?;
    } else {
        kinoplan_cli::outln!(
            "{}: {} solution(s) for the {} pose{}",
            r.name,
            list.len(),
            if tcp { "TCP" } else { "flange" },
            if sols.wrist_singular {
                " (wrist singular: θ6 from --prefer-theta6)"
            } else {
                ""
            }
        )?;
        for (b, res) in IkBranch::all().iter().zip(&sols.branches) {
            match res {
                Ok(q) => kinoplan_cli::outln!(
                    "  {:<28} [{}]",
                    b.label(),
                    q.iter()
                        .map(|v| format!("{v:>9.5}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )?,
                Err(e) => kinoplan_cli::outln!("  {:<28} none: {e}", b.label())?,
            }
        }
    }
    Ok(if list.is_empty() {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// The threads `--jobs` asks for (0: one per core), at most
/// [`MAX_THREADS`](kinoplan_study::jobs::MAX_THREADS).
fn worker_threads(jobs: usize) -> Result<usize> {
    kinoplan_study::jobs::checked_threads(jobs).context("--jobs")
}

#[derive(clap::Args)]
struct PruneArgs {
    /// Branch numbers, comma-separated (the paper: 2,6,8).
    #[arg(long)]
    branches: String,
    /// Orchard scene file (default configs/orchard.toml).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Robot file (default configs/ur5e.toml).
    #[arg(long)]
    robot: Option<PathBuf>,
    /// Methods, comma-separated: rrt, smooth, optimize, rrtconnect.
    #[arg(long, default_value = "rrt,smooth,optimize,rrtconnect")]
    method: String,
    /// Trials per method (seeds seed, seed + 1, …; default: the scene's).
    #[arg(long)]
    trials: Option<usize>,
    /// Seed of the first trial.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads for the pose searches and the trials (0: one per
    /// core). The document is the same for any number but for its measured
    /// times, which with more than one thread are taken while the threads
    /// share the machine.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// The cutting pose: `ideal` uses exactly the scene's (the paper's
    /// strict setting), `search` the nearest feasible one when it is not.
    #[arg(long, default_value = "search", value_parser = ["ideal", "search"])]
    pose: String,
    /// The home configuration: a name of the scene's `[homes]`, or `robot`
    /// for the robot file's (default: the scene's `home`).
    #[arg(long)]
    home: Option<String>,
    /// Print the JSON document instead of the table.
    #[arg(long)]
    json: bool,
    /// Write the JSON document here (`-`: standard output).
    #[arg(long)]
    output: Option<PathBuf>,
    /// Draw the tree and the paths (three orthographic views) here (`-`:
    /// standard output).
    #[arg(long)]
    svg: Option<PathBuf>,
}

/// The scene, the robot, the requested branches and the options shared by
/// `prune` and `tour`.
fn setup(
    scene: Option<PathBuf>,
    robot: Option<PathBuf>,
    branches: &str,
    pose: &str,
    home: Option<&str>,
) -> Result<(Orchard, Robot, Vec<u32>, StudyOptions)> {
    let scene = config_path(scene.as_deref(), "orchard.toml")
        .load(Orchard::load, Orchard::from_toml_str)?;
    let robot = load_robot(robot)?;
    let known: Vec<u32> = scene.branches.iter().map(|b| b.id).collect();
    let ids = branch_list(branches, &known)?;
    let home = scene
        .home_for(&robot, home)
        .map_err(|e| anyhow::anyhow!("--home: {e}"))?;
    if !robot.within_limits(&home.1) {
        bail!("--home: {} is outside the joint limits", home.0);
    }
    let options = StudyOptions {
        pose: PoseMode::from_name(pose).expect("clap checks the names"),
        home,
    };
    Ok((scene, robot, ids, options))
}

fn prune(a: PruneArgs) -> Result<ExitCode> {
    let (scene, robot, ids, options) =
        setup(a.scene, a.robot, &a.branches, &a.pose, a.home.as_deref())?;
    let mut methods = Vec::new();
    for (i, m) in a.method.split(',').map(str::trim).enumerate() {
        let Some(m) = Method::from_name(m) else {
            bail!(
                "--method: entry {} ({m:?}) is not one of rrt, smooth, optimize, rrtconnect",
                i + 1
            );
        };
        if methods.contains(&m) {
            bail!("--method: {} is listed twice", m.name());
        }
        methods.push(m);
    }
    let trials = a.trials.unwrap_or(scene.planner.trials);
    if trials == 0 {
        bail!("--trials: must be at least 1");
    }
    if trials > kinoplan_study::orchard::MAX_TRIALS {
        bail!(
            "--trials: must be at most {}, got {trials}",
            kinoplan_study::orchard::MAX_TRIALS
        );
    }
    let threads = worker_threads(a.jobs)?;
    check_outputs(a.json, &a.output, &a.svg)?;
    // On a terminal, a bar over the branches' pose searches and trials.
    let bar = kinoplan_cli::log::progress_wanted()
        .then(|| kinoplan_cli::log::progress_bar((ids.len() * (trials + 1)) as u64));
    if let Some(b) = &bar {
        b.set_message("cutting poses");
    }
    let studies = study_branches(
        &scene,
        &robot,
        &ids,
        &methods,
        trials,
        a.seed,
        &options,
        threads,
        &|id, step| {
            if let Some(b) = &bar {
                b.inc(1);
                b.set_message(match step {
                    StudyStep::Pose => format!("branch {id}: cutting pose chosen"),
                    StudyStep::Trial(k) => format!("branch {id}: trial {} done", k + 1),
                });
            }
        },
    );
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let names = SceneNames {
        robot: &robot,
        orchard: &scene,
    };
    let doc = armdoc::document(&names, &options, a.seed, trials, &studies);
    let json = serde_json::to_string_pretty(&doc)? + "\n";
    let svg = match &a.svg {
        Some(_) => Some(kinoplan_cli::svg_arm::render_figure(
            &scene,
            &robot,
            &options.home.1,
            &studies,
        )?),
        None => None,
    };
    emit_outputs(a.json, &a.output, &json, &a.svg, svg.as_deref(), || {
        armdoc::table(&doc)
    })?;
    let any_path = studies
        .iter()
        .any(|s| s.trials.iter().flatten().any(|m| m.success));
    if studies.iter().all(|s| !s.reachable) {
        eprintln!("planarm: no requested branch has a feasible cutting pose");
        Ok(ExitCode::from(1))
    } else if !any_path {
        eprintln!("planarm: no method found a path to any requested branch");
        Ok(ExitCode::from(1))
    } else {
        Ok(ExitCode::SUCCESS)
    }
}

#[derive(clap::Args)]
struct TourArgs {
    /// `all`, or branch numbers, comma-separated.
    #[arg(long, default_value = "all")]
    branches: String,
    /// Orchard scene file (default configs/orchard.toml).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Robot file (default configs/ur5e.toml).
    #[arg(long)]
    robot: Option<PathBuf>,
    /// Seed of the transits (transit a–b draws from its own stream).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads for the pose searches and the transits (0: one per
    /// core): the same tour for any number; only the compute time differs.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// The cutting pose: `ideal` or `search` (see `prune`).
    #[arg(long, default_value = "search", value_parser = ["ideal", "search"])]
    pose: String,
    /// The home configuration: a name of the scene's `[homes]`, or `robot`.
    #[arg(long)]
    home: Option<String>,
    /// Print the JSON document instead of the summary.
    #[arg(long)]
    json: bool,
    /// Write the JSON document here (`-`: standard output).
    #[arg(long)]
    output: Option<PathBuf>,
    /// Draw the tree and the tour (three orthographic views) here (`-`:
    /// standard output).
    #[arg(long)]
    svg: Option<PathBuf>,
}

fn tour(a: TourArgs) -> Result<ExitCode> {
    let (scene, robot, ids, options) =
        setup(a.scene, a.robot, &a.branches, &a.pose, a.home.as_deref())?;
    let threads = worker_threads(a.jobs)?;
    check_outputs(a.json, &a.output, &a.svg)?;
    let t0 = std::time::Instant::now();
    // On a terminal: a bar over the pose searches, then a spinner while the
    // transits are planned.
    let bar = kinoplan_cli::log::progress_wanted()
        .then(|| kinoplan_cli::log::progress_bar(ids.len() as u64));
    if let Some(b) = &bar {
        b.set_message("cutting poses");
    }
    let prepared = kinoplan_study::jobs::map_in_order(&ids, threads, |&id| {
        let p = prepare_branch(&scene, &robot, id, &options);
        if let Some(b) = &bar {
            b.inc(1);
            b.set_message(format!("branch {id}: cutting pose chosen"));
        }
        p
    });
    if let Some(b) = &bar {
        b.set_style(
            indicatif::ProgressStyle::with_template("planarm: [{elapsed_precise}] {spinner} {msg}")
                .expect("a valid template"),
        );
        b.set_message("transits between the cuts and the order");
        b.enable_steady_tick(std::time::Duration::from_millis(120));
    }
    let planned = plan_tour(&scene, &robot, &prepared, a.seed, &options, threads);
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    let studies: Vec<_> = prepared
        .iter()
        .map(|p| run_trials(&scene, &robot, p, &[], 0, a.seed, &options))
        .collect();
    let names = SceneNames {
        robot: &robot,
        orchard: &scene,
    };
    let doc = tourdoc::document(&names, &options, a.seed, &studies, &planned, ms);
    let json = serde_json::to_string_pretty(&doc)? + "\n";
    let mut svg = None;
    if let (Some(_), Ok(t)) = (&a.svg, &planned) {
        let targets: Vec<_> = t
            .cuts
            .iter()
            .map(|c| {
                studies
                    .iter()
                    .find(|s| s.branch == c.branch)
                    .expect("studied")
                    .target
            })
            .collect();
        let mut curves = Vec::new();
        for (k, leg) in doc.legs.iter().enumerate() {
            let end = doc
                .cuts
                .get(k)
                .map_or(leg.end_index, |c| 2 * c.cut_index - c.pre_cut_index);
            curves.push((
                format!("{} → {}", leg.from, leg.to),
                k,
                &t.path[leg.start_index..=end],
            ));
        }
        svg = Some(kinoplan_cli::svg_arm::draw(
            &scene,
            &robot,
            &options.home.1,
            &targets,
            &curves,
            &doc.cuts
                .iter()
                .map(|c| t.path[c.cut_index])
                .collect::<Vec<_>>(),
            "the tour's TCP path",
        )?);
    }
    emit_outputs(a.json, &a.output, &json, &a.svg, svg.as_deref(), || {
        tourdoc::table(&doc)
    })?;
    match &planned {
        Ok(_) => Ok(ExitCode::SUCCESS),
        Err(e) => {
            eprintln!("planarm: {e}");
            Ok(ExitCode::from(1))
        }
    }
}

#[derive(clap::Args)]
struct ExportArgs {
    /// A document written by `planarm prune --output` or `planarm tour
    /// --output` (`-`: standard input).
    #[arg(long)]
    document: PathBuf,
    /// For a prune document: the branch (default: its only one).
    #[arg(long)]
    branch: Option<u32>,
    /// For a prune document: the method (default: its only successful one).
    #[arg(long)]
    method: Option<String>,
    /// urscript, csv, ros-joint-trajectory or json.
    #[arg(long, value_parser = ["urscript", "csv", "ros-joint-trajectory", "json"])]
    format: String,
    /// CSV sampling rate, Hz (500: the UR5e controller's servo rate).
    #[arg(long, default_value_t = 500.0, allow_hyphen_values = true)]
    rate: f64,
    /// Write here (default `-`: standard output).
    #[arg(long)]
    output: Option<PathBuf>,
    /// The orchard scene the path is re-checked in before it is written
    /// (default configs/orchard.toml; the document's `scene` must name it).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// The robot it is re-checked for (default configs/ur5e.toml; the
    /// document's `robot` must name it).
    #[arg(long)]
    robot: Option<PathBuf>,
}

fn export(a: ExportArgs) -> Result<ExitCode> {
    use kinoplan_cli::armdoc::TrajectoryDoc;
    use kinoplan_cli::export::{Format, render};
    let output = a.output.clone().unwrap_or_else(|| PathBuf::from("-"));
    kinoplan_cli::io::check_writable(&Some(output.clone()), "--output")?;
    let file = a.document.display().to_string();
    let text = kinoplan_config::read_text(&a.document)?;
    let doc: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        anyhow::anyhow!(
            "{file}: not a JSON document: {}",
            kinoplan_config::plain_types(&e.to_string())
        )
    })?;
    let orchard = config_path(a.scene.as_deref(), "orchard.toml")
        .load(Orchard::load, Orchard::from_toml_str)?;
    let robot = load_robot(a.robot.clone())?;
    let scene = kinoplan_cli::armcheck::Scene {
        robot: &robot,
        orchard: &orchard,
    };
    // What is written for a controller is first proved safe in the scene.
    let refused = |whose: &str, e: anyhow::Error| {
        anyhow::anyhow!(
            "{file}: {whose}: not exported, it fails the re-check in {:?}: {e}",
            orchard.name
        )
    };
    let trajectory = |v: &serde_json::Value, whose: &str| -> Result<TrajectoryDoc> {
        match v.get("trajectory") {
            Some(t) if !t.is_null() => serde_json::from_value(t.clone()).map_err(|e| {
                anyhow::anyhow!(
                    "{file}: {whose}.trajectory: {}",
                    kinoplan_config::plain_types(&e.to_string())
                )
            }),
            _ => bail!("{file}: {whose}: no trajectory (no path was found)"),
        }
    };
    let (traj, what) = match doc.get("schema").and_then(|s| s.as_str()) {
        Some(armdoc::SCHEMA) => {
            let branches = doc["branches"].as_array().cloned().unwrap_or_default();
            let b = match a.branch {
                Some(id) => branches
                    .iter()
                    .find(|b| b["branch"].as_u64() == Some(u64::from(id)))
                    .ok_or_else(|| anyhow::anyhow!("--branch: {file} has no branch {id}"))?,
                None if branches.len() == 1 => &branches[0],
                None => bail!(
                    "--branch: {file} has {} branches: choose one",
                    branches.len()
                ),
            };
            let id = b["branch"].as_u64().unwrap_or(0);
            let methods = b["methods"].as_object().cloned().unwrap_or_default();
            let ok: Vec<&String> = methods
                .iter()
                .filter(|(_, m)| m["success"] == true)
                .map(|(k, _)| k)
                .collect();
            let name = match &a.method {
                Some(m) => m.clone(),
                None if ok.len() == 1 => ok[0].clone(),
                None => bail!(
                    "--method: branch {id} of {file} has paths by {}: choose one",
                    if ok.is_empty() {
                        "no method".to_string()
                    } else {
                        ok.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")
                    }
                ),
            };
            let Some(m) = methods.get(&name) else {
                bail!("--method: branch {id} of {file} has no method {name:?}");
            };
            let whose = format!("branches[branch {id}].methods.{name}");
            let traj = trajectory(m, &whose)?;
            scene
                .check_names(&doc)
                .and_then(|()| scene.check_prune_method(b, m, &traj))
                .map_err(|e| refused(&whose, e))?;
            (
                traj,
                format!(
                    "planarm export of {file}: branch {id}, {name}, {} {}",
                    doc["robot"].as_str().unwrap_or("?"),
                    doc["scene"].as_str().unwrap_or("?")
                ),
            )
        }
        Some(tourdoc::SCHEMA) => {
            if a.branch.is_some() || a.method.is_some() {
                bail!("--branch/--method: {file} is a tour: it has one trajectory");
            }
            let traj = trajectory(&doc, "(tour)")?;
            scene
                .check_names(&doc)
                .and_then(|()| scene.check_tour(&doc, &traj))
                .map_err(|e| refused("(tour)", e))?;
            (
                traj,
                format!(
                    "planarm export of {file}: the tour of {} cuts, {} {}",
                    doc["order"].as_array().map(|o| o.len()).unwrap_or(0),
                    doc["robot"].as_str().unwrap_or("?"),
                    doc["scene"].as_str().unwrap_or("?")
                ),
            )
        }
        other => bail!(
            "{file}: schema: expected {:?} or {:?}, got {other:?}",
            armdoc::SCHEMA,
            tourdoc::SCHEMA
        ),
    };
    let format = Format::from_name(&a.format).expect("clap checks the names");
    let text = render(&traj, &what, format, a.rate)?;
    kinoplan_cli::io::write_outputs(&[(&output, text.as_bytes())])?;
    Ok(ExitCode::SUCCESS)
}
