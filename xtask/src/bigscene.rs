//! `cargo xtask bigscene`: a large fixed-wing scenario for the size limits
//! (the hardening issue's 100 000 obstacles over 140 km), written as a
//! scenario file. Seeded (ChaCha8): the same arguments give the same file.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Result, bail};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Write a scenario of `obstacles` spheres (radius 20–120 m, anywhere in a
/// square of `extent_m` and 0–500 m high) with the start and destination in
/// opposite corners, 1 km in from the edges, each clear of every sphere by
/// 300 m; the planner tables ask for RRT* trees of `rrt_nodes` and allow
/// 240 s.
pub fn bigscene(
    obstacles: usize,
    extent_m: f64,
    rrt_nodes: usize,
    seed: u64,
    out: &Path,
) -> Result<()> {
    if !(extent_m.is_finite() && extent_m > 3000.0 && extent_m <= 1e9) {
        bail!("--extent-km: must be more than 3 km and at most 1e6 km");
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let l = extent_m;
    let (start, goal) = ([1000.0, 1000.0], [l - 1000.0, l - 1000.0]);
    let mut t = String::new();
    let _ = writeln!(
        t,
        "# cargo xtask bigscene --obstacles {obstacles} --extent-km {} --rrt-nodes {rrt_nodes} --seed {seed}\n\
         name = \"big-{obstacles}\"\n[workspace]\nmin = [0.0, 0.0, 0.0]\nmax = [{l:.1}, {l:.1}, 500.0]\n\
         [vehicle]\nspeed = 15.0\nsample_time = 1.0\nmin_turn_radius = 45.0\nvertical_turn_divisor = 3.0\nsafety_radius = 10.0\n\
         [start]\nposition = [{:.1}, {:.1}, 250.0]\nheading = [1.0, 1.0, 0.0]\n[goal]\nposition = [{:.1}, {:.1}, 250.0]\n\
         [fpp]\ntime_limit_s = 240.0\n[rrtstar]\nmax_nodes = {rrt_nodes}\nmax_reruns = 2\ntime_limit_s = 240.0",
        extent_m / 1000.0,
        start[0],
        start[1],
        goal[0],
        goal[1]
    );
    let mut n = 0;
    while n < obstacles {
        let (x, y, z, r): (f64, f64, f64, f64) = (
            rng.random_range(0.0..l),
            rng.random_range(0.0..l),
            rng.random_range(0.0..500.0),
            rng.random_range(20.0..120.0),
        );
        let far = |p: [f64; 2]| (x - p[0]).hypot(y - p[1]) >= r + 300.0;
        if !(far(start) && far(goal)) {
            continue;
        }
        let _ = writeln!(
            t,
            "[[obstacles]]\nkind = \"sphere\"\ncenter = [{x:.1}, {y:.1}, {z:.1}]\nradius = {r:.1}"
        );
        n += 1;
    }
    std::fs::write(out, t)?;
    kinoplan_cli::outln!("wrote {} ({obstacles} spheres)", out.display())?;
    Ok(())
}
