//! From a flyable polyline to a curve an aircraft flies: circular fillets at
//! the corners, every piece's clearance certified.
//!
//! The paper's vehicle model turns at waypoints (a heading change of at most
//! θ_max per step). A real aircraft flies circular arcs. [`fillet`] replaces
//! each corner of a validated polyline by the circular arc, in the plane of
//! the two legs, that is tangent to both legs `t = R·tan(α/2)` from the
//! corner (α the corner's 3D turn angle), and the start's heading change by
//! an arc of R_min from the start tangent to its heading, followed by a
//! straight line to a waypoint (a Dubins "CS" start). That waypoint is the
//! first one whose own fillet, at the radius its plane requires, then fits
//! in the line (usually waypoint 1; a
//! polyline that turns θ_max at once at the start, as the discrete model
//! allows, is sharper than an R_min arc, which reaches only half that chord
//! angle in one step, and is joined a few waypoints later).
//!
//! Radius. The vehicle's limits per step r_s are turn rates per metre
//! flown: yaw θ_max / r_s = 1/R_min, pitch φ_max / r_s = 1/(c·R_min). Each
//! fillet is given the smallest radius at which its plane and sweep keep
//! both ([`turn_rate_ratio`]): R_min for a level turn, more for an arc that
//! climbs or dives (a pure pull-up needs c·R_min), when its tangent length
//! fits the legs (two neighbouring fillets share a leg; where their tangents
//! do not both fit, the leg is split in proportion to their needs and the
//! radius shrinks to what fits; so does the corner where the start's arc
//! rejoins the polyline when no waypoint the arc reaches leaves room for
//! that corner's fillet in the line before it: the first it reaches is
//! joined). The discrete model allows this: a polyline
//! turning θ_max = r_s/R_min at every r_s step is a polygon whose inscribed
//! circle has radius (r_s/2)/tan(θ_max/2), about 0.9% below R_min for the
//! paper's airframe. A run of steps that each yaw θ_max and pitch φ_max at
//! once (the model's limits are a box) asks more of a planar arc, whose
//! rates are uneven along it as its plane tilts: on RRT*'s paths, which
//! clip to that corner of the box, ratios up to 1.14 (the fixed-wing Monte
//! Carlo study reports how often). Every arc's radius and turn-rate ratio are reported,
//! with the bank angle the tightest needs; the curve says whether all keep
//! within the rates ([`Curve::rates_ok`]).
//!
//! Clearance. Every line is checked by the exact segment kernels, every arc
//! by [`ObstacleSet::arc_clearance`](kinoplan_geom::ObstacleSet::arc_clearance)
//! (exact for spheres and the walls, a certified lower bound within
//! [`CurveSettings::tolerance`] for other shapes). A fillet whose arc would
//! come closer than the safety radius is not made: the polyline corner is
//! kept, and the corner says why. Pitch on an arc lies between its legs'
//! pitches up to a small overshoot, computed exactly and checked against the
//! climb bound (the vertical turn of a corner, ≤ φ_max by validation, is
//! spread over the arc).

use kinoplan_geom::arc::max_sinusoid;
use kinoplan_geom::{Arc3, ObstacleId, Vec3, unit};

use crate::scenario::Scenario;
use crate::vehicle::GRAVITY;

/// Settings of [`fillet`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveSettings {
    /// Largest amount, m, by which an arc's reported clearance to a box,
    /// cylinder or capsule may be below the exact value (spheres and walls
    /// are exact).
    pub tolerance: f64,
}

impl Default for CurveSettings {
    fn default() -> Self {
        Self { tolerance: 1e-4 }
    }
}

/// One piece of a [`Curve`], in order of flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Piece {
    /// A straight line.
    Line {
        /// First point, m.
        from: Vec3,
        /// Last point, m.
        to: Vec3,
        /// Exact minimum clearance (signed distance to the nearest obstacle
        /// or wall), m.
        clearance: f64,
    },
    /// A circular arc replacing the corner at waypoint `corner` (0: the
    /// start's heading change).
    Arc {
        /// The waypoint whose corner it replaces.
        corner: usize,
        /// The arc.
        arc: Arc3,
        /// Certified minimum clearance, m.
        clearance: f64,
    },
}

/// Why a corner was left as a polyline corner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kept {
    /// The fillet's arc (or, at the start, the arc or line to the first
    /// waypoint it reaches) would come closer than the safety radius to
    /// this obstacle.
    Clearance {
        /// The arc's (or line's) certified clearance, m.
        clearance: f64,
        /// What it was measured to.
        obstacle: Option<ObstacleId>,
    },
    /// The fillet's arc would climb or dive beyond the climb bound.
    Climb {
        /// Its largest |pitch|, radians.
        pitch: f64,
    },
    /// At the start: every waypoint lies within R_min of the start turn's
    /// centre, so no arc from the start's heading reaches a line to one.
    InsideTurn,
}

/// One corner of the polyline (the start and every interior waypoint).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corner {
    /// Waypoint index.
    pub index: usize,
    /// 3D angle between the incoming and outgoing directions, radians.
    pub turn: f64,
    /// Distance from the corner to each tangent point, m: the waypoint
    /// acceptance radius at which an autopilot that starts this turn on
    /// arrival flies the fillet (0 at the start and where no arc is made).
    pub tangent_length: f64,
    /// The fillet's radius, m, when an arc was made.
    pub radius: Option<f64>,
    /// Its [`turn_rate_ratio`] (≤ 1: within the vehicle's turn rates).
    pub turn_rate_ratio: Option<f64>,
    /// Why no arc was made, when the turn is not zero and none was.
    pub kept: Option<Kept>,
    /// The start's turn passes this waypoint by: its arc and line reach a
    /// later one (no fillet, not a kept corner).
    pub passed_by_start: bool,
}

/// A curve through a polyline's corners.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Lines and arcs from the start to the destination.
    pub pieces: Vec<Piece>,
    /// Every corner, by waypoint.
    pub corners: Vec<Corner>,
    /// Total length, m.
    pub length: f64,
    /// Smallest arc radius, m (∞ without arcs).
    pub min_radius: f64,
    /// The vehicle's minimum turn radius R_min, m.
    pub r_min: f64,
    /// Bank angle needed on the tightest arc at the vehicle's speed,
    /// radians (0 without arcs).
    pub max_bank: f64,
    /// Certified minimum clearance over every piece, m.
    pub min_clearance: f64,
    /// Largest |pitch| on the curve, radians.
    pub max_pitch: f64,
    /// The settings used.
    pub settings: CurveSettings,
}

impl Curve {
    /// Are all arcs at least R_min in radius (to 1e-9 m)?
    pub fn radius_ok(&self) -> bool {
        self.min_radius >= self.r_min - 1e-9
    }

    /// Per waypoint of the `n`-waypoint polyline, its acceptance radius: the
    /// tangent length of its fillet, 0 at the start, the destination and
    /// where no fillet was made.
    pub fn acceptance_radii(&self, n: usize) -> Vec<f64> {
        let mut out = vec![0.0; n];
        for c in &self.corners {
            if c.index > 0 && c.index + 1 < n {
                out[c.index] = c.tangent_length;
            }
        }
        out
    }

    /// The largest [`turn_rate_ratio`] of the arcs (0 without arcs).
    pub fn max_turn_rate_ratio(&self) -> f64 {
        self.corners
            .iter()
            .filter_map(|c| c.turn_rate_ratio)
            .fold(0.0, f64::max)
    }

    /// Does every arc keep within the vehicle's yaw and pitch rates (to
    /// [`RATE_TOLERANCE`])? Where two fillets' tangents do not both fit a
    /// leg, the radius shrinks below what the rates require and this is
    /// false.
    pub fn rates_ok(&self) -> bool {
        self.beyond_rates().next().is_none()
    }

    /// The corners whose arcs need more than the turn rates (a turn-rate
    /// ratio above 1 + [`RATE_TOLERANCE`]).
    pub fn beyond_rates(&self) -> impl Iterator<Item = &Corner> {
        self.corners
            .iter()
            .filter(|c| c.turn_rate_ratio.is_some_and(|x| x > 1.0 + RATE_TOLERANCE))
    }

    /// Indices of the corners left as polyline corners.
    pub fn kept(&self) -> impl Iterator<Item = &Corner> {
        self.corners.iter().filter(|c| c.kept.is_some())
    }

    /// Points along the curve no more than `spacing` m apart (every piece's
    /// ends included), for exports that take points.
    pub fn sample(&self, spacing: f64) -> Vec<Vec3> {
        self.sample_indexed(spacing)
            .into_iter()
            .map(|(p, _)| p)
            .collect()
    }

    /// As [`Self::sample`], each point with the index of the piece it
    /// starts (the last point: the last piece's).
    pub fn sample_indexed(&self, spacing: f64) -> Vec<(Vec3, usize)> {
        let mut out: Vec<(Vec3, usize)> = Vec::new();
        for (i, p) in self.pieces.iter().enumerate() {
            let len = p.length();
            let n = ((len / spacing).ceil() as usize).clamp(1, 1 << 24);
            let first = usize::from(!out.is_empty());
            for k in first..=n {
                out.push((p.at(k as f64 / n as f64), i));
            }
        }
        out
    }
}

impl Piece {
    /// Length, m.
    pub fn length(&self) -> f64 {
        match self {
            Piece::Line { from, to, .. } => (to - from).norm(),
            Piece::Arc { arc, .. } => arc.length(),
        }
    }

    /// The point a fraction `f ∈ [0, 1]` of the way along.
    pub fn at(&self, f: f64) -> Vec3 {
        match self {
            Piece::Line { from, to, .. } => from + (to - from) * f,
            Piece::Arc { arc, .. } => arc.point(arc.sweep * f),
        }
    }

    /// Its certified clearance, m.
    pub fn clearance(&self) -> f64 {
        match self {
            Piece::Line { clearance, .. } | Piece::Arc { clearance, .. } => *clearance,
        }
    }
}

/// The angle between unit vectors, radians, accurate for small angles too
/// (`acos` of the dot product loses half the digits there).
fn angle(a: &Vec3, b: &Vec3) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// |pitch| bound of direction `d` (unit), radians.
fn pitch_of(d: &Vec3) -> f64 {
    d.z.clamp(-1.0, 1.0).asin().abs()
}

/// The arc at the corner `p` from direction `din` into `dout` (both unit, not
/// parallel) with tangent length `t`.
fn corner_arc(p: &Vec3, din: &Vec3, dout: &Vec3, turn: f64, t: f64) -> Option<Arc3> {
    let m = unit(&(dout - din * dout.dot(din)))?;
    let radius = t / (turn / 2.0).tan();
    let t1 = p - din * t;
    Some(Arc3 {
        center: t1 + m * radius,
        radius,
        u: -m,
        v: *din,
        sweep: turn,
    })
}

/// The largest |pitch| along `arc`, exactly.
fn arc_max_pitch(arc: &Arc3) -> f64 {
    // Tangent z: v_z cos s − u_z sin s.
    let up = max_sinusoid(arc.v.z, -arc.u.z, arc.sweep);
    let down = max_sinusoid(-arc.v.z, arc.u.z, arc.sweep);
    up.max(down).clamp(-1.0, 1.0).asin().abs()
}

/// The turn rates along `arc` against the vehicle's, as one ratio (≤ 1:
/// within both): the larger of the yaw rate over 1/R_min and the pitch rate
/// over 1/(c·R_min), per metre flown, each the largest along the arc,
/// exactly.
///
/// With the tangent t = (cos θ cos ψ, cos θ sin ψ, sin θ) and s the arc's
/// angle, z(s) = sin θ = v_z cos s − u_z sin s and its derivative
/// w(s) = −(u_z cos s + v_z sin s) satisfy z² + w² = ρ² = u_z² + v_z²
/// = 1 − n_z² (n = u × v, the plane's normal). |dt/dl| = 1/R splits into
/// θ' = w / (R cos θ) and ψ' cos θ, so
///
/// * R ψ' = |n_z| / cos² θ = |n_z| / (1 − z²), largest where |z| is, at the
///   arc's steepest point;
/// * R θ' = |w| / cos θ = √((ρ² − z²) / (1 − z²)), which falls as z² grows
///   (ρ ≤ 1), so largest where |z| is smallest (0 where the arc levels).
///
/// Both extremes of the sinusoid z over the sweep are exact
/// ([`max_sinusoid`]), so is the ratio; it scales as 1/R. A level arc has
/// ratio R_min/R, a pull-up in a vertical plane c·R_min/R. The discrete
/// model's limits per step r_s are the same rates: θ_max / r_s = 1/R_min,
/// φ_max / r_s = 1/(c·R_min).
pub fn turn_rate_ratio(arc: &Arc3, v: &crate::Vehicle) -> f64 {
    let (a, b) = (arc.v.z, -arc.u.z);
    let z_hi = max_sinusoid(a, b, arc.sweep).clamp(-1.0, 1.0);
    let z_lo = (-max_sinusoid(-a, -b, arc.sweep)).clamp(-1.0, 1.0);
    let steepest = z_hi.abs().max(z_lo.abs());
    let flattest = if z_lo > 0.0 {
        z_lo
    } else if z_hi < 0.0 {
        -z_hi
    } else {
        0.0
    };
    let n_z = (arc.u.x * arc.v.y - arc.u.y * arc.v.x).abs();
    let rho2 = (a * a + b * b).min(1.0);
    let r_min = v.min_turn_radius;
    let (cos2_steep, cos2_flat) = (1.0 - steepest * steepest, 1.0 - flattest * flattest);
    if cos2_steep <= 0.0 || cos2_flat <= 0.0 {
        // A vertical tangent: the heading's yaw is undefined there.
        return f64::INFINITY;
    }
    let yaw = r_min * n_z / (arc.radius * cos2_steep);
    let pitch = v.vertical_turn_divisor
        * r_min
        * ((rho2 - flattest * flattest).max(0.0) / cos2_flat).sqrt()
        / arc.radius;
    yaw.max(pitch)
}

/// The smallest radius at which an arc in `arc`'s plane with its sweep
/// keeps within the turn rates (the ratio scales as 1/R).
fn required_radius(arc: &Arc3, v: &crate::Vehicle) -> f64 {
    arc.radius * turn_rate_ratio(arc, v)
}

/// The tangent length the fillet of the corner at `p` (from unit direction
/// `din` into `dout`, turning `turn` radians) needs at the radius its plane
/// requires: R_min for a level turn, more where the arc climbs or dives (the
/// pitch rate is c times tighter).
fn tangent_need(p: &Vec3, din: &Vec3, dout: &Vec3, turn: f64, v: &crate::Vehicle) -> f64 {
    let r_min = v.min_turn_radius;
    let half = (turn / 2.0).tan();
    match corner_arc(p, din, dout, turn, half) {
        Some(unit_arc) if turn > STRAIGHT => required_radius(&unit_arc, v).max(r_min) * half,
        _ => r_min * half,
    }
}

/// How far above 1 a turn-rate ratio may be and still count as within the
/// rates ([`Curve::rates_ok`]): the start's arc is found to 1e-9 of its
/// radius by fixed point.
pub const RATE_TOLERANCE: f64 = 1e-9;

/// Below this turn angle (radians) a corner needs no fillet.
const STRAIGHT: f64 = 1e-9;

/// The curve of the flyable polyline `waypoints` (start to destination) in
/// `scenario`. The polyline is not re-validated here; pass only paths the
/// validator accepted.
pub fn fillet(scenario: &Scenario, waypoints: &[Vec3], settings: &CurveSettings) -> Curve {
    let v = &scenario.vehicle;
    let r_min = v.min_turn_radius;
    let safety = v.safety_radius;
    let obstacles = scenario.obstacles();
    let n = waypoints.len();
    let mut corners = Vec::with_capacity(n.saturating_sub(1));
    let mut pieces = Vec::new();
    let mut min_clearance = f64::INFINITY;
    let mut max_pitch = 0.0f64;

    // The start: an arc of R_min from the start's heading, then a line to
    // the first waypoint outside its turning circle (waypoint 1 unless the
    // polyline turns at the start more sharply than an R_min arc can: the
    // discrete model turns θ_max at once, an arc reaches half that chord
    // angle over one step). The corners it passes are reported as such.
    let p0 = waypoints[0];
    let h0 = scenario.start_heading;
    let d0 = unit(&(waypoints[1] - p0)).unwrap_or(h0);
    let turn0 = angle(&h0, &d0);
    let mut anchor = p0;
    let mut first = 1;
    let mut start = Corner {
        index: 0,
        turn: turn0,
        tangent_length: 0.0,
        radius: None,
        turn_rate_ratio: None,
        kept: None,
        passed_by_start: false,
    };
    if turn0 > STRAIGHT {
        // Candidates in order: the first waypoint whose rejoining corner
        // also fits its fillet in the line before it, at the radius the
        // corner's plane requires (more than R_min where it climbs or
        // dives: held to R_min, a climbing corner was joined with room for
        // half its radius, 1.92 times the rates); failing that, the
        // first one reachable at all. When none is, the reason is the first
        // reachable one's (the start's own line; the later candidates skip
        // more of the polyline).
        let mut why = Kept::InsideTurn;
        let mut fallback: Option<(usize, Arc3, f64)> = None;
        let mut chosen: Option<(usize, Arc3, f64)> = None;
        for k in 1..n {
            let dk = unit(&(waypoints[k] - p0)).unwrap_or(h0);
            // The radius that keeps the arc's turn rates within the
            // vehicle's (R_min for a level turn), found by fixed point: the
            // sweep depends on it.
            let mut radius = r_min;
            let mut arc = None;
            for _ in 0..16 {
                arc = start_arc(&p0, &h0, &dk, &waypoints[k], radius);
                let Some(a) = &arc else { break };
                let want = required_radius(a, v).max(r_min);
                if (want - radius).abs() <= 1e-9 * radius {
                    break;
                }
                radius = want;
            }
            let Some(arc) = arc else {
                continue;
            };
            let c_arc = obstacles.arc_clearance(&arc, settings.tolerance);
            let q = arc.end();
            let c_line = obstacles.segment_clearance(&q, &waypoints[k]);
            let worst = if c_arc.distance <= c_line.distance {
                c_arc
            } else {
                c_line
            };
            let pitch = arc_max_pitch(&arc);
            if worst.distance < safety {
                if why == Kept::InsideTurn {
                    why = Kept::Clearance {
                        clearance: worst.distance,
                        obstacle: worst.obstacle,
                    };
                }
                continue;
            }
            if !v.pitch_is_admissible(pitch) {
                if why == Kept::InsideTurn {
                    why = Kept::Climb { pitch };
                }
                continue;
            }
            let fits = k + 1 == n || {
                let d_in = unit(&(waypoints[k] - q)).unwrap_or(dk);
                let d_out = unit(&(waypoints[k + 1] - waypoints[k])).unwrap_or(dk);
                let turn = angle(&d_in, &d_out);
                tangent_need(&waypoints[k], &d_in, &d_out, turn, v) <= (waypoints[k] - q).norm()
            };
            if fits {
                chosen = Some((k, arc, c_arc.distance));
                break;
            }
            if fallback.is_none() {
                fallback = Some((k, arc, c_arc.distance));
            }
        }
        if let Some((k, arc, clearance)) = chosen.or(fallback) {
            start.radius = Some(arc.radius);
            start.turn_rate_ratio = Some(turn_rate_ratio(&arc, v));
            max_pitch = max_pitch.max(arc_max_pitch(&arc));
            min_clearance = min_clearance.min(clearance);
            pieces.push(Piece::Arc {
                corner: 0,
                arc,
                clearance,
            });
            anchor = arc.end();
            first = k;
        } else {
            start.kept = Some(why);
        }
    }
    corners.push(start);
    for i in 1..first {
        let d_in = unit(&(waypoints[i] - waypoints[i - 1])).unwrap_or(h0);
        let d_out = unit(&(waypoints[i + 1] - waypoints[i])).unwrap_or(h0);
        corners.push(Corner {
            index: i,
            turn: angle(&d_in, &d_out),
            tangent_length: 0.0,
            radius: None,
            turn_rate_ratio: None,
            kept: None,
            passed_by_start: true,
        });
    }

    // Interior corners of the rest, `pts` (the start line's first point,
    // then waypoints `first..`): the directions in and out, and the tangent
    // length each needs at R_min.
    let pts: Vec<Vec3> = std::iter::once(anchor)
        .chain(waypoints[first..].iter().copied())
        .collect();
    let index = |j: usize| if j == 0 { 0 } else { first + j - 1 };
    let n = pts.len();
    let mut dirs = Vec::with_capacity(n);
    let mut legs = Vec::with_capacity(n);
    for w in pts.windows(2) {
        let d = w[1] - w[0];
        legs.push(d.norm());
        dirs.push(unit(&d).unwrap_or(d0));
    }
    let turns: Vec<f64> = (1..n.saturating_sub(1))
        .map(|i| angle(&dirs[i - 1], &dirs[i]))
        .collect();
    // Each corner's tangent need at the radius its plane requires (R_min,
    // more where the arc climbs or dives: the pitch rate is c times tighter).
    let need: Vec<f64> = (1..n.saturating_sub(1))
        .map(|i| tangent_need(&pts[i], &dirs[i - 1], &dirs[i], turns[i - 1], v))
        .collect();
    // Share of leg `j` (from corner j to corner j + 1 of `pts`) given to
    // corner `i`; the first leg's start and the destination take none.
    let share = |i: usize, j: usize| -> f64 {
        let l = legs[j];
        let left = if j >= 1 { need[j - 1] } else { 0.0 };
        let right = if j + 1 < n - 1 { need[j] } else { 0.0 };
        let mine = if i == j { left } else { right };
        if left + right <= l {
            mine
        } else {
            l * mine / (left + right)
        }
    };
    let mut cursor = anchor;
    for i in 1..n.saturating_sub(1) {
        let turn = turns[i - 1];
        let mut corner = Corner {
            index: index(i),
            turn,
            tangent_length: 0.0,
            radius: None,
            turn_rate_ratio: None,
            kept: None,
            passed_by_start: false,
        };
        if turn > STRAIGHT {
            let t = need[i - 1].min(share(i, i - 1)).min(share(i, i));
            let arc = corner_arc(&pts[i], &dirs[i - 1], &dirs[i], turn, t);
            if let Some(arc) = arc {
                let c = obstacles.arc_clearance(&arc, settings.tolerance);
                let pitch = arc_max_pitch(&arc);
                if c.distance < safety {
                    corner.kept = Some(Kept::Clearance {
                        clearance: c.distance,
                        obstacle: c.obstacle,
                    });
                } else if !v.pitch_is_admissible(pitch) {
                    corner.kept = Some(Kept::Climb { pitch });
                } else {
                    let t1 = arc.start();
                    push_line(&mut pieces, obstacles, &cursor, &t1, &mut min_clearance);
                    corner.tangent_length = t;
                    corner.radius = Some(arc.radius);
                    corner.turn_rate_ratio = Some(turn_rate_ratio(&arc, v));
                    max_pitch = max_pitch.max(pitch);
                    min_clearance = min_clearance.min(c.distance);
                    pieces.push(Piece::Arc {
                        corner: index(i),
                        arc,
                        clearance: c.distance,
                    });
                    cursor = arc.end();
                }
            }
        }
        if corner.radius.is_none() {
            push_line(&mut pieces, obstacles, &cursor, &pts[i], &mut min_clearance);
            cursor = pts[i];
        }
        corners.push(corner);
    }
    push_line(
        &mut pieces,
        obstacles,
        &cursor,
        &pts[n - 1],
        &mut min_clearance,
    );
    for p in &pieces {
        if let Piece::Line { from, to, .. } = p
            && let Some(d) = unit(&(to - from))
        {
            max_pitch = max_pitch.max(pitch_of(&d));
        }
    }
    let length = pieces.iter().map(Piece::length).sum();
    let min_radius = corners
        .iter()
        .filter_map(|c| c.radius)
        .fold(f64::INFINITY, f64::min);
    let max_bank = if min_radius.is_finite() {
        (v.speed * v.speed / (GRAVITY * min_radius)).atan()
    } else {
        0.0
    };
    Curve {
        pieces,
        corners,
        length,
        min_radius,
        r_min,
        max_bank,
        min_clearance,
        max_pitch,
        settings: *settings,
    }
}

fn push_line(
    pieces: &mut Vec<Piece>,
    obstacles: &kinoplan_geom::ObstacleSet,
    from: &Vec3,
    to: &Vec3,
    min_clearance: &mut f64,
) {
    // The legs between two fillets that meet (a run of maximal turns) are
    // left as rounding residue, nanometres long: no line.
    if (to - from).norm() <= 1e-6 {
        return;
    }
    let c = obstacles.segment_clearance(from, to).distance;
    *min_clearance = min_clearance.min(c);
    // A straight run through corners with no turn is one line.
    if let Some(Piece::Line {
        from: f,
        to: t,
        clearance,
    }) = pieces.last_mut()
        && (*t - from).norm() <= 1e-12
        && let (Some(a), Some(b)) = (unit(&(*t - *f)), unit(&(to - from)))
        && angle(&a, &b) <= STRAIGHT
    {
        *t = *to;
        *clearance = clearance.min(c);
        return;
    }
    pieces.push(Piece::Line {
        from: *from,
        to: *to,
        clearance: c,
    });
}

/// The start's arc: from `p0` tangent to `h0`, radius `r`, in the plane of
/// `h0` and `d0`, turning until its tangent points at `p1`; `None` when `p1`
/// lies within the turning circle.
fn start_arc(p0: &Vec3, h0: &Vec3, d0: &Vec3, p1: &Vec3, r: f64) -> Option<Arc3> {
    let m = unit(&(d0 - h0 * d0.dot(h0)))?;
    let center = p0 + m * r;
    let u = -m;
    let w = p1 - center;
    let (a, b) = (w.dot(&u), w.dot(h0));
    let rho = a.hypot(b);
    if rho <= r {
        return None;
    }
    // The tangent point q(s) satisfies (p1 − q)·(q − c) = 0, i.e.
    // a cos s + b sin s = r; the root where the tangent faces p1.
    let sweep = (b.atan2(a) - (r / rho).acos()).rem_euclid(std::f64::consts::TAU);
    Some(Arc3 {
        center,
        radius: r,
        u,
        v: *h0,
        sweep,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validate;

    fn scenario(shapes: &str, goal: [f64; 3], heading: [f64; 3]) -> Scenario {
        Scenario::from_toml_str(
            "t.toml",
            &format!(
                r#"
                name = "t"
                [workspace]
                min = [0.0, 0.0, 0.0]
                max = [1000.0, 1000.0, 200.0]
                [vehicle]
                speed = 15.0
                sample_time = 1.0
                min_turn_radius = 45.0
                vertical_turn_divisor = 3.0
                safety_radius = 10.0
                [start]
                position = [100.0, 100.0, 100.0]
                heading = {heading:?}
                [goal]
                position = {goal:?}
                {shapes}
                "#
            ),
        )
        .unwrap()
    }

    /// `s` with its destination at `goal`.
    fn with_goal(s: &Scenario, goal: Vec3) -> Scenario {
        Scenario::from_parts(
            "t",
            s.workspace,
            s.vehicle,
            s.start,
            s.start_heading,
            goal,
            Vec::new(),
        )
        .unwrap()
    }

    /// `n` level steps of r_s = 15 m from `s`'s start along +x, turning
    /// `turn(k)` rad of yaw before step k; and `s` ending where they end.
    fn steps(s: &Scenario, n: usize, turn: impl Fn(usize) -> f64) -> (Scenario, Vec<Vec3>) {
        let mut path = vec![s.start];
        let (mut p, mut yaw) = (s.start, 0.0f64);
        for k in 0..n {
            yaw += turn(k);
            p += 15.0 * Vec3::new(yaw.cos(), yaw.sin(), 0.0);
            path.push(p);
        }
        (with_goal(s, p), path)
    }

    /// G1: every piece starts where the last ended, in its direction.
    fn assert_g1(c: &Curve, s: &Scenario) {
        let mut at = s.start;
        let mut dir = None::<Vec3>;
        for p in &c.pieces {
            let (a, b, d_in, d_out) = match *p {
                Piece::Line { from, to, .. } => {
                    let d = (to - from).normalize();
                    (from, to, d, d)
                }
                Piece::Arc { arc, .. } => (
                    arc.start(),
                    arc.end(),
                    arc.tangent(0.0),
                    arc.tangent(arc.sweep),
                ),
            };
            assert!((a - at).norm() < 1e-6, "gap {} at {a:?}", (a - at).norm());
            if let Some(d) = dir {
                assert!((d - d_in).norm() < 1e-9, "kink {d:?} → {d_in:?}");
            } else if c.corners[0].kept.is_none() {
                assert!((d_in - s.start_heading).norm() < 1e-9);
            }
            at = b;
            dir = Some(d_out);
        }
        assert!((at - s.goal).norm() < 1e-9);
    }

    #[test]
    fn a_square_corner_gets_an_r_min_quarter_circle() {
        let s = scenario("", [400.0, 400.0, 100.0], [1.0, 0.0, 0.0]);
        let path = [s.start, Vec3::new(400.0, 100.0, 100.0), s.goal];
        let c = fillet(&s, &path, &CurveSettings::default());
        assert_g1(&c, &s);
        assert_eq!(c.pieces.len(), 3);
        assert_eq!(c.corners[1].radius, Some(45.0));
        assert!((c.corners[1].tangent_length - 45.0).abs() < 1e-12);
        let quarter = 45.0 * std::f64::consts::FRAC_PI_2;
        assert!((c.length - (600.0 - 90.0 + quarter)).abs() < 1e-9);
        assert!(c.radius_ok());
        assert!((c.max_bank - (225.0f64 / (GRAVITY * 45.0)).atan()).abs() < 1e-12);
    }

    #[test]
    fn a_pull_up_needs_c_times_r_min() {
        // Level, then climbing at φ_max: a pure pitch corner.
        let s = scenario("", [400.0, 100.0, 100.0], [1.0, 0.0, 0.0]);
        let phi = s.vehicle.phi_max();
        let corner = Vec3::new(250.0, 100.0, 100.0);
        let goal = corner + Vec3::new(phi.cos(), 0.0, phi.sin()) * 150.0;
        let s = with_goal(&s, goal);
        let path = [s.start, corner, goal];
        assert!(validate(&s, &path).flyable());
        let c = fillet(&s, &path, &CurveSettings::default());
        assert_g1(&c, &s);
        // In a vertical plane the pitch turns at exactly 1/R per metre.
        let want = s.vehicle.vertical_turn_divisor * 45.0;
        let r = c.corners[1].radius.unwrap();
        assert!((r - want).abs() < 1e-9, "{r} vs {want}");
        assert!((c.max_turn_rate_ratio() - 1.0).abs() < 1e-9);
        assert!(c.rates_ok());
    }

    #[test]
    fn the_start_turn_is_an_arc_then_a_line() {
        let s = scenario("", [400.0, 160.0, 100.0], [1.0, 0.0, 0.0]);
        // The first segment turns 11.3° from the start's heading.
        let path = [s.start, s.goal];
        assert!(validate(&s, &path).flyable());
        let c = fillet(&s, &path, &CurveSettings::default());
        assert_g1(&c, &s);
        assert!(matches!(c.pieces[0], Piece::Arc { corner: 0, .. }));
        assert_eq!(c.pieces.len(), 2);
    }

    #[test]
    fn a_sharp_first_step_is_passed_by_the_start_turn() {
        // The discrete model turns θ_max at the start at once; an R_min arc
        // reaches only half that chord angle in one step, so the start's
        // turn joins waypoint 2.
        let s = scenario("", [400.0, 400.0, 100.0], [1.0, 0.0, 0.0]);
        let theta = s.vehicle.theta_max();
        let (s, path) = steps(&s, 20, |k| if k == 0 { theta } else { 0.0 });
        assert!(validate(&s, &path).flyable());
        let c = fillet(&s, &path, &CurveSettings::default());
        assert_g1(&c, &s);
        assert!(c.corners[1].passed_by_start);
        assert_eq!(c.kept().count(), 0);
        // The start's arc, its line, a small fillet onto the polyline's line,
        // and the rest of it.
        assert!(c.pieces.len() <= 4, "{:?}", c.pieces);
        assert!(c.radius_ok(), "{:?}", c.corners);
    }

    #[test]
    fn max_turn_arcs_shrink_the_radius_and_say_so() {
        let s = scenario("", [400.0, 400.0, 100.0], [1.0, 0.0, 0.0]);
        let theta = s.vehicle.theta_max();
        let (s, path) = steps(&s, 12, |k| if k > 0 && k < 6 { theta } else { 0.0 });
        assert!(validate(&s, &path).flyable());
        let c = fillet(&s, &path, &CurveSettings::default());
        assert_g1(&c, &s);
        // Inside the run, the inscribed radius (r_s/2)/tan(θ_max/2).
        let inscribed = 7.5 / (theta / 2.0).tan();
        assert!((c.min_radius - inscribed).abs() < 1e-9, "{}", c.min_radius);
        assert!(!c.radius_ok());
        assert!(c.min_radius > 0.99 * 45.0);
    }

    #[test]
    fn a_fillet_into_an_obstacle_keeps_the_corner() {
        // A 19° corner, and a sphere on its inner bisector 20 m from it: the
        // polyline clears it by 20·cos 9.5° − 9.5 = 10.23 m, the fillet
        // (0.63 m inside the corner) by 9.87 m, less than the 10 m required.
        let corner = Vec3::new(400.0, 100.0, 100.0);
        let (din, dout) = (
            Vec3::x(),
            Vec3::new(19f64.to_radians().cos(), 19f64.to_radians().sin(), 0.0),
        );
        let centre = corner + (dout - din).normalize() * 20.0;
        let sphere = format!(
            "[[obstacles]]\nkind = \"sphere\"\ncenter = [{}, {}, {}]\nradius = 9.5\n",
            centre.x, centre.y, centre.z
        );
        let goal = corner + dout * 300.0;
        let s = scenario(&sphere, [goal.x, goal.y, goal.z], [1.0, 0.0, 0.0]);
        let path = [s.start, corner, s.goal];
        assert!(validate(&s, &path).flyable());
        let c = fillet(&s, &path, &CurveSettings::default());
        assert_g1_or_corner(&c);
        let kept: Vec<_> = c.kept().collect();
        assert_eq!(kept.len(), 1);
        assert_eq!(kept[0].index, 1);
        assert!(matches!(
            kept[0].kept,
            Some(Kept::Clearance {
                obstacle: Some(ObstacleId::Shape(0)),
                ..
            })
        ));
        assert!(c.min_clearance >= 10.0);
    }

    fn assert_g1_or_corner(c: &Curve) {
        for w in c.pieces.windows(2) {
            let end = match w[0] {
                Piece::Line { to, .. } => to,
                Piece::Arc { arc, .. } => arc.end(),
            };
            let start = match w[1] {
                Piece::Line { from, .. } => from,
                Piece::Arc { arc, .. } => arc.start(),
            };
            assert!((end - start).norm() < 1e-6);
        }
    }

    #[test]
    fn samples_are_on_the_curve_and_spaced() {
        let s = scenario("", [400.0, 400.0, 100.0], [1.0, 0.0, 0.0]);
        let path = [s.start, Vec3::new(400.0, 100.0, 100.0), s.goal];
        let c = fillet(&s, &path, &CurveSettings::default());
        let pts = c.sample(5.0);
        assert!((pts[0] - s.start).norm() < 1e-12);
        assert!((pts[pts.len() - 1] - s.goal).norm() < 1e-9);
        for w in pts.windows(2) {
            assert!((w[1] - w[0]).norm() <= 5.0 + 1e-9);
        }
    }
}
