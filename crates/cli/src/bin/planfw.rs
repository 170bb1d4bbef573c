//! `planfw`: plan and check fixed-wing paths.
//!
//! Exit codes: 0 a path was found (or, for `check`, the path is flyable), 1 no
//! path within the budget (or not flyable), 2 bad input.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, bail};
use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::{Parser, Subcommand};
use kinoplan_cli::fwdoc::{CurveDoc, FwPlanDoc, MovedCornerDoc, SCHEMA, SimplifyDoc, ThinDoc};
use kinoplan_cli::io::{check_outputs, emit_outputs};
use kinoplan_cli::outln;
use kinoplan_cli::svg_fw::render_figure;
use kinoplan_fixedwing::curve::CurveSettings;
use kinoplan_fixedwing::{PathReport, Vehicle, validate};
use kinoplan_plan::PlanError;
use kinoplan_study::fw::{self, FwPlanner, FwScenario};

#[derive(Parser)]
#[command(
    name = "planfw",
    version,
    about = "Turn-constrained 3D path planning for a fixed-wing aircraft"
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
    /// Plan a path for a scenario.
    Plan(PlanArgs),
    /// Verify a result document against a scenario, independently of the planner.
    Check(CheckArgs),
    /// A checked plan as a QGroundControl mission, a MAVLink WPL file,
    /// GeoJSON, KML or CSV.
    Export(ExportArgs),
}

/// `--planner`: the names and descriptions of [`FwPlanner`].
fn planner_parser() -> impl TypedValueParser<Value = FwPlanner> {
    PossibleValuesParser::new(
        FwPlanner::ALL.map(|p| PossibleValue::new(p.name()).help(p.description())),
    )
    .map(|name| FwPlanner::from_name(&name).expect("a possible value"))
}

#[derive(clap::Args)]
struct PlanArgs {
    /// Scenario file (TOML; `-`: standard input).
    #[arg(long)]
    config: PathBuf,
    /// Which planner.
    #[arg(long, value_parser = planner_parser(), default_value = "fpp")]
    planner: FwPlanner,
    /// Seed of the ChaCha8 random generator.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the result document here (`-`: standard output).
    #[arg(long)]
    output: Option<PathBuf>,
    /// Write the figure (top view, altitude, turns, clearance) here (`-`:
    /// standard output).
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Print the result document to stdout instead of the summary.
    #[arg(long)]
    json: bool,
    /// Shorten the path by turn-feasible shortcutting (reported before/after).
    #[arg(long)]
    simplify: bool,
    /// Keep only the turning points: drop waypoints within TOL metres of the
    /// straight segment that replaces them, every new segment re-validated.
    #[arg(long, value_name = "TOL", allow_hyphen_values = true)]
    thin: Option<f64>,
    /// Add the flyable curve to the document: circular fillets of R_min at
    /// the corners, their clearance certified, and the autopilot acceptance
    /// radius of every waypoint. A corner whose fillet would pass inside a
    /// safety radius is first moved outward (centimetres, re-validated) so
    /// that it fits.
    #[arg(long)]
    curve: bool,
}

#[derive(clap::Args)]
struct CheckArgs {
    /// Scenario file (TOML; `-`: standard input).
    #[arg(long)]
    config: PathBuf,
    /// Result document written by `planfw plan --output` (`-`: standard
    /// input).
    #[arg(long)]
    path: PathBuf,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    kinoplan_cli::log::set(cli.quiet, cli.verbose);
    let result = match cli.cmd {
        Cmd::Completions { shell } => {
            kinoplan_cli::log::print_completions_or_man::<Cli>(Some(shell))
        }
        Cmd::Man => kinoplan_cli::log::print_completions_or_man::<Cli>(None),
        Cmd::Plan(a) => plan(a),
        Cmd::Check(a) => check(a),
        Cmd::Export(a) => export(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("planfw: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// The path's clearance and turns against the vehicle's limits, in words,
/// with `d` decimals.
fn against_limits(report: &PathReport, v: &Vehicle, d: usize) -> String {
    format!(
        "min clearance {:.d$} m (≥ {} m required), max yaw step {:.d$}° (≤ θ_max {:.d$}°), max pitch step {:.d$}° (≤ φ_max {:.d$}°)",
        report.min_clearance(),
        v.safety_radius,
        report.max_yaw_step().to_degrees(),
        v.theta_max().to_degrees(),
        report.max_pitch_step().to_degrees(),
        v.phi_max().to_degrees()
    )
}

fn plan(a: PlanArgs) -> Result<ExitCode> {
    let text = kinoplan_config::read_text(&a.config)?;
    let file = FwScenario::from_toml_str(&a.config.display().to_string(), &text)?;
    let s = &file.scenario;
    check_outputs(a.json, &a.output, &a.svg)?;
    if kinoplan_cli::log::verbose() {
        let v = &s.vehicle;
        kinoplan_cli::log::detail(
            "planfw",
            &format!(
                "{}: {} obstacles; r_s = {} m, R_min = {} m, θ_max = {:.4}°, φ_max = {:.4}°, safety radius {} m",
                a.config.display(),
                s.obstacles().shapes().len(),
                v.step(),
                v.min_turn_radius,
                v.theta_max().to_degrees(),
                v.phi_max().to_degrees(),
                v.safety_radius
            ),
        );
        let settings = match a.planner {
            FwPlanner::RrtStar => format!("{:?}", file.rrtstar.settings(v)),
            FwPlanner::FppExact => format!("{:?}", file.fpp.settings(v).paper_exact()),
            FwPlanner::Fpp => format!("{:?}", file.fpp.settings(v)),
        };
        kinoplan_cli::log::detail(
            "planfw",
            &format!("{} settings: {settings}", a.planner.name()),
        );
    }
    if let Some(t) = a.thin
        && !(t.is_finite() && (0.0..=kinoplan_config::MAX_MAGNITUDE).contains(&t))
    {
        bail!(
            "--thin: must be a distance in metres, 0 to 1e9, got {}",
            kinoplan_config::show(t)
        );
    }
    let mut doc = FwPlanDoc {
        schema: SCHEMA.into(),
        scenario: s.name.clone(),
        scenario_fnv1a64: Some(kinoplan_cli::fwdoc::fnv1a64(&text)),
        planner: a.planner.name().into(),
        seed: a.seed,
        success: false,
        reason: None,
        length_m: None,
        plan_time_ms: 0.0,
        iterations: 0,
        nodes: 0,
        restarts: 0,
        waypoints: Vec::new(),
        min_clearance_m: None,
        max_yaw_step_deg: None,
        max_pitch_step_deg: None,
        simplify: None,
        thin: None,
        curve: None,
    };
    let mut figure = None;
    match fw::run(&file, a.planner, a.seed, a.simplify) {
        Ok(out) => {
            let r = out.plan;
            let path = match out.simplified {
                Some(short) => {
                    doc.simplify = Some(SimplifyDoc {
                        length_before_m: r.cost,
                        length_after_m: 0.0,
                        waypoints_before: r.path.len(),
                        simplify_time_ms: short.elapsed.as_secs_f64() * 1e3,
                    });
                    short.path
                }
                None => r.path,
            };
            // Every path goes through the validator before it is reported.
            let report = validate(s, &path);
            if !report.flyable() {
                bail!(
                    "internal error: {} returned a path the validator rejects: {}",
                    doc.planner,
                    report.violations[0]
                );
            }
            if let Some(sd) = &mut doc.simplify {
                sd.length_after_m = report.length;
            }
            // Thinning, then the curve after moving the corners whose
            // fillets would not clear (each changed path validated again).
            let flown = fw::fly(s, path, report, a.thin, a.curve)?;
            if let Some(t) = &flown.thinned {
                doc.thin = Some(ThinDoc {
                    tolerance_m: t.tolerance,
                    max_deviation_m: t.max_deviation,
                    waypoints_before: t.waypoints_before,
                    length_before_m: t.length_before,
                });
            }
            if let Some(fitted) = &flown.fitted {
                let mut cd = CurveDoc::new(&fitted.curve, s, fitted.path.len());
                cd.moved_corners = fitted
                    .moved
                    .iter()
                    .map(|m| MovedCornerDoc::of(m, s))
                    .collect();
                doc.curve = Some(cd);
            }
            let (path, report) = (flown.path, flown.report);
            let curve = flown.fitted.map(|f| f.curve);
            doc.success = true;
            doc.plan_time_ms = r.stats.elapsed.as_secs_f64() * 1e3;
            doc.iterations = r.stats.iterations;
            doc.nodes = r.stats.nodes;
            doc.restarts = r.stats.restarts;
            doc.set_path(&path, &report);
            figure = Some((path, report, curve.map(|c| c.sample(5.0))));
        }
        Err(e) => {
            if let PlanError::NoPath { stats, .. } = &e {
                doc.plan_time_ms = stats.elapsed.as_secs_f64() * 1e3;
                doc.iterations = stats.iterations;
                doc.nodes = stats.nodes;
                doc.restarts = stats.restarts;
            }
            doc.reason = Some(e.to_string());
        }
    }
    let json = serde_json::to_string_pretty(&doc)? + "\n";
    let svg = match (&a.svg, &figure) {
        (Some(_), Some((path, report, curve))) => {
            let title = format!(
                "{}: {} (seed {}), {:.1} m",
                s.name, doc.planner, a.seed, report.length
            );
            Some(render_figure(s, path, report, curve.as_deref(), &title)?)
        }
        _ => None,
    };
    emit_outputs(a.json, &a.output, &json, &a.svg, svg.as_deref(), || {
        let Some((_, report, _)) = &figure else {
            // No path: the reason goes to standard error.
            return String::new();
        };
        let mut t = format!(
            "{}: {} found a path of {:.1} m with {} waypoints in {:.3} ms ({} iterations, {} nodes, {} restarts/re-runs)\n",
            s.name,
            doc.planner,
            report.length,
            doc.waypoints.len(),
            doc.plan_time_ms,
            doc.iterations,
            doc.nodes,
            doc.restarts
        );
        if let Some(sd) = &doc.simplify {
            t += &format!(
                "shortcutting: {:.1} m → {:.1} m ({:.1}% shorter), {} → {} waypoints, {:.3} ms\n",
                sd.length_before_m,
                sd.length_after_m,
                100.0 * (1.0 - sd.length_after_m / sd.length_before_m),
                sd.waypoints_before,
                doc.waypoints.len(),
                sd.simplify_time_ms
            );
        }
        if let Some(td) = &doc.thin {
            t += &format!(
                "thinning (≤ {} m): {} → {} waypoints, largest deviation {:.3} m\n",
                td.tolerance_m,
                td.waypoints_before,
                doc.waypoints.len(),
                td.max_deviation_m
            );
        }
        if let Some(c) = &doc.curve {
            let arcs = c
                .pieces
                .iter()
                .filter(|p| matches!(p, kinoplan_cli::fwdoc::PieceDoc::Arc { .. }))
                .count();
            t += &format!(
                "curve: {:.1} m, {arcs} arcs, {} corners kept; smallest radius {} (R_min {} m), turn rates {:.3} of the limits{}, bank {:.2}°; certified clearance {:.3} m; acceptance radius up to {:.2} m\n",
                c.length_m,
                c.kept_corners.len(),
                c.min_radius_m
                    .map_or("none".to_string(), |r| format!("{r:.2} m")),
                c.r_min_m,
                c.max_turn_rate_ratio,
                if c.rates_ok { "" } else { " (beyond them)" },
                c.max_bank_deg,
                c.min_clearance_m,
                c.acceptance_radius_m.iter().copied().fold(0.0, f64::max)
            );
            for m in &c.moved_corners {
                // Millimetres and below in µm (a move of 33 µm is not 0).
                let by = if m.distance_m >= 1e-3 {
                    format!("{:.4} m", m.distance_m)
                } else {
                    format!("{:.1} µm", m.distance_m * 1e6)
                };
                t += &format!("  corner {} moved {by}: {}\n", m.index, m.reason);
            }
            for k in &c.kept_corners {
                t += &format!(
                    "  corner {} ({:.2}°) kept: {}\n",
                    k.index, k.turn_deg, k.reason
                );
            }
        }
        t + &format!("flyable: {}\n", against_limits(report, &s.vehicle, 2))
    })?;
    if doc.success {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!(
            "planfw: {}: {}",
            s.name,
            doc.reason.as_deref().unwrap_or("no path")
        );
        Ok(ExitCode::from(1))
    }
}

/// Where a document's `curve` differs from the one its waypoints give, one
/// line each (numbers to 1e-6 relative).
fn curve_differences(claimed: &CurveDoc, measured: &CurveDoc) -> Vec<String> {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * a.abs().max(b.abs()).max(1.0);
    let mut out = Vec::new();
    let figures = [
        ("curve.length_m", claimed.length_m, measured.length_m),
        (
            "curve.min_clearance_m",
            claimed.min_clearance_m,
            measured.min_clearance_m,
        ),
        (
            "curve.max_turn_rate_ratio",
            claimed.max_turn_rate_ratio,
            measured.max_turn_rate_ratio,
        ),
        (
            "curve.max_pitch_deg",
            claimed.max_pitch_deg,
            measured.max_pitch_deg,
        ),
    ];
    for (key, c, m) in figures {
        if !close(c, m) {
            out.push(format!("{key}: the document claims {c}, measured {m}"));
        }
    }
    if claimed.rates_ok != measured.rates_ok {
        out.push(format!(
            "curve.rates_ok: the document claims {}, measured {}",
            claimed.rates_ok, measured.rates_ok
        ));
    }
    if claimed.pieces.len() != measured.pieces.len() {
        out.push(format!(
            "curve.pieces: the document has {}, the waypoints give {}",
            claimed.pieces.len(),
            measured.pieces.len()
        ));
    }
    let kept = |d: &CurveDoc| d.kept_corners.iter().map(|k| k.index).collect::<Vec<_>>();
    if kept(claimed) != kept(measured) {
        out.push(format!(
            "curve.kept_corners: the document keeps {:?}, the waypoints give {:?}",
            kept(claimed),
            kept(measured)
        ));
    }
    out
}

fn check(a: CheckArgs) -> Result<ExitCode> {
    let config_text = kinoplan_config::read_text(&a.config)?;
    let config = a.config.display().to_string();
    let scenario = FwScenario::from_toml_str(&config, &config_text)?.scenario;
    let s = &scenario;
    let file = a.path.display().to_string();
    let text = kinoplan_config::read_text(&a.path)?;
    let doc = kinoplan_cli::fwdoc::read_document(&file, &text)?;
    // A document planned for another scenario (or another version of this
    // one) is still checked, against the one given, with a warning.
    if !doc.scenario.is_empty() && doc.scenario != s.name {
        kinoplan_cli::log::warn(
            "planfw",
            &format!(
                "warning: {file} was planned for scenario {:?}, {config} is {:?}",
                doc.scenario, s.name
            ),
        );
    } else if let Some(h) = &doc.scenario_fnv1a64
        && *h != kinoplan_cli::fwdoc::fnv1a64(&config_text)
    {
        kinoplan_cli::log::warn(
            "planfw",
            &format!("warning: {file} was planned for a different version of {config}"),
        );
    }
    // A minimal document (schema and waypoints: another tool's) makes no
    // claims: only flyability is checked.
    let minimal = doc.planner.is_empty();
    if !doc.success {
        outln!(
            "{file}: the document reports no path ({})",
            doc.reason.as_deref().unwrap_or("no reason given")
        )?;
        return Ok(ExitCode::from(1));
    }
    let points = doc.points();
    let report = validate(s, &points);
    let mut problems: Vec<String> = report.violations.iter().map(|v| v.to_string()).collect();
    // The document's own claims must match what is measured.
    let claims = [
        ("length_m", doc.length_m, report.length),
        (
            "min_clearance_m",
            doc.min_clearance_m,
            report.min_clearance(),
        ),
        (
            "max_yaw_step_deg",
            doc.max_yaw_step_deg,
            report.max_yaw_step().to_degrees(),
        ),
        (
            "max_pitch_step_deg",
            doc.max_pitch_step_deg,
            report.max_pitch_step().to_degrees(),
        ),
    ];
    for (key, claimed, measured) in claims {
        match claimed {
            Some(c) if (c - measured).abs() <= 1e-6 * measured.abs().max(1.0) => {}
            Some(c) => problems.push(format!(
                "{key}: the document claims {c}, measured {measured}"
            )),
            None if minimal => {}
            None => problems.push(format!("{key}: missing")),
        }
    }
    // A document's curve is recomputed from its waypoints (the fillets are a
    // function of them and the scenario) and compared piece by piece.
    if let Some(claimed) = &doc.curve {
        let curve = kinoplan_fixedwing::curve::fillet(s, &points, &CurveSettings::default());
        let measured = CurveDoc::new(&curve, s, points.len());
        problems.extend(curve_differences(claimed, &measured));
    }
    outln!(
        "{file}: {} waypoints, length {:.3} m, {}{}",
        points.len(),
        report.length,
        against_limits(&report, &s.vehicle, 4),
        if minimal {
            " (a minimal document: no claims to check)"
        } else {
            ""
        }
    )?;
    if problems.is_empty() {
        outln!("flyable: yes")?;
        Ok(ExitCode::SUCCESS)
    } else {
        outln!("flyable: no")?;
        for p in &problems {
            outln!("  {p}")?;
        }
        Ok(ExitCode::from(1))
    }
}

#[derive(clap::Args)]
struct ExportArgs {
    /// Scenario file (TOML; `-`: standard input); the geodetic formats need
    /// its `[origin]`.
    #[arg(long)]
    config: PathBuf,
    /// Result document written by `planfw plan --output` (`-`: standard
    /// input).
    #[arg(long)]
    path: PathBuf,
    /// qgc-plan, mavlink-wpl, geojson, kml or csv.
    #[arg(long, value_parser = ["qgc-plan", "mavlink-wpl", "geojson", "kml", "csv"])]
    format: String,
    /// Write here (default `-`: standard output).
    #[arg(long)]
    output: Option<PathBuf>,
    /// geojson, kml, csv: write the flyable curve (R_min fillets, clearance
    /// certified) sampled at most this many metres apart instead of the
    /// waypoints.
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    curve_spacing: Option<f64>,
}

fn export(a: ExportArgs) -> Result<ExitCode> {
    use kinoplan_cli::fwexport::{FwFormat, render};
    let output = a.output.clone().unwrap_or_else(|| PathBuf::from("-"));
    if let Some(m) = a.curve_spacing
        && !(m.is_finite() && (0.01..=kinoplan_config::MAX_MAGNITUDE).contains(&m))
    {
        bail!(
            "--curve-spacing: must be a distance in metres, 0.01 to 1e9, got {}",
            kinoplan_config::show(m)
        );
    }
    kinoplan_cli::io::check_writable(&Some(output.clone()), "--output")?;
    let scenario = FwScenario::load(&a.config)?.scenario;
    let file = a.path.display().to_string();
    let doc = kinoplan_cli::fwdoc::read_document(&file, &kinoplan_config::read_text(&a.path)?)?;
    if !doc.success {
        bail!("{file}: the document reports no path: nothing to export");
    }
    let points = doc.points();
    // Only a path the validator accepts leaves kinoplan.
    let report = validate(&scenario, &points);
    if let Some(v) = report.violations.first() {
        bail!("{file}: not flyable in {}: {v}", a.config.display());
    }
    let format = FwFormat::from_name(&a.format).expect("clap checks the names");
    let what = format!(
        "planfw export of {file}: {} by {}, seed {}",
        doc.scenario, doc.planner, doc.seed
    );
    let text = render(&scenario, &points, &report, format, &what, a.curve_spacing)?;
    kinoplan_cli::io::write_outputs(&[(&output, text.as_bytes())])?;
    Ok(ExitCode::SUCCESS)
}
