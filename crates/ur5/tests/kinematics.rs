//! FK against independent reference values, IK round trips and singular poses.

use std::f64::consts::{FRAC_PI_2, PI};
use std::path::Path;

use kinoplan_ur5::fk::{Dh, Pose, from_rotation_vector, pose_error};
use kinoplan_ur5::ik::{BranchFailure, nearest_representative};
use kinoplan_ur5::{Joints, Robot, Vec3};
use proptest::prelude::*;

fn robot(name: &str) -> Robot {
    Robot::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../configs")
            .join(name),
    )
    .unwrap()
}

/// Reference flange poses of the UR5e (rows of the 3×4 [R | p], m).
///
/// Computed with an independent plain-Python implementation of UR's standard
/// DH product (T_i = Rz(θ)·Tz(d)·Tx(a)·Rx(α), UR5e table), not with this
/// crate. The zero configuration also matches Universal Robots' published
/// zero pose of the UR5e: flange at (−817.2, −232.9, 62.8) mm.
const REFERENCE: [(Joints, [[f64; 4]; 3]); 5] = [
    (
        [0.0; 6],
        [
            [1.0, 0.0, 0.0, -0.8172],
            [0.0, 0.0, -1.0, -0.2329],
            [0.0, 1.0, 0.0, 0.0628],
        ],
    ),
    (
        [0.0, -FRAC_PI_2, 0.0, -FRAC_PI_2, 0.0, 0.0],
        [
            [-1.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, -1.0, -0.2329],
            [0.0, -1.0, 0.0, 1.0794],
        ],
    ),
    (
        [0.1, -1.2, 1.5, -0.3, 1.57, 0.5],
        [
            [
                0.088307388898,
                -0.048242546426,
                -0.994924349778,
                -0.611830464523,
            ],
            [
                -0.873128259765,
                0.476992142263,
                -0.100625733387,
                -0.195436809823,
            ],
            [0.479425538604, 0.877582561890, 0.0, 0.343013586483],
        ],
    ),
    (
        [-2.0, -0.7, -1.9, 2.2, -0.4, 3.0],
        [
            [
                -0.023916181262,
                0.160284204272,
                -0.986781125749,
                -0.207919217015,
            ],
            [
                0.874148937094,
                0.482283454984,
                0.057151595135,
                0.086453296826,
            ],
            [
                0.485068708588,
                -0.861226824309,
                -0.151646645326,
                0.531538368128,
            ],
        ],
    ),
    (
        [1.0, -2.5, 2.0, 0.5, 2.5, -1.0],
        [
            [
                0.038219473172,
                0.059523302750,
                -0.997494986604,
                0.010817466670,
            ],
            [
                -0.538948841354,
                -0.839363088719,
                -0.070737201668,
                -0.082182717114,
            ],
            [-0.841470984808, 0.540302305868, 0.0, 0.505181357485],
        ],
    ),
];

#[test]
fn fk_matches_reference_values() {
    let r = robot("ur5e.toml");
    assert_eq!(r.dh, Dh::ur5e());
    for (q, m) in REFERENCE {
        let t = r.flange(&q).to_homogeneous();
        for i in 0..3 {
            for j in 0..4 {
                assert!(
                    (t[(i, j)] - m[i][j]).abs() < 1e-9,
                    "q = {q:?} [{i},{j}]: {} vs {}",
                    t[(i, j)],
                    m[i][j]
                );
            }
        }
        // Every frame chains to the flange, and the TCP is 175 mm along the flange z.
        let f = r.frames(&q);
        assert!(pose_error(f.flange(), &r.flange(&q)).0 < 1e-15);
        let z = f.flange().rotation.matrix().column(2).into_owned();
        let expected = f.flange().translation.vector + z * 0.175;
        assert!((f.tcp.translation.vector - expected).norm() < 1e-12);
    }
}

#[test]
fn classic_ur5_file_loads() {
    let r = robot("ur5.toml");
    assert_eq!(r.dh.d, [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823]);
    // Zero pose of the classic UR5: (a2 + a3, −(d4 + d6), d1 − d5).
    let p = r.flange(&[0.0; 6]).translation.vector;
    assert!(
        (p - Vec3::new(-0.81725, -0.19145, -0.005491)).norm() < 1e-9,
        "{p}"
    );
}

fn joints() -> impl Strategy<Value = Joints> {
    prop::array::uniform6(-PI..PI)
}

fn contains_mod_2pi(sols: &[Joints], q: &Joints) -> bool {
    sols.iter().any(|s| {
        s.iter().zip(q).all(|(a, b)| {
            let d = (a - b).rem_euclid(2.0 * PI);
            d < 1e-7 || 2.0 * PI - d < 1e-7
        })
    })
}

proptest! {
    #![proptest_config(kinoplan_testkit::proptest_config(2000))]

    /// The position-only chain is the full pose's translation to rounding,
    /// from the angles or from their (sin, cos), on both arms.
    #[test]
    fn tcp_position_is_the_pose_translation(q in joints()) {
        for r in [robot("ur5e.toml"), robot("ur5.toml")] {
            let pose = r.tcp_pose(&q).translation.vector;
            let p = r.tcp_position(&q);
            prop_assert!((p - pose).norm() <= 1e-14, "{} vs {}", p, pose);
            prop_assert_eq!(r.tcp_position_sc(&q.map(f64::sin_cos)), p);
        }
    }

    /// FK∘IK: away from singularities, IK of FK(q) contains q (mod 2π) and
    /// every solution reproduces the pose to 1e-9 m and 1e-9 rad.
    #[test]
    fn ik_of_fk_contains_q(q in joints()) {
        let r = robot("ur5e.toml");
        // Away from the wrist (|sin θ5|), elbow (|sin θ3|) and shoulder singularities.
        prop_assume!(q[4].sin().abs() > 0.05 && q[2].sin().abs() > 0.05);
        let target = r.flange(&q);
        let p05 = target.translation.vector - target.rotation.matrix().column(2) * r.dh.d[5];
        prop_assume!(p05.x.hypot(p05.y) > r.dh.d[3] + 0.02);
        let ik = r.ik_flange(&target, q[5]);
        let sols = ik.solutions();
        prop_assert!(contains_mod_2pi(&sols, &q), "q {:?} not among {:?}", q, sols);
        for s in &sols {
            prop_assert!(r.within_limits(s));
            let (dp, dr) = pose_error(&r.flange(s), &target);
            prop_assert!(dp < 1e-9 && dr < 1e-9, "error {dp:e} m {dr:e} rad for {s:?}");
        }
        // The nearest solution to q is q itself.
        let n = ik.nearest(&q, &r.limits).unwrap();
        prop_assert!(n.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-7), "{n:?} vs {q:?}");
    }

    /// The analytic TCP Jacobian equals central differences of the TCP
    /// position (step 1e-6 rad, whose error is ~1e-12 m/rad here), and its
    /// position is the TCP pose's. Fails with the axis of frame j + 1 in
    /// column j (the modified-DH reading) or the flange instead of the TCP.
    #[test]
    fn tcp_jacobian_matches_central_differences(q in joints()) {
        let r = robot("ur5e.toml");
        let (p, jac) = r.tcp_jacobian(&q);
        prop_assert!((p - r.tcp_pose(&q).translation.vector).norm() < 1e-12);
        let h = 1e-6;
        for (j, col) in jac.iter().enumerate() {
            let (mut up, mut down) = (q, q);
            up[j] += h;
            down[j] -= h;
            let fd = (r.tcp_pose(&up).translation.vector - r.tcp_pose(&down).translation.vector)
                / (2.0 * h);
            prop_assert!((fd - col).norm() < 1e-8, "column {j}: {col:?} vs {fd:?}");
        }
    }

    /// The TCP's velocity along a straight joint-space motion changes no
    /// faster than [`Robot::tcp_speed_change_bound_at`] from its start (no
    /// larger than the configuration-free [`Robot::tcp_speed_change_bound`]):
    /// between 512 steps of the motion (velocities from the analytic
    /// Jacobian) for the UR5e's TCP and for one far outside the cutter
    /// (0.3 m aside, 0.4 m ahead). Fails with the TCP offset left out of the
    /// link chain. (The bound is 1.9–70× the largest change seen, every
    /// joint's term at its worst alignment, so a slightly low bound would
    /// pass: what it is for, timing, checks its own result against the true
    /// peak in `peak_tcp_speed_is_bounded_and_tight`.)
    #[test]
    fn tcp_velocity_changes_within_its_bound(
        q in joints(),
        dir in prop::array::uniform6(-1.0..1.0f64),
        scale in prop::sample::select(vec![0.05, 0.3, 1.0, 3.0]),
        far in any::<bool>(),
    ) {
        let mut r = robot("ur5e.toml");
        if far {
            r.tcp = Pose::from_parts(
                nalgebra::Translation3::new(0.3, 0.0, 0.4),
                r.tcp.rotation,
            );
        }
        let dq: Joints = dir.map(|d| d * scale);
        let global = r.tcp_speed_change_bound(&dq);
        let bound = r.tcp_speed_change_bound_at(&r.dh.frames(&q), &dq);
        prop_assert!(bound <= global, "{bound} above the global bound {global}");
        let velocity = |s: f64| {
            let qs: Joints = std::array::from_fn(|j| q[j] + s * dq[j]);
            let (_, jac) = r.tcp_jacobian(&qs);
            (0..6).fold(Vec3::zeros(), |v, j| v + jac[j] * dq[j])
        };
        let n = 512;
        let mut prev = velocity(0.0);
        for k in 1..=n {
            let v = velocity(k as f64 / n as f64);
            let change = (v - prev).norm() * n as f64;
            prop_assert!(change <= bound * (1.0 + 1e-9) + 1e-12, "|dv/ds| ≥ {change} > {bound} at step {k}");
            prev = v;
        }
    }

    /// TCP poses round-trip too.
    #[test]
    fn tcp_ik_round_trips(q in joints()) {
        let r = robot("ur5e.toml");
        prop_assume!(q[4].sin().abs() > 0.05 && q[2].sin().abs() > 0.05);
        let target = r.tcp_pose(&q);
        for s in r.ik_tcp(&target, 0.0).solutions() {
            let (dp, dr) = pose_error(&r.tcp_pose(&s), &target);
            prop_assert!(dp < 1e-9 && dr < 1e-9);
        }
    }

    /// At and near singularities (wrist: θ5 ≈ 0 or π; elbow: θ3 ≈ 0; shoulder:
    /// wrist centre near the d4 cylinder): no NaN, no panic, and every returned
    /// solution reproduces the pose.
    #[test]
    fn singular_poses_are_handled(q in joints(), eps in prop::sample::select(vec![0.0, 1e-14, 1e-10, 1e-7, 1e-4]), kind in 0..3usize, pref in -PI..PI) {
        let r = robot("ur5e.toml");
        let mut q = q;
        match kind {
            0 => q[4] = if q[4] > 0.0 { eps } else { PI - eps },
            1 => q[2] = eps,
            _ => {}
        }
        let target = r.flange(&q);
        let ik = r.ik_flange(&target, pref);
        for b in &ik.branches {
            match b {
                Ok(s) => {
                    prop_assert!(s.iter().all(|v| v.is_finite()));
                    let (dp, dr) = pose_error(&r.flange(s), &target);
                    prop_assert!(dp < 1e-7 && dr < 1e-7, "error {dp:e} {dr:e}");
                }
                Err(BranchFailure::Numerical { .. }) => {}
                Err(_) => {}
            }
        }
        prop_assert!(!ik.solutions().is_empty(), "a reachable pose has a solution");
        if kind == 0 && eps == 0.0 {
            prop_assert!(ik.wrist_singular);
        }
    }

    /// The branch-and-bound IK returns exactly the solution the full IK's
    /// `nearest` chooses (bits compared), for references near the pose's own
    /// configuration (the RRT's and the approach lines' case) and anywhere,
    /// at and near singularities (where branches coincide and ties decide),
    /// and with joint limits that rule branches out. It fails when a branch
    /// is closed by a bound that is not one (the margin made negative) or
    /// when ties keep the last branch instead of the first.
    #[test]
    fn ik_nearest_is_the_full_ik_nearest_bit_for_bit(
        q in joints(),
        eps in prop::sample::select(vec![0.0, 1e-14, 1e-10, 1e-7, 1e-4]),
        kind in 0..4usize,
        noise in prop::array::uniform6(-0.3..0.3f64),
        far in prop::array::uniform6(-6.0..6.0f64),
        near_reference: bool,
        narrow: bool,
        pref in -PI..PI,
    ) {
        let r = robot("ur5e.toml");
        let mut q = q;
        match kind {
            0 => q[4] = if q[4] > 0.0 { eps } else { PI - eps },
            1 => q[2] = eps,
            2 => q[4] = 0.0,
            _ => {}
        }
        let target = r.flange(&q);
        let reference: Joints = if near_reference {
            std::array::from_fn(|i| q[i] + noise[i])
        } else {
            far
        };
        // The robot's limits, or ones that leave some branches no value.
        let limits = if narrow {
            [(-PI, PI), (-PI, 0.5), (-2.0, 2.0), (-PI, PI), (-PI, PI), (-1.0, 4.0)]
        } else {
            r.limits
        };
        let full = r.dh.ik(&target, &limits, pref).nearest(&reference, &limits);
        let fast = r.dh.ik_nearest(&target, &limits, pref, &reference);
        let bits = |x: Option<Joints>| x.map(|v| v.map(f64::to_bits));
        prop_assert_eq!(bits(fast), bits(full), "reference {:?}", reference);
    }

    /// Unreachable and arbitrary poses never give NaN or a wrong solution.
    #[test]
    fn arbitrary_poses_are_safe(p in prop::array::uniform3(-1.5..1.5f64), rv in prop::array::uniform3(-3.0..3.0f64)) {
        let r = robot("ur5e.toml");
        let target = from_rotation_vector(Vec3::from(p), Vec3::from(rv));
        let ik = r.ik_flange(&target, 0.0);
        for s in ik.solutions() {
            let (dp, dr) = pose_error(&r.flange(&s), &target);
            prop_assert!(dp < 1e-9 && dr < 1e-9);
        }
    }

    #[test]
    fn nearest_representative_stays_in_limits(q in joints(), reference in prop::array::uniform6(-6.0..6.0f64)) {
        let limits = [(-2.0 * PI, 2.0 * PI); 6];
        let n = nearest_representative(&q, &reference, &limits).unwrap();
        for i in 0..6 {
            prop_assert!(n[i] >= limits[i].0 && n[i] <= limits[i].1);
            prop_assert!(((n[i] - q[i]) / (2.0 * PI)).fract().abs() < 1e-9 || ((n[i] - q[i]) / (2.0 * PI)).fract().abs() > 1.0 - 1e-9);
            // No other representative in limits is nearer.
            for k in [-2.0, -1.0, 1.0, 2.0] {
                let v = n[i] + k * 2.0 * PI;
                if v >= limits[i].0 && v <= limits[i].1 {
                    prop_assert!((v - reference[i]).abs() >= (n[i] - reference[i]).abs() - 1e-12);
                }
            }
        }
    }
}

/// θ5 = 0 is a wrist singularity: θ6 takes the caller's preference whenever
/// the elbow can reach with it.
#[test]
fn wrist_singularity_takes_the_preference() {
    let r = robot("ur5e.toml");
    let q = [0.3, -1.2, 1.0, -0.5, 0.0, 0.4];
    let target = r.flange(&q);
    for pref in [0.4, 0.45, 0.3] {
        let ik = r.ik_flange(&target, pref);
        assert!(ik.wrist_singular);
        let sols = ik.solutions();
        assert!(
            sols.iter()
                .any(|s| s[4].abs() < 1e-9 && (s[5] - pref).abs() < 1e-9),
            "{pref}: {sols:?}"
        );
        for s in &sols {
            let (dp, dr) = pose_error(&r.flange(s), &target);
            assert!(dp < 1e-9 && dr < 1e-9);
        }
    }
}

/// UR's upright home is singular at the wrist (θ5 = 0) and the elbow
/// (stretched): whatever the preference, IK still finds it.
#[test]
fn upright_home_is_found_from_any_preference() {
    let r = robot("ur5e.toml");
    let q = [0.0, -FRAC_PI_2, 0.0, -FRAC_PI_2, 0.0, 0.0];
    let target = r.flange(&q);
    for pref in [0.0, 0.7, -2.0, 3.0] {
        let sols = r.ik_flange(&target, pref).solutions();
        assert!(!sols.is_empty(), "{pref}");
        for s in &sols {
            let (dp, dr) = pose_error(&r.flange(s), &target);
            assert!(dp < 1e-7 && dr < 1e-7, "{pref}: {dp:e} {dr:e}");
        }
    }
}

#[test]
fn unreachable_poses_say_why() {
    let r = robot("ur5e.toml");
    // 2 m away: beyond the elbow's reach.
    let far = Pose::translation(2.0, 0.0, 0.3);
    let ik = r.ik_flange(&far, 0.0);
    assert!(ik.solutions().is_empty());
    assert!(
        ik.branches
            .iter()
            .all(|b| matches!(b, Err(BranchFailure::ElbowUnreachable { .. }))),
        "{:?}",
        ik.branches
    );
    // Wrist centre on the base axis: inside the d4 cylinder.
    let inside = Pose::translation(0.0, 0.0, 0.5 + r.dh.d[5]);
    let ik = r.ik_flange(&inside, 0.0);
    assert!(
        ik.branches
            .iter()
            .all(|b| matches!(b, Err(BranchFailure::ShoulderUnreachable { .. }))),
        "{:?}",
        ik.branches
    );
}

#[test]
fn joint_limits_filter_solutions() {
    let mut r = robot("ur5e.toml");
    let q = [0.3, -1.0, 1.2, -1.5, 1.0, 0.4];
    let target = r.flange(&q);
    let all = r.ik_flange(&target, 0.0).solutions().len();
    // Forbid negative elbow angles: some branches must now report joint 3.
    r.limits[2] = (0.0, PI);
    let ik = r.ik_flange(&target, 0.0);
    assert!(ik.solutions().len() < all);
    assert!(
        ik.branches
            .iter()
            .any(|b| matches!(b, Err(BranchFailure::JointLimits { joint: 3, .. })))
    );
    assert!(ik.solutions().iter().all(|s| s[2] >= 0.0));
}
