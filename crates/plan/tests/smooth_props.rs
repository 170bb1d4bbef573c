//! Property tests of the simplifiers' measure of how far a span lies from
//! its direct motion (`kinoplan_plan::arm::smooth::deviation_from_motion`),
//! which lets a shortcut over a span within `ON_THE_MOTION_TOLERANCE` of it
//! keep the path's own proofs. Its soundness in use is
//! checked where the simplifiers run on planned paths (`kinoplan-study`'s
//! `arm_props`: every output motion proved and densely re-checked, and the
//! same paths as the plain rules that prove every join).

use kinoplan_plan::arm::lerp;
use kinoplan_plan::arm::smooth::{ON_THE_MOTION_TOLERANCE, deviation_from_motion};
use kinoplan_ur5::Joints;
use proptest::prelude::*;

fn joints() -> impl Strategy<Value = Joints> {
    prop::array::uniform6(-6.0..6.0f64)
}

/// Sorted parameters in [0, 1], at least two.
fn params() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(0.0..=1.0f64, 2..12).prop_map(|mut s| {
        s.sort_by(f64::total_cmp);
        s
    })
}

proptest! {
    #![proptest_config(kinoplan_testkit::proptest_config(512))]

    /// Points placed on the motion in order lie on it to rounding (within
    /// 1e-14 rad for joints within ±6 rad); the motion from a configuration
    /// to itself has no deviation.
    #[test]
    fn points_of_the_motion_in_order_are_on_it(a in joints(), b in joints(), s in params()) {
        prop_assume!(a.iter().zip(&b).any(|(x, y)| (x - y).abs() > 1e-3));
        let mids: Vec<Joints> = s.iter().map(|&t| lerp(&a, &b, t)).collect();
        let e = deviation_from_motion(&a, &mids, &b);
        prop_assert!(e.is_some_and(|e| e <= 1e-2 * ON_THE_MOTION_TOLERANCE), "{e:?}");
        prop_assert_eq!(deviation_from_motion(&a, &mids, &a), None);
        prop_assert_eq!(deviation_from_motion(&a, &[], &a), None);
    }

    /// A point off the motion by a thousand times the tolerance, across it,
    /// lies that far from it; a point beyond its end, or two points out of
    /// order, have no deviation.
    #[test]
    fn points_off_the_motion_or_out_of_order_are_not(
        a in joints(),
        b in joints(),
        s in params(),
        across in joints(),
        which in any::<prop::sample::Index>(),
    ) {
        let d: Joints = std::array::from_fn(|k| b[k] - a[k]);
        let dd: f64 = d.iter().map(|x| x * x).sum();
        prop_assume!(dd > 1e-2);
        let k = which.index(s.len());
        let mut mids: Vec<Joints> = s.iter().map(|&t| lerp(&a, &b, t)).collect();
        // Across: `across` less its part along the motion, scaled so that
        // its largest joint is 1e-9 rad.
        let along = across.iter().zip(&d).map(|(x, y)| x * y).sum::<f64>() / dd;
        let off: Joints = std::array::from_fn(|j| across[j] - along * d[j]);
        let size = off.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        prop_assume!(size > 1e-6);
        let moved: Joints = std::array::from_fn(|j| mids[k][j] + off[j] * (1e3 * ON_THE_MOTION_TOLERANCE / size));
        let mut off_mids = mids.clone();
        off_mids[k] = moved;
        let e = deviation_from_motion(&a, &off_mids, &b).expect("in order");
        prop_assert!((e / (1e3 * ON_THE_MOTION_TOLERANCE) - 1.0).abs() < 1e-3, "{e}");
        // Beyond the end.
        let mut beyond = mids.clone();
        beyond.push(lerp(&a, &b, 1.01));
        prop_assert_eq!(deviation_from_motion(&a, &beyond, &b), None);
        // Out of order: the first and last of points at least 0.01 apart.
        if s[s.len() - 1] - s[0] >= 0.01 {
            let last = mids.len() - 1;
            mids.swap(0, last);
            prop_assert_eq!(deviation_from_motion(&a, &mids, &b), None);
        }
    }
}
