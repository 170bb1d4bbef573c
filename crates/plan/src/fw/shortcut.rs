//! Turn-feasible shortcutting: a path simplifier for any fixed-wing planner.
//!
//! A shortcut replaces the waypoints strictly between `i` and `j` by the
//! straight segment `p_i → p_j`. It is accepted only when the result stays
//! flyable: the segment is clear by the safety radius and within the climb
//! bound; it is at least r_s long unless it ends at the destination; the turn at
//! `p_i` (from its incoming direction, the initial heading at the start) and the
//! turn at `p_j` (into the following segment) are within θ_max / φ_max. A
//! shortcut never lengthens the path (triangle inequality).
//!
//! OMPL's `shortcutPath` ignores turn limits; this one cannot break them: a
//! shortcut is one motion of the [`FwSpace`] motion validator, plus the turn
//! out of its end. It runs a greedy pass (from each waypoint, the farthest
//! acceptable `j` within `max_span`), then random attempts, repeating until a
//! pass gains nothing, `max_passes` is reached or the termination condition
//! expires (the path so far is returned: every pass keeps it flyable).
//! Randomness comes from the caller's generator.

use kinoplan_fixedwing::{Scenario, Vec3};
use rand::{Rng, RngExt};

use crate::Termination;
use crate::fw::space::FwSpace;

/// Settings of [`shortcut`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShortcutSettings {
    /// Passes at most; stops earlier when a pass shortens nothing.
    pub max_passes: usize,
    /// Random shortcut attempts per pass.
    pub random_attempts: usize,
    /// Largest `j − i` tried.
    pub max_span: usize,
}

impl Default for ShortcutSettings {
    fn default() -> Self {
        Self {
            max_passes: 8,
            random_attempts: 100,
            max_span: 48,
        }
    }
}

fn length(path: &[Vec3]) -> f64 {
    path.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

/// May the segment `a → b` replace what lies between them? `prev` is the
/// waypoint before `a` (`None` at the start: the initial heading applies),
/// `next` the waypoint after `b` (`None` when `b` is the destination): the
/// motion must be valid and the turn out of `b` still admissible.
fn shortcut_is_valid(
    space: &FwSpace,
    prev: Option<&Vec3>,
    a: &Vec3,
    b: &Vec3,
    next: Option<&Vec3>,
) -> bool {
    let incoming = prev.map_or(space.scenario().start_heading, |p| a - p);
    next.is_none_or(|n| space.turn_is_admissible(&(b - a), &(n - b)))
        && space.motion_is_valid(&incoming, a, b, next.is_none())
}

/// May waypoints `i+1 .. j-1` of `path` be dropped?
fn can_shortcut(space: &FwSpace, path: &[Vec3], i: usize, j: usize) -> bool {
    let prev = i.checked_sub(1).map(|k| &path[k]);
    shortcut_is_valid(space, prev, &path[i], &path[j], path.get(j + 1))
}

/// Shorten a flyable `path` (start to destination) by turn-feasible shortcuts.
/// The result is flyable whenever the input is, and never longer.
pub fn shortcut<R: Rng + ?Sized>(
    s: &Scenario,
    path: &[Vec3],
    settings: &ShortcutSettings,
    rng: &mut R,
    term: &Termination,
) -> Vec<Vec3> {
    let space = FwSpace::new(s);
    let mut p = path.to_vec();
    for _ in 0..settings.max_passes {
        if p.len() < 3 || term.expired() {
            break;
        }
        let before = length(&p);
        // Greedy: from each waypoint, jump to the farthest acceptable one. `out`
        // is the shortened prefix, ending at p[i]; the suffix from j is p's.
        let mut out = vec![p[0]];
        let mut i = 0;
        while i < p.len() - 1 {
            let far = (i + settings.max_span).min(p.len() - 1);
            let prev = out.len().checked_sub(2).map(|k| out[k]);
            let next = (i + 2..=far)
                .rev()
                .find(|&j| shortcut_is_valid(&space, prev.as_ref(), &p[i], &p[j], p.get(j + 1)))
                .unwrap_or(i + 1);
            out.push(p[next]);
            i = next;
        }
        p = out;
        // Random attempts.
        for _ in 0..settings.random_attempts {
            if p.len() < 3 {
                break;
            }
            let i = rng.random_range(0..p.len() - 2);
            let j = rng.random_range(i + 2..p.len().min(i + settings.max_span + 1));
            if can_shortcut(&space, &p, i, j) {
                p.drain(i + 1..j);
            }
        }
        if length(&p) >= before - 1e-9 {
            break;
        }
    }
    p
}
