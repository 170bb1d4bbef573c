//! Closed-form inverse kinematics of UR-structured arms (all eight branches).
//!
//! The derivation follows Andersen, *Kinematics of a UR robot* (2018), and
//! Hawkins' `ur_kinematics` (2013), restated for this crate's frames:
//!
//! 1. Wrist centre (frame 5 origin): p05 = p06 − d6·z6.
//! 2. θ1: the wrist centre lies at height d4 along z1 = (s1, −c1, 0), so
//!    p05x·s1 − p05y·c1 = d4 and θ1 = atan2(p05y, p05x) ± acos(d4/ρ) + π/2,
//!    ρ = |p05xy|. No solution when ρ < |d4| (the wrist centre is inside the
//!    cylinder of radius d4 around the base axis).
//! 3. θ5, θ6: z1 expressed in the flange frame is (s5·c6, −s5·s6, c5). With
//!    X, Y, Z the flange's axes: c5 = Z·z1 (equivalently (p06·z1 − d4)/d6, the
//!    flange height along z1), |s5| = |(X·z1, Y·z1)|, θ5 = atan2(±|s5|, c5), and
//!    θ6 = atan2(−Y·z1/s5, X·z1/s5). Computing |s5| from the orientation
//!    rather than as sin(acos(c5)) keeps θ5 exact to rounding near 0 and π.
//!    When |s5| < 1e-12 the wrist is singular (joints 2, 3, 4 and 6 parallel):
//!    θ6 is free and takes the caller's preference, or the value nearest to it
//!    for which the elbow can reach.
//! 5. θ2, θ3: frame 4's origin in frame 1, P = T01⁻¹·T06·(T45·T56)⁻¹, is a
//!    planar two-link problem: c3 = (|P|² − a2² − a3²)/(2·a2·a3),
//!    θ3 = ±acos(c3), θ2 = atan2(Py, Px) − atan2(a3·s3, a2 + a3·c3).
//! 6. θ4 = atan2(R14(1,0), R14(0,0)) − θ2 − θ3.
//!
//! acos arguments a hair outside [−1, 1] (|x| ≤ 1 + 1e-9) are clamped; beyond
//! that the branch has no solution and says which condition failed. Near a
//! singularity or after a clamp, every candidate is checked by forward
//! kinematics (to 1e-7) before it is returned; elsewhere the closed form is
//! exact to rounding.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use crate::Joints;
use crate::fk::{Dh, Pose, pose_error};

/// Tolerance for clamping acos arguments into [−1, 1].
pub const ACOS_TOLERANCE: f64 = 1e-9;
/// |sin θ5| below this is a wrist singularity.
pub const WRIST_SINGULARITY: f64 = 1e-12;
/// A solution whose forward kinematics misses the target by more than this
/// (m or rad) is discarded as a numerical failure.
pub const VERIFY_TOLERANCE: f64 = 1e-7;

/// Which of the eight closed-form branches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct IkBranch {
    /// θ1 = … + acos(·) (true) or − acos(·) (false).
    pub shoulder_plus: bool,
    /// sin θ5 ≥ 0 (true) or ≤ 0 (false).
    pub wrist_plus: bool,
    /// θ3 = +acos(c3) (true) or −acos(c3) (false).
    pub elbow_plus: bool,
}

impl IkBranch {
    /// The eight branches, in the order of [`IkSolutions::branches`].
    pub fn all() -> [IkBranch; 8] {
        std::array::from_fn(|i| IkBranch {
            shoulder_plus: i & 4 == 0,
            wrist_plus: i & 2 == 0,
            elbow_plus: i & 1 == 0,
        })
    }

    /// A short label such as `shoulder+ wrist− elbow+`.
    pub fn label(&self) -> String {
        let s = |b: bool| if b { '+' } else { '−' };
        format!(
            "shoulder{} wrist{} elbow{}",
            s(self.shoulder_plus),
            s(self.wrist_plus),
            s(self.elbow_plus)
        )
    }
}

/// Why a branch has no solution.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum BranchFailure {
    /// The wrist centre is closer to the base axis than d4.
    #[error(
        "out of reach at the shoulder: wrist centre {radius:.4} m from the base axis, less than d4 = {d4} m"
    )]
    ShoulderUnreachable {
        /// Horizontal distance of the wrist centre from the base axis, m.
        radius: f64,
        /// d4, m.
        d4: f64,
    },
    /// |cos θ3| > 1: the target is beyond (or inside) the elbow's reach.
    #[error("out of reach at the elbow: cos θ3 = {cos_theta3:.6}")]
    ElbowUnreachable {
        /// The computed cos θ3.
        cos_theta3: f64,
    },
    /// No representative θ + 2πk of a joint lies within its limits.
    #[error("joint {joint} at {value:.4} rad is outside its limits")]
    JointLimits {
        /// Joint number, 1-based.
        joint: usize,
        /// The joint value, rad.
        value: f64,
    },
    /// Forward kinematics of the candidate missed the target (numerical breakdown).
    #[error(
        "numerical failure: the candidate misses the pose by {position:.2e} m, {rotation:.2e} rad"
    )]
    Numerical {
        /// Position error, m.
        position: f64,
        /// Rotation error, rad.
        rotation: f64,
    },
}

/// The outcome of every branch for one target pose.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolutions {
    /// One entry per branch of [`IkBranch::all`].
    pub branches: [Result<Joints, BranchFailure>; 8],
    /// Was the wrist singular (θ6 taken from the preference)?
    pub wrist_singular: bool,
}

impl IkSolutions {
    /// The solutions found, in branch order (duplicates possible at
    /// singularities).
    pub fn solutions(&self) -> Vec<Joints> {
        self.branches.iter().filter_map(|b| b.ok()).collect()
    }

    /// The solution with the smallest joint displacement (Euclidean, rad) from
    /// `reference`, each joint shifted by multiples of 2π to its
    /// representative within `limits` nearest to the reference.
    pub fn nearest(&self, reference: &Joints, limits: &[(f64, f64); 6]) -> Option<Joints> {
        // Each candidate's displacement computed once; `min_by` keeps the
        // first of equal minima, as comparing the candidates themselves did.
        self.branches
            .iter()
            .filter_map(|b| b.ok())
            .filter_map(|q| nearest_representative(&q, reference, limits))
            .map(|q| (displacement(&q, reference), q))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, q)| q)
    }
}

/// Euclidean joint-space distance, rad.
pub fn displacement(a: &Joints, b: &Joints) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// `q` with each joint moved by multiples of 2π to the value within its
/// limits nearest to `reference`; `None` if a joint has no such value.
pub fn nearest_representative(
    q: &Joints,
    reference: &Joints,
    limits: &[(f64, f64); 6],
) -> Option<Joints> {
    let mut out = *q;
    for i in 0..6 {
        let (lo, hi) = limits[i];
        // The representative nearest to the reference, then the nearest
        // in-limit neighbours of it.
        let k = ((reference[i] - q[i]) / TAU).round();
        // Within limits and nearer than π (less a margin far above the
        // rounding here), the representative k is the nearest: every other
        // lies at least 2π − |v − reference| > π away, so the scan below
        // would choose it too. (`k + 0.0` is the scan's value for dk = 0
        // bit for bit, a zero's sign included.)
        let v = q[i] + (k + 0.0) * TAU;
        if v >= lo && v <= hi && (v - reference[i]).abs() < PI - 1e-6 {
            out[i] = v;
            continue;
        }
        let mut best: Option<f64> = None;
        for dk in [-1.0, 0.0, 1.0, -2.0, 2.0] {
            let v = q[i] + (k + dk) * TAU;
            if v >= lo
                && v <= hi
                && best.is_none_or(|b| (v - reference[i]).abs() < (b - reference[i]).abs())
            {
                best = Some(v);
            }
        }
        out[i] = best?;
    }
    Some(out)
}

/// `q` with each joint in (−π, π] if that is within limits, otherwise the
/// in-limit representative nearest to 0.
fn canonical(q: &Joints, limits: &[(f64, f64); 6]) -> Result<Joints, BranchFailure> {
    let mut out = *q;
    for i in 0..6 {
        let (lo, hi) = limits[i];
        // q[i] is in (−π, π]; the next representatives are ±2π away.
        out[i] = [q[i], q[i] - TAU, q[i] + TAU]
            .into_iter()
            .find(|v| *v >= lo && *v <= hi)
            .ok_or(BranchFailure::JointLimits {
                joint: i + 1,
                value: q[i],
            })?;
    }
    Ok(out)
}

/// θ6 at a wrist singularity. Joints 2, 3, 4 and 6 are then parallel, and
/// every θ6 whose planar sub-problem is within the elbow's reach (|cos θ3| ≤ 1)
/// gives a solution. `abs_c3(θ6)` is |cos θ3| for a given θ6. Returns the
/// preference if it is reachable; otherwise the reachable θ6 nearest to it
/// (512-point scan of the circle, then bisection to 1e-12 rad on the reach
/// boundary); if no sample is reachable (the reachable set can shrink to a
/// point, e.g. UR's upright home, fully stretched), the minimiser of |cos θ3|
/// refined by golden section. The elbow test then accepts or rejects it.
fn singular_theta6(preference: f64, abs_c3: impl Fn(f64) -> f64) -> f64 {
    let ok = |t: f64| abs_c3(t) <= 1.0 + ACOS_TOLERANCE;
    if ok(preference) {
        return preference;
    }
    const N: usize = 512;
    let step = TAU / N as f64;
    // Nearest reachable sample, searching outwards from the preference.
    for k in 1..=N / 2 {
        for dir in [1.0, -1.0] {
            let good = preference + dir * k as f64 * step;
            if ok(good) {
                let (mut bad, mut good) = (good - dir * step, good);
                while (good - bad).abs() > 1e-12 {
                    let mid = 0.5 * (bad + good);
                    if ok(mid) {
                        good = mid;
                    } else {
                        bad = mid;
                    }
                }
                return good;
            }
        }
    }
    // No reachable sample: the minimiser of |cos θ3|.
    let k = (0..N)
        .min_by(|&i, &j| {
            abs_c3(preference + i as f64 * step).total_cmp(&abs_c3(preference + j as f64 * step))
        })
        .unwrap_or(0);
    let (mut lo, mut hi) = (
        preference + (k as f64 - 1.0) * step,
        preference + (k as f64 + 1.0) * step,
    );
    const INV_PHI: f64 = 0.618_033_988_749_894_9;
    while hi - lo > 1e-13 {
        let c = hi - INV_PHI * (hi - lo);
        let d = lo + INV_PHI * (hi - lo);
        if abs_c3(c) <= abs_c3(d) {
            hi = d;
        } else {
            lo = c;
        }
    }
    0.5 * (lo + hi)
}

fn wrap(a: f64) -> f64 {
    let mut w = a;
    while w > PI {
        w -= TAU;
    }
    while w <= -PI {
        w += TAU;
    }
    w
}

fn clamp_acos(x: f64) -> Option<f64> {
    if x.abs() <= 1.0 {
        Some(x.acos())
    } else if x.abs() <= 1.0 + ACOS_TOLERANCE {
        Some(if x > 0.0 { 0.0 } else { PI })
    } else {
        None
    }
}

impl Dh {
    /// Every IK branch for a *flange* pose `target`, filtered by `limits`.
    /// `theta6_preference` is used for θ6 at a wrist singularity.
    ///
    /// Requires UR's structure (a1 = a4 = a5 = a6 = 0, d2 = d3 = 0,
    /// α = [π/2, 0, 0, π/2, −π/2, 0]), which the robot file checks.
    pub fn ik(
        &self,
        target: &Pose,
        limits: &[(f64, f64); 6],
        theta6_preference: f64,
    ) -> IkSolutions {
        let (d4, d6) = (self.d[3], self.d[5]);
        let (a2, a3) = (self.a[1], self.a[2]);
        let rot = target.rotation.matrix();
        let x = rot.column(0);
        let y = rot.column(1);
        let z = rot.column(2);
        let p06 = target.translation.vector;
        let p05 = p06 - z * d6;
        let radius = p05.x.hypot(p05.y);
        let mut out = IkSolutions {
            branches: [Err(BranchFailure::ShoulderUnreachable { radius, d4 }); 8],
            wrist_singular: false,
        };
        let Some(phi) = (if radius > 0.0 {
            clamp_acos(d4 / radius)
        } else {
            None
        }) else {
            return out;
        };
        let psi = p05.y.atan2(p05.x);
        // Near the shoulder, elbow or wrist singularities, or where an acos
        // argument was clamped, every candidate is checked by FK; elsewhere the
        // closed form is exact to rounding (the property tests check it).
        let shoulder_degenerate = (d4 / radius).abs() > 1.0 - 1e-9;
        for (si, shoulder) in [phi, -phi].into_iter().enumerate() {
            let t1 = psi + shoulder + FRAC_PI_2;
            let (s1, c1) = t1.sin_cos();
            let t01_inv = self.link_sc(0, s1, c1).inverse();
            // The flange axes dotted with z1 = (s1, −c1, 0).
            let xz = x.x * s1 - x.y * c1;
            let yz = y.x * s1 - y.y * c1;
            let c5 = z.x * s1 - z.y * c1;
            let s5_abs = (xz * xz + yz * yz).sqrt();
            let n5 = (s5_abs * s5_abs + c5 * c5).sqrt();
            // The two wrist branches mirror each other: θ5 → −θ5, θ6 → θ6 + π.
            let t5_plus = s5_abs.atan2(c5);
            let (s6_plus, c6_plus) = (-yz / s5_abs, xz / s5_abs);
            let n6 = (s6_plus * s6_plus + c6_plus * c6_plus).sqrt();
            let (s6_plus, c6_plus) = (s6_plus / n6, c6_plus / n6);
            let t6_plus = s6_plus.atan2(c6_plus);
            for (wi, sign5) in [1.0, -1.0].into_iter().enumerate() {
                let s5 = sign5 * s5_abs;
                let t5 = sign5 * t5_plus;
                let t45 = self.link_sc(4, s5 / n5, c5 / n5);
                // cos θ3 of the planar sub-problem for a given θ6, and T14.
                let elbow = |s6: f64, c6: f64| {
                    let t14 = t01_inv * target * (t45 * self.link_sc(5, s6, c6)).inverse();
                    let p = t14.translation.vector;
                    (
                        (p.x * p.x + p.y * p.y - a2 * a2 - a3 * a3) / (2.0 * a2 * a3),
                        t14,
                    )
                };
                let singular = s5_abs < WRIST_SINGULARITY;
                let (t6, s6, c6) = if singular {
                    out.wrist_singular = true;
                    let t6 = singular_theta6(theta6_preference, |t6| {
                        let (s, c) = t6.sin_cos();
                        elbow(s, c).0.abs()
                    });
                    let (s, c) = t6.sin_cos();
                    (t6, s, c)
                } else if sign5 > 0.0 {
                    (t6_plus, s6_plus, c6_plus)
                } else {
                    (t6_plus + PI, -s6_plus, -c6_plus)
                };
                let (c3, t14) = elbow(s6, c6);
                let c3_raw = c3;
                let p = t14.translation.vector;
                let r14 = t14.rotation.matrix();
                let t234 = r14[(1, 0)].atan2(r14[(0, 0)]);
                let clamped = c3.abs() > 1.0;
                let c3 = if c3.abs() <= 1.0 + ACOS_TOLERANCE {
                    c3.clamp(-1.0, 1.0)
                } else {
                    f64::NAN
                };
                let s3_abs = (1.0 - c3 * c3).max(0.0).sqrt();
                // The elbow branches mirror each other: θ3 → −θ3.
                let t3_plus = s3_abs.atan2(c3);
                let verify = singular || clamped || shoulder_degenerate || s3_abs < 1e-6;
                for (ei, sign) in [1.0, -1.0].into_iter().enumerate() {
                    let idx = si * 4 + wi * 2 + ei;
                    if c3.is_nan() {
                        out.branches[idx] =
                            Err(BranchFailure::ElbowUnreachable { cos_theta3: c3_raw });
                        continue;
                    }
                    let s3 = sign * s3_abs;
                    let t3 = sign * t3_plus;
                    // θ2 = atan2(Py, Px) − atan2(a3·s3, a2 + a3·c3), as one atan2.
                    let (k1, k2) = (a2 + a3 * c3, a3 * s3);
                    let t2 = (k1 * p.y - k2 * p.x).atan2(k1 * p.x + k2 * p.y);
                    let t4 = t234 - t2 - t3;
                    let q = [wrap(t1), wrap(t2), wrap(t3), wrap(t4), wrap(t5), wrap(t6)];
                    out.branches[idx] = if verify {
                        let (dp, dr) = pose_error(&self.flange(&q), target);
                        if dp <= VERIFY_TOLERANCE && dr <= VERIFY_TOLERANCE {
                            canonical(&q, limits)
                        } else {
                            Err(BranchFailure::Numerical {
                                position: dp,
                                rotation: dr,
                            })
                        }
                    } else {
                        canonical(&q, limits)
                    };
                }
            }
        }
        out
    }
}
