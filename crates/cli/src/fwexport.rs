//! `planfw export`: a checked plan as a mission an autopilot, a ground
//! station or a GIS reads.
//!
//! * `qgc-plan`: QGroundControl's `.plan` (JSON, `fileType` "Plan",
//!   version 1): one `SimpleItem` `MAV_CMD_NAV_WAYPOINT` (16) per waypoint
//!   after the start, in `MAV_FRAME_GLOBAL_RELATIVE_ALT` (3, height above
//!   the start, which is the planned home, along the ellipsoid's normal), `cruiseSpeed` the vehicle's,
//!   and the obstacles that reach the flight's altitude band as `geoFence`
//!   exclusion circles (spheres) and polygons (the outline seen from above of
//!   a box, a cylinder or a capsule, when its height range meets the band);
//! * `mavlink-wpl`: the `QGC WPL 110` text mission (ArduPilot Mission
//!   Planner, MAVProxy): row 0 the home (absolute altitude), then the
//!   waypoints, relative altitude;
//! * `geojson`: a FeatureCollection: the path as a LineString of
//!   [lon, lat, altitude] and each obstacle's footprint as a Polygon;
//! * `kml`: the path as a LineString at absolute altitude and the obstacle
//!   footprints, for Google Earth;
//! * `csv`: per waypoint its index, x, y, z (m), lat, lon, alt (m above the
//!   ellipsoid), the compass heading and the pitch of the segment leaving it
//!   (the last: arriving), and that segment's exact clearance (m).
//!
//! Latitudes and longitudes are written to 9 decimals (0.1 mm), heights to
//! 4 (0.1 mm) in the text formats; the geodetic formats need the scenario's
//! `[origin]`. Heights are above the WGS-84 ellipsoid (`plannedHomePosition`,
//! WPL row 0, GeoJSON, KML), not above mean sea level: the origin's `alt_m`
//! says which the user means.

use std::fmt::Write as _;

use anyhow::{Result, bail};
use kinoplan_fixedwing::curve::{CurveSettings, fillet};
use kinoplan_fixedwing::geodetic::{Geodetic, enu_to_geodetic};
use kinoplan_fixedwing::{PathReport, Scenario, Vec3};
use kinoplan_geom::Shape;

/// An export format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FwFormat {
    /// QGroundControl `.plan`.
    QgcPlan,
    /// `QGC WPL 110`.
    MavlinkWpl,
    /// GeoJSON.
    GeoJson,
    /// KML.
    Kml,
    /// CSV.
    Csv,
}

impl FwFormat {
    /// Every format, by name.
    pub const ALL: [(&'static str, FwFormat); 5] = [
        ("qgc-plan", FwFormat::QgcPlan),
        ("mavlink-wpl", FwFormat::MavlinkWpl),
        ("geojson", FwFormat::GeoJson),
        ("kml", FwFormat::Kml),
        ("csv", FwFormat::Csv),
    ];

    /// The format named `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, f)| *f)
    }
}

/// An obstacle's footprint in the local frame (x, y, m) where it reaches the
/// altitude band `band` (z, m): a circle or a polygon.
enum Footprint {
    Circle(Vec3, f64),
    Polygon(Vec<Vec3>),
}

fn footprints(s: &Scenario, band: (f64, f64)) -> Vec<(usize, &'static str, Footprint)> {
    let mut out = Vec::new();
    for (i, sh) in s.obstacles().shapes().iter().enumerate() {
        let (kind, lo, hi) = match sh {
            Shape::Sphere(sp) => {
                let dz = if sp.center.z < band.0 {
                    band.0 - sp.center.z
                } else if sp.center.z > band.1 {
                    sp.center.z - band.1
                } else {
                    0.0
                };
                if dz < sp.radius {
                    let r = (sp.radius * sp.radius - dz * dz).sqrt();
                    out.push((i, "sphere", Footprint::Circle(sp.center, r)));
                }
                continue;
            }
            Shape::Aabb(b) => ("box", b.min, b.max),
            Shape::Cylinder(c) => {
                let r = Vec3::repeat(c.radius);
                ("cylinder", c.a.inf(&c.b) - r, c.a.sup(&c.b) + r)
            }
            Shape::Capsule(c) => {
                let r = Vec3::repeat(c.radius);
                ("capsule", c.a.inf(&c.b) - r, c.a.sup(&c.b) + r)
            }
            _ => continue,
        };
        if lo.z <= band.1 && hi.z >= band.0 {
            // The outline seen from above (the figure's).
            let outline = crate::svg_fw::footprint(sh)
                .into_iter()
                .map(|(x, y)| Vec3::new(x, y, 0.0))
                .collect();
            out.push((i, kind, Footprint::Polygon(outline)));
        }
    }
    out
}

fn ring(f: &Footprint) -> Vec<Vec3> {
    match f {
        Footprint::Circle(c, r) => (0..=36)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 36.0;
                Vec3::new(c.x + r * a.cos(), c.y + r * a.sin(), 0.0)
            })
            .collect(),
        Footprint::Polygon(p) => {
            let mut p = p.clone();
            p.push(p[0]);
            p
        }
    }
}

/// Compass heading (degrees clockwise from north) and pitch (degrees) of
/// the direction `d`.
fn heading_pitch(d: &Vec3) -> (f64, f64) {
    let h = d.x.atan2(d.y).to_degrees().rem_euclid(360.0);
    (h, d.z.atan2(d.x.hypot(d.y)).to_degrees())
}

/// `path` (checked by `report`) of scenario `s` in `format`; `what` names
/// the source in headers.
///
/// The mission formats (`qgc-plan`, `mavlink-wpl`) carry the validated
/// waypoints, each with the acceptance radius (MAVLink's `param2` of
/// `MAV_CMD_NAV_WAYPOINT`) at which an autopilot that starts the turn on
/// arrival flies the R_min fillet of [`kinoplan_fixedwing::curve`]. With
/// `curve_spacing`, the point formats (`geojson`, `kml`, `csv`) carry the
/// flyable curve instead, sampled at most that many metres apart, every
/// sample's clearance the certified clearance of its piece.
pub fn render(
    s: &Scenario,
    path: &[Vec3],
    report: &PathReport,
    format: FwFormat,
    what: &str,
    curve_spacing: Option<f64>,
) -> Result<String> {
    if path.len() < 2 {
        bail!("the plan has fewer than two waypoints");
    }
    let mission = matches!(format, FwFormat::QgcPlan | FwFormat::MavlinkWpl);
    if curve_spacing.is_some() && mission {
        bail!(
            "--curve-spacing: the mission formats carry the waypoints and their acceptance radii (the autopilot flies the fillets); sample the curve only for geojson, kml or csv"
        );
    }
    // The curve, where it is used: the missions' acceptance radii, or the
    // samples of `--curve-spacing`.
    let curve =
        (mission || curve_spacing.is_some()).then(|| fillet(s, path, &CurveSettings::default()));
    // A corner the curve keeps (the start's turn included) is a kink the
    // aircraft cannot fly: say so (a path planned with `--curve` has its
    // grazing corners and start's turn fitted).
    if let Some(c) = &curve {
        let kept: Vec<String> = c.kept().map(|k| k.index.to_string()).collect();
        if !kept.is_empty() {
            crate::log::warn(
                "planfw",
                &format!(
                    "warning: the curve keeps corner(s) {} as polyline corners (no fillet clears there), kinks the aircraft cannot fly; `planfw plan --curve` moves interior corners whose fillets come too close",
                    kept.join(", ")
                ),
            );
        }
        // An arc beyond the turn rates is flown wider than the curve, off
        // its certified clearance: say so too.
        if !c.rates_ok() {
            let beyond: Vec<String> = c.beyond_rates().map(|k| k.index.to_string()).collect();
            crate::log::warn(
                "planfw",
                &format!(
                    "warning: the curve's arcs at corner(s) {} need up to {:.3} times the vehicle's turn rates (radius down to {:.2} m, bank {:.2}°): their legs are too short for circular fillets within the rates, so an aircraft held to them flies wider than the curve and its certified clearance",
                    beyond.join(", "),
                    c.max_turn_rate_ratio(),
                    c.min_radius,
                    c.max_bank.to_degrees()
                ),
            );
        }
    }
    let acceptance = curve
        .as_ref()
        .map_or_else(Vec::new, |c| c.acceptance_radii(path.len()));
    // The points written by the point formats, with the clearance of what
    // leaves each.
    let (points, clearances): (Vec<Vec3>, Vec<f64>) = match (curve_spacing, &curve) {
        (Some(spacing), Some(curve)) => curve
            .sample_indexed(spacing)
            .into_iter()
            .map(|(q, i)| (q, curve.pieces[i].clearance()))
            .unzip(),
        _ => (
            path.to_vec(),
            (0..path.len())
                .map(|i| {
                    report
                        .segments
                        .get(i)
                        .map_or(report.point_clearance[i], |g| g.clearance)
                })
                .collect(),
        ),
    };
    let length = match (curve_spacing, &curve) {
        (Some(_), Some(c)) => c.length,
        _ => report.length,
    };
    let path_in = path;
    let path = &points[..];
    let origin = s.origin;
    let need_origin = || -> Result<Geodetic> {
        origin.ok_or_else(|| anyhow::anyhow!("{}: the scenario has no [origin] (lat_deg, lon_deg, alt_m): this format is geodetic", s.name))
    };
    let mut out = String::new();
    let band = {
        let (lo, hi) = path
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
                (a.0.min(p.z), a.1.max(p.z))
            });
        (lo - s.vehicle.safety_radius, hi + s.vehicle.safety_radius)
    };
    match format {
        FwFormat::Csv => {
            let _ = writeln!(
                out,
                "index,x_m,y_m,z_m,lat_deg,lon_deg,alt_m,heading_deg,pitch_deg,clearance_m"
            );
            for (i, p) in path.iter().enumerate() {
                let d = if i + 1 < path.len() {
                    path[i + 1] - p
                } else {
                    p - path[i - 1]
                };
                let (h, pitch) = heading_pitch(&d);
                let clearance = clearances[i];
                let geo = origin.map(|o| enu_to_geodetic(&o, p));
                let _ = writeln!(
                    out,
                    "{i},{:.4},{:.4},{:.4},{},{},{},{h:.4},{pitch:.4},{clearance:.4}",
                    p.x,
                    p.y,
                    p.z,
                    geo.map_or(String::new(), |g| format!("{:.9}", g.lat_deg)),
                    geo.map_or(String::new(), |g| format!("{:.9}", g.lon_deg)),
                    geo.map_or(String::new(), |g| format!("{:.4}", g.alt_m)),
                );
            }
        }
        FwFormat::QgcPlan => {
            let o = need_origin()?;
            let home = enu_to_geodetic(&o, &path_in[0]);
            let items: Vec<serde_json::Value> = path_in[1..]
                .iter()
                .enumerate()
                .map(|(k, p)| {
                    let g = enu_to_geodetic(&o, p);
                    let accept = (acceptance[k + 1] * 1e3).ceil() / 1e3;
                    serde_json::json!({
                        "type": "SimpleItem",
                        "autoContinue": true,
                        "command": 16,
                        "doJumpId": k + 1,
                        "frame": 3,
                        "params": [0, accept, 0, null, g.lat_deg, g.lon_deg, g.alt_m - home.alt_m],
                        "Altitude": g.alt_m - home.alt_m,
                        "AltitudeMode": 1,
                        "AMSLAltAboveTerrain": null
                    })
                })
                .collect();
            let mut circles = Vec::new();
            let mut polygons = Vec::new();
            for (_, _, f) in footprints(s, band) {
                match &f {
                    Footprint::Circle(c, r) => {
                        let g = enu_to_geodetic(&o, &Vec3::new(c.x, c.y, 0.0));
                        circles.push(serde_json::json!({"circle": {"center": [g.lat_deg, g.lon_deg], "radius": r}, "inclusion": false, "version": 1}));
                    }
                    Footprint::Polygon(p) => {
                        let pts: Vec<[f64; 2]> = p
                            .iter()
                            .map(|v| {
                                let g = enu_to_geodetic(&o, v);
                                [g.lat_deg, g.lon_deg]
                            })
                            .collect();
                        polygons.push(
                            serde_json::json!({"polygon": pts, "inclusion": false, "version": 1}),
                        );
                    }
                }
            }
            let doc = serde_json::json!({
                "fileType": "Plan",
                "version": 1,
                "groundStation": format!("kinoplan ({what})"),
                "mission": {
                    "version": 2,
                    "firmwareType": 3,
                    "vehicleType": 1,
                    "cruiseSpeed": s.vehicle.speed,
                    "hoverSpeed": s.vehicle.speed,
                    "plannedHomePosition": [home.lat_deg, home.lon_deg, home.alt_m],
                    "items": items
                },
                "geoFence": {"version": 2, "circles": circles, "polygons": polygons},
                "rallyPoints": {"version": 2, "points": []}
            });
            out = serde_json::to_string_pretty(&doc)? + "\n";
        }
        FwFormat::MavlinkWpl => {
            let o = need_origin()?;
            let _ = writeln!(out, "QGC WPL 110");
            let home = enu_to_geodetic(&o, &path_in[0]);
            for (i, p) in path_in.iter().enumerate() {
                let g = enu_to_geodetic(&o, p);
                let accept = (acceptance[i] * 1e3).ceil() / 1e3;
                // index, current, frame, command, p1–p4, lat, lon, alt, autocontinue
                let (current, frame, alt) = if i == 0 {
                    (1, 0, g.alt_m)
                } else {
                    // Above the home along the ellipsoid's normal (not the
                    // local z: the Earth curves 0.3 m over 2 km).
                    (0, 3, g.alt_m - home.alt_m)
                };
                let _ = writeln!(
                    out,
                    "{i}\t{current}\t{frame}\t16\t0\t{accept}\t0\t0\t{:.9}\t{:.9}\t{alt:.4}\t1",
                    g.lat_deg, g.lon_deg
                );
            }
        }
        FwFormat::GeoJson => {
            let o = need_origin()?;
            let geo = |p: &Vec3| {
                let g = enu_to_geodetic(&o, p);
                [g.lon_deg, g.lat_deg, g.alt_m]
            };
            let mut features = vec![serde_json::json!({
                "type": "Feature",
                "properties": {"name": s.name, "kind": "path", "source": what, "length_m": length},
                "geometry": {"type": "LineString", "coordinates": path.iter().map(geo).collect::<Vec<_>>()}
            })];
            for (i, kind, f) in footprints(s, band) {
                let r: Vec<[f64; 2]> = ring(&f)
                    .iter()
                    .map(|v| {
                        let g = geo(v);
                        [g[0], g[1]]
                    })
                    .collect();
                features.push(serde_json::json!({
                    "type": "Feature",
                    "properties": {"kind": kind, "obstacle": i},
                    "geometry": {"type": "Polygon", "coordinates": [r]}
                }));
            }
            out = serde_json::to_string_pretty(
                &serde_json::json!({"type": "FeatureCollection", "features": features}),
            )? + "\n";
        }
        FwFormat::Kml => {
            let o = need_origin()?;
            let esc = |t: &str| {
                t.replace('&', "&amp;")
                    .replace('<', "&lt;")
                    .replace('>', "&gt;")
            };
            let _ = writeln!(out, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
            let _ = writeln!(
                out,
                "<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n<Document>\n<name>{}</name>",
                esc(&s.name)
            );
            let _ = writeln!(out, "<description>{}</description>", esc(what));
            let coords: Vec<String> = path
                .iter()
                .map(|p| {
                    let g = enu_to_geodetic(&o, p);
                    format!("{:.9},{:.9},{:.4}", g.lon_deg, g.lat_deg, g.alt_m)
                })
                .collect();
            let _ = writeln!(
                out,
                "<Placemark><name>path</name><LineString><altitudeMode>absolute</altitudeMode><coordinates>{}</coordinates></LineString></Placemark>",
                coords.join(" ")
            );
            for (i, kind, f) in footprints(s, band) {
                let r: Vec<String> = ring(&f)
                    .iter()
                    .map(|v| {
                        let g = enu_to_geodetic(&o, v);
                        format!("{:.9},{:.9}", g.lon_deg, g.lat_deg)
                    })
                    .collect();
                let _ = writeln!(
                    out,
                    "<Placemark><name>obstacle {i}</name><description>{kind}</description><Polygon><altitudeMode>clampToGround</altitudeMode><outerBoundaryIs><LinearRing><coordinates>{}</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark>",
                    r.join(" ")
                );
            }
            let _ = writeln!(out, "</Document>\n</kml>");
        }
    }
    Ok(out)
}
