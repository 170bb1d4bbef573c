//! Forward kinematics in Universal Robots' standard-DH convention.
//!
//! Frame i (i = 1..6) is reached from frame i−1 by
//! A_i(θ_i) = Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i); frame 0 is the base, frame 6 the
//! tool flange. The TCP is the flange composed with a fixed flange→TCP pose.

use nalgebra::{Matrix3, Matrix4, Rotation3, Translation3};

use crate::{Joints, Vec3};

/// A rigid transform (rotation matrix and translation, metres).
pub type Pose = nalgebra::IsometryMatrix3<f64>;

/// A DH table: one row per joint, UR's standard convention.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dh {
    /// Link offsets d_i, m.
    pub d: [f64; 6],
    /// Link lengths a_i, m.
    pub a: [f64; 6],
    /// Link twists α_i, rad.
    pub alpha: [f64; 6],
    sin_alpha: [f64; 6],
    cos_alpha: [f64; 6],
}

impl Dh {
    /// A table from its columns.
    pub fn new(d: [f64; 6], a: [f64; 6], alpha: [f64; 6]) -> Self {
        Self {
            d,
            a,
            alpha,
            sin_alpha: alpha.map(f64::sin),
            cos_alpha: alpha.map(f64::cos),
        }
    }

    /// The UR5e's table (Universal Robots' published values).
    pub fn ur5e() -> Self {
        use std::f64::consts::FRAC_PI_2;
        Self::new(
            [0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996],
            [0.0, -0.425, -0.3922, 0.0, 0.0, 0.0],
            [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0],
        )
    }

    /// A_i(θ): the transform from frame i−1 to frame i (`i` is 0-based here).
    #[inline]
    pub fn link(&self, i: usize, theta: f64) -> Pose {
        let (s, c) = theta.sin_cos();
        self.link_sc(i, s, c)
    }

    /// A_i from sin θ and cos θ (which the caller keeps consistent).
    #[inline]
    pub fn link_sc(&self, i: usize, s: f64, c: f64) -> Pose {
        let (sa, ca) = (self.sin_alpha[i], self.cos_alpha[i]);
        let r = Matrix3::new(c, -s * ca, s * sa, s, c * ca, -c * sa, 0.0, sa, ca);
        Pose::from_parts(
            Translation3::new(self.a[i] * c, self.a[i] * s, self.d[i]),
            Rotation3::from_matrix_unchecked(r),
        )
    }

    /// The flange pose in the base frame.
    pub fn flange(&self, q: &Joints) -> Pose {
        let mut t = self.link(0, q[0]);
        for (i, &qi) in q.iter().enumerate().skip(1) {
            t *= self.link(i, qi);
        }
        t
    }

    /// The point `local` (flange frame, m) in the base frame: what
    /// `flange(q) * local` is, equal to it up to rounding (about 1e-16 m
    /// relative), for a fraction of the arithmetic. The point is carried
    /// from the flange back to the base, one link at a time,
    /// v ← Rz(θ_i)·(Rx(α_i)·v + (a_i, 0, 0)) + (0, 0, d_i), which is A_i
    /// applied to v (no rotation products are formed).
    pub fn flange_point(&self, q: &Joints, local: &Vec3) -> Vec3 {
        self.flange_point_sc(&q.map(f64::sin_cos), local)
    }

    /// [`Self::flange_point`] from each joint angle's (sin, cos), which the
    /// caller keeps consistent (a planner that knows them along a motion
    /// saves the trigonometry).
    pub fn flange_point_sc(&self, sc: &[(f64, f64); 6], local: &Vec3) -> Vec3 {
        let (mut x, mut y, mut z) = (local.x, local.y, local.z);
        for i in (0..6).rev() {
            let (s, c) = sc[i];
            let (sa, ca) = (self.sin_alpha[i], self.cos_alpha[i]);
            let yr = ca * y - sa * z;
            let zr = sa * y + ca * z;
            let xr = x + self.a[i];
            x = c * xr - s * yr;
            y = s * xr + c * yr;
            z = zr + self.d[i];
        }
        Vec3::new(x, y, z)
    }

    /// Every frame: `frames[0]` is the base (identity), `frames[6]` the flange.
    pub fn frames(&self, q: &Joints) -> [Pose; 7] {
        let mut out = [Pose::identity(); 7];
        for i in 0..6 {
            out[i + 1] = out[i] * self.link(i, q[i]);
        }
        out
    }
}

/// Every frame of a configuration and the TCP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frames {
    /// Base (index 0) through flange (index 6), in the base frame.
    pub joints: [Pose; 7],
    /// The tool centre point.
    pub tcp: Pose,
}

impl Frames {
    /// The flange pose.
    pub fn flange(&self) -> &Pose {
        &self.joints[6]
    }
}

/// A pose as a 4×4 homogeneous matrix.
pub fn to_matrix(p: &Pose) -> Matrix4<f64> {
    p.to_homogeneous()
}

/// A pose from a position and a rotation vector (axis × angle, rad), the
/// convention of UR's teach pendant and of `planarm ik --pose`.
pub fn from_rotation_vector(position: Vec3, rotvec: Vec3) -> Pose {
    Pose::from_parts(Translation3::from(position), Rotation3::new(rotvec))
}

/// Position error (m) and rotation error (rad, the angle of a⁻¹·b) between
/// two poses. The angle is atan2(sin, cos) of the relative rotation, which
/// stays accurate (and finite) near 0 where acos of the trace would not.
pub fn pose_error(a: &Pose, b: &Pose) -> (f64, f64) {
    let dp = (a.translation.vector - b.translation.vector).norm();
    let r = a.rotation.matrix().tr_mul(b.rotation.matrix());
    let sin = 0.5
        * Vec3::new(
            r[(2, 1)] - r[(1, 2)],
            r[(0, 2)] - r[(2, 0)],
            r[(1, 0)] - r[(0, 1)],
        )
        .norm();
    let cos = 0.5 * (r.trace() - 1.0);
    (dp, sin.atan2(cos))
}
