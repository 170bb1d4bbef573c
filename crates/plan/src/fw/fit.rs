//! Making the curve's fillets fit: corners the flyable curve would have to
//! keep as kinks are moved outward, a little, until their fillet clears.
//!
//! [`fillet`] replaces each corner of a flyable polyline by a circular arc
//! inside the corner. Shortcutting and thinning leave segments that graze an
//! obstacle's safety sphere (they accept exactly the safety radius), so an
//! arc inside such a corner can pass a fraction of a millimetre too close;
//! the curve then keeps that corner as a polyline corner, which an aircraft
//! cannot fly. [`fit_fillets`] moves such a waypoint away from the inside of
//! its turn (along the outward bisector of its two legs), or else away from
//! the obstacle (in 3D, then level), by as little as makes its fillet clear:
//! the shortfall × 1.25, then doubling, up to [`FitSettings::max_shift`]. A
//! move is kept only if the whole polyline is still flyable by
//! `kinoplan_fixedwing::validate` (turns, climbs, lengths, exact clearance)
//! and the curve through it keeps strictly fewer corners, none it did not
//! keep before, and takes no arc beyond the turn rates unless the curve
//! already had one as far. Deterministic; no random choice.
//!
//! The start's own turn (an arc of R_min from the start's heading, then a
//! line to the first waypoint it reaches) is fitted the same way: when it is
//! kept because its arc or line comes too close, the first few waypoints
//! after the start are tried in turn, each moved as a corner would be.

use kinoplan_fixedwing::curve::{Curve, CurveSettings, Kept, fillet};
use kinoplan_fixedwing::{Scenario, Vec3, validate};
use kinoplan_geom::{ObstacleId, SignedDistance};

/// Settings of [`fit_fillets`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitSettings {
    /// The curve's settings.
    pub curve: CurveSettings,
    /// Largest distance, m, a waypoint may be moved.
    pub max_shift: f64,
    /// Moves tried per corner (the shortfall × 1.25, then doubling).
    pub tries: usize,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            curve: CurveSettings::default(),
            max_shift: 2.0,
            tries: 12,
        }
    }
}

/// A waypoint [`fit_fillets`] moved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moved {
    /// Its index in the path.
    pub index: usize,
    /// The corner the move lets the curve fly: `index` itself, or 0 when
    /// the move is for the start's turn.
    pub corner: usize,
    /// How far it moved, m.
    pub distance: f64,
    /// The clearance its fillet would have had before, m.
    pub clearance_before: f64,
    /// What that clearance was measured to.
    pub obstacle: Option<ObstacleId>,
}

/// What [`fit_fillets`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Fitted {
    /// The polyline, flyable, with the moved waypoints.
    pub path: Vec<Vec3>,
    /// The curve through it.
    pub curve: Curve,
    /// The waypoints moved, in the order they were.
    pub moved: Vec<Moved>,
}

/// The corners `c` keeps because a fillet (or the start's turn, corner 0)
/// would come too close, with that clearance and the obstacle.
fn kept_for_clearance(c: &Curve, n: usize) -> Vec<(usize, f64, Option<ObstacleId>)> {
    c.kept()
        .filter(|k| k.index + 1 < n && n >= 3)
        .filter_map(|k| match k.kept {
            Some(Kept::Clearance {
                clearance,
                obstacle,
            }) => Some((k.index, clearance, obstacle)),
            _ => None,
        })
        .collect()
}

/// The directions a kept corner at `path[i]` is moved in, in the order
/// tried: away from the inside of its turn (the outward bisector of its
/// legs), away from the obstacle its fillet comes too close to (the
/// gradient of the obstacle's distance at the corner, by central
/// differences), and that gradient's horizontal part (which leaves the
/// legs' pitch nearly as it was, when the climb limits bind).
fn directions(
    scenario: &Scenario,
    path: &[Vec3],
    i: usize,
    obstacle: Option<ObstacleId>,
) -> Vec<Vec3> {
    let mut out = Vec::new();
    let (d_in, d_out) = (path[i] - path[i - 1], path[i + 1] - path[i]);
    let inward = d_out.normalize() - d_in.normalize();
    if inward.norm() > 1e-12 {
        out.push(-inward.normalize());
    }
    let distance = |p: &Vec3| match obstacle {
        Some(ObstacleId::Shape(k)) => scenario.obstacles().shapes()[k].point_distance(p),
        Some(ObstacleId::Walls) => scenario
            .obstacles()
            .walls()
            .map_or(f64::INFINITY, |w| w.point_distance(p)),
        None => f64::INFINITY,
    };
    let h = 1e-4;
    let gradient = Vec3::from_fn(|a, _| {
        let mut e = Vec3::zeros();
        e[a] = h;
        (distance(&(path[i] + e)) - distance(&(path[i] - e))) / (2.0 * h)
    });
    if gradient.iter().all(|g| g.is_finite()) && gradient.norm() > 1e-9 {
        out.push(gradient.normalize());
        let level = Vec3::new(gradient.x, gradient.y, 0.0);
        if level.norm() > 1e-9 {
            out.push(level.normalize());
        }
    }
    out
}

/// The start's turn is fitted by moving one of this many waypoints after
/// the start (the turn passes those inside its R_min circle and reaches a
/// line to one a few steps on).
pub const START_WAYPOINTS: usize = 4;

/// Move the corners of the flyable `path` whose fillets would pass inside
/// an obstacle's safety radius, as the module documentation says. `path`
/// must be flyable (`validate` finds no violation); the result is, and its
/// curve keeps no corner that `path`'s did not.
pub fn fit_fillets(scenario: &Scenario, path: &[Vec3], settings: &FitSettings) -> Fitted {
    let safety = scenario.vehicle.safety_radius;
    let mut path = path.to_vec();
    let mut curve = fillet(scenario, &path, &settings.curve);
    let mut moved = Vec::new();
    // Each pass tries every kept corner once; a pass that moves nothing ends.
    loop {
        let kept = kept_for_clearance(&curve, path.len());
        let mut progress = false;
        for (corner, clearance, obstacle) in kept {
            let before: Vec<usize> = curve.kept().map(|k| k.index).collect();
            if !before.contains(&corner) {
                continue; // fixed by an earlier move in this pass
            }
            // The waypoint to move: the corner itself, or for the start's
            // turn each of the first few after it.
            let movable = if corner == 0 {
                1..=START_WAYPOINTS.min(path.len() - 2)
            } else {
                corner..=corner
            };
            let tries: Vec<(usize, Vec3)> = movable
                .flat_map(|i| {
                    directions(scenario, &path, i, obstacle)
                        .into_iter()
                        .map(move |d| (i, d))
                })
                .collect();
            'directions: for (i, direction) in tries {
                let mut shift = (safety - clearance).max(1e-6) * 1.25;
                for _ in 0..settings.tries {
                    if shift > settings.max_shift {
                        break;
                    }
                    let mut candidate = path.clone();
                    candidate[i] += direction * shift;
                    if validate(scenario, &candidate).flyable() {
                        let c = fillet(scenario, &candidate, &settings.curve);
                        let after: Vec<usize> = c.kept().map(|k| k.index).collect();
                        // Fewer kept corners, none new, and no arc pushed
                        // beyond the turn rates (a sharper corner's longer
                        // tangents can squeeze its neighbours' radii): the
                        // curve's own test (the start's arc is found to
                        // 1e-9 of its radius), or no worse than before.
                        let rates = c.rates_ok()
                            || c.max_turn_rate_ratio() <= curve.max_turn_rate_ratio() + 1e-12;
                        if after.len() < before.len()
                            && after.iter().all(|k| before.contains(k))
                            && rates
                        {
                            moved.push(Moved {
                                index: i,
                                corner,
                                distance: shift,
                                clearance_before: clearance,
                                obstacle,
                            });
                            path = candidate;
                            curve = c;
                            progress = true;
                            break 'directions;
                        }
                    }
                    shift *= 2.0;
                }
            }
        }
        if !progress {
            return Fitted { path, curve, moved };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinoplan_fixedwing::Vehicle;
    use kinoplan_geom::{Shape, Sphere};

    /// A scenario with one sphere of radius 5 m inside the corner of the
    /// legs a → corner → b (then on along b's leg), its centre on the
    /// corner's inward bisector 1 cm beyond the safety radius from both
    /// legs' lines (the feet of the perpendiculars lie on the legs): the
    /// polyline is flyable, the fillet inside the corner is not.
    fn grazing(a: Vec3, corner: Vec3, b: Vec3) -> (Scenario, Vec<Vec3>) {
        let vehicle = Vehicle::paper();
        let (safety, r) = (vehicle.safety_radius, vehicle.min_turn_radius);
        let (d1, d2) = ((corner - a).normalize(), (b - corner).normalize());
        let inward = (d2 - d1).normalize();
        let half_turn = d1.angle(&d2) / 2.0;
        let radius = 5.0;
        let center = corner + inward * ((safety + radius + 0.01) / half_turn.cos());
        let end = b + d2 * 3.0 * r;
        let s = Scenario::from_parts(
            "grazing corner",
            kinoplan_geom::WorkspaceBox {
                min: Vec3::zeros(),
                max: Vec3::new(600.0, 400.0, 300.0),
            },
            vehicle,
            a,
            d1,
            end,
            vec![Shape::Sphere(Sphere { center, radius })],
        )
        .unwrap();
        let path = vec![a, corner, b, end];
        assert!(
            validate(&s, &path).flyable(),
            "{:?}",
            validate(&s, &path).violations
        );
        let before = fillet(&s, &path, &CurveSettings::default());
        assert_eq!(
            kept_for_clearance(&before, path.len()).len(),
            1,
            "the fillet must be kept"
        );
        (s, path)
    }

    /// A level corner: moved outward a few centimetres, its fillet clears.
    #[test]
    fn a_grazing_corner_is_moved_just_enough() {
        let corner = Vec3::new(220.0, 100.0, 100.0);
        let (s, path) = grazing(
            Vec3::new(20.0, 100.0, 100.0),
            corner,
            Vec3::new(420.0, 140.0, 100.0),
        );
        let f = fit_fillets(&s, &path, &FitSettings::default());
        assert!(validate(&s, &f.path).flyable());
        assert_eq!(f.curve.kept().count(), 0, "{:?}", f.curve.corners);
        assert!(f.curve.min_clearance >= s.vehicle.safety_radius);
        assert_eq!(f.moved.len(), 1);
        assert_eq!((f.moved[0].index, f.moved[0].corner), (1, 1));
        assert!(f.moved[0].distance < 1.0, "moved {} m", f.moved[0].distance);
        assert!(((f.path[1] - corner).norm() - f.moved[0].distance).abs() < 1e-9);
    }

    /// A corner that also pulls up at the climb limit: the outward bisector
    /// points down and would steepen the climb beyond a step's limit, so the
    /// corner is moved level, away from the obstacle.
    #[test]
    fn a_climbing_corner_is_moved_level() {
        let phi = Vehicle::paper().phi_max();
        let corner = Vec3::new(220.0, 100.0, 100.0);
        // The second leg climbs just under one step's pitch limit.
        let run = Vec3::new(200.0, 40.0, 0.0);
        let climb = run.norm() * (phi * 0.995).tan();
        let (s, path) = grazing(
            Vec3::new(20.0, 100.0, 100.0),
            corner,
            corner + run + Vec3::new(0.0, 0.0, climb),
        );
        let f = fit_fillets(&s, &path, &FitSettings::default());
        assert!(validate(&s, &f.path).flyable());
        assert_eq!(f.curve.kept().count(), 0, "{:?}", f.curve.corners);
        assert_eq!(f.moved.len(), 1);
        let shift = f.path[1] - corner;
        assert!(shift.z.abs() < 1e-12, "moved {shift:?}");
    }
}
