//! Prune a whole tree: one trajectory from home through every reachable cut
//! and back, in the order of least total move time.
//!
//! Every cut is reached as in the per-branch study: at its pre-cut pose (of
//! its chosen cutting pose; the IK solution whose pre-cut pose is nearest
//! home), then the certified straight insertion, the dwell, and the same
//! insertion back out. Between pre-cut poses (and home) the arm moves by
//! RRT-Connect and shortcutting with every branch an obstacle, each pair
//! planned once (seeded per pair) and timed with the cubic time scaling.
//! The order is exact: Held–Karp dynamic programming over the planned
//! pairwise move times (O(n²·2ⁿ), instant for the 12 branches of a tree).
//! The tour's total is set beside the paper's way of working — home → cut →
//! home for each branch in turn.

use kinoplan_plan::PlanError;
use kinoplan_plan::arm::ArmSpace;
use kinoplan_plan::arm::trajectory::time_path;
use kinoplan_ur5::{Joints, Robot};

use crate::cut::{Approach, PoseEval};
use crate::orchard::Orchard;
use crate::prune::{GoalSchedule, PreparedBranch, StudyOptions, approach_ending, connect};
use crate::streams::{Stream, rng_for};

/// The most cuts Held–Karp is run on (2ⁿ states).
pub const MAX_CUTS: usize = 16;

/// One cut of the tour.
#[derive(Debug, Clone, PartialEq)]
pub struct TourCut {
    /// The branch.
    pub branch: u32,
    /// The cutting pose used.
    pub pose: PoseEval,
    /// The approach used (its pre-cut pose is where the transits meet).
    pub approach: Approach,
    /// Pre-cut → cut.
    pub insertion: Vec<Joints>,
    /// The insertion's move time, s (each way).
    pub insertion_time: f64,
    /// Index in the tour's `path` of the pre-cut pose (the insertion starts).
    pub pre_cut_index: usize,
    /// Index in the tour's `path` of the cut.
    pub cut_index: usize,
}

/// A planned transit between two places (home or a pre-cut pose).
#[derive(Debug, Clone, PartialEq)]
pub struct Transit {
    /// From: `None` for home, else the branch whose pre-cut pose it is.
    pub from: Option<u32>,
    /// To, likewise.
    pub to: Option<u32>,
    /// The configurations, from → to.
    pub path: Vec<Joints>,
    /// Its move time, s.
    pub time: f64,
    /// Length of its TCP curve, m.
    pub length: f64,
    /// RRT-Connect found no direct motion no slower than through home: the
    /// transit goes through home.
    pub via_home: bool,
}

/// Why the tour could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TourFailure {
    /// No requested branch is reachable (from home).
    #[error("no requested branch has a feasible cutting pose and a motion to it from home")]
    NothingReachable,
    /// More cuts than Held–Karp takes.
    #[error("{0} cuts: at most {MAX_CUTS} are ordered exactly")]
    TooMany(usize),
}

/// A tour of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Tour {
    /// The cuts, in the order visited.
    pub cuts: Vec<TourCut>,
    /// The requested branches left out: no feasible cutting pose.
    pub unreachable: Vec<u32>,
    /// The requested branches left out: a feasible cutting pose, but no
    /// motion from home to its pre-cut pose within the planner's budget.
    pub no_transit: Vec<(u32, PlanError)>,
    /// The transits: home → first pre-cut, between consecutive pre-cuts,
    /// last pre-cut → home.
    pub legs: Vec<Transit>,
    /// The whole trajectory home → … → home, as configurations joined by
    /// straight joint-space motions.
    pub path: Vec<Joints>,
    /// Its move time: transits, insertions both ways and dwells, s.
    pub total_time: f64,
    /// Home → cut → home for each cut in turn (the paper's way), s.
    pub one_by_one_time: f64,
    /// Transits planned (home to each cut, and between each pair of cuts).
    pub transits_planned: usize,
    /// Of those between cuts, how many go through home (RRT-Connect found
    /// no direct motion, or none faster).
    pub via_home: usize,
    /// Length of the TCP curve of `path`, m.
    pub path_length: f64,
    /// Smallest distance to the tree along `path` (the branch being cut in
    /// the jaws' slot during its insertion; sampled every 2 mm of arm
    /// motion), m.
    pub min_clearance: f64,
    /// Wall-clock time of the transits and the order (not of the pose
    /// choices), ms.
    pub compute_time_ms: f64,
    /// Configurations the transits' planning evaluated against the scene
    /// (see [`kinoplan_plan::arm::configurations_evaluated`]), summed over
    /// every transit planned: the tour's planning work, the same for any
    /// number of threads.
    pub configurations: u64,
}

/// The order of least total cost over `n` cuts: `home[i]` is the cost home
/// ↔ cut i, `between[i][j]` cut i → cut j. Exact (Held–Karp). Returns the
/// order and its cost.
pub fn held_karp(home: &[f64], between: &[Vec<f64>]) -> (Vec<usize>, f64) {
    let n = home.len();
    if n == 0 {
        return (Vec::new(), 0.0);
    }
    let full = 1usize << n;
    // best[s][j]: least cost from home through the set s, ending at j ∈ s.
    let mut best = vec![vec![f64::INFINITY; n]; full];
    let mut from = vec![vec![usize::MAX; n]; full];
    for j in 0..n {
        best[1 << j][j] = home[j];
    }
    for s in 1..full {
        for j in 0..n {
            if s & (1 << j) == 0 || !best[s][j].is_finite() {
                continue;
            }
            for k in 0..n {
                if s & (1 << k) != 0 {
                    continue;
                }
                let t = s | (1 << k);
                let c = best[s][j] + between[j][k];
                if c < best[t][k] {
                    best[t][k] = c;
                    from[t][k] = j;
                }
            }
        }
    }
    let (mut last, cost) = (0..n)
        .map(|j| (j, best[full - 1][j] + home[j]))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("n > 0");
    let mut order = vec![last];
    let mut s = full - 1;
    while order.len() < n {
        let prev = from[s][last];
        s &= !(1 << last);
        last = prev;
        order.push(last);
    }
    order.reverse();
    (order, cost)
}

fn cost_of(legs: &[Vec<Option<Transit>>], a: usize, b: usize) -> f64 {
    legs[a][b].as_ref().expect("planned").time
}

/// Plan the tour of the branches `prepared` (their cutting poses chosen by
/// [`prepare_branch`](crate::prune::prepare_branch); the unreachable ones
/// are left out), the transits on up to `threads` threads (each draws from
/// its own stream, so the tour does not depend on `threads`; only
/// `compute_time_ms` does).
pub fn plan_tour(
    orchard: &Orchard,
    robot: &Robot,
    prepared: &[PreparedBranch],
    seed: u64,
    options: &StudyOptions,
    threads: usize,
) -> Result<Tour, TourFailure> {
    let t0 = std::time::Instant::now();
    let cfg = &orchard.planner;
    let home = options.home.1;
    let transit_space = ArmSpace::new(robot, orchard.obstacles(), None, cfg.contact_margin);
    // Each transit draws from its own stream, keyed by the branch numbers of
    // its ends (home = 0), so that the set of branches asked for does not
    // change what a pair draws. Each returns its path and its work (counted
    // on the thread that plans it).
    let plan = |from: &Joints, goals: &[Joints], a: u32, b: u32| {
        let mut rng = rng_for(seed ^ (u64::from(a) << 32 | u64::from(b)), Stream::ArmTour);
        let term = cfg.termination();
        let meter = crate::prune::Meter::start();
        let path = connect(
            cfg.rrt_connect(),
            GoalSchedule::NearestFirst,
            &transit_space,
            from,
            goals,
            &mut rng,
            &term,
        )
        .and_then(|r| cfg.shortcut.apply(&transit_space, &r.path, &mut rng, &term));
        (path, meter.spent().configurations)
    };
    let mut configurations = 0;
    // A transit, timed unless its time is already known.
    let timed = |from: Option<u32>,
                 to: Option<u32>,
                 path: Vec<Joints>,
                 via_home: bool,
                 time: Option<f64>| Transit {
        from,
        to,
        time: time.unwrap_or_else(|| time_path(&transit_space, &path, 0.0).out),
        length: transit_space.tcp_length(&path),
        path,
        via_home,
    };
    let transit = |from: Option<u32>, to: Option<u32>, path: Vec<Joints>, via_home: bool| {
        timed(from, to, path, via_home, None)
    };
    let mut cuts = Vec::new();
    let mut home_legs = Vec::new();
    let mut unreachable = Vec::new();
    let mut no_transit = Vec::new();
    let mut planned = 0;
    // In the order of the branch numbers, so that the order asked for
    // changes nothing.
    let mut prepared: Vec<&PreparedBranch> = prepared.iter().collect();
    prepared.sort_by_key(|p| p.id);
    // From home to whichever approach's pre-cut pose RRT-Connect reaches
    // (as the per-branch study's rrtconnect does), every reachable branch's
    // at once.
    let outs = crate::jobs::map_in_order(&prepared, threads, |p| {
        p.pose.chosen.as_ref().map(|pose| {
            let goals: Vec<Joints> = pose.approaches.iter().map(Approach::pre_cut).collect();
            plan(&home, &goals, 0, p.id)
        })
    });
    for (p, out) in prepared.into_iter().zip(outs) {
        let id = p.id;
        let (Some(pose), Some((out, work))) = (p.pose.chosen.clone(), out) else {
            unreachable.push(id);
            continue;
        };
        planned += 1;
        configurations += work;
        let out = match out {
            Ok(path) => path,
            Err(e) => {
                no_transit.push((id, e));
                continue;
            }
        };
        // RRT-Connect ends exactly at one of the goals, the pre-cut poses.
        let approach = approach_ending(&pose.approaches, out.last().expect("a path"), robot)
            .expect("RRT-Connect ends at a pre-cut pose");
        let t = orchard.obstacle_index(id).expect("a branch");
        let cut_space = ArmSpace::new(robot, orchard.obstacles(), Some(t), cfg.contact_margin);
        let insertion = approach.line.insertion(approach.pre_cut_index());
        let insertion_time = time_path(&cut_space, &insertion, 0.0).out;
        home_legs.push(transit(None, Some(id), out, false));
        cuts.push(TourCut {
            branch: id,
            pose,
            approach,
            insertion,
            insertion_time,
            pre_cut_index: 0,
            cut_index: 0,
        });
    }
    if cuts.is_empty() {
        return Err(TourFailure::NothingReachable);
    }
    if cuts.len() > MAX_CUTS {
        return Err(TourFailure::TooMany(cuts.len()));
    }
    let n = cuts.len();
    // legs[a][b]: place a → place b, place 0 = home, 1 + i = cut i's pre-cut
    // pose. A pair RRT-Connect cannot join goes through home.
    let mut legs: Vec<Vec<Option<Transit>>> = vec![vec![None; n + 1]; n + 1];
    for (k, leg) in home_legs.into_iter().enumerate() {
        let mut back = leg.path.clone();
        back.reverse();
        legs[k + 1][0] = Some(transit(leg.to, None, back, false));
        legs[0][k + 1] = Some(leg);
    }
    // Every pair's direct transit and its time, at once.
    let pairs: Vec<(usize, usize)> = (1..=n)
        .flat_map(|a| (a + 1..=n).map(move |b| (a, b)))
        .collect();
    let direct = crate::jobs::map_in_order(&pairs, threads, |&(a, b)| {
        let (ia, ib) = (cuts[a - 1].branch, cuts[b - 1].branch);
        let pb = cuts[b - 1].approach.pre_cut();
        let (path, work) = plan(&cuts[a - 1].approach.pre_cut(), &[pb], ia, ib);
        let timed = path.map(|path| {
            let time = time_path(&transit_space, &path, 0.0).out;
            (path, time)
        });
        (timed, work)
    });
    let mut via_home = 0;
    for (&(a, b), (planned_pair, work)) in pairs.iter().zip(direct) {
        let (ia, ib) = (cuts[a - 1].branch, cuts[b - 1].branch);
        planned += 1;
        configurations += work;
        let through = || {
            let mut path = legs[a][0].as_ref().expect("planned").path.clone();
            path.extend(legs[0][b].as_ref().expect("planned").path.iter().skip(1));
            path
        };
        let home_time = cost_of(&legs, a, 0) + cost_of(&legs, 0, b);
        // The direct motion when RRT-Connect finds one no slower than going
        // through home (so the tour is never slower than the paper's
        // one-by-one way).
        let (path, through_home, time) = match planned_pair {
            Ok((path, time)) if time <= home_time => (path, false, Some(time)),
            _ => {
                via_home += 1;
                (through(), true, None)
            }
        };
        let mut back = path.clone();
        back.reverse();
        legs[b][a] = Some(transit(Some(ib), Some(ia), back, through_home));
        legs[a][b] = Some(timed(Some(ia), Some(ib), path, through_home, time));
    }
    let cost = |a: usize, b: usize| cost_of(&legs, a, b);
    let home_cost: Vec<f64> = (1..=n).map(|k| cost(0, k)).collect();
    let between: Vec<Vec<f64>> = (1..=n)
        .map(|a| {
            (1..=n)
                .map(|b| if a == b { 0.0 } else { cost(a, b) })
                .collect()
        })
        .collect();
    let (order, _) = held_karp(&home_cost, &between);
    let visit = |k: usize| 2.0 * cuts[k].insertion_time + orchard.dwell;
    let one_by_one_time: f64 = (0..n).map(|k| 2.0 * home_cost[k] + visit(k)).sum();
    // The trajectory: home → (transit, insertion, back out) per cut → home.
    let mut path = vec![home];
    let mut chosen_legs = Vec::new();
    let mut visited = Vec::new();
    let mut total_time = 0.0;
    let mut min_clearance = f64::INFINITY;
    let mut at = 0;
    for &k in &order {
        let leg = legs[at][k + 1].clone().expect("planned");
        min_clearance = min_clearance.min(transit_space.min_clearance_along(&leg.path));
        path.extend(leg.path.iter().skip(1));
        total_time += leg.time + visit(k);
        chosen_legs.push(leg);
        let mut cut = cuts[k].clone();
        let t = orchard.obstacle_index(cut.branch).expect("a branch");
        let cut_space = ArmSpace::new(robot, orchard.obstacles(), Some(t), cfg.contact_margin);
        min_clearance = min_clearance.min(cut_space.min_clearance_along(&cut.insertion));
        cut.pre_cut_index = path.len() - 1;
        path.extend(cut.insertion.iter().skip(1));
        cut.cut_index = path.len() - 1;
        path.extend(cut.insertion.iter().rev().skip(1));
        visited.push(cut);
        at = k + 1;
    }
    let back = legs[at][0].clone().expect("planned");
    min_clearance = min_clearance.min(transit_space.min_clearance_along(&back.path));
    path.extend(back.path.iter().skip(1));
    total_time += back.time;
    chosen_legs.push(back);
    Ok(Tour {
        cuts: visited,
        unreachable,
        legs: chosen_legs,
        path_length: transit_space.tcp_length(&path),
        path,
        total_time,
        one_by_one_time,
        transits_planned: planned,
        via_home,
        no_transit,
        min_clearance,
        compute_time_ms: t0.elapsed().as_secs_f64() * 1e3,
        configurations,
    })
}

#[cfg(test)]
mod tests {
    use super::held_karp;

    /// Against every permutation of five cuts with asymmetric costs.
    #[test]
    fn held_karp_is_exact() {
        let home = [3.0, 1.0, 4.0, 1.5, 2.5];
        let between: Vec<Vec<f64>> = (0..5)
            .map(|i| (0..5).map(|j| ((i * 7 + j * 3) % 5) as f64 + 0.5).collect())
            .collect();
        let (order, cost) = held_karp(&home, &between);
        let tour_cost = |p: &[usize]| {
            home[p[0]] + p.windows(2).map(|w| between[w[0]][w[1]]).sum::<f64>() + home[p[4]]
        };
        assert!((tour_cost(&order) - cost).abs() < 1e-12);
        let mut best = f64::INFINITY;
        let mut p = [0, 1, 2, 3, 4];
        // Heap's algorithm over all 120 orders.
        fn heap(k: usize, p: &mut [usize; 5], f: &mut dyn FnMut(&[usize; 5])) {
            if k == 1 {
                f(p);
                return;
            }
            for i in 0..k {
                heap(k - 1, p, f);
                if k.is_multiple_of(2) {
                    p.swap(i, k - 1)
                } else {
                    p.swap(0, k - 1)
                }
            }
        }
        heap(5, &mut p, &mut |q| best = best.min(tour_cost(q)));
        assert!((best - cost).abs() < 1e-12, "{best} vs {cost}");
        let mut sorted = order.clone();
        sorted.sort();
        assert_eq!(sorted, [0, 1, 2, 3, 4]);
    }
}
