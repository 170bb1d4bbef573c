//! The pruning figure: the tree and the TCP paths in three orthographic
//! views (top x–y, front x–z, side y–z), millimetres.

use anyhow::{Result, anyhow};
use kinoplan_geom::Vec3;
use kinoplan_plan::arm::lerp;
use kinoplan_study::orchard::Orchard;
use kinoplan_study::prune::BranchStudy;
use kinoplan_ur5::{Joints, Robot};
use plotters::prelude::*;

/// Distinct series colours (matplotlib's tab10, its light tab20 companions,
/// then plotters' 99-colour palette): one per branch × method curve.
pub fn color(k: usize) -> RGBColor {
    const LIGHT: [RGBColor; 10] = [
        RGBColor(174, 199, 232),
        RGBColor(255, 187, 120),
        RGBColor(152, 223, 138),
        RGBColor(255, 152, 150),
        RGBColor(197, 176, 213),
        RGBColor(196, 156, 148),
        RGBColor(247, 182, 210),
        RGBColor(199, 199, 199),
        RGBColor(219, 219, 141),
        RGBColor(158, 218, 229),
    ];
    const TAB10: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    if k < TAB10.len() {
        TAB10[k]
    } else if k < 2 * TAB10.len() {
        LIGHT[k - TAB10.len()]
    } else {
        let c = Palette99::pick(k - 2 * TAB10.len()).to_rgba();
        RGBColor(c.0, c.1, c.2)
    }
}

const TRUNK: RGBColor = RGBColor(120, 80, 40);
const BRANCH: RGBColor = RGBColor(150, 110, 60);
const ARM: RGBColor = RGBColor(90, 90, 110);

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing the figure: {e}")
}

/// The configuration of `path` whose TCP is nearest `target`: the cut.
fn cut_configuration(robot: &Robot, path: &[Joints], target: &Vec3) -> Option<Joints> {
    path.iter().copied().min_by(|a, b| {
        let da = (robot.tcp_pose(a).translation.vector - target).norm();
        let db = (robot.tcp_pose(b).translation.vector - target).norm();
        da.total_cmp(&db)
    })
}

/// The tree and every successful method's TCP path (first trial), as SVG
/// text; `home` is the configuration the paths start from. The arm is drawn
/// at each branch's cut (of its first successful method).
pub fn render_figure(
    orchard: &Orchard,
    robot: &Robot,
    home: &Joints,
    studies: &[BranchStudy],
) -> Result<String> {
    let mut curves = Vec::new();
    let mut arms = Vec::new();
    for s in studies {
        let mut arm_drawn = false;
        for m in &s.trials[0] {
            if m.success {
                let k = curves.len();
                curves.push((
                    format!("branch {} {}", s.branch, m.method.name()),
                    k,
                    m.path.as_slice(),
                ));
                if !arm_drawn && let Some(q) = cut_configuration(robot, &m.path, &s.target) {
                    arms.push(q);
                    arm_drawn = true;
                }
            }
        }
    }
    let targets: Vec<Vec3> = studies.iter().map(|s| s.target).collect();
    draw(orchard, robot, home, &targets, &curves, &arms, "TCP paths")
}

/// Draw the tree, the cut points `targets`, the TCP curves of `curves`
/// (label, colour index, joint path whose motions are straight in joint
/// space) and the arm (its capsules and cutter) at each configuration of
/// `arms`, in three orthographic views and a legend beside them.
pub fn draw(
    orchard: &Orchard,
    robot: &Robot,
    home: &Joints,
    targets: &[Vec3],
    curves: &[(String, usize, &[Joints])],
    arms: &[Joints],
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
        let root = SVGBackend::with_string(&mut svg, (1760, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(
                &format!("{}: {what} in {} (mm)", robot.name, orchard.name),
                ("sans-serif", 20),
            )
            .map_err(err)?;
        let (views_area, legend_area) = root.split_horizontally(1500);
        let panels = views_area.split_evenly((1, 3));
        let geometry: Vec<_> = arms.iter().map(|q| robot.geometry(q)).collect();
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
            // Pixels per millimetre, to draw capsules at their true width.
            let px_per_mm = c.plotting_area().get_pixel_range().0.len() as f64 / (xr.1 - xr.0);
            let width =
                |radius_m: f64| ((2.0 * radius_m * 1000.0 * px_per_mm).round() as u32).max(1);
            let seg = |a: Vec3, b: Vec3, w: u32, col: ShapeStyle| {
                LineSeries::new([pr(&(a * 1000.0)), pr(&(b * 1000.0))], col.stroke_width(w))
            };
            c.draw_series(seg(
                orchard.trunk.a,
                orchard.trunk.b,
                width(orchard.trunk.radius),
                TRUNK.into(),
            ))
            .map_err(err)?;
            for b in &orchard.branches {
                c.draw_series(seg(
                    b.cylinder.a,
                    b.cylinder.b,
                    width(b.cylinder.radius).max(2),
                    BRANCH.into(),
                ))
                .map_err(err)?;
            }
            // The arm at each cut: its capsules at their width, the cutter's
            // boxes by their edges.
            for g in &geometry {
                for cap in &g.capsules {
                    let outline = crate::svg_fw::stadium(
                        pr(&(cap.a * 1000.0)),
                        pr(&(cap.b * 1000.0)),
                        cap.radius * 1000.0,
                    );
                    c.draw_series(std::iter::once(Polygon::new(
                        outline,
                        ARM.mix(0.35).filled(),
                    )))
                    .map_err(err)?;
                }
                for obb in [g.tool, g.jaws].into_iter().flatten() {
                    for (a, b) in obb.edges() {
                        c.draw_series(seg(a, b, 1, ARM.into())).map_err(err)?;
                    }
                }
            }
            for (_, k, pts) in &curves {
                let col = color(*k);
                c.draw_series(LineSeries::new(pts.iter().map(pr), col.stroke_width(2)))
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
            // Branch numbers beside the branch's outer end, offset along the
            // branch so that neighbouring labels do not sit on each other.
            for b in &orchard.branches {
                let (a, e) = (b.cylinder.a * 1000.0, b.cylinder.b * 1000.0);
                let d = e - a;
                let along = d.normalize() * 25.0;
                let at = e + along;
                c.draw_series(std::iter::once(Text::new(
                    format!("{}", b.id),
                    pr(&at),
                    ("sans-serif", 12),
                )))
                .map_err(err)?;
            }
        }
        // The legend, beside the views: every series and marker explained.
        let mut l = ChartBuilder::on(&legend_area)
            .margin(10)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)
            .map_err(err)?;
        let nothing = || std::iter::empty::<Circle<(f64, f64), i32>>();
        l.draw_series(nothing())
            .map_err(err)?
            .label("trunk")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 14, y)], TRUNK.stroke_width(6)));
        l.draw_series(nothing())
            .map_err(err)?
            .label("branch (number)")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 14, y)], BRANCH.stroke_width(3)));
        l.draw_series(nothing())
            .map_err(err)?
            .label("robot base")
            .legend(|(x, y)| TriangleMarker::new((x + 7, y), 6, BLACK.filled()));
        l.draw_series(nothing())
            .map_err(err)?
            .label("home (TCP)")
            .legend(|(x, y)| Circle::new((x + 7, y), 4, BLACK.filled()));
        l.draw_series(nothing())
            .map_err(err)?
            .label("cut point")
            .legend(|(x, y)| Cross::new((x + 7, y), 5, BLACK.stroke_width(2)));
        if !arms.is_empty() {
            l.draw_series(nothing())
                .map_err(err)?
                .label("arm at the cut")
                .legend(|(x, y)| {
                    PathElement::new([(x, y), (x + 14, y)], ARM.mix(0.35).stroke_width(8))
                });
        }
        for (name, k, _) in &curves {
            let col = color(*k);
            l.draw_series(nothing())
                .map_err(err)?
                .label(name.to_string())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 14, y)], col.stroke_width(2)));
        }
        l.configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE)
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}
