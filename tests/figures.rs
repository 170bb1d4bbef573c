//! The figures, rendered (resvg) and read back: what they show is checked in
//! their pixels and in their SVG structure, not only that they were written.

use std::path::{Path, PathBuf};
use std::process::Command;

use kinoplan_testkit::ScratchDir;
use resvg::tiny_skia::Pixmap;
use resvg::usvg;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn svg_of(bin: &str, args: &[&str]) -> String {
    let o = Command::new(bin)
        .current_dir(root())
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

fn render(svg: &str) -> Pixmap {
    let tree = usvg::Tree::from_str(svg, &usvg::Options::default()).unwrap();
    let size = tree.size().to_int_size();
    let mut pixmap = Pixmap::new(size.width(), size.height()).unwrap();
    resvg::render(&tree, usvg::Transform::default(), &mut pixmap.as_mut());
    pixmap
}

/// The text of every `<text>` element.
fn texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .map(|t| {
            let body = &t[t.find('>').unwrap() + 1..t.find("</text>").unwrap()];
            body.trim().to_string()
        })
        .collect()
}

/// `(fill colour, points)` of every `<polygon>`.
fn polygons(svg: &str) -> Vec<(String, Vec<(f64, f64)>)> {
    svg.split("<polygon")
        .skip(1)
        .map(|p| {
            let attr = |name: &str| {
                let k = format!("{name}=\"");
                let a = p.find(&k).map(|i| i + k.len()).unwrap_or(0);
                p[a..a + p[a..].find('"').unwrap_or(0)].to_string()
            };
            let pts = attr("points")
                .split_whitespace()
                .map(|xy| {
                    let (x, y) = xy.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect();
            (attr("fill"), pts)
        })
        .collect()
}

/// The fraction of the pixels of the box (x0..x1, y0..y1) whose colour is
/// not white-ish nor a grid grey: the share of it that is painted.
fn painted_fraction(pm: &Pixmap, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    let (mut painted, mut all) = (0, 0);
    for y in y0.ceil() as u32..y1.floor() as u32 {
        for x in x0.ceil() as u32..x1.floor() as u32 {
            let c = pm.pixel(x, y).unwrap();
            let (r, b) = (c.red() as i32, c.blue() as i32);
            // The shades are blue-grey: blue clearly above red.
            if b - r > 8 {
                painted += 1;
            }
            all += 1;
        }
    }
    painted as f64 / all.max(1) as f64
}

/// A scenario with a vertical cylinder, a box and a sphere away from the
/// straight path, so that their footprints are not crossed.
const SCENE: &str = r#"
name = "figure-shapes"
[workspace]
min = [0.0, 0.0, 0.0]
max = [1000.0, 1000.0, 200.0]
[vehicle]
speed = 15.0
sample_time = 1.0
min_turn_radius = 45.0
vertical_turn_divisor = 3.0
safety_radius = 10.0
[start]
position = [100.0, 500.0, 50.0]
heading = [1.0, 0.0, 0.0]
[goal]
position = [900.0, 500.0, 50.0]
[[obstacles]]
kind = "cylinder"
a = [300.0, 200.0, 0.0]
b = [300.0, 200.0, 150.0]
radius = 80.0
[[obstacles]]
kind = "box"
min = [550.0, 120.0, 0.0]
max = [700.0, 270.0, 60.0]
[[obstacles]]
kind = "capsule"
a = [400.0, 800.0, 40.0]
b = [700.0, 800.0, 40.0]
radius = 50.0
"#;

#[test]
fn planfw_top_view_draws_true_footprints_and_a_legend() {
    let dir = ScratchDir::new("fig");
    let scene = dir.join("shapes.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let svg = svg_of(
        env!("CARGO_BIN_EXE_planfw"),
        &[
            "plan",
            "--config",
            scene.to_str().unwrap(),
            "--curve",
            "--svg",
            "-",
        ],
    );
    // A legend names every marker and series of the top view.
    let t = texts(&svg);
    for want in ["start", "destination", "waypoints", "flyable curve"] {
        assert!(
            t.iter().any(|x| x == want),
            "legend entry {want:?} missing: {t:?}"
        );
    }
    assert!(t.iter().any(|x| x.starts_with("obstacle top")));
    // Every horizontal axis (waypoint indices, metres) is labelled with
    // integers: the numeric texts centred under their ticks.
    let x_ticks: Vec<String> = svg
        .split("<text")
        .skip(1)
        .filter(|t| t.contains("text-anchor=\"middle\""))
        .map(|t| {
            t[t.find('>').unwrap() + 1..t.find("</text>").unwrap()]
                .trim()
                .to_string()
        })
        .filter(|x| x.parse::<f64>().is_ok())
        .collect();
    assert!(x_ticks.len() > 15, "{x_ticks:?}");
    assert!(
        x_ticks.iter().all(|x| x.parse::<i64>().is_ok()),
        "{x_ticks:?}"
    );
    // The three obstacles, in drawing order by height (box 60 m, capsule
    // 90 m, cylinder 150 m): their outlines.
    let polys: Vec<_> = polygons(&svg)
        .into_iter()
        .filter(|(_, p)| p.len() >= 4)
        .collect();
    assert!(polys.len() >= 3, "{} polygons", polys.len());
    let bbox = |p: &[(f64, f64)]| {
        p.iter()
            .fold((f64::MAX, f64::MIN, f64::MAX, f64::MIN), |b, &(x, y)| {
                (b.0.min(x), b.1.max(x), b.2.min(y), b.3.max(y))
            })
    };
    let (box_p, capsule, cylinder) = (&polys[0].1, &polys[1].1, &polys[2].1);
    assert_eq!(box_p.len(), 4, "the box is its rectangle");
    // Shaded by altitude: the higher, the darker.
    let lum = |fill: &str| {
        let h = fill.trim_start_matches('#');
        (0..3)
            .map(|k| u32::from_str_radix(&h[2 * k..2 * k + 2], 16).unwrap())
            .sum::<u32>()
    };
    assert!(lum(&polys[0].0) > lum(&polys[1].0) && lum(&polys[1].0) > lum(&polys[2].0));
    // Rendered: the vertical cylinder fills π/4 of its bounding square (a
    // circle), the box all of its rectangle, the capsule (a stadium 400 ×
    // 100 m) 1 − (1 − π/4)·100/400 of its box.
    let pm = render(&svg);
    let frac = |p: &[(f64, f64)], shrink: f64| {
        let (x0, x1, y0, y1) = bbox(p);
        painted_fraction(&pm, x0 + shrink, x1 - shrink, y0 + shrink, y1 - shrink)
    };
    let circle = frac(cylinder, 1.0);
    assert!(
        (circle - std::f64::consts::FRAC_PI_4).abs() < 0.05,
        "cylinder fills {circle}"
    );
    let rect = frac(box_p, 1.0);
    assert!(rect > 0.97, "box fills {rect}");
    let stadium = frac(capsule, 1.0);
    let want = 1.0 - (1.0 - std::f64::consts::FRAC_PI_4) * 100.0 / 400.0;
    assert!(
        (stadium - want).abs() < 0.05,
        "capsule fills {stadium}, want {want}"
    );
}

#[test]
fn prune_figure_has_a_colour_per_series_the_arm_and_a_legend() {
    let svg = svg_of(
        env!("CARGO_BIN_EXE_planarm"),
        &[
            "prune",
            "--branches",
            "2,6,8",
            "--trials",
            "1",
            "--svg",
            "-",
        ],
    );
    let t = texts(&svg);
    for want in [
        "trunk",
        "branch (number)",
        "robot base",
        "home (TCP)",
        "cut point",
        "arm at the cut",
    ] {
        assert!(t.iter().any(|x| x == want), "legend entry {want:?} missing");
    }
    // Every branch × method series in the legend, each in its own colour.
    let series: Vec<&String> = t
        .iter()
        .filter(|x| x.starts_with("branch ") && x != &"branch (number)")
        .collect();
    assert_eq!(series.len(), 12, "{series:?}");
    let strokes: std::collections::BTreeSet<String> = svg
        .split("<polyline")
        .skip(1)
        .filter(|p| p.contains("stroke-width=\"2\""))
        .filter_map(|p| {
            let k = p.find("stroke=\"")? + 8;
            Some(p[k..k + 7].to_string())
        })
        .filter(|c| c != "#000000")
        .collect();
    assert!(
        strokes.len() >= 12,
        "{} distinct series colours: {strokes:?}",
        strokes.len()
    );
    // The arm at each of the three cuts: its capsules as filled outlines.
    let arm = polygons(&svg)
        .into_iter()
        .filter(|(f, _)| f == "#5A5A6E")
        .count();
    assert!(arm >= 3 * 3 * 6, "{arm} arm outlines");
    // Branch numbers do not sit on each other in any view: labels at least
    // 8 px apart.
    let labels: Vec<(f64, f64)> = svg
        .split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..t.find("</text>")?];
            body.trim()
                .parse::<u32>()
                .ok()
                .filter(|n| (1..=12).contains(n))?;
            let num = |k: &str| {
                let a = t.find(k)? + k.len();
                t[a..a + t[a..].find('"')?].parse::<f64>().ok()
            };
            Some((num("x=\"")?, num("y=\"")?))
        })
        .collect();
    assert_eq!(labels.len(), 36);
    for (i, a) in labels.iter().enumerate() {
        for b in &labels[i + 1..] {
            assert!(
                (a.0 - b.0).hypot(a.1 - b.1) >= 8.0,
                "labels at {a:?} and {b:?} overlap"
            );
        }
    }
    let pm = render(&svg);
    assert_eq!((pm.width(), pm.height()), (1760, 560));
}
