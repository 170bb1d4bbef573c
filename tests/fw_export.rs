//! `planfw export` read back by readers that are not its writer: the
//! `.plan` and GeoJSON by a JSON parser, the WPL by splitting its rows, the
//! KML by Python's XML parser, the CSV by splitting, and every geodetic
//! position converted back to local metres, by this crate's WGS-84 and, in
//! CI, by pymap3d (an independent implementation; `KINOPLAN_PYTHON`): all
//! within 0.01 m of the plan's waypoints.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use kinoplan_fixedwing::Vec3;
use kinoplan_fixedwing::geodetic::{Geodetic, geodetic_to_enu};
use kinoplan_testkit::ScratchDir;
use serde_json::Value;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn planfw(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_planfw"))
        .current_dir(root())
        .args(args)
        .output()
        .unwrap()
}

fn ok(o: Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

const ORIGIN: Geodetic = Geodetic {
    lat_deg: 47.397742,
    lon_deg: 8.545594,
    alt_m: 488.0,
};

/// The plan of scenario 1 (its document and waypoints).
fn plan(dir: &Path) -> (PathBuf, Vec<Vec3>) {
    let doc = dir.join("plan.json");
    ok(planfw(&[
        "plan",
        "--config",
        "configs/scenario1.toml",
        "--output",
        doc.to_str().unwrap(),
    ]));
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&doc).unwrap()).unwrap();
    let w: Vec<[f64; 3]> = serde_json::from_value(v["waypoints"].clone()).unwrap();
    (doc, w.into_iter().map(Vec3::from).collect())
}

/// `planfw export` of `doc` in scenario 1 as `format`, as it ran.
fn export_output(doc: &Path, format: &str) -> Output {
    planfw(&[
        "export",
        "--config",
        "configs/scenario1.toml",
        "--path",
        doc.to_str().unwrap(),
        "--format",
        format,
    ])
}

fn export(doc: &Path, format: &str) -> String {
    ok(export_output(doc, format))
}

/// `doc`'s WPL mission exports with nothing to warn of (no kept corner, no
/// arc beyond the turn rates).
fn exports_without_warning(doc: &Path) {
    let o = export_output(doc, "mavlink-wpl");
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("warning"), "{err}");
}

fn scratch(tag: &str) -> ScratchDir {
    ScratchDir::new(&format!("fwx-{tag}"))
}

/// Every `(lat, lon, height)` back to local metres, by this crate and by
/// pymap3d when the Python has it, against `want`.
fn back_to_local(points: &[[f64; 3]], want: &[Vec3], what: &str) {
    assert_eq!(points.len(), want.len(), "{what}");
    for (g, w) in points.iter().zip(want) {
        let p = geodetic_to_enu(
            &ORIGIN,
            &Geodetic {
                lat_deg: g[0],
                lon_deg: g[1],
                alt_m: g[2],
            },
        );
        assert!((p - w).norm() < 0.01, "{what}: {p:?} vs {w:?}");
    }
    let python = std::env::var("KINOPLAN_PYTHON").unwrap_or_else(|_| "python3".into());
    let has = Command::new(&python)
        .args(["-c", "import pymap3d"])
        .output()
        .is_ok_and(|o| o.status.success());
    if std::env::var("KINOPLAN_PYTHON").is_ok() {
        assert!(has, "KINOPLAN_PYTHON={python} has pymap3d");
    }
    if has {
        let input = serde_json::to_string(&(
            points,
            want.iter().map(|w| [w.x, w.y, w.z]).collect::<Vec<_>>(),
        ))
        .unwrap();
        let script = format!(
            "import json, sys, pymap3d\npts, want = json.loads(sys.stdin.read())\nworst = 0\nfor g, w in zip(pts, want):\n    e, n, u = pymap3d.geodetic2enu(g[0], g[1], g[2], {}, {}, {})\n    worst = max(worst, ((e - w[0])**2 + (n - w[1])**2 + (u - w[2])**2) ** 0.5)\nassert worst < 0.01, worst\nprint(worst)",
            ORIGIN.lat_deg, ORIGIN.lon_deg, ORIGIN.alt_m
        );
        let mut child = Command::new(&python)
            .args(["-c", &script])
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        use std::io::Write;
        child
            .stdin
            .take()
            .unwrap()
            .write_all(input.as_bytes())
            .unwrap();
        let o = child.wait_with_output().unwrap();
        assert!(
            o.status.success(),
            "{what}: pymap3d: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

#[test]
fn qgc_plan_and_wpl_missions_fly_the_plan() {
    let d = scratch("qgc");
    let (doc, w) = plan(&d);
    let plan: Value = serde_json::from_str(&export(&doc, "qgc-plan")).unwrap();
    assert_eq!(plan["fileType"], "Plan");
    assert_eq!(plan["version"], 1);
    let m = &plan["mission"];
    assert_eq!(m["cruiseSpeed"], 15.0);
    let home: [f64; 3] = serde_json::from_value(m["plannedHomePosition"].clone()).unwrap();
    let items = m["items"].as_array().unwrap();
    assert_eq!(items.len(), w.len() - 1);
    let mut pts = vec![home];
    for it in items {
        assert_eq!(
            (
                it["type"].as_str(),
                it["command"].as_u64(),
                it["frame"].as_u64()
            ),
            (Some("SimpleItem"), Some(16), Some(3))
        );
        let p = it["params"].as_array().unwrap();
        pts.push([
            p[4].as_f64().unwrap(),
            p[5].as_f64().unwrap(),
            home[2] + p[6].as_f64().unwrap(),
        ]);
    }
    back_to_local(&pts, &w, "qgc-plan");
    let circles = plan["geoFence"]["circles"].as_array().unwrap();
    assert!(
        !circles.is_empty(),
        "the spheres at flight level are fenced"
    );
    assert!(
        circles
            .iter()
            .all(|c| c["inclusion"] == false && c["circle"]["radius"].as_f64().unwrap() > 0.0)
    );
    // The WPL: a header, then index, current, frame, command, p1–p4, lat, lon, alt, autocontinue.
    let wpl = export(&doc, "mavlink-wpl");
    let mut lines = wpl.lines();
    assert_eq!(lines.next(), Some("QGC WPL 110"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split('\t').collect()).collect();
    assert_eq!(rows.len(), w.len());
    let mut pts: Vec<[f64; 3]> = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), 12, "row {i}");
        assert_eq!(r[0], i.to_string());
        assert_eq!(
            (r[1], r[2], r[3]),
            if i == 0 {
                ("1", "0", "16")
            } else {
                ("0", "3", "16")
            }
        );
        let (lat, lon, alt): (f64, f64, f64) = (
            r[8].parse().unwrap(),
            r[9].parse().unwrap(),
            r[10].parse().unwrap(),
        );
        let h = if i == 0 { alt } else { pts[0][2] + alt };
        pts.push([lat, lon, h]);
    }
    back_to_local(&pts, &w, "mavlink-wpl");
}

#[test]
fn geojson_and_kml_draw_the_plan_on_the_map() {
    let d = scratch("geo");
    let (doc, w) = plan(&d);
    let g: Value = serde_json::from_str(&export(&doc, "geojson")).unwrap();
    assert_eq!(g["type"], "FeatureCollection");
    let features = g["features"].as_array().unwrap();
    assert_eq!(features[0]["geometry"]["type"], "LineString");
    let coords: Vec<[f64; 3]> =
        serde_json::from_value(features[0]["geometry"]["coordinates"].clone()).unwrap();
    back_to_local(
        &coords
            .iter()
            .map(|c| [c[1], c[0], c[2]])
            .collect::<Vec<_>>(),
        &w,
        "geojson",
    );
    for f in &features[1..] {
        assert_eq!(f["geometry"]["type"], "Polygon");
        let ring = f["geometry"]["coordinates"][0].as_array().unwrap();
        assert!(
            ring.len() >= 4 && ring.first() == ring.last(),
            "a closed ring"
        );
    }
    assert!(features.len() > 1, "obstacle footprints");
    // The KML through Python's XML parser (the standard library).
    let kml = d.join("plan.kml");
    std::fs::write(&kml, export(&doc, "kml")).unwrap();
    let script = "import sys, json, xml.etree.ElementTree as ET\nns = {'k': 'http://www.opengis.net/kml/2.2'}\nroot = ET.parse(sys.argv[1]).getroot()\nline = root.find('.//k:LineString', ns)\nassert line.find('k:altitudeMode', ns).text == 'absolute'\npts = [[float(v) for v in c.split(',')] for c in line.find('k:coordinates', ns).text.split()]\nprint(json.dumps([[p[1], p[0], p[2]] for p in pts]))";
    let o = Command::new("python3")
        .args(["-c", script])
        .arg(&kml)
        .output()
        .expect("python3 is on every machine");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let pts: Vec<[f64; 3]> = serde_json::from_slice(&o.stdout).unwrap();
    back_to_local(&pts, &w, "kml");
}

#[test]
fn csv_rows_are_the_waypoints_with_their_headings_and_clearances() {
    let d = scratch("csv");
    let (doc, w) = plan(&d);
    let text = export(&doc, "csv");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("index,x_m,y_m,z_m,lat_deg,lon_deg,alt_m,heading_deg,pitch_deg,clearance_m")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), w.len());
    let mut geo = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0] as usize, i);
        assert!((Vec3::new(r[1], r[2], r[3]) - w[i]).norm() < 1e-3);
        geo.push([r[4], r[5], r[6]]);
        let dvec = if i + 1 < w.len() {
            w[i + 1] - w[i]
        } else {
            w[i] - w[i - 1]
        };
        let heading = dvec.x.atan2(dvec.y).to_degrees().rem_euclid(360.0);
        assert!((r[7] - heading).abs() < 1e-3, "row {i}: compass heading");
        assert!(
            r[9] >= 10.0 - 1e-3,
            "row {i}: clearance {} below the safety radius",
            r[9]
        );
    }
    back_to_local(&geo, &w, "csv");
}

#[test]
fn geodetic_formats_need_an_origin_and_a_flyable_path() {
    let d = scratch("bad");
    let (doc, _) = plan(&d);
    let text = std::fs::read_to_string(root().join("configs/scenario1.toml")).unwrap();
    let start = text.find("[origin]").unwrap();
    let end = start + text[start..].find("[workspace]").unwrap();
    let no_origin = d.join("no-origin.toml");
    std::fs::write(&no_origin, format!("{}{}", &text[..start], &text[end..])).unwrap();
    let o = planfw(&[
        "export",
        "--config",
        no_origin.to_str().unwrap(),
        "--path",
        doc.to_str().unwrap(),
        "--format",
        "kml",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("[origin]"));
    // CSV without an origin: the geodetic columns empty.
    let o = planfw(&[
        "export",
        "--config",
        no_origin.to_str().unwrap(),
        "--path",
        doc.to_str().unwrap(),
        "--format",
        "csv",
    ]);
    assert!(ok(o).lines().nth(1).unwrap().contains(",,,"));
    // A document that is not flyable in the scenario is not exported.
    let o = planfw(&[
        "export",
        "--config",
        "configs/scenario2.toml",
        "--path",
        doc.to_str().unwrap(),
        "--format",
        "csv",
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("not flyable"));
}

/// `planfw plan --config configs/scenario1.toml <args> --curve` into a
/// scratch directory named after `tag`, its document checked by `planfw
/// check`: the directory (removed when dropped), the document's path, the summary and the document.
fn curve_plan(tag: &str, args: &[&str]) -> (ScratchDir, PathBuf, String, Value) {
    let dir = scratch(tag);
    let doc = dir.join("plan.json");
    let path = doc.to_str().unwrap();
    let mut plan = vec!["plan", "--config", "configs/scenario1.toml"];
    plan.extend_from_slice(args);
    plan.extend_from_slice(&["--curve", "--output", path]);
    let summary = ok(planfw(&plan));
    ok(planfw(&[
        "check",
        "--config",
        "configs/scenario1.toml",
        "--path",
        path,
    ]));
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&doc).unwrap()).unwrap();
    (dir, doc, summary, v)
}

/// `planfw plan --thin --curve`: the thinned waypoints pass `planfw check`;
/// the document's curve, rebuilt here from its arcs' centre, start, normal
/// and sweep alone, is continuous in position and direction from the start's
/// heading to the destination, its arcs are at least R_min where the
/// document says so, every piece is clear; the WPL mission carries the
/// document's acceptance radii (rounded up to the mm), and the CSV of the
/// curve is spaced as asked.
#[test]
fn thinned_plan_and_its_flyable_curve() {
    let (_dir, doc, summary, v) = curve_plan("curve", &["--thin", "2"]);
    assert!(summary.contains("thinning (≤ 2 m): "), "{summary}");
    let n = v["waypoints"].as_array().unwrap().len();
    let thin = &v["thin"];
    assert!(n < thin["waypoints_before"].as_u64().unwrap() as usize);
    assert!(thin["max_deviation_m"].as_f64().unwrap() <= 2.0);
    let c = &v["curve"];
    let r_min = c["r_min_m"].as_f64().unwrap();
    let vec3 = |x: &Value| {
        Vec3::new(
            x[0].as_f64().unwrap(),
            x[1].as_f64().unwrap(),
            x[2].as_f64().unwrap(),
        )
    };
    let mut at = vec3(&v["waypoints"][0]);
    let kept: Vec<Vec3> = c["kept_corners"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| vec3(&v["waypoints"][k["index"].as_u64().unwrap() as usize]))
        .collect();
    // Scenario 1's thinned path grazes a safety sphere at one corner: its
    // waypoint was moved so that the fillet clears, and no corner is kept.
    assert!(kept.is_empty(), "{} corners kept", kept.len());
    let moved = c["moved_corners"].as_array().unwrap();
    assert!(!moved.is_empty(), "{c}");
    for m in moved {
        let d = m["distance_m"].as_f64().unwrap();
        assert!(d > 0.0 && d < 0.5, "{m}");
        assert!(m["clearance_before_m"].as_f64().unwrap() < 10.0, "{m}");
    }
    assert!(summary.contains(" moved "), "{summary}");
    let mut dir_in: Option<Vec3> = None;
    let mut arcs = 0;
    let mut smallest = f64::INFINITY;
    let mut length = 0.0;
    for p in c["pieces"].as_array().unwrap() {
        assert!(p["clearance_m"].as_f64().unwrap() >= 10.0, "{p}");
        let (a, b, d0, d1) = match p["kind"].as_str().unwrap() {
            "line" => {
                let (a, b) = (vec3(&p["from"]), vec3(&p["to"]));
                length += (b - a).norm();
                let d = (b - a).normalize();
                (a, b, d, d)
            }
            "arc" => {
                arcs += 1;
                let (centre, start, normal) =
                    (vec3(&p["center"]), vec3(&p["start"]), vec3(&p["normal"]));
                let r = p["radius_m"].as_f64().unwrap();
                let sweep = p["sweep_deg"].as_f64().unwrap().to_radians();
                smallest = smallest.min(r);
                length += r * sweep;
                let u = (start - centre) / r;
                assert!((u.norm() - 1.0).abs() < 1e-9);
                let w = normal.cross(&u);
                let end = centre + r * (u * sweep.cos() + w * sweep.sin());
                assert!((end - vec3(&p["end"])).norm() < 1e-6, "{p}");
                (start, end, w, w * sweep.cos() - u * sweep.sin())
            }
            k => panic!("unknown piece {k}"),
        };
        assert!((a - at).norm() < 1e-6, "gap before {p}");
        if let Some(d) = dir_in {
            // Direction continuous, but at a corner the document reports as
            // kept (there the polyline corner remains).
            let at_kept = kept.iter().any(|k| (*k - a).norm() < 1e-6);
            assert!(at_kept || (d - d0).norm() < 1e-6, "kink before {p}");
        }
        at = b;
        dir_in = Some(d1);
    }
    let goal = vec3(v["waypoints"].as_array().unwrap().last().unwrap());
    assert!((at - goal).norm() < 1e-6);
    assert!(arcs > 5);
    assert!((length - c["length_m"].as_f64().unwrap()).abs() < 1e-6);
    assert_eq!(c["radius_ok"].as_bool().unwrap(), smallest >= r_min - 1e-9);
    let worst = c["max_turn_rate_ratio"].as_f64().unwrap();
    assert_eq!(c["rates_ok"].as_bool().unwrap(), worst <= 1.0 + 1e-9);
    assert!(smallest >= 0.9 * r_min);
    // The mission's acceptance radii are the document's.
    let accept: Vec<f64> = serde_json::from_value(c["acceptance_radius_m"].clone()).unwrap();
    assert_eq!(accept.len(), n);
    let wpl = export(&doc, "mavlink-wpl");
    let rows: Vec<&str> = wpl.lines().skip(1).collect();
    assert_eq!(rows.len(), n);
    for (i, row) in rows.iter().enumerate() {
        let p2: f64 = row.split('\t').nth(5).unwrap().parse().unwrap();
        let want = if i + 1 == n {
            0.0
        } else {
            (accept[i] * 1e3).ceil() / 1e3
        };
        assert!((p2 - want).abs() < 1e-9, "row {i}: {p2} vs {want}");
        assert!(p2 <= 0.5 * r_min);
    }
    assert!(accept.iter().any(|a| *a > 1.0));
    // The curve as CSV, ≤ 5 m apart.
    let csv = ok(planfw(&[
        "export",
        "--config",
        "configs/scenario1.toml",
        "--path",
        doc.to_str().unwrap(),
        "--format",
        "csv",
        "--curve-spacing",
        "5",
    ]));
    let pts: Vec<Vec3> = csv
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l
                .split(',')
                .skip(1)
                .take(3)
                .map(|x| x.parse().unwrap())
                .collect();
            Vec3::new(f[0], f[1], f[2])
        })
        .collect();
    assert!(pts.len() as f64 >= c["length_m"].as_f64().unwrap() / 5.0);
    for w in pts.windows(2) {
        assert!((w[1] - w[0]).norm() <= 5.0 + 1e-3);
    }
    assert!((pts[pts.len() - 1] - goal).norm() < 1e-3);
}

/// The GeoJSON and KML read by the `geojson` and `kml` crates (readers of
/// those formats, not of our writer): the path back in local metres within
/// 0.01 m, every obstacle footprint a closed ring, the KML path at absolute
/// altitude.
#[test]
fn geojson_and_kml_parse_with_their_crates() {
    use std::str::FromStr;
    let d = scratch("crates");
    let (doc, w) = plan(&d);
    let gj = geojson::GeoJson::from_str(&export(&doc, "geojson")).expect("geojson parses it");
    let geojson::GeoJson::FeatureCollection(fc) = gj else {
        panic!("not a FeatureCollection")
    };
    let mut lines = 0;
    let mut rings = 0;
    for f in &fc.features {
        match &f.geometry.as_ref().expect("a geometry").value {
            geojson::GeometryValue::LineString { coordinates } => {
                lines += 1;
                let pts: Vec<[f64; 3]> = coordinates
                    .iter()
                    .map(|p| {
                        let s = p.as_slice();
                        [s[1], s[0], s[2]]
                    })
                    .collect();
                back_to_local(&pts, &w, "geojson (geojson crate)");
            }
            geojson::GeometryValue::Polygon { coordinates } => {
                rings += 1;
                let r = &coordinates[0];
                assert!(r.len() >= 4 && r.first() == r.last(), "a closed ring");
            }
            other => panic!("unexpected geometry {other:?}"),
        }
    }
    assert_eq!(lines, 1);
    assert!(rings >= 1);

    let k = kml::Kml::<f64>::from_str(&export(&doc, "kml")).expect("kml parses it");
    fn walk(k: &kml::Kml<f64>, lines: &mut Vec<kml::types::LineString<f64>>, polygons: &mut usize) {
        match k {
            kml::Kml::KmlDocument(d) => d.elements.iter().for_each(|e| walk(e, lines, polygons)),
            kml::Kml::Document { elements, .. } => {
                elements.iter().for_each(|e| walk(e, lines, polygons))
            }
            kml::Kml::Folder(f) => f.elements.iter().for_each(|e| walk(e, lines, polygons)),
            kml::Kml::Placemark(p) => match &p.geometry {
                Some(kml::types::Geometry::LineString(l)) => lines.push(l.clone()),
                Some(kml::types::Geometry::Polygon(_)) => *polygons += 1,
                _ => {}
            },
            _ => {}
        }
    }
    let (mut klines, mut kpolys) = (Vec::new(), 0);
    walk(&k, &mut klines, &mut kpolys);
    assert_eq!(klines.len(), 1);
    assert_eq!(klines[0].altitude_mode, kml::types::AltitudeMode::Absolute);
    let pts: Vec<[f64; 3]> = klines[0]
        .coords
        .iter()
        .map(|c| [c.y, c.x, c.z.expect("an altitude")])
        .collect();
    back_to_local(&pts, &w, "kml (kml crate)");
    assert_eq!(kpolys, rings);
}

/// Scenario 1, seed 11, shortcut and thinned: the start's own turn (an arc
/// of R_min from the start's heading, then a line) would pass 9.88 m from
/// obstacle 0, as the polyline's leg grazes its safety sphere. `--curve`
/// moves the first waypoint that line reaches so that the turn clears:
/// no corner is kept, the move says it was for the start's turn, the
/// document checks, and the mission export has nothing to warn of.
#[test]
fn a_start_turn_that_grazes_is_fitted_too() {
    let (_dir, doc, summary, v) =
        curve_plan("start-turn", &["--seed", "11", "--simplify", "--thin", "2"]);
    assert!(summary.contains("0 corners kept"), "{summary}");
    assert!(
        summary.contains("the start's turn would have passed"),
        "{summary}"
    );
    let c = &v["curve"];
    assert!(c["kept_corners"].as_array().unwrap().is_empty(), "{c}");
    let moved = c["moved_corners"].as_array().unwrap();
    let start: Vec<&Value> = moved
        .iter()
        .filter(|m| {
            m["reason"]
                .as_str()
                .unwrap()
                .starts_with("the start's turn")
        })
        .collect();
    assert_eq!(start.len(), 1, "{moved:?}");
    let m = start[0];
    assert!(m["index"].as_u64().unwrap() >= 1, "{m}");
    assert!(m["distance_m"].as_f64().unwrap() < 0.5, "{m}");
    assert!(m["clearance_before_m"].as_f64().unwrap() < 10.0, "{m}");
    exports_without_warning(&doc);
}

/// RRT*'s scenario 1 path of seed 42, shortcut and thinned, turns at both
/// the yaw and the pitch limit on four 15 m steps in a row (corners 12–15):
/// circular fillets there need 1.140 times the turn rates. The curve says
/// so (`rates_ok` false, each arc's ratio), `planfw plan` marks it beyond
/// the limits, and the mission export warns with the corners and the
/// figures; FPP's plan of the same seed keeps within the rates and the
/// export is silent.
#[test]
fn a_curve_beyond_the_turn_rates_is_reported_and_warned_of() {
    let (_dir, doc, summary, v) = curve_plan(
        "beyond-rates",
        &[
            "--planner",
            "rrtstar",
            "--seed",
            "42",
            "--simplify",
            "--thin",
            "2",
        ],
    );
    assert!(
        summary.contains("turn rates 1.140 of the limits (beyond them)"),
        "{summary}"
    );
    let c = &v["curve"];
    assert_eq!(c["rates_ok"], Value::Bool(false), "{c}");
    let ratio = c["max_turn_rate_ratio"].as_f64().unwrap();
    assert!((ratio - 1.1397).abs() < 1e-3, "{ratio}");
    let beyond: Vec<u64> = c["pieces"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["kind"] == "arc" && p["turn_rate_ratio"].as_f64().unwrap() > 1.1)
        .map(|p| p["corner"].as_u64().unwrap())
        .collect();
    assert_eq!(beyond, [12, 13, 14, 15]);
    let o = export_output(&doc, "mavlink-wpl");
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("need up to 1.140 times the vehicle's turn rates")
            && err.contains("12, 13, 14, 15"),
        "{err}"
    );
    let (_dir, doc, summary, _) = curve_plan(
        "within-rates",
        &["--seed", "42", "--simplify", "--thin", "2"],
    );
    assert!(
        summary.contains("turn rates 1.000 of the limits"),
        "{summary}"
    );
    exports_without_warning(&doc);
}

/// Scenario 1, seed 5091 (held out: beyond the shipped study's seeds),
/// shortcut and thinned: the polyline climbs slightly into waypoint 3, the
/// first the start's arc reaches. The start used to join it because an
/// R_min fillet would fit in the line before it, but a climbing corner
/// needs more than R_min (there, 125 m): its fillet got 65 m and needed
/// 1.92 times the turn rates. The start now joins the first waypoint with
/// room for the fillet its plane requires (waypoint 4), whose arc keeps
/// within the rates.
#[test]
fn the_start_joins_where_the_rejoining_fillet_keeps_the_rates() {
    let (_dir, _doc, _summary, v) = curve_plan(
        "start-rejoin",
        &["--seed", "5091", "--simplify", "--thin", "2"],
    );
    let c = &v["curve"];
    let joined = c["start_joins_waypoint"].as_u64().unwrap();
    assert_eq!(joined, 4, "{c}");
    let arc = c["pieces"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["kind"] == "arc" && p["corner"].as_u64() == Some(joined))
        .expect("the rejoining corner has a fillet");
    assert!(
        arc["turn_rate_ratio"].as_f64().unwrap() <= 1.0 + 1e-9,
        "{arc}"
    );
    assert!(c["max_turn_rate_ratio"].as_f64().unwrap() < 1.02, "{c}");
}
