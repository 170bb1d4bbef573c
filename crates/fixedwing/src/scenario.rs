//! The fixed-wing planning problem of a scenario file (schema in
//! `DESIGN.md`), read strictly.
//!
//! A scenario file holds the problem (`name`, `[workspace]`, `[vehicle]`,
//! `[start]`, `[goal]`, `[[obstacles]]`) and, optionally, planner settings
//! (`[fpp]`, `[rrtstar]`). This module reads the problem; this crate knows no
//! planner, so the planner tables are taken out of the file by the study
//! crate (`kinoplan-study`) before [`Scenario::from_table`] sees the rest.
//!
//! Unknown keys, missing required keys, non-finite numbers and impossible
//! values are errors naming the file, the key and the problem. Semantic checks
//! go beyond types: the start and the goal must lie inside the workspace and
//! clear every obstacle by the safety radius, the initial heading must be a
//! non-zero vector within the climb bound, radii must be positive.

use kinoplan_config::{
    Checker, ConfigError, Table, from_table, parse_array_table, parse_table, split_array_tables,
};
use kinoplan_geom::{
    Aabb, Capsule, Cylinder, ObstacleId, ObstacleSet, Shape, SignedDistance, Sphere, Vec3,
    WorkspaceBox,
};
use serde::Deserialize;

use crate::heading::yaw_pitch;
use crate::vehicle::Vehicle;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    workspace: WorkspaceTable,
    vehicle: VehicleTable,
    start: StartTable,
    goal: GoalTable,
    #[serde(default)]
    obstacles: Vec<ObstacleTable>,
    origin: Option<OriginTable>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct OriginTable {
    lat_deg: f64,
    lon_deg: f64,
    alt_m: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WorkspaceTable {
    min: [f64; 3],
    max: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct VehicleTable {
    speed: f64,
    sample_time: f64,
    min_turn_radius: Option<f64>,
    bank_angle_deg: Option<f64>,
    vertical_turn_divisor: f64,
    max_climb_deg: Option<f64>,
    safety_radius: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StartTable {
    position: [f64; 3],
    heading: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GoalTable {
    position: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum ObstacleTable {
    Sphere {
        center: [f64; 3],
        radius: f64,
    },
    Box {
        min: [f64; 3],
        max: [f64; 3],
    },
    Cylinder {
        a: [f64; 3],
        b: [f64; 3],
        radius: f64,
    },
    Capsule {
        a: [f64; 3],
        b: [f64; 3],
        radius: f64,
    },
}

/// A validated fixed-wing planning problem.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Scenario name, reported in result documents.
    pub name: String,
    /// The workspace; its walls are obstacles.
    pub workspace: WorkspaceBox,
    /// The airframe.
    pub vehicle: Vehicle,
    /// Start position, m.
    pub start: Vec3,
    /// Initial velocity direction (unit vector).
    pub start_heading: Vec3,
    /// Destination, m.
    pub goal: Vec3,
    /// Where the local frame is on the Earth (`[origin]`): x east, y north,
    /// z up, z = 0 at the origin's height above the WGS-84 ellipsoid.
    pub origin: Option<crate::geodetic::Geodetic>,
    obstacles: ObstacleSet,
}

impl Scenario {
    /// Parse and validate problem TOML `text` (a scenario file without
    /// planner tables); `file` names it in errors.
    pub fn from_toml_str(file: &str, text: &str) -> Result<Self, ConfigError> {
        match split_array_tables(text, "obstacles") {
            Some(split) => {
                let table = parse_table(file, &split.rest)?;
                Self::from_split(file, table, text, &split.tables)
            }
            None => Self::from_table(file, parse_table(file, text)?),
        }
    }

    /// Validate the problem tables of a parsed scenario file (any planner
    /// tables already taken out); `file` names it in errors.
    pub fn from_table(file: &str, table: Table) -> Result<Self, ConfigError> {
        let raw: File = from_table(file, table, "")?;
        Self::build(file, raw)
    }

    /// As [`Self::from_table`], the `[[obstacles]]` tables read one at a
    /// time from `text` (`tables`: their header lines and ranges, from
    /// [`kinoplan_config::split_array_tables`]), so that a file of 10⁶
    /// obstacles is read in the memory of its typed values.
    pub fn from_split(
        file: &str,
        table: Table,
        text: &str,
        tables: &[(usize, std::ops::Range<usize>)],
    ) -> Result<Self, ConfigError> {
        if table.contains_key("obstacles") {
            return Err(Checker::new(file).error(
                "obstacles",
                "given both as [[obstacles]] tables and as a key",
            ));
        }
        let mut raw: File = from_table(file, table, "")?;
        raw.obstacles = tables
            .iter()
            .enumerate()
            .map(|(i, (line, range))| {
                parse_array_table(file, &text[range.clone()], *line, "obstacles", i)
            })
            .collect::<Result<_, _>>()?;
        Self::build(file, raw)
    }

    /// Build a scenario from parts (for generated problems, e.g. in tests),
    /// with the same validation as a file.
    #[allow(clippy::too_many_arguments)]
    pub fn from_parts(
        name: &str,
        workspace: WorkspaceBox,
        vehicle: Vehicle,
        start: Vec3,
        start_heading: Vec3,
        goal: Vec3,
        shapes: Vec<Shape>,
    ) -> Result<Self, ConfigError> {
        let c = Checker::new(name);
        let s = Self {
            name: name.to_string(),
            workspace,
            vehicle,
            start,
            start_heading: start_direction(&c, start_heading)?,
            goal,
            origin: None,
            obstacles: ObstacleSet::new(shapes, Some(workspace)),
        };
        s.check_geometry(&c)?;
        Ok(s)
    }

    /// The obstacles, workspace walls included.
    pub fn obstacles(&self) -> &ObstacleSet {
        &self.obstacles
    }

    fn build(file: &str, raw: File) -> Result<Self, ConfigError> {
        let c = Checker::new(file);
        if raw.name.trim().is_empty() {
            return Err(c.error("name", "must not be empty"));
        }
        let min = vec3(&c, "workspace.min", raw.workspace.min)?;
        let max = vec3(&c, "workspace.max", raw.workspace.max)?;
        for i in 0..3 {
            if min[i] >= max[i] {
                return Err(c.error(
                    format!("workspace.max[{i}]"),
                    format!(
                        "must be greater than workspace.min[{i}] ({} ≥ {})",
                        min[i], max[i]
                    ),
                ));
            }
        }
        let workspace = WorkspaceBox { min, max };
        let vehicle = vehicle(&c, &raw.vehicle)?;
        let start = vec3(&c, "start.position", raw.start.position)?;
        let heading = vec3(&c, "start.heading", raw.start.heading)?;
        let goal = vec3(&c, "goal.position", raw.goal.position)?;
        let mut shapes = Vec::with_capacity(raw.obstacles.len());
        for (i, o) in raw.obstacles.iter().enumerate() {
            shapes.push(obstacle(&c, i, o)?);
        }
        let s = Self {
            name: raw.name,
            workspace,
            vehicle,
            start,
            start_heading: start_direction(&c, heading)?,
            goal,
            origin: match &raw.origin {
                None => None,
                Some(o) => Some(origin(&c, o)?),
            },
            obstacles: ObstacleSet::new(shapes, Some(workspace)),
        };
        s.check_geometry(&c)?;
        Ok(s)
    }

    fn check_geometry(&self, c: &Checker) -> Result<(), ConfigError> {
        let r = self.vehicle.safety_radius;
        if let Some(climb) = self.vehicle.max_climb {
            let pitch = yaw_pitch(&self.start_heading).1;
            if pitch.abs() > climb {
                return Err(c.error(
                    "start.heading",
                    format!(
                        "pitch {:.3}° exceeds vehicle.max_climb_deg {:.3}°",
                        pitch.to_degrees(),
                        climb.to_degrees()
                    ),
                ));
            }
        }
        for (key, p) in [("start.position", self.start), ("goal.position", self.goal)] {
            let w = self.workspace.point_distance(&p);
            if w < 0.0 {
                return Err(c.error(
                    key,
                    format!("[{}, {}, {}] is outside the workspace", p.x, p.y, p.z),
                ));
            }
            if w < r {
                return Err(c.error(
                    key,
                    format!("is {w} m from a workspace wall, less than the safety radius {r} m"),
                ));
            }
            let n = self.obstacles.point_clearance(&p);
            if let Some(ObstacleId::Shape(i)) = n.obstacle {
                if n.distance < 0.0 {
                    return Err(c.error(key, format!("is inside obstacles[{i}]")));
                }
                if n.distance < r {
                    return Err(c.error(
                        key,
                        format!(
                            "is {:.3} m from obstacles[{i}], less than the safety radius {r} m",
                            n.distance
                        ),
                    ));
                }
            }
        }
        if (self.goal - self.start).norm() < 1e-9 {
            return Err(c.error("goal.position", "coincides with start.position"));
        }
        Ok(())
    }
}

/// The unit initial heading (robustly normalised: any non-zero finite
/// vector gives its direction, however large or small its components).
fn start_direction(c: &Checker, heading: Vec3) -> Result<Vec3, ConfigError> {
    kinoplan_geom::unit(&heading)
        .ok_or_else(|| c.error("start.heading", "must be a non-zero finite vector"))
}

fn vec3(c: &Checker, key: &str, v: [f64; 3]) -> Result<Vec3, ConfigError> {
    c.finite_array(key, v).map(Vec3::from)
}

fn origin(c: &Checker, o: &OriginTable) -> Result<crate::geodetic::Geodetic, ConfigError> {
    let lat = c.finite("origin.lat_deg", o.lat_deg)?;
    if !(-90.0..=90.0).contains(&lat) {
        return Err(c.error("origin.lat_deg", format!("must be in [-90, 90], got {lat}")));
    }
    let lon = c.finite("origin.lon_deg", o.lon_deg)?;
    if !(-180.0..=180.0).contains(&lon) {
        return Err(c.error(
            "origin.lon_deg",
            format!("must be in [-180, 180], got {lon}"),
        ));
    }
    Ok(crate::geodetic::Geodetic {
        lat_deg: lat,
        lon_deg: lon,
        alt_m: c.finite("origin.alt_m", o.alt_m)?,
    })
}

/// The shortest axis a cylinder or capsule obstacle may have, m.
pub const MIN_AXIS_LENGTH: f64 = 1e-6;

fn vehicle(c: &Checker, v: &VehicleTable) -> Result<Vehicle, ConfigError> {
    let speed = c.positive("vehicle.speed", v.speed)?;
    let sample_time = c.positive("vehicle.sample_time", v.sample_time)?;
    let min_turn_radius = match (v.min_turn_radius, v.bank_angle_deg) {
        (Some(_), Some(_)) => {
            return Err(c.error(
                "vehicle.bank_angle_deg",
                "give either min_turn_radius or bank_angle_deg, not both",
            ));
        }
        (None, None) => {
            return Err(c.error(
                "vehicle.min_turn_radius",
                "missing: give min_turn_radius (m) or bank_angle_deg",
            ));
        }
        (Some(r), None) => c.positive("vehicle.min_turn_radius", r)?,
        (None, Some(b)) => {
            let b = c.finite("vehicle.bank_angle_deg", b)?;
            if !(b > 0.0 && b < 90.0) {
                return Err(c.error(
                    "vehicle.bank_angle_deg",
                    format!("must be in (0, 90), got {b}"),
                ));
            }
            Vehicle::turn_radius_from_bank(speed, b.to_radians())
        }
    };
    let divisor = c.finite("vehicle.vertical_turn_divisor", v.vertical_turn_divisor)?;
    if divisor < 1.0 {
        return Err(c.error(
            "vehicle.vertical_turn_divisor",
            format!("must be ≥ 1, got {divisor}"),
        ));
    }
    let max_climb = match v.max_climb_deg {
        None => None,
        Some(d) => {
            let d = c.finite("vehicle.max_climb_deg", d)?;
            if !(d > 0.0 && d < 90.0) {
                return Err(c.error(
                    "vehicle.max_climb_deg",
                    format!("must be in (0, 90), got {d}"),
                ));
            }
            Some(d.to_radians())
        }
    };
    let safety_radius = c.non_negative("vehicle.safety_radius", v.safety_radius)?;
    let out = Vehicle {
        speed,
        sample_time,
        min_turn_radius,
        vertical_turn_divisor: divisor,
        max_climb,
        safety_radius,
    };
    // Derived quantities: every one finite and in range, else name the
    // inputs that produced it.
    let inputs = match v.bank_angle_deg {
        Some(_) => "vehicle.speed, vehicle.bank_angle_deg",
        None => "vehicle.min_turn_radius",
    };
    if !(min_turn_radius.is_finite() && min_turn_radius > 0.0) {
        return Err(c.error(
            if v.bank_angle_deg.is_some() {
                "vehicle.bank_angle_deg"
            } else {
                "vehicle.min_turn_radius"
            },
            format!(
                "the minimum turn radius R_min from {inputs} is {}, not a positive finite length",
                kinoplan_config::show(min_turn_radius)
            ),
        ));
    }
    let step = out.step();
    if !(step.is_finite() && step > 0.0) {
        return Err(c.error(
            "vehicle.sample_time",
            format!(
                "the step r_s = vehicle.speed · vehicle.sample_time = {} is not a positive finite length",
                kinoplan_config::show(step)
            ),
        ));
    }
    let (theta, phi) = (out.theta_max(), out.phi_max());
    if !(theta.is_finite() && theta > 0.0 && phi.is_finite() && phi > 0.0) {
        return Err(c.error(
            "vehicle.sample_time",
            format!(
                "the turn limits θ_max = r_s / R_min = {} rad and φ_max = θ_max / c = {} rad \
                 (from vehicle.speed, vehicle.sample_time, {inputs}, vehicle.vertical_turn_divisor) \
                 must be positive and finite",
                kinoplan_config::show(theta),
                kinoplan_config::show(phi)
            ),
        ));
    }
    if out.theta_max() >= std::f64::consts::PI {
        return Err(c.error(
            "vehicle.min_turn_radius",
            format!(
                "turn per step θ_max = speed·sample_time/min_turn_radius = {:.3} rad must be < π",
                out.theta_max()
            ),
        ));
    }
    Ok(out)
}

fn obstacle(c: &Checker, i: usize, o: &ObstacleTable) -> Result<Shape, ConfigError> {
    let k = |f: &str| format!("obstacles[{i}].{f}");
    Ok(match o {
        ObstacleTable::Sphere { center, radius } => Shape::Sphere(Sphere {
            center: vec3(c, &k("center"), *center)?,
            radius: c.positive(&k("radius"), *radius)?,
        }),
        ObstacleTable::Box { min, max } => {
            let (mn, mx) = (vec3(c, &k("min"), *min)?, vec3(c, &k("max"), *max)?);
            for j in 0..3 {
                if mn[j] >= mx[j] {
                    return Err(c.error(
                        format!("obstacles[{i}].max[{j}]"),
                        "must be greater than min",
                    ));
                }
            }
            Shape::Aabb(Aabb::new(mn, mx))
        }
        ObstacleTable::Cylinder { a, b, radius } | ObstacleTable::Capsule { a, b, radius } => {
            let (a, b) = (vec3(c, &k("a"), *a)?, vec3(c, &k("b"), *b)?);
            let radius = c.positive(&k("radius"), *radius)?;
            if (b - a).norm() < MIN_AXIS_LENGTH {
                return Err(c.error(
                    k("b"),
                    format!(
                        "must be at least {MIN_AXIS_LENGTH} m from a (the axis is {} m long)",
                        kinoplan_config::show((b - a).norm())
                    ),
                ));
            }
            if matches!(o, ObstacleTable::Cylinder { .. }) {
                Shape::Cylinder(Cylinder { a, b, radius })
            } else {
                Shape::Capsule(Capsule { a, b, radius })
            }
        }
    })
}
