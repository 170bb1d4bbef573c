//! The fixed-wing result document, `"schema": "kinoplan.fixedwing.plan/1"`.

use kinoplan_fixedwing::curve::{Curve, Kept, Piece};
use kinoplan_fixedwing::{PathReport, Scenario, Vec3};
use kinoplan_geom::ObstacleId;
use kinoplan_plan::fw::fit::Moved;
use serde::{Deserialize, Serialize};

/// Schema tag of [`FwPlanDoc`].
pub const SCHEMA: &str = "kinoplan.fixedwing.plan/1";

/// What shortcutting did to a path (present when `--simplify` was given).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SimplifyDoc {
    /// Length of the planner's path, m.
    pub length_before_m: f64,
    /// Length after shortcutting, m.
    pub length_after_m: f64,
    /// Waypoints before shortcutting.
    pub waypoints_before: usize,
    /// Time spent shortcutting, ms.
    pub simplify_time_ms: f64,
}

/// What waypoint thinning did (present when `--thin` was given).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ThinDoc {
    /// Largest allowed distance from a removed waypoint to its replacing
    /// segment, m.
    pub tolerance_m: f64,
    /// Largest distance actually used, m.
    pub max_deviation_m: f64,
    /// Waypoints before thinning.
    pub waypoints_before: usize,
    /// Length before thinning, m.
    pub length_before_m: f64,
}

/// One piece of the flyable curve, in order of flight.
///
/// An arc's point at angle `s ∈ [0, sweep]` is
/// `center + R (u cos s + v sin s)` with `u = (start − center)/R` and
/// `v = normal × u` (the direction of travel at `start`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PieceDoc {
    /// A straight line.
    Line {
        /// First point, m.
        from: [f64; 3],
        /// Last point, m.
        to: [f64; 3],
        /// Exact minimum clearance, m.
        clearance_m: f64,
    },
    /// A circular arc replacing a corner.
    Arc {
        /// Index of the waypoint whose corner it replaces (0: the start's
        /// heading change).
        corner: usize,
        /// Centre, m.
        center: [f64; 3],
        /// Radius, m.
        radius_m: f64,
        /// First point, m.
        start: [f64; 3],
        /// Last point, m.
        end: [f64; 3],
        /// Unit normal of the arc's plane; the arc turns counter-clockwise
        /// about it.
        normal: [f64; 3],
        /// The larger of its yaw rate over 1/R_min and its pitch rate over
        /// 1/(c·R_min) (≤ 1: within the vehicle's turn rates).
        turn_rate_ratio: f64,
        /// Swept angle, degrees.
        sweep_deg: f64,
        /// Certified minimum clearance, m (exact for spheres and walls,
        /// within `tolerance_m` below the exact value otherwise).
        clearance_m: f64,
    },
}

/// A corner left as a polyline corner, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct KeptCornerDoc {
    /// Waypoint index.
    pub index: usize,
    /// The corner's 3D turn, degrees.
    pub turn_deg: f64,
    /// Why no fillet was made there.
    pub reason: String,
}

/// A waypoint moved so that its fillet, or the start's turn, clears
/// (`kinoplan_plan::fw::fit`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct MovedCornerDoc {
    /// Waypoint index.
    pub index: usize,
    /// How far it was moved, away from the inside of its turn, m.
    pub distance_m: f64,
    /// The certified clearance its fillet (or the start's turn) would have
    /// had before, m.
    pub clearance_before_m: f64,
    /// Why it was moved, in words.
    pub reason: String,
}

/// The flyable curve (present when `--curve` was given): circular fillets
/// at the polyline's corners (`kinoplan_fixedwing::curve`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CurveDoc {
    /// Length, m.
    pub length_m: f64,
    /// The vehicle's minimum turn radius R_min, m.
    pub r_min_m: f64,
    /// Smallest arc radius, m (null without arcs).
    pub min_radius_m: Option<f64>,
    /// Are all arcs at least R_min?
    pub radius_ok: bool,
    /// The largest arc `turn_rate_ratio` (0 without arcs).
    pub max_turn_rate_ratio: f64,
    /// Does every arc keep within the vehicle's yaw and pitch rates?
    pub rates_ok: bool,
    /// Bank angle the tightest arc needs at the vehicle's speed, degrees.
    pub max_bank_deg: f64,
    /// Certified minimum clearance over the whole curve, m.
    pub min_clearance_m: f64,
    /// Largest |pitch| on the curve, degrees.
    pub max_pitch_deg: f64,
    /// Largest amount by which an arc's clearance to a box, cylinder or
    /// capsule may be under-stated, m.
    pub tolerance_m: f64,
    /// Per waypoint, the acceptance radius at which an autopilot that starts
    /// the turn on arrival flies the fillet: the tangent length, m (0 at the
    /// start, the destination and kept corners).
    pub acceptance_radius_m: Vec<f64>,
    /// The first waypoint the start's turn reaches: its arc from the start's
    /// heading, then a line to this waypoint (1 unless the polyline's first
    /// turn is sharper than an R_min arc can fly; the waypoints before it are
    /// passed by).
    pub start_joins_waypoint: usize,
    /// The corners left as polyline corners.
    pub kept_corners: Vec<KeptCornerDoc>,
    /// The waypoints `planfw plan --curve` moved so that their fillets clear
    /// (the document's waypoints are the moved ones; empty when none was).
    #[serde(default)]
    pub moved_corners: Vec<MovedCornerDoc>,
    /// Lines and arcs from the start to the destination.
    pub pieces: Vec<PieceDoc>,
}

/// The document `planfw plan` prints with `--json` and writes with `--output`.
///
/// Field order is the schema's. On failure `success` is false, `reason` says
/// why, `waypoints` is empty and the path measurements are null. Read back
/// (`planfw check`, `planfw export`), only `schema` and `waypoints` are
/// required: a minimal document from another tool is a successful plan with
/// no claims.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct FwPlanDoc {
    /// Always [`SCHEMA`].
    pub schema: String,
    /// Scenario name.
    #[serde(default)]
    pub scenario: String,
    /// FNV-1a (64-bit, hex) of the scenario file's text: `planfw check`
    /// warns when the file it is given differs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario_fnv1a64: Option<String>,
    /// Planner name (empty in a minimal document).
    #[serde(default)]
    pub planner: String,
    /// Seed of the ChaCha8 generator.
    #[serde(default)]
    pub seed: u64,
    /// Was a path found? (A minimal document is a path.)
    #[serde(default = "yes")]
    pub success: bool,
    /// Why not, when no path was found.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Path length, m.
    pub length_m: Option<f64>,
    /// Wall-clock planning time, ms (shortcutting excluded).
    #[serde(default)]
    pub plan_time_ms: f64,
    /// Planner iterations.
    #[serde(default)]
    pub iterations: usize,
    /// Nodes created.
    #[serde(default)]
    pub nodes: usize,
    /// FPP restarts or RRT* re-runs.
    #[serde(default)]
    pub restarts: usize,
    /// Waypoints from the start to the destination, m.
    pub waypoints: Vec<[f64; 3]>,
    /// Minimum segment clearance, m (exact).
    pub min_clearance_m: Option<f64>,
    /// Largest yaw change at a waypoint, degrees.
    pub max_yaw_step_deg: Option<f64>,
    /// Largest pitch change at a waypoint, degrees.
    pub max_pitch_step_deg: Option<f64>,
    /// Shortcutting, when requested.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub simplify: Option<SimplifyDoc>,
    /// Waypoint thinning, when requested.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thin: Option<ThinDoc>,
    /// The flyable curve, when requested.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curve: Option<CurveDoc>,
}

/// An obstacle as the curve's reasons name it.
fn obstacle_name(o: Option<ObstacleId>) -> String {
    match o {
        Some(ObstacleId::Shape(i)) => format!("obstacle {i}"),
        Some(ObstacleId::Walls) => "the workspace walls".to_string(),
        None => "nothing".to_string(),
    }
}

/// "`what` {clearance} m from {obstacle} (< {safety radius} m)": why a
/// fillet was kept or its corner moved.
fn too_close(what: &str, clearance: f64, obstacle: Option<ObstacleId>, s: &Scenario) -> String {
    let safety = s.vehicle.safety_radius;
    // Four decimals, or as many more as show the shortfall (9.999987 m is
    // not "10.0000 m (< 10 m)").
    let digits = (4..=9)
        .find(|&d| {
            format!("{clearance:.d$}")
                .parse::<f64>()
                .is_ok_and(|v| v < safety)
        })
        .unwrap_or(9);
    format!(
        "{what} {clearance:.digits$} m from {} (< {safety} m)",
        obstacle_name(obstacle),
    )
}

impl MovedCornerDoc {
    /// The document form of a move of [`kinoplan_plan::fw::fit`] in `scenario`.
    pub fn of(m: &Moved, scenario: &Scenario) -> Self {
        Self {
            index: m.index,
            distance_m: m.distance,
            clearance_before_m: m.clearance_before,
            reason: too_close(
                if m.corner == 0 {
                    "the start's turn would have passed"
                } else {
                    "its fillet would have passed"
                },
                m.clearance_before,
                m.obstacle,
                scenario,
            ),
        }
    }
}

impl CurveDoc {
    /// The document form of `c`, a curve of `scenario`.
    pub fn new(c: &Curve, scenario: &Scenario, n_waypoints: usize) -> Self {
        let v3 = |p: &Vec3| [p.x, p.y, p.z];
        let kept_corners = c
            .kept()
            .map(|k| KeptCornerDoc {
                index: k.index,
                turn_deg: k.turn.to_degrees(),
                reason: match k.kept.expect("a kept corner") {
                    Kept::Clearance {
                        clearance,
                        obstacle,
                    } => too_close("the fillet would pass", clearance, obstacle, scenario),
                    Kept::Climb { pitch } => format!(
                        "the fillet would pitch {:.3}° (beyond the climb bound)",
                        pitch.to_degrees()
                    ),
                    Kept::InsideTurn => {
                        "the first waypoint lies inside the start's R_min turning circle".into()
                    }
                },
            })
            .collect();
        let pieces = c
            .pieces
            .iter()
            .map(|p| match *p {
                Piece::Line {
                    from,
                    to,
                    clearance,
                } => PieceDoc::Line {
                    from: v3(&from),
                    to: v3(&to),
                    clearance_m: clearance,
                },
                Piece::Arc {
                    corner,
                    arc,
                    clearance,
                } => PieceDoc::Arc {
                    corner,
                    center: v3(&arc.center),
                    radius_m: arc.radius,
                    start: v3(&arc.start()),
                    end: v3(&arc.end()),
                    normal: v3(&arc.normal()),
                    turn_rate_ratio: kinoplan_fixedwing::curve::turn_rate_ratio(
                        &arc,
                        &scenario.vehicle,
                    ),
                    sweep_deg: arc.sweep.to_degrees(),
                    clearance_m: clearance,
                },
            })
            .collect();
        Self {
            length_m: c.length,
            r_min_m: c.r_min,
            min_radius_m: c.min_radius.is_finite().then_some(c.min_radius),
            radius_ok: c.radius_ok(),
            max_turn_rate_ratio: c.max_turn_rate_ratio(),
            rates_ok: c.rates_ok(),
            max_bank_deg: c.max_bank.to_degrees(),
            min_clearance_m: c.min_clearance,
            max_pitch_deg: c.max_pitch.to_degrees(),
            tolerance_m: c.settings.tolerance,
            acceptance_radius_m: c.acceptance_radii(n_waypoints),
            start_joins_waypoint: c
                .corners
                .iter()
                .filter(|k| k.passed_by_start)
                .map(|k| k.index + 1)
                .max()
                .unwrap_or(1)
                .min(n_waypoints.saturating_sub(1)),
            kept_corners,
            moved_corners: Vec::new(),
            pieces,
        }
    }
}

fn yes() -> bool {
    true
}

/// FNV-1a, 64-bit, of `text`, as 16 hex digits (a content fingerprint, not
/// a cryptographic hash).
pub fn fnv1a64(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

impl FwPlanDoc {
    /// The waypoints as vectors.
    pub fn points(&self) -> Vec<Vec3> {
        self.waypoints
            .iter()
            .map(|w| Vec3::new(w[0], w[1], w[2]))
            .collect()
    }

    /// Fill the path fields from waypoints and their validation report.
    pub fn set_path(&mut self, path: &[Vec3], report: &PathReport) {
        self.waypoints = path.iter().map(|p| [p.x, p.y, p.z]).collect();
        self.length_m = Some(report.length);
        self.min_clearance_m = Some(report.min_clearance());
        self.max_yaw_step_deg = Some(report.max_yaw_step().to_degrees());
        self.max_pitch_step_deg = Some(report.max_pitch_step().to_degrees());
    }
}

/// Read a plan document's `text` (from `file`, for messages): valid JSON of
/// this schema, a successful plan with at least two waypoints, every
/// coordinate at most [`kinoplan_config::MAX_MAGNITUDE`] in magnitude.
/// Errors are one line naming the file and the key.
pub fn read_document(file: &str, text: &str) -> anyhow::Result<FwPlanDoc> {
    use anyhow::{anyhow, bail};
    let doc: FwPlanDoc = serde_json::from_str(text).map_err(|e| {
        anyhow!(
            "{file}: not a {SCHEMA} document: {}",
            kinoplan_config::plain_types(&e.to_string())
        )
    })?;
    if doc.schema != SCHEMA {
        bail!("{file}: schema: expected {SCHEMA:?}, got {:?}", doc.schema);
    }
    if doc.success && doc.waypoints.len() < 2 {
        bail!(
            "{file}: waypoints: a successful plan has at least 2 (start and destination), got {}",
            doc.waypoints.len()
        );
    }
    for (i, w) in doc.waypoints.iter().enumerate() {
        for (j, c) in w.iter().enumerate() {
            if c.abs() > kinoplan_config::MAX_MAGNITUDE {
                bail!(
                    "{file}: waypoints[{i}][{j}]: must be at most 1e9 in magnitude, got {}",
                    kinoplan_config::show(*c)
                );
            }
        }
    }
    Ok(doc)
}
