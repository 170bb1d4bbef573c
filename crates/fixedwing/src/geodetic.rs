//! Local east-north-up metres ↔ WGS-84 geodetic coordinates.
//!
//! A scenario's optional `[origin]` (`lat_deg`, `lon_deg`, `alt_m`) places
//! its local frame on the Earth: x east, y north, z up, the origin at that
//! latitude and longitude, z = 0 at `alt_m` above the WGS-84 ellipsoid. The
//! conversion is exact: geodetic → ECEF in closed form, ECEF → ENU by the
//! rotation at the origin, and back by Bowring's iteration to convergence
//! (below 1e-9 m; the height by the formula that stays exact at the poles).

use crate::Vec3;

/// WGS-84 semi-major axis, m.
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS-84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;

fn e2() -> f64 {
    WGS84_F * (2.0 - WGS84_F)
}

/// A geodetic position: latitude and longitude in degrees, height above the
/// WGS-84 ellipsoid in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodetic {
    /// Latitude, degrees north.
    pub lat_deg: f64,
    /// Longitude, degrees east.
    pub lon_deg: f64,
    /// Height above the ellipsoid, m.
    pub alt_m: f64,
}

/// Earth-centred, Earth-fixed coordinates of `g`, m.
pub fn to_ecef(g: &Geodetic) -> Vec3 {
    let (lat, lon) = (g.lat_deg.to_radians(), g.lon_deg.to_radians());
    let n = WGS84_A / (1.0 - e2() * lat.sin().powi(2)).sqrt();
    Vec3::new(
        (n + g.alt_m) * lat.cos() * lon.cos(),
        (n + g.alt_m) * lat.cos() * lon.sin(),
        (n * (1.0 - e2()) + g.alt_m) * lat.sin(),
    )
}

/// The geodetic position of ECEF point `p`, m.
pub fn from_ecef(p: &Vec3) -> Geodetic {
    let e2 = e2();
    let lon = p.y.atan2(p.x);
    let r = p.x.hypot(p.y);
    let mut lat = p.z.atan2(r * (1.0 - e2));
    for _ in 0..10 {
        let n = WGS84_A / (1.0 - e2 * lat.sin().powi(2)).sqrt();
        let h = r * lat.cos() + p.z * lat.sin() - WGS84_A * WGS84_A / n;
        let next = p.z.atan2(r * (1.0 - e2 * n / (n + h)));
        if (next - lat).abs() < 1e-15 {
            lat = next;
            break;
        }
        lat = next;
    }
    let n = WGS84_A / (1.0 - e2 * lat.sin().powi(2)).sqrt();
    let h = r * lat.cos() + p.z * lat.sin() - WGS84_A * WGS84_A / n;
    Geodetic {
        lat_deg: lat.to_degrees(),
        lon_deg: lon.to_degrees(),
        alt_m: h,
    }
}

/// The rotation ECEF → ENU at `o` (rows: east, north, up).
fn enu_axes(o: &Geodetic) -> [Vec3; 3] {
    let (lat, lon) = (o.lat_deg.to_radians(), o.lon_deg.to_radians());
    let (sl, cl, so, co) = (lat.sin(), lat.cos(), lon.sin(), lon.cos());
    [
        Vec3::new(-so, co, 0.0),
        Vec3::new(-sl * co, -sl * so, cl),
        Vec3::new(cl * co, cl * so, sl),
    ]
}

/// The geodetic position of local point `p` (east, north, up from `origin`), m.
pub fn enu_to_geodetic(origin: &Geodetic, p: &Vec3) -> Geodetic {
    let [e, n, u] = enu_axes(origin);
    from_ecef(&(to_ecef(origin) + e * p.x + n * p.y + u * p.z))
}

/// The local point (east, north, up from `origin`, m) of `g`.
pub fn geodetic_to_enu(origin: &Geodetic, g: &Geodetic) -> Vec3 {
    let [e, n, u] = enu_axes(origin);
    let d = to_ecef(g) - to_ecef(origin);
    Vec3::new(e.dot(&d), n.dot(&d), u.dot(&d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Points whose ECEF coordinates follow from the ellipsoid's definition
    /// (the equator, the prime meridian, the poles), and values of an
    /// independent implementation.
    #[test]
    fn reference_points() {
        let close = |a: Vec3, b: Vec3| (a - b).norm() < 1e-6;
        let g = |lat, lon, alt| Geodetic {
            lat_deg: lat,
            lon_deg: lon,
            alt_m: alt,
        };
        assert!(close(
            to_ecef(&g(0.0, 0.0, 0.0)),
            Vec3::new(WGS84_A, 0.0, 0.0)
        ));
        assert!(close(
            to_ecef(&g(0.0, 90.0, 10.0)),
            Vec3::new(0.0, WGS84_A + 10.0, 0.0)
        ));
        let b = WGS84_A * (1.0 - WGS84_F);
        assert!(close(to_ecef(&g(90.0, 0.0, 0.0)), Vec3::new(0.0, 0.0, b)));
        assert!(
            (b - 6_356_752.314_245).abs() < 1e-6,
            "the WGS-84 polar radius"
        );
        // An independent implementation: pymap3d 3.1.0,
        // geodetic2ecef(42, -82, 200) = (660675.251824733,
        // -4700948.683162267, 4245737.662222387) m, and
        // enu2geodetic(1000, 2000, 300, 47.3977, 8.5456, 488) =
        // (47.415686054554385, 8.558849697662199, 788.3921701691731).
        let p = to_ecef(&g(42.0, -82.0, 200.0));
        let want = Vec3::new(
            660_675.251_824_733,
            -4_700_948.683_162_267,
            4_245_737.662_222_387,
        );
        assert!((p - want).norm() < 1e-6, "{p:?}");
        let q = enu_to_geodetic(
            &g(47.3977, 8.5456, 488.0),
            &Vec3::new(1000.0, 2000.0, 300.0),
        );
        assert!((q.lat_deg - 47.415_686_054_554_385).abs() < 1e-11);
        assert!((q.lon_deg - 8.558_849_697_662_199).abs() < 1e-11);
        assert!((q.alt_m - 788.392_170_169_173_1).abs() < 1e-6);
        let back = from_ecef(&p);
        assert!((back.lat_deg - 42.0).abs() < 1e-12 && (back.lon_deg + 82.0).abs() < 1e-12);
        assert!((back.alt_m - 200.0).abs() < 1e-6);
        // The poles, where the height formula must not divide by cos(lat).
        let pole = from_ecef(&Vec3::new(0.0, 0.0, b + 50.0));
        assert!((pole.lat_deg - 90.0).abs() < 1e-12 && (pole.alt_m - 50.0).abs() < 1e-6);
    }

    proptest! {
        #![proptest_config(kinoplan_testkit::proptest_config(512))]

        /// ENU → geodetic → ENU within 1 mm over ±200 km and ±10 km up,
        /// anywhere on Earth.
        #[test]
        fn enu_round_trips(lat in -89.9..89.9f64, lon in -180.0..180.0f64, alt in -100.0..5000.0f64,
                           e in -2e5..2e5f64, n in -2e5..2e5f64, u in -1e4..1e4f64) {
            let o = Geodetic { lat_deg: lat, lon_deg: lon, alt_m: alt };
            let p = Vec3::new(e, n, u);
            let back = geodetic_to_enu(&o, &enu_to_geodetic(&o, &p));
            prop_assert!((back - p).norm() < 1e-3, "{:?} → {:?}", p, back);
        }
    }
}
