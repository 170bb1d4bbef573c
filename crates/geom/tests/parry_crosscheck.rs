//! Cross-checks of every kernel against parry3d-f64 and against dense sampling.
//!
//! Two properties per kernel:
//! * agreement with parry's independent implementation within a tolerance
//!   (1e-9 for closed forms parry also computes in closed form, 1e-6 where parry
//!   falls back to GJK);
//! * clearance is never over-estimated: the segment value is never above the
//!   point value at any sample along the segment.

use kinoplan_geom::shapes::obb_obb_distance;
use kinoplan_geom::{
    Aabb, Capsule, Cylinder, First, Mat3, Obb, ObstacleSet, Shape, SignedDistance, Sphere, Vec3,
};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query;
use parry3d_f64::shape as ps;
use proptest::prelude::*;

fn v3(range: f64) -> impl Strategy<Value = Vec3> {
    (-range..range, -range..range, -range..range).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn pv(v: &Vec3) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// A random rotation from a random axis and angle.
fn rotation() -> impl Strategy<Value = Mat3> {
    (v3(1.0), 0.0..std::f64::consts::PI).prop_filter_map("axis", |(axis, angle)| {
        let n = axis.norm();
        (n > 1e-3).then(|| {
            *nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle)
                .matrix()
        })
    })
}

fn pose_of(center: &Vec3, rot: &Mat3) -> Pose {
    let m = parry3d_f64::math::Mat3::from_cols(
        Vector::new(rot[(0, 0)], rot[(1, 0)], rot[(2, 0)]),
        Vector::new(rot[(0, 1)], rot[(1, 1)], rot[(2, 1)]),
        Vector::new(rot[(0, 2)], rot[(1, 2)], rot[(2, 2)]),
    );
    Pose::from_parts(pv(center), parry3d_f64::math::Rot3::from_mat3(&m))
}

/// parry's cylinder is along local y, centred at the origin.
fn parry_cylinder(c: &Cylinder) -> (Pose, ps::Cylinder) {
    let axis = c.b - c.a;
    let h = axis.norm();
    let rot = parry3d_f64::math::Rot3::from_rotation_arc(Vector::Y, pv(&(axis / h)));
    (
        Pose::from_parts(pv(&((c.a + c.b) * 0.5)), rot),
        ps::Cylinder::new(h / 2.0, c.radius),
    )
}

fn parry_distance(p1: &Pose, s1: &dyn ps::Shape, p2: &Pose, s2: &dyn ps::Shape) -> f64 {
    query::distance(p1, s1, p2, s2).unwrap().distance
}

fn parry_intersects(p1: &Pose, s1: &dyn ps::Shape, p2: &Pose, s2: &dyn ps::Shape) -> bool {
    query::intersection_test(p1, s1, p2, s2)
        .unwrap()
        .intersecting
}

/// Signed distance to a parry shape's boundary (negative inside).
fn parry_signed_point(pose: &Pose, s: &dyn ps::Shape, p: &Vec3) -> f64 {
    let proj = s.project_point(pose, pv(p), false);
    let d = (proj.point - pv(p)).length();
    if proj.is_inside { -d } else { d }
}

/// Min of the point distance at 2001 samples: an upper bound of the segment value.
fn sampled_min<S: SignedDistance>(s: &S, a: &Vec3, b: &Vec3) -> f64 {
    (0..=2000)
        .map(|i| s.point_distance(&(a + (b - a) * (i as f64 / 2000.0))))
        .fold(f64::INFINITY, f64::min)
}

/// The minimum over the segment by three levels of dense sampling, each level
/// zooming on the best sample of the one before (valid for convex functions):
/// an upper bound of the true minimum, within about 1e-9 of it.
fn refined_min<S: SignedDistance>(s: &S, a: &Vec3, b: &Vec3) -> f64 {
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let n = 2000;
        // The best sample of this level (not of all levels), to zoom on.
        let (mut level_best, mut best_t) = (f64::INFINITY, lo);
        for i in 0..=n {
            let t = lo + (hi - lo) * (i as f64 / n as f64);
            let d = s.point_distance(&(a + (b - a) * t));
            if d < level_best {
                level_best = d;
                best_t = t;
            }
        }
        best = best.min(level_best);
        let w = (hi - lo) / n as f64;
        lo = (best_t - w).max(0.0);
        hi = (best_t + w).min(1.0);
    }
    best
}

/// Two-sided check against sampling, independent of parry: the segment value is
/// never above any sample (never over-estimated) and within 1e-8 of the refined
/// sampled minimum.
fn check_sampled<S: SignedDistance>(
    s: &S,
    a: &Vec3,
    b: &Vec3,
    ours: f64,
) -> Result<(), TestCaseError> {
    let sampled = sampled_min(s, a, b).min(refined_min(s, a, b));
    prop_assert!(
        ours <= sampled + 1e-12,
        "over-estimated: ours {ours} sampled {sampled}"
    );
    prop_assert!(
        ours >= sampled - 1e-8,
        "too low: ours {ours} sampled {sampled}"
    );
    Ok(())
}

/// Compare a segment value with parry's: equal when separated, both report
/// overlap when ours is clearly negative.
/// `tol` is relative for distances above 1 (parry's GJK stops at a relative
/// tolerance).
fn check_against(
    ours: f64,
    theirs: f64,
    intersecting: bool,
    tol: f64,
) -> Result<(), TestCaseError> {
    let tol = tol * ours.abs().max(1.0);
    if ours > tol {
        prop_assert!(!intersecting, "ours {ours} but parry intersects");
        prop_assert!((ours - theirs).abs() <= tol, "ours {ours} parry {theirs}");
    } else if ours < -tol {
        prop_assert!(intersecting, "ours {ours} but parry separated at {theirs}");
    } else {
        prop_assert!(theirs <= 2.0 * tol, "ours {ours} parry {theirs}");
    }
    Ok(())
}

proptest! {
    #![proptest_config(kinoplan_testkit::proptest_config(512))]

    #[test]
    fn sphere_segment(c in v3(3.0), r in 0.1..2.0f64, a in v3(5.0), b in v3(5.0)) {
        let s = Sphere { center: c, radius: r };
        let ours = s.segment_distance(&a, &b);
        let seg = ps::Segment::new(pv(&a), pv(&b));
        let ball = ps::Ball::new(r);
        let cp = Pose::from_translation(pv(&c));
        let id = Pose::IDENTITY;
        check_against(ours, parry_distance(&id, &seg, &cp, &ball), parry_intersects(&id, &seg, &cp, &ball), 1e-9)?;
        check_sampled(&s, &a, &b, ours)?;
        prop_assert!((s.point_distance(&a) - parry_signed_point(&cp, &ball, &a)).abs() < 1e-9);
    }

    #[test]
    fn capsule_segment(ca in v3(3.0), cb in v3(3.0), r in 0.1..1.5f64, a in v3(5.0), b in v3(5.0)) {
        let s = Capsule { a: ca, b: cb, radius: r };
        let ours = s.segment_distance(&a, &b);
        let seg = ps::Segment::new(pv(&a), pv(&b));
        let cap = ps::Capsule::new(pv(&ca), pv(&cb), r);
        let id = Pose::IDENTITY;
        // parry uses GJK for this pair, which stops at a relative gap of about
        // 1e-6: agreement to 1e-5 (check_sampled is the precise check).
        check_against(ours, parry_distance(&id, &seg, &id, &cap), parry_intersects(&id, &seg, &id, &cap), 1e-5)?;
        check_sampled(&s, &a, &b, ours)?;
        prop_assert!((s.point_distance(&a) - parry_signed_point(&id, &cap, &a)).abs() < 1e-9);
    }

    #[test]
    fn cylinder_segment(ca in v3(3.0), cb in v3(3.0), r in 0.1..1.5f64, a in v3(5.0), b in v3(5.0)) {
        prop_assume!((cb - ca).norm() > 0.2);
        let s = Cylinder { a: ca, b: cb, radius: r };
        let ours = s.segment_distance(&a, &b);
        let (cp, cyl) = parry_cylinder(&s);
        let seg = ps::Segment::new(pv(&a), pv(&b));
        let id = Pose::IDENTITY;
        // parry uses GJK for this pair, which stops at a relative gap of about
        // 1e-6: agreement to 1e-5 (check_sampled is the precise check).
        check_against(ours, parry_distance(&id, &seg, &cp, &cyl), parry_intersects(&id, &seg, &cp, &cyl), 1e-5)?;
        check_sampled(&s, &a, &b, ours)?;
        prop_assert!((s.point_distance(&a) - parry_signed_point(&cp, &cyl, &a)).abs() < 1e-9);
    }

    /// The closed-form first steps bracket the exact distances: an exact
    /// first step is the distance, bounds hold it between them (the
    /// deferred queries prune by the upper bound and refine from the
    /// lower), for segments and boxes near a cylinder's caps and sides.
    #[test]
    fn first_steps_bracket_the_distance(ca in v3(1.0), cb in v3(1.0), r in 0.01..0.3f64, a in v3(1.5), b in v3(1.5), he in v3(0.3), rot in rotation(), bound in prop::option::of(0.0..0.5f64)) {
        prop_assume!((cb - ca).norm() > 0.05);
        let cy = Cylinder { a: ca, b: cb, radius: r };
        let shape = Shape::Cylinder(cy);
        let exact = cy.segment_distance(&a, &b);
        let bound = bound.unwrap_or(f64::INFINITY);
        match shape.segment_distance_first(&a, &b, bound) {
            First::Exact(d) => prop_assert!((d - exact).abs() < 1e-12, "exact {d} vs {exact}"),
            First::Bounds { lower, upper } => {
                prop_assert!(lower <= exact + 1e-12 && exact <= upper + 1e-12, "{lower} {exact} {upper}");
            }
        }
        let o = Obb { center: a, rotation: rot, half_extents: he.abs().add_scalar(0.01) };
        let exact = shape.obb_distance(&o);
        match shape.obb_distance_first(&o, bound) {
            First::Exact(d) => {
                prop_assert!(d < bound, "exact {d} at or above the bound {bound}");
                prop_assert!((d - exact).abs() < 1e-9, "exact {d} vs {exact}");
            }
            First::Bounds { lower, upper } => {
                prop_assert!(lower <= exact + 1e-12 && exact <= upper + 1e-9, "{lower} {exact} {upper}");
            }
        }
    }

    #[test]
    fn cylinder_rim_cases(r in 0.2..1.0f64, h in 0.5..3.0f64, off in 0.0..2.0f64, lift in 0.01..1.0f64, dir in v3(1.0)) {
        // Segments near a cap: the case the closed form does not cover.
        let s = Cylinder { a: Vec3::zeros(), b: Vec3::new(0.0, 0.0, h), radius: r };
        let mid = Vec3::new(r + off * 0.1, 0.0, h + lift);
        let a = mid - dir;
        let b = mid + dir;
        let ours = s.segment_distance(&a, &b);
        let (cp, cyl) = parry_cylinder(&s);
        let seg = ps::Segment::new(pv(&a), pv(&b));
        let id = Pose::IDENTITY;
        check_against(ours, parry_distance(&id, &seg, &cp, &cyl), parry_intersects(&id, &seg, &cp, &cyl), 1e-5)?;
        check_sampled(&s, &a, &b, ours)?;
    }

    #[test]
    fn box_segment(c in v3(2.0), he in (0.1..2.0f64, 0.1..2.0f64, 0.1..2.0f64), rot in rotation(), a in v3(5.0), b in v3(5.0)) {
        let half = Vec3::new(he.0, he.1, he.2);
        let s = Obb { center: c, rotation: rot, half_extents: half };
        let ours = s.segment_distance(&a, &b);
        let pose = pose_of(&c, &rot);
        let cub = ps::Cuboid::new(pv(&half));
        let seg = ps::Segment::new(pv(&a), pv(&b));
        let id = Pose::IDENTITY;
        check_against(ours, parry_distance(&id, &seg, &pose, &cub), parry_intersects(&id, &seg, &pose, &cub), 1e-7)?;
        check_sampled(&s, &a, &b, ours)?;
        prop_assert!((s.point_distance(&a) - parry_signed_point(&pose, &cub, &a)).abs() < 1e-9);
        // The axis-aligned special case.
        let ab = Aabb::new(c - half, c + half);
        let ours_aabb = ab.segment_distance(&a, &b);
        let ap = Pose::from_translation(pv(&c));
        check_against(ours_aabb, parry_distance(&id, &seg, &ap, &cub), parry_intersects(&id, &seg, &ap, &cub), 1e-7)?;
    }

    /// The slab-piece closed form against the vertex/edge enumeration.
    #[test]
    fn box_gap_matches_edge_enumeration(he in (0.1..2.0f64, 0.1..2.0f64, 0.1..2.0f64), a in v3(5.0), b in v3(5.0)) {
        let h = Vec3::new(he.0, he.1, he.2);
        let bx = Aabb::new(-h, h);
        let enumeration = bx.edges().iter().map(|(e0, e1)| kinoplan_geom::kernels::segment_segment(&a, &b, e0, e1).distance())
            .fold(bx.point_distance(&a).min(bx.point_distance(&b)), f64::min);
        match kinoplan_geom::shapes::segment_box_gap(&a, &b, &h) {
            Some(d) => prop_assert!((d - enumeration).abs() < 1e-9, "{d} vs {enumeration}"),
            None => prop_assert!(kinoplan_geom::kernels::segment_hits_aabb(&a, &b, &-h, &h)),
        }
    }

    #[test]
    fn box_box(c1 in v3(3.0), c2 in v3(3.0), h1 in v3(1.0), h2 in v3(1.0), r1 in rotation(), r2 in rotation()) {
        let h1 = h1.abs().add_scalar(0.1);
        let h2 = h2.abs().add_scalar(0.1);
        let p = Obb { center: c1, rotation: r1, half_extents: h1 };
        let q = Obb { center: c2, rotation: r2, half_extents: h2 };
        let ours = obb_obb_distance(&p, &q);
        let (pp, pq) = (pose_of(&c1, &r1), pose_of(&c2, &r2));
        let (bp, bq) = (ps::Cuboid::new(pv(&h1)), ps::Cuboid::new(pv(&h2)));
        check_against(ours, parry_distance(&pp, &bp, &pq, &bq), parry_intersects(&pp, &bp, &pq, &bq), 1e-6)?;
        // Penetration depth: minus the largest separation of the boxes'
        // extents over all directions, which one of the 15 axes attains, so
        // no direction may separate them more than `ours`: not parry's
        // contact normal, nor any of 800 spread over the sphere. (Parry's
        // contact depth itself is not the reference: on a case another seed
        // found, kept in the regressions file, it reports 0.95 mm less
        // overlap than every direction allows; a search over directions
        // gives ours to 1e-8.)
        if ours < -1e-6 {
            let t = c2 - c1;
            let extent = |b: &Obb, n: &Vec3| b.rotation.tr_mul(n).abs().dot(&b.half_extents);
            let sep = |n: &Vec3| t.dot(n).abs() - extent(&p, n) - extent(&q, n);
            let c = query::contact(&pp, &bp, &pq, &bq, 10.0).unwrap().unwrap();
            let normal = Vec3::new(c.normal1.x, c.normal1.y, c.normal1.z);
            prop_assert!(sep(&normal) <= ours + 1e-9, "parry's normal separates by {}, ours {ours}", sep(&normal));
            for k in 0..800 {
                // A Fibonacci lattice on the sphere.
                let z = 1.0 - (2 * k + 1) as f64 / 800.0;
                let phi = k as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
                let r = (1.0 - z * z).sqrt();
                let n = Vec3::new(r * phi.cos(), r * phi.sin(), z);
                prop_assert!(sep(&n) <= ours + 1e-9, "direction {n:?} separates by {}, ours {ours}", sep(&n));
            }
        }
    }

    #[test]
    fn box_capsule(c in v3(2.0), he in v3(1.0), rot in rotation(), ca in v3(4.0), cb in v3(4.0), r in 0.05..1.0f64) {
        let half = he.abs().add_scalar(0.1);
        let b = Obb { center: c, rotation: rot, half_extents: half };
        let shape = Shape::Capsule(Capsule { a: ca, b: cb, radius: r });
        let ours = shape.obb_distance(&b);
        let pose = pose_of(&c, &rot);
        let cub = ps::Cuboid::new(pv(&half));
        let cap = ps::Capsule::new(pv(&ca), pv(&cb), r);
        let id = Pose::IDENTITY;
        check_against(ours, parry_distance(&pose, &cub, &id, &cap), parry_intersects(&pose, &cub, &id, &cap), 1e-5)?;
    }

    /// Box–cylinder by certified GJK: within 1e-6 of parry's GJK when apart,
    /// never above the distance of any sampled pair of points, and ≤ 0 when
    /// they overlap (the depth is then a penetration measure, as for the
    /// other arm kernels, not the translational depth).
    #[test]
    fn box_cylinder(c in v3(2.0), he in v3(1.0), rot in rotation(), ca in v3(4.0), cb in v3(4.0), r in 0.05..1.0f64) {
        prop_assume!((cb - ca).norm() > 0.2);
        let half = he.abs().add_scalar(0.1);
        let b = Obb { center: c, rotation: rot, half_extents: half };
        let cy = Cylinder { a: ca, b: cb, radius: r };
        let ours = Shape::Cylinder(cy).obb_distance(&b);
        let pose = pose_of(&c, &rot);
        let (cp, cyl) = parry_cylinder(&cy);
        let cub = ps::Cuboid::new(pv(&half));
        if parry_intersects(&pose, &cub, &cp, &cyl) {
            prop_assert!(ours <= 1e-9, "ours {ours} but parry says they intersect");
        } else {
            let theirs = parry_distance(&pose, &cub, &cp, &cyl);
            // parry's GJK stops at a relative gap of a few 1e-6; its value is
            // realised by a pair of points, so ours is never above it, and our
            // own bounds close to 1e-9.
            prop_assert!((ours - theirs).abs() < 1e-5, "ours {ours} parry {theirs}");
            prop_assert!(ours <= theirs + 1e-12, "ours {ours} parry {theirs}");
            let bounds = kinoplan_geom::gjk::distance_bounds(&b, &cy, &[], f64::INFINITY);
            prop_assert!(bounds.upper - bounds.lower <= 1e-9, "{bounds:?}");
        }
        // Never above a realised distance: box surface samples against the
        // cylinder's exact point distance.
        let n = 8;
        let mut sampled = f64::INFINITY;
        for i in 0..=n {
            for j in 0..=n {
                for k in 0..=n {
                    let l = Vec3::new(
                        half.x * (2.0 * i as f64 / n as f64 - 1.0),
                        half.y * (2.0 * j as f64 / n as f64 - 1.0),
                        half.z * (2.0 * k as f64 / n as f64 - 1.0),
                    );
                    sampled = sampled.min(cy.point_distance(&(c + rot * l)));
                }
            }
        }
        prop_assert!(ours <= sampled + 1e-12, "ours {ours} sampled {sampled}");
    }

    /// Near-contact configurations, the hard case for a tolerance: a box
    /// beside a cylinder's rim or side at a small gap.
    #[test]
    fn box_cylinder_near_contact(gap in 1e-6..0.05f64, side in any::<bool>(), tilt in -1.2..1.2f64, r in 0.005..0.02f64) {
        let cy = Cylinder { a: Vec3::zeros(), b: Vec3::new(0.0, 0.0, 0.3), radius: r };
        let rot = *nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::y_axis(), tilt).matrix();
        let half = Vec3::new(0.025, 0.025, 0.025);
        // Place the box by its support point towards the cylinder.
        let dir = if side { Vec3::x() } else { Vec3::new(1.0, 0.0, 1.0).normalize() };
        let anchor = if side { Vec3::new(r, 0.0, 0.15) } else { Vec3::new(r, 0.0, 0.3) };
        let probe = Obb { center: Vec3::zeros(), rotation: rot, half_extents: half };
        let reach = kinoplan_geom::gjk::Support::support_value(&probe, &-dir);
        let b = Obb { center: anchor + dir * (gap + reach), ..probe };
        let ours = Shape::Cylinder(cy).obb_distance(&b);
        let pose = pose_of(&b.center, &rot);
        let (cp, cyl) = parry_cylinder(&cy);
        let theirs = parry_distance(&pose, &ps::Cuboid::new(pv(&half)), &cp, &cyl);
        // parry's GJK stops within a few 1e-7 here; ours within 1e-10.
        prop_assert!((ours - theirs).abs() < 1e-6, "ours {ours} parry {theirs}");
        prop_assert!(ours <= theirs + 1e-12, "ours {ours} parry {theirs}");
        // The plane at `gap` beyond the anchor separates them: never below it.
        prop_assert!(ours >= gap - 2e-10, "ours {ours} gap {gap}");
        if side {
            // Beside the lateral surface the gap is the exact distance.
            prop_assert!(ours <= gap + 1e-12, "ours {ours} gap {gap}");
        }
    }

    #[test]
    fn mixed_obstacle_set_matches_brute_force(
        items in prop::collection::vec((0..4u8, v3(20.0), v3(6.0), 0.2..3.0f64), 1..60),
        a in v3(25.0), d in v3(10.0), margin in -1.0..4.0f64,
    ) {
        let shapes: Vec<Shape> = items.iter().map(|(k, c, e, r)| match k {
            0 => Shape::Sphere(Sphere { center: *c, radius: *r }),
            1 => Shape::Capsule(Capsule { a: *c, b: c + e, radius: *r }),
            2 => Shape::Cylinder(Cylinder { a: *c, b: c + e.add_scalar(0.5), radius: *r }),
            _ => Shape::Aabb(Aabb::new(*c, c + e.abs().add_scalar(0.1))),
        }).collect();
        let set = ObstacleSet::new(shapes.clone(), None);
        let b = a + d;
        let brute = shapes.iter().map(|s| s.segment_distance(&a, &b)).fold(f64::INFINITY, f64::min);
        prop_assert_eq!(set.segment_clearance(&a, &b).distance, brute);
        prop_assert_eq!(set.segment_is_clear(&a, &b, margin), brute >= margin);
        for s in &shapes {
            prop_assert_eq!(s.segment_within(&a, &b, margin), s.segment_distance(&a, &b) < margin);
        }
    }

    /// The shapes `near_ball` keeps are all a segment inside the ball can
    /// come within the margin of: the test among them gives the full set's
    /// answer, for sets of spheres (flat and through the BVH) and of mixed
    /// shapes, with and without walls, for segments ending anywhere in the
    /// ball and on its sphere.
    #[test]
    fn segments_in_a_ball_need_only_the_shapes_near_it(
        items in prop::collection::vec((0..4u8, v3(20.0), v3(6.0), 0.2..3.0f64), 1..60),
        spheres_only in any::<bool>(), walls in any::<bool>(),
        center in v3(22.0), radius in 0.1..12.0f64, margin in -1.0..4.0f64,
        ends in prop::collection::vec((v3(1.0), 0.0..1.0f64, v3(1.0), 0.0..1.0f64, any::<bool>()), 1..24),
    ) {
        let shapes: Vec<Shape> = items.iter().map(|(k, c, e, r)| match (spheres_only, k) {
            (true, _) | (_, 0) => Shape::Sphere(Sphere { center: *c, radius: *r }),
            (_, 1) => Shape::Capsule(Capsule { a: *c, b: c + e, radius: *r }),
            (_, 2) => Shape::Cylinder(Cylinder { a: *c, b: c + e.add_scalar(0.5), radius: *r }),
            _ => Shape::Aabb(Aabb::new(*c, c + e.abs().add_scalar(0.1))),
        }).collect();
        let walls = walls.then_some(kinoplan_geom::WorkspaceBox { min: Vec3::repeat(-30.0), max: Vec3::repeat(30.0) });
        let set = ObstacleSet::new(shapes, walls);
        let mut near = Vec::new();
        set.near_ball(&center, radius, margin, &mut near);
        for (u, s, w, t, on_sphere) in ends {
            let (Some(u), Some(w)) = (u.try_normalize(1e-9), w.try_normalize(1e-9)) else { continue };
            // One end at the center (FPP's node) or inside; the other inside
            // or on the sphere.
            let a = center + u * (radius * s * s);
            let b = center + w * (radius * if on_sphere { 1.0 } else { t });
            prop_assert_eq!(
                set.segment_is_clear_among(&a, &b, margin, &near),
                set.segment_is_clear(&a, &b, margin),
                "near {:?}", near
            );
        }
    }

    #[test]
    fn obstacle_set_matches_brute_force(
        spheres in prop::collection::vec((v3(50.0), 0.5..8.0f64), 1..200),
        a in v3(60.0), d in v3(20.0), margin in -2.0..10.0f64, skip in 0..200usize,
    ) {
        // Sets of at most FLAT_SPHERES spheres are tested sphere by sphere,
        // larger ones through the BVH: both give the brute-force answer.
        let shapes: Vec<Shape> = spheres.iter().map(|(c, r)| Shape::Sphere(Sphere { center: *c, radius: *r })).collect();
        let set = ObstacleSet::new(shapes.clone(), None);
        let b = a + d;
        let brute = shapes.iter().map(|s| s.segment_distance(&a, &b)).fold(f64::INFINITY, f64::min);
        prop_assert_eq!(set.segment_clearance(&a, &b).distance, brute);
        prop_assert_eq!(set.segment_is_clear(&a, &b, margin), brute >= margin);
        // Skipping the nearest sphere, or any other.
        let nearest = (0..shapes.len())
            .min_by(|&i, &j| shapes[i].segment_distance(&a, &b).total_cmp(&shapes[j].segment_distance(&a, &b)))
            .unwrap();
        for skip in [nearest, skip % shapes.len()] {
            let others = shapes.iter().enumerate().filter(|&(i, _)| i != skip)
                .map(|(_, s)| s.segment_distance(&a, &b)).fold(f64::INFINITY, f64::min);
            prop_assert_eq!(set.segment_is_clear_except(&a, &b, margin, Some(skip)), others >= margin);
        }
    }
}

/// A random obstacle shape of every kind.
fn any_shape() -> impl Strategy<Value = Shape> {
    prop_oneof![
        (v3(2.0), 0.05..1.0f64)
            .prop_map(|(center, radius)| Shape::Sphere(Sphere { center, radius })),
        (v3(2.0), v3(2.0), 0.05..1.0f64).prop_map(|(a, b, radius)| Shape::Capsule(Capsule {
            a,
            b,
            radius
        })),
        (v3(2.0), v3(2.0), 0.05..1.0f64).prop_map(|(a, b, radius)| Shape::Cylinder(Cylinder {
            a,
            b,
            radius
        })),
        (v3(2.0), v3(1.0)).prop_map(|(c, h)| {
            let h = h.abs() + Vec3::repeat(0.05);
            Shape::Aabb(Aabb::new(c - h, c + h))
        }),
        (v3(2.0), v3(1.0), rotation()).prop_map(|(center, h, rotation)| Shape::Obb(Obb {
            center,
            rotation,
            half_extents: h.abs() + Vec3::repeat(0.05),
        })),
    ]
}

proptest! {
    #![proptest_config(kinoplan_testkit::proptest_config(1024))]

    /// Where a witness is given, its point lies on the moving body and
    /// translating the body by v changes the distance at the rate
    /// normal · v (central differences), for a segment against every shape
    /// and a box against spheres, capsules and cylinders. Rotations are
    /// checked through the arm's terms (`term_gradients_match_central_differences`).
    #[test]
    fn witnesses_give_the_distance_rate(
        shape in any_shape(),
        a in v3(4.0),
        b in v3(4.0),
        c in v3(3.0),
        he in v3(0.6),
        rot in rotation(),
        dir in v3(1.0),
    ) {
        prop_assume!(dir.norm() > 1e-3);
        let v = dir.normalize();
        let h = 1e-6;
        if let Some(w) = shape.segment_witness(&a, &b) {
            prop_assert!(kinoplan_geom::kernels::point_segment_distance(&w.point, &a, &b) <= 1e-9);
            prop_assert!((w.normal.norm() - 1.0).abs() <= 1e-12);
            let d0 = shape.segment_distance(&a, &b);
            if d0 > 1e-3 {
                let at = |s: f64| shape.segment_distance(&(a + v * s), &(b + v * s));
                let rate = (at(h) - at(-h)) / (2.0 * h);
                prop_assert!((rate - w.normal.dot(&v)).abs() <= 1e-5, "segment: rate {rate}, witness {}", w.normal.dot(&v));
            }
        }
        let o = Obb { center: c, rotation: rot, half_extents: he.abs() + Vec3::repeat(0.02) };
        if let Some(w) = shape.obb_witness(&o) {
            prop_assert!(o.point_distance(&w.point) <= 1e-9);
            let d0 = shape.obb_distance(&o);
            if d0 > 1e-3 {
                let at = |s: f64| shape.obb_distance(&Obb { center: c + v * s, ..o });
                let rate = (at(h) - at(-h)) / (2.0 * h);
                prop_assert!((rate - w.normal.dot(&v)).abs() <= 1e-5, "box: rate {rate}, witness {}", w.normal.dot(&v));
            }
        }
    }
}
