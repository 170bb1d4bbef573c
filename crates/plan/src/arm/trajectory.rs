//! Time scaling: a cubic polynomial per motion, zero velocity at every
//! waypoint, under joint speed limits and a tool (TCP) speed limit.
//!
//! Along a straight joint-space motion q(t) = a + s(t)·(b − a) with
//! s = 3τ² − 2τ³, τ = t/T, the path speed ds/dt peaks at 1.5/T (τ = ½). So
//! joint j peaks at 1.5·|b_j − a_j|/T and the TCP at 1.5·max_s|dp/ds|/T;
//! T is the smallest duration keeping both within their limits. max_s|dp/ds|
//! is bounded, not sampled ([`peak_tcp_speed`]): over a piece of s of length
//! h the TCP's mean velocity is its chord / h, and the velocity differs from
//! that mean by at most A·h/2 anywhere on the piece (A bounds |dv/ds| along
//! the motion), so the TCP never exceeds its limit; pieces are halved until
//! the bound is within 1 % of the largest mean speed. The study's
//! trajectory is home → target, a dwell for the cut, then the same path back.

use kinoplan_ur5::Joints;

use crate::arm::{ArmSpace, lerp};

/// Durations of a timed path.
#[derive(Debug, Clone, PartialEq)]
pub struct Timing {
    /// Duration of each motion, s (home → target).
    pub segments: Vec<f64>,
    /// Home → target, s.
    pub out: f64,
    /// Dwell at the target, s.
    pub dwell: f64,
    /// Out, dwell and back, s.
    pub total: f64,
}

/// The smallest duration of the cubic motion `a → b` (rad) within the
/// robot's joint speed limits and its tool speed limit, s: what
/// [`time_path`] and [`time_with_stops`] give each motion, and so the
/// least time a trajectory may spend on it.
pub fn segment_time(space: &ArmSpace, a: &Joints, b: &Joints) -> f64 {
    let r = space.robot;
    let joint = (0..6)
        .map(|j| 1.5 * (b[j] - a[j]).abs() / r.max_velocity[j])
        .fold(0.0, f64::max);
    let tool = 1.5 * peak_tcp_speed(space, a, b) / r.max_tcp_speed;
    joint.max(tool)
}

/// Pieces of s the TCP's speed bound starts from.
pub const SPEED_PIECES: usize = 8;

/// A piece is split further while its bound exceeds the largest mean speed
/// found by more than this fraction.
pub const SPEED_TOLERANCE: f64 = 1e-2;

/// A piece is also left when its bound exceeds the largest mean speed by
/// at most this, m per unit of s (a nanometre over the whole motion): where
/// the TCP hardly moves (a turn of the last joint about an axis through it)
/// the relative test alone would split pieces down to rounding noise.
pub const SPEED_ABSOLUTE: f64 = 1e-9;

/// Halvings of a starting piece at most.
pub const SPEED_DEPTH: u32 = 13;

/// An upper bound on max_s |dp/ds| along the motion `a → b` (p the TCP, s ∈
/// [0, 1]), m per unit s: over a piece of length h whose chord is c, the
/// speed is at most |c|/h + A·h/2 ([`Robot::tcp_speed_change_bound_at`] A; the
/// mean velocity over the piece is c/h, and v(s) differs from it by at
/// most A times the mean distance of s from the piece's points). The
/// [`SPEED_PIECES`] pieces are halved (to [`SPEED_DEPTH`] levels) while a
/// piece's bound exceeds the largest mean speed |c|/h found, a lower bound
/// on the peak, by more than [`SPEED_TOLERANCE`] of it and
/// [`SPEED_ABSOLUTE`]; the result is the largest bound of the final pieces,
/// so within those tolerances of the true peak unless the depth runs out. The bound of `b → a` is the bound of `a → b`.
///
/// [`Robot::tcp_speed_change_bound_at`]: kinoplan_ur5::Robot::tcp_speed_change_bound_at
pub fn peak_tcp_speed(space: &ArmSpace, a: &Joints, b: &Joints) -> f64 {
    peak_tcp_speed_counted(space, a, b).0
}

/// [`peak_tcp_speed`] and how many TCP positions it computed.
fn peak_tcp_speed_counted(space: &ArmSpace, a: &Joints, b: &Joints) -> (f64, usize) {
    // The same pieces both ways, so that a motion and its reverse (the way
    // back) have the same bound, to the bit.
    let reversed = a
        .iter()
        .zip(b)
        .map(|(x, y)| x.total_cmp(y))
        .find(|o| o.is_ne())
        .is_some_and(|o| o.is_gt());
    let (a, b) = if reversed { (b, a) } else { (a, b) };
    let dq: Joints = std::array::from_fn(|j| b[j] - a[j]);
    // The bound from either end's geometry (A depends on |dq| only, so the
    // motion back has the same).
    let r = space.robot;
    let change = r
        .tcp_speed_change_bound_at(&r.dh.frames(a), &dq)
        .min(r.tcp_speed_change_bound_at(&r.dh.frames(b), &dq));
    let evaluations = std::cell::Cell::new(0);
    let at = |s: f64| {
        evaluations.set(evaluations.get() + 1);
        space.tcp(&lerp(a, b, s))
    };
    let h0 = 1.0 / SPEED_PIECES as f64;
    // Pieces to decide: (start, end, TCP at both, depth).
    let mut open = Vec::with_capacity(SPEED_PIECES);
    let mut mean_peak: f64 = 0.0;
    let mut prev = at(0.0);
    for k in 1..=SPEED_PIECES {
        let p = at(k as f64 * h0);
        let (s0, s1) = ((k - 1) as f64 * h0, k as f64 * h0);
        mean_peak = mean_peak.max((p - prev).norm() / (s1 - s0));
        open.push((s0, s1, prev, p, 0));
        prev = p;
    }
    let mut peak: f64 = 0.0;
    while let Some((s0, s1, p0, p1, depth)) = open.pop() {
        let h = s1 - s0;
        let bound = (p1 - p0).norm() / h + change * h / 2.0;
        if bound <= mean_peak * (1.0 + SPEED_TOLERANCE) + SPEED_ABSOLUTE || depth >= SPEED_DEPTH {
            peak = peak.max(bound);
            continue;
        }
        let sm = 0.5 * (s0 + s1);
        let pm = at(sm);
        mean_peak = mean_peak
            .max((pm - p0).norm() / (sm - s0))
            .max((p1 - pm).norm() / (s1 - sm));
        open.push((s0, sm, p0, pm, depth + 1));
        open.push((sm, s1, pm, p1, depth + 1));
    }
    (peak, evaluations.get())
}

/// Time `path` (home → target) with a `dwell` at the end and the way back.
pub fn time_path(space: &ArmSpace, path: &[Joints], dwell: f64) -> Timing {
    let segments: Vec<f64> = path
        .windows(2)
        .map(|w| segment_time(space, &w[0], &w[1]))
        .collect();
    let out: f64 = segments.iter().sum();
    Timing {
        segments,
        out,
        dwell,
        total: 2.0 * out + dwell,
    }
}

/// The configuration at time `t` ∈ [0, total] of the out–dwell–back
/// trajectory of `path`.
pub fn state_at(path: &[Joints], timing: &Timing, t: f64) -> Joints {
    let t = t.clamp(0.0, timing.total);
    let forward = |t: f64| -> Joints {
        let mut acc = 0.0;
        for (k, &d) in timing.segments.iter().enumerate() {
            if t <= acc + d || k + 1 == timing.segments.len() {
                let tau = if d > 0.0 {
                    ((t - acc) / d).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                let s = tau * tau * (3.0 - 2.0 * tau);
                return lerp(&path[k], &path[k + 1], s);
            }
            acc += d;
        }
        path[path.len() - 1]
    };
    if path.len() < 2 {
        return path[0];
    }
    if t <= timing.out {
        forward(t)
    } else if t <= timing.out + timing.dwell {
        path[path.len() - 1]
    } else {
        forward(timing.total - t)
    }
}

/// The round trip's joint path: home → target → home (the target once).
pub fn round_trip(path: &[Joints]) -> Vec<Joints> {
    let mut out = path.to_vec();
    out.extend(path.iter().rev().skip(1));
    out
}

/// A path timed for execution: each configuration with its time from the
/// start, s. Consecutive motions are the cubic of [`time_path`] (zero
/// velocity at every configuration); a configuration listed twice in a row
/// is a stop (the cut's dwell) from the first time to the second.
#[derive(Debug, Clone, PartialEq)]
pub struct TimedPath {
    /// The configurations, rad.
    pub points: Vec<Joints>,
    /// Their times from the start, s, non-decreasing.
    pub times: Vec<f64>,
}

impl TimedPath {
    /// Total duration, s.
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// Position (rad) and velocity (rad/s) at time `t` (clamped to the
    /// path's span).
    pub fn sample(&self, t: f64) -> (Joints, Joints) {
        let n = self.points.len();
        if n == 0 {
            return ([0.0; 6], [0.0; 6]);
        }
        let t = t.clamp(0.0, self.duration());
        // The motion k → k + 1 whose span holds t.
        let k = match self.times.partition_point(|&x| x <= t) {
            0 => 0,
            i => (i - 1).min(n.saturating_sub(2)),
        };
        if n == 1 || self.times[k + 1] <= self.times[k] {
            return (self.points[k.min(n - 1)], [0.0; 6]);
        }
        let d = self.times[k + 1] - self.times[k];
        let tau = ((t - self.times[k]) / d).clamp(0.0, 1.0);
        let s = tau * tau * (3.0 - 2.0 * tau);
        let ds = 6.0 * tau * (1.0 - tau) / d;
        let (a, b) = (self.points[k], self.points[k + 1]);
        (lerp(&a, &b, s), std::array::from_fn(|j| (b[j] - a[j]) * ds))
    }
}

/// Time `path` for execution with a stop of `dwell` s after each index of
/// `stops` (the configuration is repeated, so the stop shows as two points).
///
/// A motion and its reverse take the same time to the bit (the joint steps'
/// magnitudes are equal and [`peak_tcp_speed`] is symmetric), so a motion
/// the path makes again, either way (a round trip's way back, a tour's
/// retreat after its insertion), is timed once.
pub fn time_with_stops(space: &ArmSpace, path: &[Joints], stops: &[(usize, f64)]) -> TimedPath {
    let mut points = Vec::with_capacity(path.len() + stops.len());
    let mut times = Vec::with_capacity(path.len() + stops.len());
    let mut timed: std::collections::HashMap<[u64; 12], f64> = std::collections::HashMap::new();
    let mut t = 0.0;
    for (i, q) in path.iter().enumerate() {
        if i > 0 {
            let (a, b) = (path[i - 1].map(f64::to_bits), q.map(f64::to_bits));
            let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
            let key: [u64; 12] = std::array::from_fn(|k| if k < 6 { lo[k] } else { hi[k - 6] });
            t += *timed
                .entry(key)
                .or_insert_with(|| segment_time(space, &path[i - 1], q));
        }
        points.push(*q);
        times.push(t);
        for &(k, dwell) in stops {
            if k == i {
                t += dwell;
                points.push(*q);
                times.push(t);
            }
        }
    }
    TimedPath { points, times }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinoplan_geom::ObstacleSet;

    use crate::arm::test_robot as robot;

    /// The last joint turning about its axis, which passes through the
    /// UR5e's TCP: the TCP stands still (its speed is rounding noise) and
    /// the bound is found from the starting pieces alone, not by splitting
    /// them down to that noise (without [`SPEED_ABSOLUTE`], 8·2¹³ pieces).
    /// A base turn of the same size is refined as usual, and bounded above
    /// its peak.
    #[test]
    fn a_tcp_that_stands_still_is_not_refined_to_rounding_noise() {
        let r = robot();
        let obstacles = ObstacleSet::new(Vec::new(), None);
        let space = ArmSpace::new(&r, &obstacles, None, 0.005);
        let a = r.home;
        let mut b = a;
        b[5] += 1.0;
        let (peak, evaluations) = peak_tcp_speed_counted(&space, &a, &b);
        assert!(peak < 1e-9, "peak {peak}");
        assert_eq!(evaluations, SPEED_PIECES + 1);
        let mut b = a;
        b[0] += 1.0;
        let (peak, evaluations) = peak_tcp_speed_counted(&space, &a, &b);
        let radius = r.tcp_pose(&a).translation.vector.xy().norm();
        assert!(
            peak >= radius * (1.0 - 1e-9),
            "{peak} below the TCP's turning radius {radius}"
        );
        assert!(
            evaluations > SPEED_PIECES + 1 && evaluations < 200,
            "{evaluations}"
        );
    }
}
