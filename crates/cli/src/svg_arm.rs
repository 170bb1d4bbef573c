//! The pruning figure: the tree and the TCP paths in three orthographic
//! views (top x–y, front x–z, side y–z), millimetres.

use anyhow::{Result, anyhow};
use kinoplan_geom::Vec3;
use kinoplan_plan::arm::lerp;
use kinoplan_study::orchard::Orchard;
use kinoplan_study::prune::BranchStudy;
use kinoplan_ur5::{Joints, Robot};
use plotters::prelude::*;

const COLORS: [RGBColor; 4] = [
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(31, 119, 180),
    RGBColor(148, 103, 189),
];

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing the figure: {e}")
}

/// The tree and every successful method's TCP path (first trial), as SVG
/// text; `home` is the configuration the paths start from.
pub fn render_figure(
    orchard: &Orchard,
    robot: &Robot,
    home: &Joints,
    studies: &[BranchStudy],
) -> Result<String> {
    let mut curves = Vec::new();
    for s in studies {
        for (k, m) in s.trials[0].iter().enumerate() {
            if m.success {
                curves.push((
                    format!("branch {} {}", s.branch, m.method.name()),
                    k,
                    m.path.as_slice(),
                ));
            }
        }
    }
    let targets: Vec<Vec3> = studies.iter().map(|s| s.target).collect();
    draw(orchard, robot, home, &targets, &curves, "TCP paths")
}

/// Draw the tree, the cut points `targets` and the TCP curves of `curves`
/// (label, colour index, joint path whose motions are straight in joint
/// space) in three orthographic views.
pub fn draw(
    orchard: &Orchard,
    robot: &Robot,
    home: &Joints,
    targets: &[Vec3],
    curves: &[(String, usize, &[Joints])],
    what: &str,
) -> Result<String> {
    // TCP curves, each motion densified.
    let curves: Vec<(&String, usize, Vec<Vec3>)> = curves
        .iter()
        .map(|(name, k, path)| {
            let mut pts = Vec::new();
            for w in path.windows(2) {
                for i in 0..=16 {
                    pts.push(
                        robot
                            .tcp_pose(&lerp(&w[0], &w[1], i as f64 / 16.0))
                            .translation
                            .vector
                            * 1000.0,
                    );
                }
            }
            (name, *k, pts)
        })
        .collect();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1500, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(
                &format!("{}: {what} in {} (mm)", robot.name, orchard.name),
                ("sans-serif", 20),
            )
            .map_err(err)?;
        let panels = root.split_evenly((1, 3));
        // (title, horizontal axis, vertical axis, horizontal range, vertical range)
        type View<'a> = (&'a str, usize, usize, (f64, f64), (f64, f64));
        let views: [View; 3] = [
            ("top (x, y)", 0, 1, (-900.0, 800.0), (-200.0, 900.0)),
            ("front (x, z)", 0, 2, (-900.0, 800.0), (0.0, 1150.0)),
            ("side (y, z)", 1, 2, (-200.0, 900.0), (0.0, 1150.0)),
        ];
        for (panel, (title, i, j, xr, yr)) in panels.iter().zip(views) {
            let mut c = ChartBuilder::on(panel)
                .caption(title, ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(45)
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
                .map_err(err)?;
            c.configure_mesh().draw().map_err(err)?;
            let pr = |v: &Vec3| (v[i], v[j]);
            let seg = |a: Vec3, b: Vec3, w: u32, col: RGBColor| {
                LineSeries::new([pr(&(a * 1000.0)), pr(&(b * 1000.0))], col.stroke_width(w))
            };
            c.draw_series(seg(
                orchard.trunk.a,
                orchard.trunk.b,
                6,
                RGBColor(120, 80, 40),
            ))
            .map_err(err)?;
            for b in &orchard.branches {
                c.draw_series(seg(b.cylinder.a, b.cylinder.b, 3, RGBColor(150, 110, 60)))
                    .map_err(err)?;
                let mid = (b.cylinder.a + b.cylinder.b) * 500.0;
                c.draw_series(std::iter::once(Text::new(
                    format!("{}", b.id),
                    pr(&mid),
                    ("sans-serif", 12),
                )))
                .map_err(err)?;
            }
            for t in targets {
                c.draw_series(std::iter::once(Cross::new(
                    pr(&(t * 1000.0)),
                    5,
                    BLACK.stroke_width(2),
                )))
                .map_err(err)?;
            }
            let home = robot.tcp_pose(home).translation.vector * 1000.0;
            c.draw_series(std::iter::once(Circle::new(pr(&home), 4, BLACK.filled())))
                .map_err(err)?;
            c.draw_series(std::iter::once(TriangleMarker::new(
                pr(&Vec3::zeros()),
                7,
                BLACK.filled(),
            )))
            .map_err(err)?;
            for (name, k, pts) in &curves {
                let col = COLORS[k % COLORS.len()];
                let s = c
                    .draw_series(LineSeries::new(pts.iter().map(pr), col.stroke_width(2)))
                    .map_err(err)?;
                if i == 0 && j == 1 {
                    s.label(name.to_string()).legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 14, y)], col.stroke_width(2))
                    });
                }
            }
            if i == 0 && j == 1 && !curves.is_empty() {
                c.configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .draw()
                    .map_err(err)?;
            }
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}
