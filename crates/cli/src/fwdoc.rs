//! The fixed-wing result document, `"schema": "kinoplan.fixedwing.plan/1"`.

use kinoplan_fixedwing::{PathReport, Vec3};
use serde::{Deserialize, Serialize};

/// Schema tag of [`FwPlanDoc`].
pub const SCHEMA: &str = "kinoplan.fixedwing.plan/1";

/// What shortcutting did to a path (present when `--simplify` was given).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

/// The document `planfw plan` prints with `--json` and writes with `--output`.
///
/// Field order is the schema's. On failure `success` is false, `reason` says
/// why, `waypoints` is empty and the path measurements are null. Read back
/// (`planfw check`, `planfw export`), only `schema` and `waypoints` are
/// required: a minimal document from another tool is a successful plan with
/// no claims.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    use anyhow::{Context, bail};
    let doc: FwPlanDoc =
        serde_json::from_str(text).with_context(|| format!("{file}: not a {SCHEMA} document"))?;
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
