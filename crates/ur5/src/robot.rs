//! The robot file (`configs/ur5e.toml`, `configs/ur5.toml`) and the [`Robot`].

use std::path::Path;

use kinoplan_config::{Checker, ConfigError, load_toml, parse_toml};
use kinoplan_geom::{ObstacleSet, Vec3};
use nalgebra::{Rotation3, Translation3};
use serde::Deserialize;

use crate::Joints;
use crate::collision::{
    ArmClearance, ArmGeometry, Body, CollisionModel, LinkCapsule, SelfClearance,
};
use crate::fk::{Dh, Frames, Pose};
use crate::ik::IkSolutions;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    dh: DhTable,
    joints: JointsTable,
    tool: ToolTable,
    capsules: Vec<CapsuleTable>,
    self_collision: SelfTable,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DhTable {
    d: [f64; 6],
    a: [f64; 6],
    alpha_deg: [f64; 6],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointsTable {
    lower_deg: [f64; 6],
    upper_deg: [f64; 6],
    home_deg: [f64; 6],
    max_velocity_deg_s: [f64; 6],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ToolTable {
    flange_to_tcp_xyz: [f64; 3],
    flange_to_tcp_rpy_deg: [f64; 3],
    max_tcp_speed: f64,
    box_size: [f64; 3],
    box_center: [f64; 3],
    jaw_depth: f64,
    jaw_opening: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CapsuleTable {
    name: String,
    frame: usize,
    a: [f64; 3],
    b: [f64; 3],
    radius: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SelfTable {
    pairs: Vec<[String; 2]>,
}

/// The blades' thickness when the robot file gives no `tool.jaw_opening`, m:
/// the slot is then the box's width less two 5 mm blades.
pub const DEFAULT_BLADE_THICKNESS: f64 = 0.005;

fn vec3(c: &Checker, key: &str, v: [f64; 3]) -> Result<Vec3, ConfigError> {
    c.finite_array(key, v).map(Vec3::from)
}

/// The largest magnitude of any length in a robot file (the DH lengths,
/// the tool's offset and box, the capsules' points and radii), m: several
/// times the largest industrial arm's reach. Beyond it a part would sweep
/// kilometres per radian, and proving a motion clear would bisect it to the
/// validator's full depth on every edge.
pub const MAX_ARM_LENGTH: f64 = 10.0;

/// A length `v` of the robot file: finite and at most [`MAX_ARM_LENGTH`]
/// in magnitude.
fn length(c: &Checker, key: &str, v: f64) -> Result<f64, ConfigError> {
    let v = c.finite(key, v)?;
    if v.abs() > MAX_ARM_LENGTH {
        return Err(c.error(
            key,
            format!(
                "must be at most {MAX_ARM_LENGTH} m in magnitude (an arm's length), got {}",
                kinoplan_config::show(v)
            ),
        ));
    }
    Ok(v)
}

/// An array of lengths of the robot file (DH lengths, a point, an extent),
/// each component a [`length`]; errors name the component (`key[i]`).
fn lengths<const N: usize>(c: &Checker, key: &str, v: [f64; N]) -> Result<[f64; N], ConfigError> {
    for (i, x) in v.iter().enumerate() {
        length(c, &format!("{key}[{i}]"), *x)?;
    }
    Ok(v)
}

/// A point or extent of the robot file: [`lengths`] as a vector.
fn lengths3(c: &Checker, key: &str, v: [f64; 3]) -> Result<Vec3, ConfigError> {
    lengths(c, key, v).map(Vec3::from)
}

/// A UR-structured 6R arm with its cutter: kinematics, limits, collision model.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// Model name.
    pub name: String,
    /// The DH table.
    pub dh: Dh,
    /// Joint limits (lower, upper), rad.
    pub limits: [(f64, f64); 6],
    /// The home configuration, rad.
    pub home: Joints,
    /// Joint speed limits, rad/s.
    pub max_velocity: [f64; 6],
    /// Flange → TCP.
    pub tcp: Pose,
    /// Tool (TCP) speed limit, m/s.
    pub max_tcp_speed: f64,
    /// Capsules, cutter box, self-collision pairs.
    pub collision: CollisionModel,
    /// Reach of the arm from each joint axis, m (see [`Robot::motion_bound`]).
    reach: [f64; 6],
    /// The bounding sphere of the parts fixed to each frame (centre in
    /// that frame, radius), m; `None` for a frame without parts.
    spheres: [Option<(Vec3, f64)>; 7],
}

/// The joint axes and the parts' bounding spheres of one configuration, in
/// the world: what [`Robot::motion_bounds_at`] needs to bound how far the
/// arm moves along a motion starting there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axes {
    /// A point of each joint's axis (the origin of DH frame j), m.
    pub origin: [Vec3; 6],
    /// Each joint's unit axis (z of DH frame j).
    pub axis: [Vec3; 6],
    /// The centre of the bounding sphere of the parts fixed to each frame
    /// (0 = base … 6 = flange; the origin for a frame without parts), m.
    pub center: [Vec3; 7],
}

impl Robot {
    /// Read and validate a robot file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let file = path.display().to_string();
        let raw: File = load_toml(path)?;
        Self::build(&file, raw)
    }

    /// Parse and validate robot TOML `text`; `file` names it in errors.
    pub fn from_toml_str(file: &str, text: &str) -> Result<Self, ConfigError> {
        Self::build(file, parse_toml(file, text)?)
    }

    fn build(file: &str, raw: File) -> Result<Self, ConfigError> {
        let c = Checker::new(file);
        let six = |key: &str, v: [f64; 6]| -> Result<[f64; 6], ConfigError> {
            for (i, x) in v.iter().enumerate() {
                c.finite(&format!("{key}[{i}]"), *x)?;
            }
            Ok(v)
        };
        let d = lengths(&c, "dh.d", raw.dh.d)?;
        let a = lengths(&c, "dh.a", raw.dh.a)?;
        let alpha = six("dh.alpha_deg", raw.dh.alpha_deg)?.map(f64::to_radians);
        // The closed-form IK needs UR's structure.
        let zero = |key: String, v: f64| -> Result<(), ConfigError> {
            if v.abs() > 1e-12 {
                Err(c.error(
                    key,
                    format!("must be 0 for a UR-structured arm (closed-form IK), got {v}"),
                ))
            } else {
                Ok(())
            }
        };
        for i in [0, 3, 4, 5] {
            zero(format!("dh.a[{i}]"), a[i])?;
        }
        for i in [1, 2] {
            zero(format!("dh.d[{i}]"), d[i])?;
        }
        let expected = [90.0, 0.0, 0.0, 90.0, -90.0, 0.0];
        for (i, e) in expected.iter().enumerate() {
            if (raw.dh.alpha_deg[i] - e).abs() > 1e-9 {
                return Err(c.error(
                    format!("dh.alpha_deg[{i}]"),
                    format!(
                        "must be {e} for a UR-structured arm (closed-form IK), got {}",
                        raw.dh.alpha_deg[i]
                    ),
                ));
            }
        }
        for (key, v) in [("dh.a[1]", a[1]), ("dh.a[2]", a[2])] {
            if v == 0.0 {
                return Err(c.error(key, "must be non-zero"));
            }
        }
        c.positive("dh.d[5]", d[5])?;
        let dh = Dh::new(d, a, alpha);

        let lower = six("joints.lower_deg", raw.joints.lower_deg)?.map(f64::to_radians);
        let upper = six("joints.upper_deg", raw.joints.upper_deg)?.map(f64::to_radians);
        let mut limits = [(0.0, 0.0); 6];
        for i in 0..6 {
            if lower[i] >= upper[i] {
                return Err(c.error(
                    format!("joints.upper_deg[{i}]"),
                    "must be greater than joints.lower_deg",
                ));
            }
            limits[i] = (lower[i], upper[i]);
        }
        let home = six("joints.home_deg", raw.joints.home_deg)?.map(f64::to_radians);
        for i in 0..6 {
            if home[i] < limits[i].0 || home[i] > limits[i].1 {
                return Err(c.error(
                    format!("joints.home_deg[{i}]"),
                    "is outside the joint limits",
                ));
            }
        }
        let max_velocity = six("joints.max_velocity_deg_s", raw.joints.max_velocity_deg_s)?;
        for (i, v) in max_velocity.iter().enumerate() {
            c.positive(&format!("joints.max_velocity_deg_s[{i}]"), *v)?;
        }
        let max_velocity = max_velocity.map(f64::to_radians);

        let t = &raw.tool;
        let xyz = lengths3(&c, "tool.flange_to_tcp_xyz", t.flange_to_tcp_xyz)?;
        let rpy = vec3(&c, "tool.flange_to_tcp_rpy_deg", t.flange_to_tcp_rpy_deg)?;
        let tcp = Pose::from_parts(
            Translation3::from(xyz),
            Rotation3::from_euler_angles(
                rpy.x.to_radians(),
                rpy.y.to_radians(),
                rpy.z.to_radians(),
            ),
        );
        let max_tcp_speed = c.positive("tool.max_tcp_speed", t.max_tcp_speed)?;
        let size = lengths3(&c, "tool.box_size", t.box_size)?;
        for i in 0..3 {
            c.positive(&format!("tool.box_size[{i}]"), size[i])?;
        }
        let center = lengths3(&c, "tool.box_center", t.box_center)?;
        let jaw_depth = c.non_negative("tool.jaw_depth", t.jaw_depth)?;
        if jaw_depth > size.z {
            return Err(c.error("tool.jaw_depth", "must not exceed box_size[2]"));
        }
        let jaw_opening = match t.jaw_opening {
            None => (size.y - 2.0 * DEFAULT_BLADE_THICKNESS).max(0.0),
            Some(w) => {
                let w = c.positive("tool.jaw_opening", w)?;
                if w > size.y {
                    return Err(c.error(
                        "tool.jaw_opening",
                        format!("must not exceed box_size[1] ({} m), got {w}", size.y),
                    ));
                }
                w
            }
        };

        if raw.capsules.is_empty() {
            return Err(c.error("capsules", "at least one capsule is needed"));
        }
        let mut capsules = Vec::with_capacity(raw.capsules.len());
        for (i, cap) in raw.capsules.iter().enumerate() {
            let k = |f: &str| format!("capsules[{i}].{f}");
            if cap.frame > 6 {
                return Err(c.error(
                    k("frame"),
                    format!("must be 0 (base) to 6 (flange), got {}", cap.frame),
                ));
            }
            if ["tool", "jaws"].contains(&cap.name.as_str())
                || capsules.iter().any(|x: &LinkCapsule| x.name == cap.name)
            {
                return Err(c.error(
                    k("name"),
                    format!("{:?} is reserved or already used", cap.name),
                ));
            }
            capsules.push(LinkCapsule {
                name: cap.name.clone(),
                frame: cap.frame,
                a: lengths3(&c, &k("a"), cap.a)?,
                b: lengths3(&c, &k("b"), cap.b)?,
                radius: length(&c, &k("radius"), c.positive(&k("radius"), cap.radius)?)?,
            });
        }
        let body = |key: String, name: &str| -> Result<Body, ConfigError> {
            match name {
                "tool" => Ok(Body::Tool),
                "jaws" => Ok(Body::Jaws),
                n => capsules
                    .iter()
                    .position(|x| x.name == n)
                    .map(Body::Link)
                    .ok_or_else(|| c.error(key, format!("no capsule named {n:?}"))),
            }
        };
        let mut self_pairs = Vec::new();
        for (i, [p, q]) in raw.self_collision.pairs.iter().enumerate() {
            let bp = body(format!("self_collision.pairs[{i}][0]"), p)?;
            let bq = body(format!("self_collision.pairs[{i}][1]"), q)?;
            if bp == bq {
                return Err(c.error(
                    format!("self_collision.pairs[{i}]"),
                    "a body cannot collide with itself",
                ));
            }
            self_pairs.push((bp, bq));
        }
        let mut robot = Robot {
            name: raw.name,
            dh,
            limits,
            home,
            max_velocity,
            tcp,
            max_tcp_speed,
            collision: CollisionModel {
                capsules,
                tool_center: center,
                tool_half_extents: size / 2.0,
                jaw_depth,
                jaw_opening,
                self_pairs,
            },
            reach: [0.0; 6],
            spheres: [None; 7],
        };
        robot.reach = std::array::from_fn(|j| {
            robot
                .collision
                .reach_from_joint(&robot.dh.a, &robot.dh.d, &robot.dh.alpha, j)
        });
        robot.spheres = std::array::from_fn(|f| robot.collision.frame_sphere(f));
        let sc = robot.self_clearance(&robot.home);
        if sc.distance < 0.0 {
            let (x, y) = sc.pair.expect("a pair");
            return Err(c.error(
                "joints.home_deg",
                format!(
                    "home is in self-collision: {} and {} overlap by {:.4} m",
                    robot.collision.body_name(x),
                    robot.collision.body_name(y),
                    -sc.distance
                ),
            ));
        }
        Ok(robot)
    }

    /// Every DH frame and the TCP at `q`.
    pub fn frames(&self, q: &Joints) -> Frames {
        let joints = self.dh.frames(q);
        Frames {
            joints,
            tcp: joints[6] * self.tcp,
        }
    }

    /// The flange pose at `q`.
    pub fn flange(&self, q: &Joints) -> Pose {
        self.dh.flange(q)
    }

    /// The TCP pose at `q`.
    pub fn tcp_pose(&self, q: &Joints) -> Pose {
        self.dh.flange(q) * self.tcp
    }

    /// The TCP position at `q`, m: `tcp_pose(q)`'s translation up to
    /// rounding ([`Dh::flange_point`] of the flange→TCP offset), for about
    /// half its cost. What the planners measure TCP paths with.
    pub fn tcp_position(&self, q: &Joints) -> Vec3 {
        self.dh.flange_point(q, &self.tcp.translation.vector)
    }

    /// [`Robot::tcp_position`] from each joint angle's (sin, cos)
    /// ([`Dh::flange_point_sc`]).
    pub fn tcp_position_sc(&self, sc: &[(f64, f64); 6]) -> Vec3 {
        self.dh.flange_point_sc(sc, &self.tcp.translation.vector)
    }

    /// The TCP position at `q` and its Jacobian, by column: column j is
    /// ∂tcp/∂θ_j = z_j × (tcp − o_j), with z_j, o_j the axis and origin of
    /// DH frame j (joint j + 1 of the standard convention turns about frame
    /// j's z axis), base frame, m per rad. One forward kinematics pass.
    pub fn tcp_jacobian(&self, q: &Joints) -> (Vec3, [Vec3; 6]) {
        let frames = self.dh.frames(q);
        let p = (frames[6] * self.tcp).translation.vector;
        let columns = std::array::from_fn(|j| {
            let f = &frames[j];
            let z = f.rotation.matrix().column(2).into_owned();
            z.cross(&(p - f.translation.vector))
        });
        (p, columns)
    }

    /// A bound A on how fast the TCP's velocity can change along the
    /// straight joint-space motion by `dq` (any start), per unit of the
    /// motion's parameter s ∈ [0, 1]: |dv/ds| ≤ A everywhere on it, with
    /// v = dp/ds the TCP's velocity, m.
    ///
    /// With v = Σ_j dq_j z_j × (p − o_j) (axes z_j, origins o_j),
    /// dv/ds = Σ_j dq_j (ż_j × (p − o_j) + z_j × (ṗ − ȯ_j)); |ż_j| ≤ S_j =
    /// Σ_{k<j} |dq_k| (the earlier joints turn axis j), |p − o_j| ≤ L_j, and
    /// ṗ − ȯ_j = Σ_{k<j} dq_k z_k × (p − o_j) + Σ_{k≥j} dq_k z_k × (p − o_k),
    /// at most S_j·L_j + Σ_{k≥j} |dq_k|·L_k. So
    /// A = Σ_j |dq_j|·(2·S_j·L_j + Σ_{k≥j} |dq_k|·L_k), with L_j the
    /// TCP's largest distance from joint j's origin in any configuration:
    /// the links after it, √(a_i² + d_i²) each (d_i along one axis, a_i
    /// along a perpendicular one), plus the flange → TCP offset. It holds
    /// for any TCP, inside the cutter box or not (the motion validator's
    /// [`Robot::speed_change_bounds`] covers the parts only).
    pub fn tcp_speed_change_bound(&self, dq: &Joints) -> f64 {
        let reach = self.tcp_origin_reach();
        Self::speed_changes(dq, &reach.map(|l| 2.0 * l), &reach)[0]
    }

    /// [`Robot::tcp_speed_change_bound`] for the motion by `dq` from the
    /// configuration whose DH frames are `frames` (never larger): the TCP's
    /// distances from each joint's origin and axis there, plus how far they
    /// can change along the motion, in place of their largest values. The
    /// TCP's distances from joint j's origin and axis change only through
    /// the joints after j (the earlier ones move the TCP and the axis
    /// rigidly together, joint j turns the TCP about that axis), so by at
    /// most Σ_{i>j} |dq_i|·L_i.
    pub fn tcp_speed_change_bound_at(&self, frames: &[Pose; 7], dq: &Joints) -> f64 {
        let global = self.tcp_origin_reach();
        let p = (frames[6] * self.tcp).translation.vector;
        let abs = dq.map(f64::abs);
        let mut origin = [0.0; 6];
        let mut axis = [0.0; 6];
        // Σ_{i>j} |dq_i|·L_i while walking down.
        let mut after = 0.0;
        for j in (0..6).rev() {
            let w = p - frames[j].translation.vector;
            let z = frames[j].rotation.matrix().column(2).into_owned();
            axis[j] = (z.cross(&w).norm() + after).min(global[j]);
            origin[j] = (w.norm() + after).min(global[j]);
            after += abs[j] * global[j];
        }
        Self::speed_changes(dq, &origin.map(|l| 2.0 * l), &axis)[0]
    }

    /// The TCP's largest distance from each joint's origin, in any
    /// configuration (L_j of [`Robot::tcp_speed_change_bound`]), m.
    fn tcp_origin_reach(&self) -> [f64; 6] {
        let mut reach = [0.0; 6];
        let mut chain = self.tcp.translation.vector.norm();
        for j in (0..6).rev() {
            chain += self.dh.a[j].hypot(self.dh.d[j]);
            reach[j] = chain;
        }
        reach
    }

    /// The second-order sums for the points moving with each frame `f` and
    /// later ones (`out[6]` is 0), given the weight of axis j's own turn
    /// (`turn`) and each joint's distance from the points to its axis
    /// (`axis`): Σ_{j≥f} |dq_j|·(S_j·turn_j + Σ_{k≥j} |dq_k|·axis_k),
    /// S_j = Σ_{f≤k<j} |dq_k|. The motion validator's
    /// ([`Robot::speed_change_bounds`]) weighs the turn by the distance
    /// from the axis, the two parts of the derivative paired (see
    /// [`Robot::motion_bounds_at`]); the TCP's
    /// ([`Robot::tcp_speed_change_bound_at`], the world's sum) by twice the
    /// distance from the origin, the two parts bounded apart.
    fn speed_changes(dq: &Joints, turn: &[f64; 6], axis: &[f64; 6]) -> [f64; 7] {
        let abs = dq.map(f64::abs);
        let mut tail = [0.0; 7];
        for k in (0..6).rev() {
            tail[k] = tail[k + 1] + abs[k] * axis[k];
        }
        std::array::from_fn(|f| {
            let mut turned = 0.0;
            let mut a = 0.0;
            for j in f..6 {
                a += abs[j] * (turned * turn[j] + tail[j]);
                turned += abs[j];
            }
            a
        })
    }

    /// All IK branches for a flange pose (limits applied); θ6 at a wrist
    /// singularity takes `theta6_preference`.
    pub fn ik_flange(&self, flange: &Pose, theta6_preference: f64) -> IkSolutions {
        self.dh.ik(flange, &self.limits, theta6_preference)
    }

    /// All IK branches for a TCP pose.
    pub fn ik_tcp(&self, tcp: &Pose, theta6_preference: f64) -> IkSolutions {
        self.ik_flange(&(tcp * self.tcp.inverse()), theta6_preference)
    }

    /// The IK solution for a flange pose nearest to `reference`:
    /// `self.ik_flange(flange, theta6_preference).nearest(reference,
    /// &self.limits)` bit for bit, for less work ([`crate::fk::Dh::ik_nearest`]).
    pub fn ik_flange_nearest(
        &self,
        flange: &Pose,
        theta6_preference: f64,
        reference: &Joints,
    ) -> Option<Joints> {
        self.dh
            .ik_nearest(flange, &self.limits, theta6_preference, reference)
    }

    /// [`Self::ik_flange_nearest`] for a TCP pose.
    pub fn ik_tcp_nearest(
        &self,
        tcp: &Pose,
        theta6_preference: f64,
        reference: &Joints,
    ) -> Option<Joints> {
        self.ik_flange_nearest(&(tcp * self.tcp.inverse()), theta6_preference, reference)
    }

    /// The IK branch `q` lies on: the branch whose solution for `q`'s own
    /// TCP pose is `q` (up to 2π per joint); `None` at a singularity where
    /// no branch reproduces it.
    pub fn ik_branch_of(&self, q: &Joints) -> Option<crate::IkBranch> {
        let ik = self.ik_flange(&self.flange(q), q[5]);
        crate::IkBranch::all()
            .into_iter()
            .zip(&ik.branches)
            .filter_map(|(b, r)| {
                let s = r.as_ref().ok()?;
                let s = crate::ik::nearest_representative(s, q, &self.limits).unwrap_or(*s);
                Some((b, crate::ik::displacement(&s, q)))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .filter(|(_, d)| *d < 1e-6)
            .map(|(b, _)| b)
    }

    /// Is every joint within its limits?
    pub fn within_limits(&self, q: &Joints) -> bool {
        q.iter()
            .zip(&self.limits)
            .all(|(v, (lo, hi))| v >= lo && v <= hi)
    }

    /// The arm's world shapes at `q`.
    pub fn geometry(&self, q: &Joints) -> ArmGeometry {
        self.collision.geometry(&self.dh.frames(q))
    }

    /// Nearest approach of the arm at `q` to `obstacles` (the jaws ignoring
    /// obstacle `target`).
    pub fn clearance(
        &self,
        q: &Joints,
        obstacles: &ObstacleSet,
        target: Option<usize>,
    ) -> ArmClearance {
        self.collision
            .clearance(&self.geometry(q), obstacles, target)
    }

    /// Nearest approach of the arm at `q` to itself.
    pub fn self_clearance(&self, q: &Joints) -> SelfClearance {
        self.collision.self_clearance(&self.geometry(q))
    }

    /// Upper bound on the distance any point of the arm can move, m, along the
    /// straight joint-space motion from `a` to `b`: Σ_j ρ_j·|b_j − a_j| with ρ_j
    /// the arm's reach from joint j's axis.
    pub fn motion_bound(&self, a: &Joints, b: &Joints) -> f64 {
        (0..6).map(|j| self.reach[j] * (b[j] - a[j]).abs()).sum()
    }

    /// The reach ρ_j of the arm from each joint axis, m.
    pub fn reach(&self) -> [f64; 6] {
        self.reach
    }

    /// The reach of the arm from each joint axis *at one configuration*: for
    /// joint j, the largest distance from its axis of a capsule (end points
    /// plus radius) or box corner that moves with it, given the DH frames and
    /// the world geometry of that configuration.
    ///
    /// Along a straight joint-space motion from this configuration by `dq`,
    /// a point's distance from axis j changes only through the joints after j,
    /// by at most Σ_{i>j} ρ_i·|dq_i|; so every point moves at most
    /// Σ_j |dq_j|·(R_j + Σ_{i>j} ρ_i·|dq_i|) — see [`Robot::motion_bound_from`].
    /// (The arm's motion validator uses the reach over all configurations
    /// instead, [`Robot::reach`]: beside the joint axes' bounds this one
    /// proves almost nothing more for its cost.)
    pub fn reach_at(&self, frames: &[Pose; 7], g: &ArmGeometry) -> [f64; 6] {
        // The boxes move with the flange, after every joint. The tool body
        // and the jaws together make the cutter box, and a distance from an
        // axis is largest over a box at one of its corners: the farther
        // corners of the two boxes (the body's back face, the jaws' front
        // face) are the only ones that can set the reach. Distances are
        // compared squared and rooted once: the square root is monotone and
        // correctly rounded, so the result is the same as rooting each.
        let mut corners = [Vec3::zeros(); 16];
        let mut count = 0;
        let outer = |b: &kinoplan_geom::Obb, front: bool| {
            let z = if front { 1.0 } else { -1.0 };
            let h = b.half_extents;
            [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
                .map(|(x, y)| b.center + b.rotation * Vec3::new(x * h.x, y * h.y, z * h.z))
        };
        match (&g.tool, &g.jaws) {
            (Some(t), Some(j)) => {
                for c in outer(t, false).into_iter().chain(outer(j, true)) {
                    corners[count] = c;
                    count += 1;
                }
            }
            (t, j) => {
                for b in [t, j].into_iter().flatten() {
                    for c in b.corners() {
                        corners[count] = c;
                        count += 1;
                    }
                }
            }
        }
        let corners = &corners[..count];
        std::array::from_fn(|j| {
            let o = frames[j].translation.vector;
            let u = frames[j].rotation.matrix().column(2).into_owned();
            let dist2 = |p: &Vec3| {
                let w = p - o;
                (w - u * w.dot(&u)).norm_squared()
            };
            let mut m: f64 = 0.0;
            for (c, cap) in self.collision.capsules.iter().zip(&g.capsules) {
                if c.frame > j {
                    m = m.max(dist2(&cap.a).max(dist2(&cap.b)).sqrt() + cap.radius);
                }
            }
            m.max(corners.iter().map(dist2).fold(0.0, f64::max).sqrt())
        })
    }

    /// Upper bound on the distance any point of the arm can move along the
    /// straight joint-space motion from a configuration whose [`Robot::reach_at`]
    /// is `reach_here`, by `dq`, m. Never larger than [`Robot::motion_bound`].
    pub fn motion_bound_from(&self, reach_here: &[f64; 6], dq: &[f64; 6]) -> f64 {
        self.motion_bounds_from(reach_here, dq)[0]
    }

    /// The joint axes and the parts' sphere centres at the DH frames
    /// `frames`, for [`Robot::motion_bounds_at`].
    pub fn axes_at(&self, frames: &[Pose; 7]) -> Axes {
        Axes {
            origin: std::array::from_fn(|j| frames[j].translation.vector),
            axis: std::array::from_fn(|j| frames[j].rotation.matrix().column(2).into_owned()),
            center: std::array::from_fn(|f| match self.spheres[f] {
                Some((c, _)) => (frames[f] * nalgebra::Point3::from(c)).coords,
                None => frames[f].translation.vector,
            }),
        }
    }

    /// A bound on the *speed* of every point of the arm along the straight
    /// joint-space motion by `dq` from the configuration whose
    /// [`Robot::axes_at`] is `axes`, per unit of the motion's parameter s ∈
    /// [0, 1], relative to every frame as [`Robot::motion_bounds_from`]
    /// (`out[f]` for the points that move with frame f or a later one, in
    /// frame f: only joints f + 1 … 6 moving), m. A speed bound holds at
    /// every s, so it bounds how far a point moves over any part of the
    /// motion from either end, as the motion validator uses it.
    ///
    /// The velocity of the points of the parts fixed to frame g is
    /// v + ω × (x − c) at s = 0, with c the centre of their bounding sphere
    /// (radius R), ω = Σ dq_j z_j and v = Σ dq_j z_j × (c − o_j) over the
    /// joints j before g: at most |v| + |ω|·R, where the joints' motions
    /// partly cancel (which the sum of each joint's reach does not see).
    /// Along the motion the speed changes by at most A per unit s, with
    /// A = Σ_j |dq_j|·(S_j·ρ_j + Σ_{k ≥ j} |dq_k|·ρ_k): S_j = Σ_{k<j} |dq_k|
    /// bounds how fast axis j turns, ρ_k the reach from axis k. It is the
    /// derivative of Σ dq_j z_j × r_j (r_j = x − o_j) term by term: with
    /// ω_j = Σ_{k<j} dq_k z_k the turn of frame j, ż_j = ω_j × z_j and
    /// ṙ_j = ω_j × r_j + Σ_{k≥j} dq_k z_k × r_k, and the first parts
    /// (ω_j × z_j) × r_j + z_j × (ω_j × r_j) sum to ω_j × (z_j × r_j) (Jacobi's
    /// identity), at most S_j times x's distance from axis j; the rest is at
    /// most Σ_{k≥j} |dq_k|·ρ_k. (Bounding the two parts apart, each by
    /// S_j·L_j with L_j the distance from the origin, gives twice the first
    /// term and more: 5–6% more configurations in the arm studies.) So the
    /// speed is at most |v| + |ω|·R + A everywhere on the motion. Tight for
    /// the small motions a proof bisects to (A is second order in dq), and
    /// 1.1–1.3× the true travel where [`Robot::motion_bounds_from`] is
    /// 2–3×; the validator uses the smaller of the two.
    pub fn motion_bounds_at(&self, axes: &Axes, dq: &[f64; 6]) -> [f64; 7] {
        self.motion_bounds_with(axes, dq, &self.speed_change_bounds(dq))
    }

    /// The second-order part A of [`Robot::motion_bounds_at`] relative to
    /// every frame (`out[6]` is 0): how much the speed of any point can
    /// change along the motion by `dq`, per unit of its parameter, m. It
    /// depends on |dq| only, so it is the same from either end of a
    /// motion; where it alone reaches another bound, the axes' bound cannot
    /// be the smaller.
    pub fn speed_change_bounds(&self, dq: &[f64; 6]) -> [f64; 7] {
        Self::speed_changes(dq, &self.reach, &self.reach)
    }

    /// [`Robot::motion_bounds_at`] with its second-order part `change`
    /// ([`Robot::speed_change_bounds`]`(dq)`) already computed.
    pub fn motion_bounds_with(&self, axes: &Axes, dq: &[f64; 6], change: &[f64; 7]) -> [f64; 7] {
        Self::with_speed_change(&self.first_order_bounds(axes, dq), change)
    }

    /// The first-order part of [`Robot::motion_bounds_at`]: for each frame f
    /// the largest |v| + |ω|·R at the start of the motion by `dq` over the
    /// parts' spheres that move with frame f or later, relative to frame f
    /// (before the second-order part is added and the bounds are made
    /// non-increasing; `out[6]` is 0), m per unit of the motion's
    /// parameter. It is positively homogeneous of degree one in `dq` and
    /// even: λ·`dq` gives |λ| times it, exactly when λ is ±2^k (barring
    /// under- and overflow), which is what lets a bisection's halves take
    /// half of their whole's ([`Robot::first_order_step_sensitivity`]
    /// bounds the rest).
    pub fn first_order_bounds(&self, axes: &Axes, dq: &[f64; 6]) -> [f64; 7] {
        let mut out = [0.0f64; 7];
        // Each joint's angular velocity, the same for every sphere.
        let zs: [Vec3; 6] = std::array::from_fn(|j| axes.axis[j] * dq[j]);
        for g in 1..7 {
            let Some((_, radius)) = self.spheres[g] else {
                continue;
            };
            let c = axes.center[g];
            let (mut v, mut w) = (Vec3::zeros(), Vec3::zeros());
            // Joints g−1 down to 0: after joint j the sums are those of the
            // motion relative to frame j.
            for j in (0..g).rev() {
                let z = zs[j];
                v += z.cross(&(c - axes.origin[j]));
                w += z;
                out[j] = out[j].max(v.norm() + w.norm() * radius);
            }
        }
        out
    }

    /// The motion bounds of [`Robot::motion_bounds_at`] from their
    /// first-order part `first` ([`Robot::first_order_bounds`]) and their
    /// second-order part `change` ([`Robot::speed_change_bounds`]): their
    /// sum, made non-increasing from the base out (a frame's bound covers
    /// the later frames' points too; cancelling joints can make an earlier
    /// frame's first-order sum the smaller).
    pub fn with_speed_change(first: &[f64; 7], change: &[f64; 7]) -> [f64; 7] {
        let mut out: [f64; 7] = std::array::from_fn(|f| first[f] + change[f]);
        for f in (0..6).rev() {
            out[f] = out[f].max(out[f + 1]);
        }
        out
    }

    /// How much [`Robot::first_order_bounds`] can change, in any frame, when
    /// each joint's step changes by at most `delta[j]` (rad), m: Σ_j
    /// delta_j·(ρ_j + 2·R), with ρ_j the arm's reach from joint j's axis and
    /// R the largest sphere radius. A change δ_j of joint j's step moves v
    /// by δ_j·z_j × (c − o_j), at most δ_j times the distance of the sphere's
    /// centre c from axis j, which is at most ρ_j + R (the sphere holds
    /// parts that move with joint j, each within ρ_j of its axis), and ω by
    /// δ_j, so |v| + |ω|·R by at most δ_j·(ρ_j + 2·R) for every sphere: the
    /// largest over the spheres changes by no more.
    pub fn first_order_step_sensitivity(&self, delta: &[f64; 6]) -> f64 {
        let radius = self
            .spheres
            .iter()
            .flatten()
            .fold(0.0f64, |m, &(_, r)| m.max(r));
        (0..6)
            .map(|j| delta[j] * (self.reach[j] + 2.0 * radius))
            .sum()
    }

    /// [`Robot::motion_bound_from`] relative to every frame: `out[f]` bounds
    /// how far any point of the arm that moves with frame f or a later one
    /// moves *in frame f* (0 = base … 6 = flange) along the motion, m. Frame
    /// f moves only through the joints before it, and such a point's path in
    /// frame f is its path in the world with those joints held, so `out[f]`
    /// is the bound with only joints f + 1 … 6 moving (a suffix of the same
    /// sum: `out[0]` is [`Robot::motion_bound_from`], `out[6]` is 0). The
    /// distances from the later joints' axes in `reach_here` do not depend
    /// on the earlier joints, so they hold in frame f too.
    pub fn motion_bounds_from(&self, reach_here: &[f64; 6], dq: &[f64; 6]) -> [f64; 7] {
        let mut out = [0.0; 7];
        let mut total = 0.0;
        let mut distal = 0.0;
        for j in (0..6).rev() {
            let local = (reach_here[j] + distal).min(self.reach[j]);
            total += dq[j].abs() * local;
            distal += self.reach[j] * dq[j].abs();
            out[j] = total;
        }
        out
    }
}

/// ∫₀¹ min(r, va + a·s, vb + a·(1 − s)) ds for a ≥ 0, rounded up (a relative
/// 1e-9 above the computed value, far beyond its rounding), m: how far a
/// point can travel along a motion (parameter s ∈ [0, 1]) whose speed is at
/// most `r` everywhere and, from either end, at most its first-order part
/// there (`va` at s = 0, `vb` at s = 1) plus `a` per unit of s from that
/// end. With the speed bounds of [`Robot::motion_bounds_at`] from both ends
/// of a motion (`va`, `vb` those less their second-order part A, `a` = A)
/// and the reach sums' `r` ([`Robot::motion_bounds_from`]), it bounds every
/// point's travel over the whole motion, at most the uniform
/// min(r, va + a, vb + a) and about A·3/4 below it when the two ends' first
/// orders agree. Never above the uniform bound; the uniform bound itself
/// when `a` is not positive, a first-order part is negative or an input is
/// not finite.
pub fn travel_bound(r: f64, va: f64, vb: f64, a: f64) -> f64 {
    let uniform = r.min(va + a).min(vb + a);
    let usable = a > 0.0 && va >= 0.0 && vb >= 0.0 && uniform.is_finite();
    if !usable {
        return uniform;
    }
    // ∫₀ˡ min(r, v + a·t) dt.
    let part = |v: f64, len: f64| {
        if v >= r {
            return r * len;
        }
        let tc = (r - v) / a;
        if tc >= len {
            v * len + a * len * len / 2.0
        } else {
            v * tc + a * tc * tc / 2.0 + r * (len - tc)
        }
    };
    // The two lines cross at x; left of it the one from s = 0 is lower.
    let x = ((vb - va + a) / (2.0 * a)).clamp(0.0, 1.0);
    let integral = part(va, x) + part(vb, 1.0 - x);
    (integral * (1.0 + 1e-9)).min(uniform)
}
