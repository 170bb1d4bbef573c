//! Path simplifiers for arm paths; each keeps every motion proved valid.
//! Each takes a valid path (every motion proved, as the planners return
//! them): the motions it keeps, and those it merges along a straight run
//! ([`deviation_from_motion`]), stand on those proofs; every other motion it makes
//! is proved by [`ArmSpace::edge_is_valid`].
//!
//! * [`node_elimination`]: the pruning paper's §3.2 (after Cao et al. 2019):
//!   consider consecutive nodes n, n+1, n+2; when the direct motion n → n+2 is
//!   collision-free and shorter (the "displacement vector" rule
//!   D(n, n+2) < D(n, n+1) + D(n+1, n+2)), drop n+1 and consider n, n+2, n+3;
//!   otherwise keep n+1 and move on to n+1, n+2, n+3. One pass, as published.
//!   The paper checks the direct motion at sub-step points; here it is proved
//!   collision-free by [`ArmSpace::edge_is_valid`].
//! * [`shortcut`]: OMPL-style random shortcutting (seeded): join two random
//!   waypoints when that motion is valid and shortens the TCP path.
//! * [`greedy_shortcut`]: the same test, deterministic: each waypoint in turn
//!   joined to the farthest of a few candidates ahead of it, in two passes.
//!   [`Shortcutting`] chooses between the two.
//!
//! Each measures a path once ([`MeasuredPath`]: each waypoint's TCP position
//! and each motion's TCP length) and keep the measures in step with it; the
//! paper's RRT hands its measured path to [`node_elimination_measured`].
//!
//! None lengthens the path's TCP curve. Each honours the caller's
//! [`Termination`]: when it expires they stop and report the time limit (the
//! study counts an unfinished simplification as a failure of its method).

use std::collections::HashSet;

use kinoplan_ur5::Joints;
use rand::{Rng, RngExt};

use kinoplan_geom::Vec3;

use crate::arm::{ArmSpace, lerp};
use crate::{PlanError, PlanStats, Termination};

fn interrupted(term: &Termination, iterations: usize, nodes: usize) -> PlanError {
    PlanError::NoPath {
        budget: term.budget(),
        stats: PlanStats {
            iterations,
            nodes,
            restarts: 0,
            elapsed: term.elapsed(),
        },
    }
}

/// A joint path with what the simplifiers measure of it, each measured
/// once: `tcp()[i]` is [`ArmSpace::tcp`] of `path()[i]` and `lengths()[i]`
/// [`ArmSpace::tcp_edge_length`] of the motion `path()[i]` → `path()[i + 1]`,
/// m. Forward kinematics is most of what measuring costs, so a planner that
/// has measured its path hands these on instead of having them measured
/// again (the same numbers, so the same choices).
///
/// The fields are private so that the three always agree: a value is made
/// only by measuring ([`MeasuredPath::new`]), and the simplifiers that
/// shorten it keep them in step.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredPath {
    path: Vec<Joints>,
    tcp: Vec<Vec3>,
    lengths: Vec<f64>,
    /// Per motion, how far (rad, in any joint) it may lie from motions
    /// proved valid: 0 for the measured path's own motions and for joins
    /// proved by the motion validator; for a join kept on the proofs of the
    /// motions it replaces ([`deviation_from_motion`]), its waypoints' deviation
    /// plus the largest of theirs, never above [`ON_THE_MOTION_TOLERANCE`].
    slop: Vec<f64>,
}

impl MeasuredPath {
    /// `path` measured in `space`: one forward kinematics per waypoint, then
    /// each motion's length from its ends' positions.
    pub fn new(space: &ArmSpace, path: Vec<Joints>) -> Self {
        Self::new_within(space, path, &Termination::none()).expect("no limit")
    }

    /// [`Self::new`] under `term`, checked every 16 waypoints: `None` once it
    /// has expired (a long path takes a while to measure).
    pub fn new_within(space: &ArmSpace, path: Vec<Joints>, term: &Termination) -> Option<Self> {
        let mut tcp: Vec<Vec3> = Vec::with_capacity(path.len());
        let mut lengths = Vec::with_capacity(path.len().saturating_sub(1));
        for (k, q) in path.iter().enumerate() {
            if k % 16 == 0 && term.expired() {
                return None;
            }
            let p = space.tcp(q);
            if k > 0 {
                lengths.push(space.tcp_edge_length_placed(&path[k - 1], tcp[k - 1], q, p));
            }
            tcp.push(p);
        }
        let slop = vec![0.0; lengths.len()];
        Some(Self {
            path,
            tcp,
            lengths,
            slop,
        })
    }

    /// `path`, whose motions have slops `slop`, densified to `max_step`
    /// ([`densify`]) and measured under `term` (`None` once it has
    /// expired), each new motion keeping the slop of the motion it is part
    /// of.
    fn dense_within(
        space: &ArmSpace,
        path: &[Joints],
        slop: &[f64],
        max_step: f64,
        term: &Termination,
    ) -> Option<Self> {
        let (dense, slop) = densify_carrying(path, slop, max_step, term)?;
        Self::new_within(space, dense, term).map(|m| Self { slop, ..m })
    }

    /// A planner's path, every motion proved (slop 0), densified and
    /// measured as [`Self::dense_within`] does.
    fn dense_proved_within(
        space: &ArmSpace,
        path: &[Joints],
        max_step: f64,
        term: &Termination,
    ) -> Option<Self> {
        let proved = vec![0.0; path.len().saturating_sub(1)];
        Self::dense_within(space, path, &proved, max_step, term)
    }

    /// The waypoints.
    pub fn path(&self) -> &[Joints] {
        &self.path
    }

    /// The TCP position at each waypoint, m.
    pub fn tcp(&self) -> &[Vec3] {
        &self.tcp
    }

    /// The TCP length of each motion, m (one fewer than the waypoints).
    pub fn lengths(&self) -> &[f64] {
        &self.lengths
    }

    /// The TCP path's length, m: the motions' lengths summed in order, as
    /// [`ArmSpace::tcp_length`] sums them (the same value).
    pub fn length(&self) -> f64 {
        self.lengths.iter().sum()
    }
}

/// Two cheap rejections of a candidate motion a → b (TCP positions `pa`,
/// `pb`) that must be shorter than `bound` and valid, each implying one of
/// those fails (so a simplifier that asks first decides the same): a lower
/// bound of its TCP length already above `bound`
/// ([`ArmSpace::tcp_edge_length_exceeds`]), or its midpoint invalid (a
/// valid motion has only valid configurations). Most rejected shortcuts are
/// caught here for about a tenth of the cost of measuring their length.
fn rejected_early(
    space: &ArmSpace,
    a: &Joints,
    pa: Vec3,
    b: &Joints,
    pb: Vec3,
    bound: f64,
) -> bool {
    space.tcp_edge_length_exceeds_placed(a, pa, b, pb, bound) || !space.is_valid(&lerp(a, b, 0.5))
}

/// The paper's node elimination, one pass.
pub fn node_elimination(
    space: &ArmSpace,
    path: &[Joints],
    term: &Termination,
) -> Result<Vec<Joints>, PlanError> {
    if path.len() < 3 {
        return Ok(path.to_vec());
    }
    let Some(measured) = MeasuredPath::new_within(space, path.to_vec(), term) else {
        return Err(interrupted(term, 0, path.len()));
    };
    node_elimination_measured(space, &measured, term)
}

/// [`node_elimination`] of a path already measured (the same result).
pub fn node_elimination_measured(
    space: &ArmSpace,
    measured: &MeasuredPath,
    term: &Termination,
) -> Result<Vec<Joints>, PlanError> {
    let MeasuredPath {
        path,
        tcp,
        lengths,
        slop,
    } = measured;
    if path.len() < 3 {
        return Ok(path.to_vec());
    }
    let mut out = vec![path[0]];
    // The kept waypoint n the next triple starts from, by index.
    let mut n = 0;
    // The TCP length of n → n+1, known from the step before: the direct
    // motion it accepted, or the n+1 → n+2 it measured; and its slop.
    let mut to_next = lengths[0];
    let mut to_next_slop = slop[0];
    let mut k = 1;
    while k + 1 < path.len() {
        if term.expired() {
            return Err(interrupted(term, k - 1, path.len()));
        }
        let (a, b) = (path[k], path[k + 1]);
        let onward = lengths[k];
        let via = to_next + onward;
        let (from, pn, pb) = (path[n], tcp[n], tcp[k + 1]);
        // The path runs n → k → k + 1 here, on proved motions (to their
        // slop).
        let direct = (!rejected_early(space, &from, pn, &b, pb, via))
            .then(|| space.tcp_edge_length_placed(&from, pn, &b, pb))
            .filter(|&d| d < via)
            .and_then(|d| {
                let merged = merged_slop(
                    &from,
                    std::slice::from_ref(&a),
                    &b,
                    &[to_next_slop, slop[k]],
                );
                merged
                    .or_else(|| space.edge_is_valid(&from, &b).then_some(0.0))
                    .map(|e| (d, e))
            });
        match direct {
            // Drop n+1: the next triple is n, n+2, n+3.
            Some((d, e)) => (to_next, to_next_slop) = (d, e),
            None => {
                out.push(a);
                n = k;
                (to_next, to_next_slop) = (onward, slop[k]);
            }
        }
        k += 1;
    }
    out.push(path[path.len() - 1]);
    Ok(out)
}

/// The joint step, rad, the shortcutters first densify a path to (the new
/// waypoints lie on its valid motions, so the path is unchanged): the
/// points a shortcut may start or end at.
pub const SHORTCUT_STEP: f64 = 0.1;

/// How far, rad in any joint, a motion a simplifier keeps on the proofs of
/// the motions it replaces may lie from proved motions (its waypoints'
/// deviation from it, [`deviation_from_motion`], plus how far those motions lay).
///
/// The waypoints a shortcutter sees on one straight run lie within about
/// 1e-15 rad of it (RRT-Connect's connect steps towards one target and the
/// densified points between, each computed in floating point); over
/// branches 6 and 7 the next-nearest waypoints of the spans it tries lie
/// 0.03 rad or more off the direct motion.
pub const ON_THE_MOTION_TOLERANCE: f64 = 1e-12;

/// How far `mids` lie from the straight joint-space motion `a` → `b`, rad:
/// the largest difference, in any joint, between a waypoint and the point of
/// the motion its projection names, when the projections are in order
/// (non-decreasing) and within the motion; `None` when they are not, or when
/// `a` = `b`.
///
/// Within ε, the motion `a` → `b` is the motions `a` → mids → `b` to ε:
/// every configuration of it lies within ε, per joint, of one of theirs
/// (the two are piecewise linear with matching vertices), so every point of
/// the arm within Σ reach × ε of where those motions have it. A simplifier
/// whose span lies within [`ON_THE_MOTION_TOLERANCE`] of its direct motion,
/// counting how far the span's own motions lay from proved ones (their
/// slop, which [`MeasuredPath`] keeps), keeps the proofs the path's motions
/// already have (its input path must be valid, as every simplifier
/// requires) instead of proving the same motion again: every motion it
/// returns then lies within 1e-12 rad of proved motions, the arm within a
/// few 1e-12 m of where they have it, three orders of magnitude inside the
/// 1e-9 m to which the validator's distances are certified. On a tight corridor that proof is
/// the costliest a shortcutter makes, for a TCP length shorter only by the
/// measure's rounding.
pub fn deviation_from_motion(a: &Joints, mids: &[Joints], b: &Joints) -> Option<f64> {
    let d: Joints = std::array::from_fn(|k| b[k] - a[k]);
    let dd: f64 = d.iter().map(|x| x * x).sum();
    if dd.is_nan() || dd <= 0.0 {
        return None;
    }
    let mut last = 0.0;
    let mut worst = 0.0f64;
    for w in mids {
        let s = (0..6).map(|k| (w[k] - a[k]) * d[k]).sum::<f64>() / dd;
        if !(s >= last && s <= 1.0) {
            return None;
        }
        last = s;
        for k in 0..6 {
            worst = worst.max((w[k] - (a[k] + s * d[k])).abs());
        }
    }
    Some(worst)
}

/// The slop of the motion `a` → `b` replacing the motions through `mids`
/// whose slops are `slops`, when it may be kept on their proofs (within
/// [`ON_THE_MOTION_TOLERANCE`] of proved motions, see [`deviation_from_motion`]).
fn merged_slop(a: &Joints, mids: &[Joints], b: &Joints, slops: &[f64]) -> Option<f64> {
    let own = deviation_from_motion(a, mids, b)?;
    let e = own + slops.iter().fold(0.0f64, |m, &x| m.max(x));
    (e <= ON_THE_MOTION_TOLERANCE).then_some(e)
}

/// Join waypoints `i` and `j` (> i + 1) of `m` by their direct motion when it
/// is shorter in TCP length than the span it replaces and valid (asked in
/// that order, after [`rejected_early`]); whether it did. The test of both
/// shortcutters. A span whose waypoints lie on the direct motion
/// ([`deviation_from_motion`]) is valid by the path's own proofs.
fn join_if_shorter(space: &ArmSpace, m: &mut MeasuredPath, i: usize, j: usize) -> bool {
    let before: f64 = m.lengths[i..j].iter().sum();
    let (a, b, pa, pb) = (m.path[i], m.path[j], m.tcp[i], m.tcp[j]);
    if rejected_early(space, &a, pa, &b, pb, before) {
        return false;
    }
    let direct = space.tcp_edge_length_placed(&a, pa, &b, pb);
    if direct >= before {
        return false;
    }
    let slop = merged_slop(&a, &m.path[i + 1..j], &b, &m.slop[i..j])
        .or_else(|| space.edge_is_valid(&a, &b).then_some(0.0));
    let Some(slop) = slop else {
        return false;
    };
    m.path.drain(i + 1..j);
    m.tcp.drain(i + 1..j);
    m.lengths.splice(i..j, [direct]);
    m.slop.splice(i..j, [slop]);
    true
}

/// How a path found by a search is shortened ([`Shortcutting::apply`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shortcutting {
    /// [`greedy_shortcut`]: deterministic (the default).
    Greedy,
    /// [`shortcut`] with this many random attempts (OMPL's
    /// `shortcutPath`).
    Random(usize),
}

impl Shortcutting {
    /// The name used in files: `greedy` or `random`.
    pub fn name(self) -> &'static str {
        match self {
            Shortcutting::Greedy => "greedy",
            Shortcutting::Random(_) => "random",
        }
    }

    /// The way named `name` ([`Shortcutting::name`]), the random one with
    /// `attempts`.
    pub fn from_name(name: &str, attempts: usize) -> Option<Self> {
        match name {
            "greedy" => Some(Shortcutting::Greedy),
            "random" => Some(Shortcutting::Random(attempts)),
            _ => None,
        }
    }

    /// Shorten `path` this way (`rng` is drawn from by [`shortcut`] only).
    pub fn apply<R: Rng + ?Sized>(
        self,
        space: &ArmSpace,
        path: &[Joints],
        rng: &mut R,
        term: &Termination,
    ) -> Result<Vec<Joints>, PlanError> {
        match self {
            Shortcutting::Greedy => greedy_shortcut(space, path, term),
            Shortcutting::Random(attempts) => shortcut(space, path, attempts, rng, term),
        }
    }
}

/// Passes of [`greedy_shortcut`]. A second pass over the path densified
/// again cuts the corners the first leaves at its waypoints. Measured over
/// 50 trials of every branch from seeds 100 and 1000: with two passes,
/// rrtconnect's mean paths on branches 5, 6, 7, 8, 9 and 11 are from 0.2 %
/// longer to 6 % shorter than with random shortcutting, on 1 and 3 0.5–3 %
/// longer, for 0–35 % fewer configurations checked (1–5 % more on 5); a
/// third pass shortened them by up to 3 % more (0.2 % longer on 3) for
/// 6–31 % more configurations.
pub const GREEDY_PASSES: usize = 2;

/// Greedy shortcutting, deterministic: the path is densified to
/// [`SHORTCUT_STEP`]; then, from the first waypoint on, each waypoint i is
/// joined to the first of the candidates last, i + (last − i)/2,
/// i + (last − i)/4, … (integer halving, down to i + 2) whose direct motion
/// is shorter in TCP length than the span it replaces and valid (the test of
/// [`shortcut`]), and the pass moves on to the next waypoint. The result is
/// densified again and passed over [`GREEDY_PASSES`] times in all; redundant
/// waypoints left on straight runs are then removed by node elimination.
/// Proving a motion is most of a shortcutter's cost: each accepted shortcut
/// here spans as much of the path as the candidates allow, so fewer are
/// proved than by random attempts, most of which are superseded.
pub fn greedy_shortcut(
    space: &ArmSpace,
    path: &[Joints],
    term: &Termination,
) -> Result<Vec<Joints>, PlanError> {
    let mut tried = 0;
    let mut m = MeasuredPath::dense_proved_within(space, path, SHORTCUT_STEP, term)
        .ok_or_else(|| interrupted(term, tried, path.len()))?;
    greedy_pass(space, &mut m, term, &mut tried)?;
    for _ in 1..GREEDY_PASSES {
        m = MeasuredPath::dense_within(space, &m.path, &m.slop, SHORTCUT_STEP, term)
            .ok_or_else(|| interrupted(term, tried, m.path.len()))?;
        greedy_pass(space, &mut m, term, &mut tried)?;
    }
    node_elimination_measured(space, &m, term)
}

/// One pass of [`greedy_shortcut`] over `m`, counting the candidates it
/// tries in `tried`.
fn greedy_pass(
    space: &ArmSpace,
    m: &mut MeasuredPath,
    term: &Termination,
    tried: &mut usize,
) -> Result<(), PlanError> {
    let mut i = 0;
    while i + 2 < m.path.len() {
        let mut j = m.path.len() - 1;
        while j >= i + 2 {
            if term.expired() {
                return Err(interrupted(term, *tried, m.path.len()));
            }
            *tried += 1;
            if join_if_shorter(space, m, i, j) {
                break;
            }
            j = i + (j - i) / 2;
        }
        i += 1;
    }
    Ok(())
}

/// Random shortcutting (OMPL's `shortcutPath` idea): the path is first
/// densified to [`SHORTCUT_STEP`] (the new waypoints lie on the valid
/// motions, so the path is unchanged), then
/// `attempts` tries join two random waypoints i < j − 1 when that is valid and
/// shortens the TCP path; redundant waypoints left on straight runs are then
/// removed by [`node_elimination`].
pub fn shortcut<R: Rng + ?Sized>(
    space: &ArmSpace,
    path: &[Joints],
    attempts: usize,
    rng: &mut R,
    term: &Termination,
) -> Result<Vec<Joints>, PlanError> {
    // Each waypoint's TCP position and each motion's TCP length, measured
    // once (adaptive FK is the costly part) and kept in step with the path:
    // a span's length is then a sum of cached values, the same numbers in
    // the same order as measuring it.
    let Some(mut m) = MeasuredPath::dense_proved_within(space, path, SHORTCUT_STEP, term) else {
        return Err(interrupted(term, 0, path.len()));
    };
    // The spans tried since the path last changed: trying one again would
    // decide the same (the same motion, the same proof), so it is skipped,
    // its draws still made (the same choices after it). Once the path has
    // shrunk to a few waypoints most attempts are such repeats.
    let mut tried: HashSet<(usize, usize)> = HashSet::new();
    for attempt in 0..attempts {
        let len = m.path.len();
        if len < 3 {
            break;
        }
        if term.expired() {
            return Err(interrupted(term, attempt, len));
        }
        let i = rng.random_range(0..len - 2);
        let j = rng.random_range(i + 2..len);
        if tried.insert((i, j)) && join_if_shorter(space, &mut m, i, j) {
            tried.clear();
        }
    }
    node_elimination_measured(space, &m, term)
}

/// `path` with waypoints inserted on its motions so that no joint changes by
/// more than `max_step` rad between consecutive ones.
pub fn densify(path: &[Joints], max_step: f64) -> Vec<Joints> {
    let zeros = vec![0.0; path.len().saturating_sub(1)];
    densify_carrying(path, &zeros, max_step, &Termination::none())
        .expect("no limit")
        .0
}

/// [`densify`] under `term`, checked every 1024 motions (`None` once it has
/// expired: a long path takes a while), and for each new motion the value
/// `per_motion` gives the motion of `path` it is part of.
fn densify_carrying(
    path: &[Joints],
    per_motion: &[f64],
    max_step: f64,
    term: &Termination,
) -> Option<(Vec<Joints>, Vec<f64>)> {
    let mut out = vec![path[0]];
    let mut carried = Vec::with_capacity(per_motion.len());
    for (motion, (w, &v)) in path.windows(2).zip(per_motion).enumerate() {
        if motion % 1024 == 1023 && term.expired() {
            return None;
        }
        let worst = (0..6)
            .map(|j| (w[1][j] - w[0][j]).abs())
            .fold(0.0, f64::max);
        let n = ((worst / max_step).ceil() as usize).max(1);
        for k in 1..=n {
            out.push(if k == n {
                w[1]
            } else {
                lerp(&w[0], &w[1], k as f64 / n as f64)
            });
            carried.push(v);
        }
    }
    Some((out, carried))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A merged motion's slop is its waypoints' deviation plus the largest
    /// slop of the motions it replaces, and it may be kept only within the
    /// tolerance: slop adds up over merges instead of each merge being
    /// measured against the tolerance alone.
    #[test]
    fn merged_slop_adds_up_and_stays_within_the_tolerance() {
        let tol = ON_THE_MOTION_TOLERANCE;
        let a = [0.0; 6];
        let b = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mid = |off: f64| [0.5, off, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(merged_slop(&a, &[mid(0.0)], &b, &[0.0, 0.0]), Some(0.0));
        assert_eq!(
            merged_slop(&a, &[mid(0.4 * tol)], &b, &[0.5 * tol, 0.0]),
            Some(0.9 * tol)
        );
        assert_eq!(
            merged_slop(&a, &[mid(0.6 * tol)], &b, &[0.0, 0.5 * tol]),
            None
        );
        assert_eq!(merged_slop(&a, &[mid(1.1 * tol)], &b, &[0.0, 0.0]), None);
        assert_eq!(merged_slop(&a, &[mid(0.0)], &a, &[0.0, 0.0]), None);
    }

    /// Densifying carries each motion's value to every piece of it.
    #[test]
    fn densifying_carries_each_motions_value_to_its_pieces() {
        let path = [
            [0.0; 6],
            [0.25, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.3, 0.0, 0.0, 0.0, 0.0, 0.0],
        ];
        let (dense, carried) =
            densify_carrying(&path, &[1.0, 2.0], 0.1, &Termination::none()).unwrap();
        assert_eq!(dense.len(), 5);
        assert_eq!(carried, vec![1.0, 1.0, 1.0, 2.0]);
        assert_eq!(dense, densify(&path, 0.1));
    }
}
