//! `cargo xtask home`: the search that reconstructs the pruning paper's home
//! configuration (`kinoplan_study::home`), and why its IK branch.

use anyhow::Result;
use kinoplan_study::home::{
    HomeCandidate, HomeCriteria, HomeGrid, assess, rounded_degrees, search,
};
use kinoplan_study::jobs::{map_in_order, threads};
use kinoplan_study::orchard::Orchard;
use kinoplan_study::prune::{Method, StudyOptions, study_branch};
use kinoplan_ur5::{IkBranch, Robot};

const TRIALS: usize = 4;

fn line(c: &HomeCandidate) -> String {
    format!(
        "{:?} | {:.1} | ({:.0}, {:.0}, {:.0}) | {} | {:.0} | {:.0} |",
        rounded_degrees(&c.q),
        c.score * 1000.0,
        c.tcp.x * 1000.0,
        c.tcp.y * 1000.0,
        c.tcp.z * 1000.0,
        c.to_cuts
            .iter()
            .map(|(id, d)| format!("{id}: {:.0}", d * 1000.0))
            .collect::<Vec<_>>()
            .join(", "),
        c.clearance * 1000.0,
        c.self_clearance * 1000.0,
    )
}

/// Run the search and print its report (markdown) to stdout.
pub fn home(top: usize) -> Result<()> {
    let robot = Robot::load(&crate::repo_root().join("configs/ur5e.toml"))?;
    let scene = Orchard::load(&crate::repo_root().join("configs/orchard.toml"))?;
    let wanted = HomeCriteria::default();
    let any = HomeCriteria {
        ik_branch: None,
        ..wanted.clone()
    };
    let grid = HomeGrid::default();
    let t0 = std::time::Instant::now();
    let all = search(&robot, &scene, &any, &grid);
    kinoplan_cli::outln!(
        "# The reconstructed home\n\nCommand: `cargo xtask home --top {top}`. {} configurations of {} grid poses meet the criteria \
         (≥ {:.0} mm from the tree, self-clearance ≥ {:.0} mm, nothing below z = 0, |sin θ5|, |sin θ3| ≥ {}, the wrist ≥ {:.0} mm \
         from the base axis, the TCP nearer than {} mm to the cuts of branches {} and {}, branch {} the farthest of {}, {}, {}); \
         searched in {:.1} s. Score = the smallest margin (mm).\n",
        all.len(),
        grid.x.2 * grid.y.2 * grid.z.2 * grid.yaw_deg.len() * grid.pitch_deg.len(),
        wanted.min_clearance * 1000.0,
        wanted.min_self_clearance * 1000.0,
        wanted.min_sin,
        wanted.min_wrist_radius * 1000.0,
        wanted
            .paper_smoothed
            .map(|(_, l)| format!("{:.0}", l * 1000.0))
            .join(" / "),
        wanted.paper_smoothed[0].0,
        wanted.paper_smoothed[1].0,
        wanted.farthest.0,
        wanted.farthest.0,
        wanted.farthest.1[0],
        wanted.farthest.1[1],
        t0.elapsed().as_secs_f64()
    )?;
    // The best of each IK branch, and whether the paper's RRT (which
    // follows IK continuously from home, on home's branch) reaches 2, 6, 8.
    kinoplan_cli::outln!(
        "## The best home of each IK branch, and the paper's RRT from it\n\n\
         RRT and smoothing from that home to the cuts of branches 2, 6 and 8 (searched poses), seeds 1–{TRIALS}: the RRT's successes and the mean smoothed TCP path (the paper: 257 and 382 mm for 2 and 6).\n\n\
         | IK branch | home (deg) | score | TCP (mm) | to the cuts (mm) | clearance (mm) | self (mm) | rrt 2 / 6 / 8 | smoothed 2 / 6 / 8 (mm) |\n|---|---|---|---|---|---|---|---|---|"
    )?;
    let best: Vec<(IkBranch, &HomeCandidate)> = IkBranch::all()
        .into_iter()
        .filter_map(|b| all.iter().find(|c| c.ik_branch == Some(b)).map(|c| (b, c)))
        .collect();
    // Per IK branch: its row, whether the RRT reached all three cuts every
    // time, and the sum of the mean smoothed lengths to 2 and 6 (mm).
    let rows: Vec<(IkBranch, String, bool, f64)> = map_in_order(&best, threads(0), |(b, c)| {
        let options = StudyOptions {
            home: ("candidate".into(), c.q),
            ..StudyOptions::defaults(&scene, &robot)
        };
        let mut rrt = Vec::new();
        let mut smooth = Vec::new();
        let mut all_reached = true;
        let mut to_2_and_6 = 0.0;
        for id in [2, 6, 8] {
            let s = study_branch(
                &scene,
                &robot,
                id,
                &[Method::Rrt, Method::Smooth],
                TRIALS,
                1,
                &options,
            );
            let ok: Vec<f64> = s
                .trials
                .iter()
                .filter(|t| t[1].success)
                .map(|t| t[1].path_length_mm)
                .collect();
            let reached = s.trials.iter().filter(|t| t[0].success).count();
            all_reached &= reached == TRIALS;
            rrt.push(format!("{reached}/{TRIALS}"));
            let mean = ok.iter().sum::<f64>() / ok.len() as f64;
            if id != 8 {
                to_2_and_6 += mean;
            }
            smooth.push(if ok.is_empty() {
                "—".to_string()
            } else {
                format!("{mean:.0}")
            });
        }
        let row = format!(
            "| {} | {} {} | {} |",
            b.label(),
            line(c),
            rrt.join(" / "),
            smooth.join(" / ")
        );
        (*b, row, all_reached, to_2_and_6)
    });
    for r in &rows {
        kinoplan_cli::outln!("{}", r.1)?;
    }
    let pick = rows
        .iter()
        .filter(|r| r.2 && r.3.is_finite())
        .min_by(|a, b| a.3.total_cmp(&b.3));
    match pick {
        Some((b, _, _, sum)) => kinoplan_cli::outln!(
            "\nOf the IK branches whose best home lets the paper's RRT reach all three cuts in every trial, \
             {} has the shortest smoothed paths to branches 2 and 6 ({sum:.0} mm together): the criteria's IK branch{}.",
            b.label(),
            if wanted.ik_branch == Some(*b) {
                ""
            } else {
                " would be this one, not the criteria's"
            }
        )?,
        None => kinoplan_cli::outln!(
            "\nNo IK branch's best home lets the RRT reach all three cuts in every trial."
        )?,
    }
    let label = wanted.ik_branch.map_or("any".into(), |b| b.label());
    kinoplan_cli::outln!(
        "\n## The best {top} on {label}\n\n| home (deg) | score | TCP (mm) | to the cuts (mm) | clearance (mm) | self (mm) |\n|---|---|---|---|---|---|"
    )?;
    let chosen: Vec<&HomeCandidate> = all
        .iter()
        .filter(|c| wanted.ik_branch.is_none() || c.ik_branch == wanted.ik_branch)
        .take(top)
        .collect();
    for c in &chosen {
        kinoplan_cli::outln!("| {}", line(c))?;
    }
    if let Some(first) = chosen.first() {
        let deg = rounded_degrees(&first.q);
        let q = deg.map(f64::to_radians);
        let ok = assess(&robot, &scene, &wanted, &q);
        kinoplan_cli::outln!(
            "\nFor `[homes]` of configs/orchard.toml (0.1°): `reconstructed = {deg:?}`; rounded, it {}.",
            match ok {
                Ok(c) => format!(
                    "still meets every criterion (score {:.1} mm)",
                    c.score * 1000.0
                ),
                Err(e) => format!("fails: {e}"),
            }
        )?;
        let shipped = scene.home_for(&robot, Some("reconstructed")).map(|h| h.1);
        if let Ok(s) = shipped {
            kinoplan_cli::outln!(
                "The shipped one is {}.",
                if rounded_degrees(&s) == deg {
                    "this one"
                } else {
                    "a different one"
                }
            )?;
        }
    }
    Ok(())
}
