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
//! [`Dh::ik`] solves every branch; [`Dh::ik_nearest`] returns the one
//! solution nearest a reference configuration (what the planners step
//! with) by branch and bound, leaving the branches whose first joints
//! already lie farther from the reference than a solution found.
//!
//! acos arguments a hair outside [−1, 1] (|x| ≤ 1 + 1e-9, the elbow's
//! cos θ3 ≤ 1 + 1e-6: [`ELBOW_TOLERANCE`]) are clamped; beyond that the
//! branch has no solution and says which condition failed. Near a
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
/// Tolerance for clamping the elbow's cos θ3 into [−1, 1]: wider than
/// [`ACOS_TOLERANCE`] because near a wrist singularity (|sin θ5| ~ 1e-10,
/// above [`WRIST_SINGULARITY`]) θ6 comes from a ratio of tiny numbers and
/// carries ~1e-6 rad of rounding into the wrist's back-computation, so a
/// straight elbow's cos θ3 lands up to ~5e-7 beyond 1 (a reachable pose
/// then had no solution). A clamped solution is checked by forward
/// kinematics, so the wider clamp returns nothing FK does not confirm.
pub const ELBOW_TOLERANCE: f64 = 1e-6;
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
    displacement_squared(a, b).sqrt()
}

/// The square of [`displacement`] (the same sum, before its square root).
fn displacement_squared(a: &Joints, b: &Joints) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>()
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
        out[i] = nearest_representative_of(q[i], reference[i], limits[i])?;
    }
    Some(out)
}

/// One joint of [`nearest_representative`]: the value `v + 2πk` in
/// `[lo, hi]` nearest to `reference`.
fn nearest_representative_of(v: f64, reference: f64, (lo, hi): (f64, f64)) -> Option<f64> {
    // The representative nearest to the reference, then the nearest
    // in-limit neighbours of it.
    let k = ((reference - v) / TAU).round();
    // Within limits and nearer than π (less a margin far above the
    // rounding here), the representative k is the nearest: every other
    // lies at least 2π − |w − reference| > π away, so the scan below
    // would choose it too. (`k + 0.0` is the scan's value for dk = 0
    // bit for bit, a zero's sign included.)
    let w = v + (k + 0.0) * TAU;
    if w >= lo && w <= hi && (w - reference).abs() < PI - 1e-6 {
        return Some(w);
    }
    let mut best: Option<f64> = None;
    for dk in [-1.0, 0.0, 1.0, -2.0, 2.0] {
        let w = v + (k + dk) * TAU;
        if w >= lo && w <= hi && best.is_none_or(|b| (w - reference).abs() < (b - reference).abs())
        {
            best = Some(w);
        }
    }
    best
}

/// `q` with each joint in (−π, π] if that is within limits, otherwise the
/// in-limit representative nearest to 0.
fn canonical(q: &Joints, limits: &[(f64, f64); 6]) -> Result<Joints, BranchFailure> {
    let mut out = *q;
    for i in 0..6 {
        out[i] = canonical_of(i, q[i], limits[i])?;
    }
    Ok(out)
}

/// One joint (index `i`) of [`canonical`].
fn canonical_of(i: usize, v: f64, (lo, hi): (f64, f64)) -> Result<f64, BranchFailure> {
    // v is in (−π, π]; the next representatives are ±2π away.
    [v, v - TAU, v + TAU]
        .into_iter()
        .find(|w| *w >= lo && *w <= hi)
        .ok_or(BranchFailure::JointLimits {
            joint: i + 1,
            value: v,
        })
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

/// How [`Dh::explore`] walks the eight branches: which alternative first,
/// and whether a branch whose first joints are fixed can still matter.
/// Joint values are given as the closed form yields them, in (−π, π], with
/// their 0-based joint index.
trait Explore {
    /// Explore alternative `b` before `a` (each with the joints it fixes)?
    fn swap(&mut self, a: &[(usize, f64)], b: &[(usize, f64)]) -> bool;
    /// Can a branch with these joints fixed still matter?
    fn open(&mut self, known: &[(usize, f64)]) -> bool;
    /// Branch `index` of [`IkBranch::all`] solved (or failed).
    fn found(&mut self, index: usize, result: Result<Joints, BranchFailure>);
    /// The wrist is singular (θ6 taken from the preference).
    fn singular(&mut self);
}

/// Every branch, in order: [`Dh::ik`].
struct AllBranches(IkSolutions);

impl Explore for AllBranches {
    fn swap(&mut self, _: &[(usize, f64)], _: &[(usize, f64)]) -> bool {
        false
    }
    fn open(&mut self, _: &[(usize, f64)]) -> bool {
        true
    }
    fn found(&mut self, index: usize, result: Result<Joints, BranchFailure>) {
        self.0.branches[index] = result;
    }
    fn singular(&mut self) {
        self.0.wrist_singular = true;
    }
}

/// The branch [`IkSolutions::nearest`] would choose, found by branch and
/// bound: [`Dh::ik_nearest`].
struct NearestBranch<'a> {
    reference: &'a Joints,
    limits: &'a [(f64, f64); 6],
    /// The best so far: its squared displacement, displacement, branch
    /// index and joints.
    best: Option<(f64, f64, usize, Joints)>,
}

impl NearestBranch<'_> {
    /// A lower bound of the squared displacement of every solution with
    /// these joints fixed (+∞ when a joint has no value within its limits).
    /// Each fixed joint's term is the one the solution's own displacement
    /// will have: the same per-joint maps, [`canonical_of`] and
    /// [`nearest_representative_of`].
    fn bound(&self, known: &[(usize, f64)]) -> f64 {
        let mut sum = 0.0;
        for &(i, v) in known {
            let Some(w) = canonical_of(i, v, self.limits[i])
                .ok()
                .and_then(|c| nearest_representative_of(c, self.reference[i], self.limits[i]))
            else {
                return f64::INFINITY;
            };
            sum += (w - self.reference[i]) * (w - self.reference[i]);
        }
        sum
    }
}

impl Explore for NearestBranch<'_> {
    fn swap(&mut self, a: &[(usize, f64)], b: &[(usize, f64)]) -> bool {
        self.bound(b) < self.bound(a)
    }
    fn open(&mut self, known: &[(usize, f64)]) -> bool {
        // A branch is closed only when its bound exceeds the best's squared
        // displacement by a relative 1e-12: its own displacement, a sum
        // of the same terms and more in another order (rounding ~1e-15)
        // and its square root, is then strictly greater than the best's,
        // so it can neither be the nearest nor tie with it.
        self.best
            .is_none_or(|(sum, ..)| self.bound(known) <= sum * (1.0 + 1e-12))
    }
    fn found(&mut self, index: usize, result: Result<Joints, BranchFailure>) {
        let Some(q) = result
            .ok()
            .and_then(|q| nearest_representative(&q, self.reference, self.limits))
        else {
            return;
        };
        let sum = displacement_squared(&q, self.reference);
        let d = sum.sqrt();
        // The first of equal minima in branch order, as `nearest` keeps.
        let better = self
            .best
            .is_none_or(|(_, bd, bi, _)| match d.total_cmp(&bd) {
                std::cmp::Ordering::Less => true,
                std::cmp::Ordering::Equal => index < bi,
                std::cmp::Ordering::Greater => false,
            });
        if better {
            self.best = Some((sum, d, index, q));
        }
    }
    fn singular(&mut self) {}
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
        let p05 = target.translation.vector - target.rotation.matrix().column(2) * d6;
        let radius = p05.x.hypot(p05.y);
        let mut all = AllBranches(IkSolutions {
            branches: [Err(BranchFailure::ShoulderUnreachable { radius, d4 }); 8],
            wrist_singular: false,
        });
        self.explore(target, limits, theta6_preference, &mut all);
        all.0
    }

    /// `self.ik(target, limits, theta6_preference).nearest(reference,
    /// limits)`, bit for bit, without solving the branches that cannot be
    /// the nearest: the shoulder, wrist and elbow alternatives are explored
    /// nearest first, and a branch is left as soon as the joints it has
    /// fixed already take it farther from `reference` than the best
    /// solution so far (ties keep the first in branch order, as
    /// [`IkSolutions::nearest`] does).
    pub fn ik_nearest(
        &self,
        target: &Pose,
        limits: &[(f64, f64); 6],
        theta6_preference: f64,
        reference: &Joints,
    ) -> Option<Joints> {
        let mut nearest = NearestBranch {
            reference,
            limits,
            best: None,
        };
        self.explore(target, limits, theta6_preference, &mut nearest);
        nearest.best.map(|(.., q)| q)
    }

    /// The closed form of the module documentation, branch by branch as
    /// `explore` directs (a branch it closes is not solved).
    fn explore(
        &self,
        target: &Pose,
        limits: &[(f64, f64); 6],
        theta6_preference: f64,
        explore: &mut impl Explore,
    ) {
        let (d4, d6) = (self.d[3], self.d[5]);
        let (a2, a3) = (self.a[1], self.a[2]);
        let rot = target.rotation.matrix();
        let x = rot.column(0);
        let y = rot.column(1);
        let z = rot.column(2);
        let p06 = target.translation.vector;
        let p05 = p06 - z * d6;
        let radius = p05.x.hypot(p05.y);
        let Some(phi) = (if radius > 0.0 {
            clamp_acos(d4 / radius)
        } else {
            None
        }) else {
            return;
        };
        let psi = p05.y.atan2(p05.x);
        // Near the shoulder, elbow or wrist singularities, or where an acos
        // argument was clamped, every candidate is checked by FK; elsewhere the
        // closed form is exact to rounding (the property tests check it).
        let shoulder_degenerate = (d4 / radius).abs() > 1.0 - 1e-9;
        let t1s = [phi, -phi].map(|shoulder| psi + shoulder + FRAC_PI_2);
        let shoulders = if explore.swap(&[(0, wrap(t1s[0]))], &[(0, wrap(t1s[1]))]) {
            [1, 0]
        } else {
            [0, 1]
        };
        for si in shoulders {
            let t1 = t1s[si];
            if !explore.open(&[(0, wrap(t1))]) {
                continue;
            }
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
            let singular = s5_abs < WRIST_SINGULARITY;
            // The joints each wrist branch fixes before its elbow is solved
            // (θ6 only where the wrist is regular: at the singularity it
            // comes from the search below).
            let wrist_known = |wi: usize| -> [(usize, f64); 3] {
                let t5 = if wi == 0 { t5_plus } else { -t5_plus };
                let t6 = if wi == 0 { t6_plus } else { t6_plus + PI };
                [(0, wrap(t1)), (4, wrap(t5)), (5, wrap(t6))]
            };
            let known_len = if singular { 2 } else { 3 };
            let wrists = if explore.swap(&wrist_known(0)[..known_len], &wrist_known(1)[..known_len])
            {
                [1, 0]
            } else {
                [0, 1]
            };
            for wi in wrists {
                if !explore.open(&wrist_known(wi)[..known_len]) {
                    continue;
                }
                let sign5 = if wi == 0 { 1.0 } else { -1.0 };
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
                let (t6, s6, c6) = if singular {
                    explore.singular();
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
                let c3 = if c3.abs() <= 1.0 + ELBOW_TOLERANCE {
                    c3.clamp(-1.0, 1.0)
                } else {
                    f64::NAN
                };
                let s3_abs = (1.0 - c3 * c3).max(0.0).sqrt();
                // The elbow branches mirror each other: θ3 → −θ3.
                let t3_plus = s3_abs.atan2(c3);
                let verify = singular || clamped || shoulder_degenerate || s3_abs < 1e-6;
                let elbow_known = |ei: usize| -> [(usize, f64); 4] {
                    let t3 = if ei == 0 { t3_plus } else { -t3_plus };
                    [(0, wrap(t1)), (4, wrap(t5)), (5, wrap(t6)), (2, wrap(t3))]
                };
                let elbows = if !c3.is_nan() && explore.swap(&elbow_known(0), &elbow_known(1)) {
                    [1, 0]
                } else {
                    [0, 1]
                };
                for ei in elbows {
                    let idx = si * 4 + wi * 2 + ei;
                    if c3.is_nan() {
                        explore.found(
                            idx,
                            Err(BranchFailure::ElbowUnreachable { cos_theta3: c3_raw }),
                        );
                        continue;
                    }
                    if !explore.open(&elbow_known(ei)) {
                        continue;
                    }
                    let sign = if ei == 0 { 1.0 } else { -1.0 };
                    let s3 = sign * s3_abs;
                    let t3 = sign * t3_plus;
                    // θ2 = atan2(Py, Px) − atan2(a3·s3, a2 + a3·c3), as one atan2.
                    let (k1, k2) = (a2 + a3 * c3, a3 * s3);
                    let t2 = (k1 * p.y - k2 * p.x).atan2(k1 * p.x + k2 * p.y);
                    let t4 = t234 - t2 - t3;
                    let q = [wrap(t1), wrap(t2), wrap(t3), wrap(t4), wrap(t5), wrap(t6)];
                    explore.found(
                        idx,
                        if verify {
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
                        },
                    );
                }
            }
        }
    }
}
