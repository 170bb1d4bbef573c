//! The pruning paper's tree as obstacles, shared by the tests and benches.

use kinoplan_geom::{Cylinder, ObstacleSet, Shape, Vec3};
use kinoplan_ur5::{Body, Joints, Robot};

/// A point fixed to body `b` of the arm at `q`, inside it: the midpoint of a
/// capsule's axis, or the centre of a box (for tests that place obstacles
/// through a body).
#[allow(dead_code)]
pub fn body_center(r: &Robot, q: &Joints, b: Body) -> Vec3 {
    let g = r.geometry(q);
    match b {
        Body::Link(i) => (g.capsules[i].a + g.capsules[i].b) / 2.0,
        Body::Tool => g.tool.map_or(Vec3::zeros(), |o| o.center),
        Body::Jaws => g.jaws.map_or(Vec3::zeros(), |o| o.center),
    }
}

/// The 13 obstacles of the pruning paper's Table 2 (mm → m): the trunk (axis
/// near (−352, 406) mm from z = 500 to 1100 mm, Ø 50 mm) and the 12 branches.
pub fn paper_tree() -> ObstacleSet {
    let t: [[f64; 7]; 12] = [
        [15., -355., 415., 513., 338., 844., 448.],
        [18., -370., 402., 513., -789., 282., 533.],
        [14., -355., 430., 513., -324., -40., 451.],
        [16., -340., 402., 513., 92., 408., 539.],
        [17., -334., 410., 712., -604., 758., 647.],
        [14., -348., 394., 712., -746., 205., 643.],
        [17., -363., 440., 712., -282., -42., 715.],
        [18., -348., 394., 712., 33., 630., 716.],
        [15., -351., 415., 914., -137., 792., 885.],
        [14., -370., 397., 914., 741., 617., 893.],
        [15., -351., 382., 914., -510., -19., 902.],
        [13., -337., 397., 914., 43., 182., 900.],
    ];
    let mut shapes = vec![Shape::Cylinder(Cylinder {
        a: Vec3::new(-0.352, 0.406, 0.5),
        b: Vec3::new(-0.352, 0.406, 1.1),
        radius: 0.025,
    })];
    for b in t {
        shapes.push(Shape::Cylinder(Cylinder {
            a: Vec3::new(b[1], b[2], b[3]) / 1000.0,
            b: Vec3::new(b[4], b[5], b[6]) / 1000.0,
            radius: b[0] / 2000.0,
        }));
    }
    ObstacleSet::new(shapes, None)
}
