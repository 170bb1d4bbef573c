//! Path simplifiers for arm paths; each keeps every motion proved valid.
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
//!
//! Neither lengthens the path's TCP curve. Both honour the caller's
//! [`Termination`]: when it expires they stop and report the time limit (the
//! study counts an unfinished simplification as a failure of its method).

use std::collections::HashSet;

use kinoplan_ur5::Joints;
use rand::{Rng, RngExt};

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

/// Two cheap rejections of a candidate motion a → b that must be shorter
/// than `bound` and valid, each implying one of those fails (so a simplifier
/// that asks first decides the same): a lower bound of its TCP length
/// already above `bound` ([`ArmSpace::tcp_edge_length_exceeds`]), or its
/// midpoint invalid (a valid motion has only valid configurations). Most
/// rejected shortcuts are caught here for about a tenth of the cost of
/// measuring their length.
fn rejected_early(space: &ArmSpace, a: &Joints, b: &Joints, bound: f64) -> bool {
    space.tcp_edge_length_exceeds(a, b, bound) || !space.is_valid(&lerp(a, b, 0.5))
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
    let mut out = vec![path[0]];
    // The TCP length of n → n+1, known from the step before: the direct
    // motion it accepted, or the n+1 → n+2 it measured.
    let mut to_next = space.tcp_edge_length(&path[0], &path[1]);
    let mut k = 1;
    while k + 1 < path.len() {
        if term.expired() {
            return Err(interrupted(term, k - 1, path.len()));
        }
        let n = *out.last().expect("non-empty");
        let (a, b) = (path[k], path[k + 1]);
        let onward = space.tcp_edge_length(&a, &b);
        let via = to_next + onward;
        let direct = (!rejected_early(space, &n, &b, via))
            .then(|| space.tcp_edge_length(&n, &b))
            .filter(|&d| d < via && space.edge_is_valid(&n, &b));
        match direct {
            // Drop n+1: the next triple is n, n+2, n+3.
            Some(d) => to_next = d,
            None => {
                out.push(a);
                to_next = onward;
            }
        }
        k += 1;
    }
    out.push(path[path.len() - 1]);
    Ok(out)
}

/// Random shortcutting (OMPL's `shortcutPath` idea): the path is first
/// densified so that no motion changes a joint by more than `0.1` rad (the new
/// waypoints lie on the valid motions, so the path is unchanged), then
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
    let mut p = densify(path, 0.1);
    // Each motion's TCP length, measured once (adaptive FK is the costly
    // part) and kept in step with the path: a span's length is then a sum of
    // cached values, the same numbers in the same order as measuring it.
    let mut lens: Vec<f64> = p
        .windows(2)
        .map(|w| space.tcp_edge_length(&w[0], &w[1]))
        .collect();
    // The spans tried since the path last changed: trying one again would
    // decide the same (the same motion, the same proof), so it is skipped,
    // its draws still made (the same choices after it). Once the path has
    // shrunk to a few waypoints most attempts are such repeats.
    let mut tried: HashSet<(usize, usize)> = HashSet::new();
    for attempt in 0..attempts {
        if p.len() < 3 {
            break;
        }
        if term.expired() {
            return Err(interrupted(term, attempt, p.len()));
        }
        let i = rng.random_range(0..p.len() - 2);
        let j = rng.random_range(i + 2..p.len());
        if !tried.insert((i, j)) {
            continue;
        }
        let before: f64 = lens[i..j].iter().sum();
        if rejected_early(space, &p[i], &p[j], before) {
            continue;
        }
        let direct = space.tcp_edge_length(&p[i], &p[j]);
        if direct < before && space.edge_is_valid(&p[i], &p[j]) {
            p.drain(i + 1..j);
            lens.splice(i..j, [direct]);
            tried.clear();
        }
    }
    node_elimination(space, &p, term)
}

/// `path` with waypoints inserted on its motions so that no joint changes by
/// more than `max_step` rad between consecutive ones.
pub fn densify(path: &[Joints], max_step: f64) -> Vec<Joints> {
    let mut out = vec![path[0]];
    for w in path.windows(2) {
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
        }
    }
    out
}
