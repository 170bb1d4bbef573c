//! The fixed-wing figure: the paper's Figures 2–4 in one SVG.
//!
//! (a) top view of the obstacles and the path, start as a red cross and the
//! destination as a black one; (b) altitude along the path; (c) yaw and pitch
//! change per waypoint against θ_max and φ_max; (d) clearance per waypoint and
//! per segment against the safety radius.

use anyhow::{Result, anyhow};
use kinoplan_fixedwing::{PathReport, Scenario, Vec3};
use kinoplan_geom::{Shape, SignedDistance};
use plotters::prelude::*;

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing the figure: {e}")
}

fn circle(cx: f64, cy: f64, r: f64) -> Vec<(f64, f64)> {
    (0..=48)
        .map(|i| {
            let a = i as f64 / 48.0 * std::f64::consts::TAU;
            (cx + r * a.cos(), cy + r * a.sin())
        })
        .collect()
}

/// The convex hull of `pts` (Andrew's monotone chain), counter-clockwise.
fn hull(mut pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut lower: Vec<(f64, f64)> = Vec::new();
    for &p in &pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0.0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<(f64, f64)> = Vec::new();
    for &p in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0.0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

/// The colour of the flyable curve.
const CURVE: RGBColor = RGBColor(0, 150, 60);

/// Grey-blue shade of an altitude fraction `f` (0 floor, 1 ceiling): light
/// low, dark high.
fn altitude_shade(f: f64) -> RGBColor {
    let f = f.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    RGBColor(lerp(200.0, 40.0), lerp(205.0, 55.0), lerp(215.0, 95.0))
}

/// The outline of a capsule of radius `r` around the segment `a`–`b`
/// (already projected to the drawing plane): the hull of its end circles.
pub fn stadium(a: (f64, f64), b: (f64, f64), r: f64) -> Vec<(f64, f64)> {
    hull(
        circle(a.0, a.1, r)
            .into_iter()
            .chain(circle(b.0, b.1, r))
            .collect(),
    )
}

/// An obstacle's outline seen from above (x, y, m): a sphere's circle, a
/// box's rectangle, a capsule's stadium (the hull of its end circles), a
/// cylinder's hull of its two projected end discs (ellipses when tilted).
pub fn footprint(s: &Shape) -> Vec<(f64, f64)> {
    const N: usize = 72;
    match s {
        Shape::Sphere(sp) => circle(sp.center.x, sp.center.y, sp.radius),
        Shape::Capsule(c) => stadium((c.a.x, c.a.y), (c.b.x, c.b.y), c.radius),
        Shape::Cylinder(c) => {
            let u = (c.b - c.a).normalize();
            let any = if u.x.abs() < 0.9 {
                Vec3::x()
            } else {
                Vec3::y()
            };
            let e1 = u.cross(&any).normalize();
            let e2 = u.cross(&e1);
            let mut pts = Vec::with_capacity(2 * N);
            for end in [c.a, c.b] {
                for k in 0..N {
                    let t = k as f64 / N as f64 * std::f64::consts::TAU;
                    let p = end + (e1 * t.cos() + e2 * t.sin()) * c.radius;
                    pts.push((p.x, p.y));
                }
            }
            hull(pts)
        }
        other => {
            let b = other.aabb();
            vec![
                (b.min.x, b.min.y),
                (b.max.x, b.min.y),
                (b.max.x, b.max.y),
                (b.min.x, b.max.y),
            ]
        }
    }
}

/// Draw `path` in `scenario` with its `report`: the SVG text.
pub fn render_figure(
    scenario: &Scenario,
    path: &[Vec3],
    report: &PathReport,
    curve: Option<&[Vec3]>,
    title: &str,
) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1400, 1000)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 22)).map_err(err)?;
        let panels = root.split_evenly((2, 2));
        let ws = &scenario.workspace;

        // (a) top view, its legend beside it.
        let (top_area, legend_area) =
            panels[0].split_horizontally(panels[0].dim_in_pixel().0 - 175);
        let mut c = ChartBuilder::on(&top_area)
            .caption("(a) top view", ("sans-serif", 18))
            .margin(12)
            .margin_right(24)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(ws.min.x..ws.max.x, ws.min.y..ws.max.y)
            .map_err(err)?;
        c.configure_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| format!("{y:.0}"))
            .draw()
            .map_err(err)?;
        // Obstacles shaded by the altitude they reach: the darker, the
        // higher its top (from the workspace floor to its ceiling).
        let shade = |top: f64| altitude_shade((top - ws.min.z) / (ws.max.z - ws.min.z));
        let mut order: Vec<&Shape> = scenario.obstacles().shapes().iter().collect();
        order.sort_by(|a, b| a.aabb().max.z.total_cmp(&b.aabb().max.z));
        for s in order {
            let outline = footprint(s);
            c.draw_series(std::iter::once(Polygon::new(
                outline,
                shade(s.aabb().max.z).mix(0.75).filled(),
            )))
            .map_err(err)?;
        }
        c.draw_series(LineSeries::new(
            path.iter().map(|p| (p.x, p.y)),
            BLUE.stroke_width(2),
        ))
        .map_err(err)?;
        if let Some(curve) = curve {
            // The flyable curve (fillets), over the polyline.
            c.draw_series(LineSeries::new(
                curve.iter().map(|p| (p.x, p.y)),
                CURVE.stroke_width(2),
            ))
            .map_err(err)?;
        }
        c.draw_series(std::iter::once(Cross::new(
            (scenario.start.x, scenario.start.y),
            8,
            RED.stroke_width(3),
        )))
        .map_err(err)?;
        c.draw_series(std::iter::once(Cross::new(
            (scenario.goal.x, scenario.goal.y),
            8,
            BLACK.stroke_width(3),
        )))
        .map_err(err)?;
        let mut l = ChartBuilder::on(&legend_area)
            .margin_top(60)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)
            .map_err(err)?;
        let nothing = || std::iter::empty::<Circle<(f64, f64), i32>>();
        l.draw_series(nothing())
            .map_err(err)?
            .label("start")
            .legend(|(x, y)| Cross::new((x + 7, y), 6, RED.stroke_width(3)));
        l.draw_series(nothing())
            .map_err(err)?
            .label("destination")
            .legend(|(x, y)| Cross::new((x + 7, y), 6, BLACK.stroke_width(3)));
        l.draw_series(nothing())
            .map_err(err)?
            .label("waypoints")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 14, y)], BLUE.stroke_width(2)));
        if curve.is_some() {
            l.draw_series(nothing())
                .map_err(err)?
                .label("flyable curve")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 14, y)], CURVE.stroke_width(2)));
        }
        for (frac, what) in [(0.0, "floor"), (0.5, "mid"), (1.0, "ceiling")] {
            let z = ws.min.z + frac * (ws.max.z - ws.min.z);
            let col = altitude_shade(frac).mix(0.75);
            l.draw_series(nothing())
                .map_err(err)?
                .label(format!("obstacle top {z:.0} m ({what})"))
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], col.filled()));
        }
        l.configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE)
            .border_style(BLACK)
            .draw()
            .map_err(err)?;

        // (b) altitude profile.
        let mut along = vec![0.0];
        for w in path.windows(2) {
            along.push(along.last().unwrap() + (w[1] - w[0]).norm());
        }
        let total = along.last().copied().unwrap_or(1.0).max(1.0);
        let mut c = ChartBuilder::on(&panels[1])
            .caption("(b) altitude along the path", ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..total, ws.min.z..ws.max.z)
            .map_err(err)?;
        c.configure_mesh()
            .x_desc("distance flown (m)")
            .y_desc("z (m)")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| format!("{y:.0}"))
            .draw()
            .map_err(err)?;
        c.draw_series(LineSeries::new(
            along.iter().zip(path).map(|(d, p)| (*d, p.z)),
            BLUE.stroke_width(2),
        ))
        .map_err(err)?;
        let r = scenario.vehicle.safety_radius;
        for z in [ws.min.z + r, ws.max.z - r] {
            c.draw_series(DashedLineSeries::new(
                [(0.0, z), (total, z)],
                6,
                4,
                RED.into(),
            ))
            .map_err(err)?;
        }

        // (c) turn per waypoint.
        let theta = scenario.vehicle.theta_max().to_degrees();
        let phi = scenario.vehicle.phi_max().to_degrees();
        let n = report.turns.len().max(1) as f64;
        let mut c = ChartBuilder::on(&panels[2])
            .caption("(c) heading change per waypoint", ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            // Headroom above θ_max for the legend: no turn reaches it.
            .build_cartesian_2d(0.0..n, 0.0..theta * 1.75)
            .map_err(err)?;
        c.configure_mesh()
            .x_desc("waypoint")
            .y_desc("degrees")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .draw()
            .map_err(err)?;
        c.draw_series(LineSeries::new(
            report
                .turns
                .iter()
                .map(|t| (t.index as f64, t.step.yaw.abs().to_degrees())),
            BLUE.stroke_width(2),
        ))
        .map_err(err)?
        .label("|Δyaw|")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLUE));
        c.draw_series(LineSeries::new(
            report
                .turns
                .iter()
                .map(|t| (t.index as f64, t.step.pitch.abs().to_degrees())),
            GREEN.stroke_width(2),
        ))
        .map_err(err)?
        .label("|Δpitch|")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], GREEN));
        c.draw_series(DashedLineSeries::new(
            [(0.0, theta), (n, theta)],
            6,
            4,
            RED.into(),
        ))
        .map_err(err)?
        .label("θ_max")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], RED));
        c.draw_series(DashedLineSeries::new(
            [(0.0, phi), (n, phi)],
            6,
            4,
            MAGENTA.into(),
        ))
        .map_err(err)?
        .label("φ_max")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], MAGENTA));
        c.configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;

        // (d) clearance.
        let top = report
            .point_clearance
            .iter()
            .copied()
            .filter(|d| d.is_finite())
            .fold(r * 2.0, f64::max)
            // Headroom above every value for the legend.
            * 1.6;
        let m = path.len().max(2) as f64;
        let mut c = ChartBuilder::on(&panels[3])
            .caption(
                "(d) distance to the nearest obstacle boundary",
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..m, 0.0..top)
            .map_err(err)?;
        c.configure_mesh()
            .x_desc("waypoint")
            .y_desc("m")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .draw()
            .map_err(err)?;
        c.draw_series(LineSeries::new(
            report
                .point_clearance
                .iter()
                .enumerate()
                .map(|(i, d)| (i as f64, *d)),
            BLUE.stroke_width(2),
        ))
        .map_err(err)?
        .label("waypoint")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], BLUE));
        c.draw_series(LineSeries::new(
            report
                .segments
                .iter()
                .enumerate()
                .map(|(i, s)| (i as f64 + 0.5, s.clearance)),
            GREEN.stroke_width(1),
        ))
        .map_err(err)?
        .label("segment (exact minimum)")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], GREEN));
        c.draw_series(DashedLineSeries::new([(0.0, r), (m, r)], 6, 4, RED.into()))
            .map_err(err)?
            .label("safety radius")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], RED));
        c.configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinoplan_geom::{Aabb, Capsule, Cylinder, Sphere};

    fn area(p: &[(f64, f64)]) -> f64 {
        let n = p.len();
        (0..n)
            .map(|i| {
                let (a, b) = (p[i], p[(i + 1) % n]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum::<f64>()
            .abs()
            / 2.0
    }

    /// The outlines have the areas of the true footprints (to the polygon's
    /// sampling), not of bounding squares.
    #[test]
    fn footprints_are_the_shapes_seen_from_above() {
        let pi = std::f64::consts::PI;
        let close = |a: f64, b: f64| (a - b).abs() < 0.005 * b;
        let sphere = Shape::Sphere(Sphere {
            center: Vec3::new(5.0, 5.0, 3.0),
            radius: 10.0,
        });
        assert!(close(area(&footprint(&sphere)), pi * 100.0));
        let vertical = Shape::Cylinder(Cylinder {
            a: Vec3::zeros(),
            b: Vec3::new(0.0, 0.0, 50.0),
            radius: 10.0,
        });
        assert!(close(area(&footprint(&vertical)), pi * 100.0));
        let level = Shape::Cylinder(Cylinder {
            a: Vec3::zeros(),
            b: Vec3::new(100.0, 0.0, 0.0),
            radius: 10.0,
        });
        assert!(
            close(area(&footprint(&level)), 2000.0),
            "{}",
            area(&footprint(&level))
        );
        let diagonal = Shape::Capsule(Capsule {
            a: Vec3::zeros(),
            b: Vec3::new(100.0, 100.0, 20.0),
            radius: 10.0,
        });
        let stadium = 20.0 * 100.0 * 2f64.sqrt() + pi * 100.0;
        assert!(
            close(area(&footprint(&diagonal)), stadium),
            "{} vs {stadium}",
            area(&footprint(&diagonal))
        );
        let b = Shape::Aabb(Aabb::new(Vec3::zeros(), Vec3::new(30.0, 20.0, 5.0)));
        assert!(close(area(&footprint(&b)), 600.0));
    }
}
