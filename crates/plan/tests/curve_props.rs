//! Property tests of waypoint thinning and of the flyable curve on FPP's
//! paths through random scenarios.

mod common;

use common::random_scenario;
use kinoplan_fixedwing::Scenario;
use kinoplan_fixedwing::curve::{Curve, CurveSettings, Kept, Piece, fillet, turn_rate_ratio};
use kinoplan_fixedwing::{Vec3, validate, wrap_angle, yaw_pitch};
use kinoplan_geom::SignedDistance;
use kinoplan_plan::Termination;
use kinoplan_plan::fw::fit::{FitSettings, fit_fillets};
use kinoplan_plan::fw::fpp::{FppSettings, solve};
use kinoplan_plan::fw::shortcut::{ShortcutSettings, shortcut};
use kinoplan_plan::fw::space::FwSpace;
use kinoplan_plan::fw::thin::{ThinSettings, thin};
use kinoplan_testkit::check_counting;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Run `test` on FPP's paths through 64 random scenarios (a bounded search;
/// a scenario FPP finds no path through is not exercised, one whose start
/// and goal coincide is rejected), each with its scenario, the generator
/// after the search and a thinning tolerance of 0–4 m; returns how many
/// were exercised.
fn for_fpp_paths(
    test: impl Fn(Scenario, Vec<Vec3>, ChaCha8Rng, f64) -> Result<(), TestCaseError>,
) -> u32 {
    check_counting(
        file!(),
        64,
        (random_scenario(), 0u64..1000, 0.0..4.0f64),
        |(rs, seed, tolerance)| {
            let s = rs.build();
            prop_assume!(s.is_some(), "start and goal coincide");
            let s = s.unwrap();
            let settings = FppSettings {
                max_nodes: 20_000,
                max_restarts: 5,
                ..FppSettings::default()
            };
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let Ok(r) = solve(&s, &settings, &mut rng, &Termination::none()) else {
                return Ok(false);
            };
            test(s, r.path, rng, tolerance).map(|()| true)
        },
    )
}

/// Thinning keeps a path flyable and within its tolerance, never adds
/// waypoints; the curve through it is continuous in position and direction
/// (G1), starts along the start's heading, ends at the destination, and its
/// certified clearance is a lower bound of the clearance at dense samples
/// and at least the safety radius on every piece it reports.
#[test]
fn thinned_paths_and_their_curves_are_safe() {
    let exercised = for_fpp_paths(|s, fpp_path, _, tolerance| {
        let space = FwSpace::new(&s);
        let t = thin(&space, &fpp_path, &ThinSettings { tolerance });
        let rep = validate(&s, &t.path);
        prop_assert!(rep.flyable(), "{:?}", rep.violations);
        prop_assert!(t.path.len() <= fpp_path.len());
        prop_assert!(t.max_deviation <= tolerance + 1e-12);

        let c = fillet(&s, &t.path, &CurveSettings::default());
        let safety = s.vehicle.safety_radius;
        let mut at = s.start;
        let mut dir: Option<Vec3> = None;
        for p in &c.pieces {
            let (a, b, d_in, d_out, clearance) = match *p {
                Piece::Line {
                    from,
                    to,
                    clearance,
                } => {
                    let d = (to - from).normalize();
                    (from, to, d, d, clearance)
                }
                Piece::Arc { arc, clearance, .. } => {
                    prop_assert!(arc.radius > 0.0);
                    // The turn-rate ratio is the largest of the yaw and
                    // pitch rates measured by finite differences along the
                    // arc: it bounds every one and is attained (to the
                    // differences' resolution, sweep/2000 of the arc).
                    let ratio = turn_rate_ratio(&arc, &s.vehicle);
                    let v = &s.vehicle;
                    let (yaw_limit, pitch_limit) = (
                        1.0 / v.min_turn_radius,
                        1.0 / (v.vertical_turn_divisor * v.min_turn_radius),
                    );
                    let k = 2000;
                    let ds = arc.sweep / k as f64;
                    let mut largest = 0.0f64;
                    for j in 0..k {
                        let (a, b) = (arc.tangent(j as f64 * ds), arc.tangent((j + 1) as f64 * ds));
                        let (ya, pa) = yaw_pitch(&a);
                        let (yb, pb) = yaw_pitch(&b);
                        let dl = arc.radius * ds;
                        let yaw_rate = wrap_angle(yb - ya).abs() / dl;
                        let pitch_rate = (pb - pa).abs() / dl;
                        prop_assert!(
                            yaw_rate <= ratio * yaw_limit * (1.0 + 1e-3) + 1e-9,
                            "yaw rate {yaw_rate} vs ratio {ratio}"
                        );
                        prop_assert!(
                            pitch_rate <= ratio * pitch_limit * (1.0 + 1e-3) + 1e-9,
                            "pitch rate {pitch_rate} vs ratio {ratio}"
                        );
                        largest = largest
                            .max(yaw_rate / yaw_limit)
                            .max(pitch_rate / pitch_limit);
                    }
                    if arc.sweep > 1e-3 {
                        prop_assert!(
                            largest >= ratio * (1.0 - 5e-3),
                            "ratio {ratio} not attained: rates up to {largest}"
                        );
                    }
                    (
                        arc.start(),
                        arc.end(),
                        arc.tangent(0.0),
                        arc.tangent(arc.sweep),
                        clearance,
                    )
                }
            };
            prop_assert!((a - at).norm() < 1e-6, "gap {}", (a - at).norm());
            match dir {
                Some(d) if c.kept().count() == 0 => {
                    prop_assert!((d - d_in).norm() < 1e-6, "kink {:?} {:?}", d, d_in)
                }
                None if c.corners[0].kept.is_none() => {
                    prop_assert!((d_in - s.start_heading).norm() < 1e-6)
                }
                _ => {}
            }
            prop_assert!(clearance >= safety - 1e-9, "piece clearance {clearance}");
            // Dense samples: the certified value never exceeds them.
            let sampled = (0..=200)
                .map(|k| {
                    let f = k as f64 / 200.0;
                    let q = match *p {
                        Piece::Line { from, to, .. } => from + (to - from) * f,
                        Piece::Arc { arc, .. } => arc.point(arc.sweep * f),
                    };
                    let walls = s.workspace.point_distance(&q);
                    s.obstacles()
                        .shapes()
                        .iter()
                        .map(|sh| sh.point_distance(&q))
                        .fold(walls, f64::min)
                })
                .fold(f64::INFINITY, f64::min);
            prop_assert!(clearance <= sampled + 1e-9, "{clearance} > {sampled}");
            at = b;
            dir = Some(d_out);
        }
        prop_assert!((at - s.goal).norm() < 1e-6);
        prop_assert!(c.min_clearance >= safety - 1e-9);
        // Arcs are R_min wherever their tangents fit; never far below, but
        // where the start's arc rejoins the polyline: a polyline that turns
        // at the limit for several steps from the start lies inside an
        // R_min arc's circle, so the arc reaches only a later waypoint, and
        // when no waypoint it reaches has room for its own fillet (the
        // straight way on to the next blocked) the first it reaches is
        // joined with what room there is (0.44 R_min on a case another seed
        // found, kept in the regressions file). The curve reports it.
        let r_min = s.vehicle.min_turn_radius;
        let joined = c.corners.iter().find(|k| k.index > 0 && !k.passed_by_start);
        for k in &c.corners {
            if k.radius.is_some_and(|r| r < 0.5 * r_min) {
                prop_assert!(
                    c.corners[0].radius.is_some()
                        && joined.map(|j| j.index) == Some(k.index)
                        && k.turn_rate_ratio.is_some_and(|x| x > 1.0)
                        && !c.rates_ok(),
                    "corner {} radius {:?} (R_min {r_min}): {:?}",
                    k.index,
                    k.radius,
                    c.corners
                );
            }
        }
        Ok(())
    });
    assert!(exercised >= 48, "only {exercised} of 64 exercised");
}

/// Fitting the fillets ([`fit_fillets`]) keeps the polyline flyable (by the
/// validator) with its waypoints, never keeps a corner the plain curve did
/// not nor pushes an arc beyond the turn rates, moves each waypoint at most
/// its settings' limit and only where a fillet came too close, and returns
/// the curve its polyline gives.
#[test]
fn fitted_fillets_keep_the_path_flyable() {
    let exercised = for_fpp_paths(|s, fpp_path, mut rng, tolerance| {
        let path = grazing_path(&s, &fpp_path, tolerance, &mut rng);
        let plain = fillet(&s, &path, &CurveSettings::default());
        let fit = FitSettings::default();
        let f = fit_fillets(&s, &path, &fit);
        let rep = validate(&s, &f.path);
        prop_assert!(rep.flyable(), "{:?}", rep.violations);
        prop_assert_eq!(f.path.len(), path.len());
        let was: Vec<usize> = plain.kept().map(|k| k.index).collect();
        prop_assert!(
            f.curve.kept().all(|k| was.contains(&k.index)),
            "a new kept corner"
        );
        // Within the rates as the curve judges them (`rates_ok`: the
        // start's arc is found to 1e-9 of its radius, so its ratio may be
        // 1 + 4e-10, as on a case another seed found, kept in the
        // regressions file), or no worse than before.
        prop_assert!(
            f.curve.max_turn_rate_ratio() <= plain.max_turn_rate_ratio().max(1.0 + 1e-9) + 1e-12,
            "an arc pushed beyond the turn rates: {} against {}",
            f.curve.max_turn_rate_ratio(),
            plain.max_turn_rate_ratio()
        );
        for m in &f.moved {
            prop_assert!(m.distance > 0.0 && m.distance <= fit.max_shift);
            prop_assert!(m.clearance_before < s.vehicle.safety_radius);
        }
        prop_assert_eq!(&f.curve, &fillet(&s, &f.path, &CurveSettings::default()));
        Ok(())
    });
    assert!(exercised >= 48, "only {exercised} of 64 exercised");
}

/// FPP's `path` shortcut, then thinned to `tolerance`: the segments that
/// graze safety spheres, as `planfw plan --simplify --thin` makes them.
fn grazing_path(s: &Scenario, path: &[Vec3], tolerance: f64, rng: &mut ChaCha8Rng) -> Vec<Vec3> {
    let short = shortcut(
        s,
        path,
        &ShortcutSettings::default(),
        rng,
        &Termination::none(),
    );
    thin(&FwSpace::new(s), &short, &ThinSettings { tolerance }).path
}

/// On the shipped scenarios (FPP, shortcutting and thinning to 2 m, seeds
/// 1–40), every corner the plain curve keeps because its fillet (or the
/// start's turn) would pass inside a safety radius is cleared by fitting,
/// each by moving a waypoint less than 0.5 m, and the fitted polyline stays
/// flyable. Fails with the fitting off, and with the start's turn left
/// out of it (scenario 1, seed 11). (The interior corners all clear along
/// the outward bisector; the other directions are `fit`'s unit tests'.)
#[test]
fn fitting_clears_every_grazing_corner_of_the_shipped_scenarios() {
    let (mut grazing, mut starts) = (0, 0);
    for name in ["scenario1.toml", "scenario2.toml"] {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../configs")
            .join(name);
        // The scenario without its planner tables (the study's, not the
        // scenario's).
        let text = std::fs::read_to_string(&file).unwrap();
        let mut keep = true;
        let scenario_only: String = text
            .lines()
            .filter(|l| {
                if l.starts_with('[') {
                    keep = !(l.starts_with("[fpp]") || l.starts_with("[rrtstar]"));
                }
                keep
            })
            .map(|l| format!("{l}\n"))
            .collect();
        let s = Scenario::from_toml_str(name, &scenario_only).unwrap();
        for seed in 1..=40u64 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let r = solve(&s, &FppSettings::default(), &mut rng, &Termination::none()).unwrap();
            let path = grazing_path(&s, &r.path, 2.0, &mut rng);
            let for_clearance = |c: &Curve| {
                c.kept()
                    .filter(|k| matches!(k.kept, Some(Kept::Clearance { .. })))
                    .map(|k| k.index)
                    .collect::<Vec<_>>()
            };
            let before = for_clearance(&fillet(&s, &path, &CurveSettings::default()));
            grazing += before.len();
            starts += before.iter().filter(|&&i| i == 0).count();
            let f = fit_fillets(&s, &path, &FitSettings::default());
            assert!(validate(&s, &f.path).flyable(), "{name} seed {seed}");
            assert_eq!(
                for_clearance(&f.curve).len(),
                0,
                "{name} seed {seed}: {:?}",
                f.curve.corners
            );
            assert!(
                f.moved.iter().all(|m| m.distance < 0.5),
                "{name} seed {seed}: {:?}",
                f.moved
            );
        }
    }
    assert!(grazing >= 4, "only {grazing} grazing corners");
    assert!(starts >= 1, "no start turn grazed ({grazing} corners did)");
}
