//! Spatial algebra in Pinocchio's conventions (Featherstone, "Rigid Body Dynamics Algorithms", 2008,
//! ch. 2, with the linear part first).
//!
//! - [`Se3`] `a_from_b`: rotation `rot` (3x3) and translation `trans` (m) of frame b expressed in a.
//! - [`Motion`] a spatial velocity or acceleration `[v; w]` (m/s, rad/s or m/s^2, rad/s^2), the linear
//!   part being the velocity of the point at the origin of the frame it is expressed in.
//! - [`Force`] a wrench `[f; n]` (N, N m), the moment taken about the origin of its frame.
//! - [`Inertia`] a rigid-body inertia: mass (kg), centre of mass (m) and rotational inertia about the
//!   centre of mass (kg m^2), all in the frame it is expressed in.
//!
//! All types are `Copy` and fixed-size: nothing here allocates.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Skew-symmetric matrix `[a]x` with `[a]x b = a x b`.
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// Rotation matrix from URDF roll-pitch-yaw (rad): `R = Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rot_from_rpy(rpy: &Vector3<f64>) -> Matrix3<f64> {
    let (sr, cr) = rpy.x.sin_cos();
    let (sp, cp) = rpy.y.sin_cos();
    let (sy, cy) = rpy.z.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// Rotation by `angle_rad` about the unit vector `axis` (Rodrigues' formula).
#[inline]
pub fn rot_about_axis(axis: &Vector3<f64>, angle_rad: f64) -> Matrix3<f64> {
    let (s, c) = angle_rad.sin_cos();
    let k = skew(axis);
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// The SO(3) logarithm: the rotation vector `axis * angle` (rad) of a rotation matrix, angle in
/// [0, pi]. Near pi the axis comes from the symmetric part (the skew part vanishes there).
pub fn log3(r: &Matrix3<f64>) -> Vector3<f64> {
    let cos = ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
    let angle = cos.acos();
    let v = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    if angle < 1e-9 {
        v / 2.0
    } else if angle > std::f64::consts::PI - 1e-6 {
        let b = (r + r.transpose()) / 2.0 - Matrix3::identity() * cos;
        let col = (0..3)
            .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
            .unwrap_or(0);
        let axis = b.column(col).normalize();
        let axis = if axis.dot(&v) < 0.0 { -axis } else { axis };
        axis * angle
    } else {
        v * (angle / (2.0 * angle.sin()))
    }
}

/// A rigid transform `a_from_b`: `p_a = rot * p_b + trans`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3 {
    /// Rotation of frame b in frame a (3x3, orthonormal).
    pub rot: Matrix3<f64>,
    /// Origin of frame b in frame a (m).
    pub trans: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    /// The identity transform.
    pub fn identity() -> Self {
        Self {
            rot: Matrix3::identity(),
            trans: Vector3::zeros(),
        }
    }

    /// From a URDF origin: translation (m) and roll-pitch-yaw (rad).
    pub fn from_xyz_rpy(xyz: &Vector3<f64>, rpy: &Vector3<f64>) -> Self {
        Self {
            rot: rot_from_rpy(rpy),
            trans: *xyz,
        }
    }

    /// Composition `a_from_c = a_from_b * b_from_c`.
    #[inline]
    pub fn mul(&self, b_from_c: &Se3) -> Se3 {
        Se3 {
            rot: self.rot * b_from_c.rot,
            trans: self.rot * b_from_c.trans + self.trans,
        }
    }

    /// The inverse `b_from_a`.
    #[inline]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rot.transpose();
        Se3 {
            rot: rt,
            trans: -(rt * self.trans),
        }
    }

    /// A point given in b, expressed in a.
    #[inline]
    pub fn act_point(&self, p_b: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p_b + self.trans
    }

    /// A motion given in b, expressed in a (`X_a_b m`).
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let w = self.rot * m.ang;
        Motion {
            lin: self.rot * m.lin + self.trans.cross(&w),
            ang: w,
        }
    }

    /// A motion given in a, expressed in b (`X_a_b^-1 m`).
    #[inline]
    pub fn act_inv_motion(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.rot.tr_mul(&(m.lin - self.trans.cross(&m.ang))),
            ang: self.rot.tr_mul(&m.ang),
        }
    }

    /// A force given in b, expressed in a.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = self.rot * f.lin;
        Force {
            lin,
            ang: self.rot * f.ang + self.trans.cross(&lin),
        }
    }

    /// A force given in a, expressed in b.
    #[inline]
    pub fn act_inv_force(&self, f: &Force) -> Force {
        Force {
            lin: self.rot.tr_mul(&f.lin),
            ang: self.rot.tr_mul(&(f.ang - self.trans.cross(&f.lin))),
        }
    }

    /// An inertia given in b, expressed in a.
    #[inline]
    pub fn act_inertia(&self, y: &Inertia) -> Inertia {
        Inertia {
            mass: y.mass,
            com: self.act_point(&y.com),
            inertia_com: self.rot * y.inertia_com * self.rot.transpose(),
        }
    }

    /// The 6x6 force transform `[R 0; [p]x R  R]` (forces in b to forces in a).
    pub fn force_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rot);
        x.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(skew(&self.trans) * self.rot));
        x
    }
}

/// A spatial motion `[v; w]` (see the module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Linear part (m/s or m/s^2), at the origin of the frame it is expressed in.
    pub lin: Vector3<f64>,
    /// Angular part (rad/s or rad/s^2).
    pub ang: Vector3<f64>,
}

impl Motion {
    /// The zero motion.
    pub fn zero() -> Self {
        Self {
            lin: Vector3::zeros(),
            ang: Vector3::zeros(),
        }
    }

    /// `[v; w]` as a 6-vector.
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.lin.x, self.lin.y, self.lin.z, self.ang.x, self.ang.y, self.ang.z,
        )
    }

    /// Sum.
    #[inline]
    pub fn add(&self, o: &Motion) -> Motion {
        Motion {
            lin: self.lin + o.lin,
            ang: self.ang + o.ang,
        }
    }

    /// Scaled by `s`.
    #[inline]
    pub fn scale(&self, s: f64) -> Motion {
        Motion {
            lin: self.lin * s,
            ang: self.ang * s,
        }
    }

    /// Motion cross product `self x m` (the derivative of `m` carried by a frame moving with `self`).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
            ang: self.ang.cross(&m.ang),
        }
    }

    /// Force cross product `self x* f`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            lin: self.ang.cross(&f.lin),
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
        }
    }

    /// Pairing `m . f` (power, W).
    #[inline]
    pub fn dot_force(&self, f: &Force) -> f64 {
        self.lin.dot(&f.lin) + self.ang.dot(&f.ang)
    }
}

/// A spatial force `[f; n]` (see the module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Force (N).
    pub lin: Vector3<f64>,
    /// Moment about the origin of the frame it is expressed in (N m).
    pub ang: Vector3<f64>,
}

impl Force {
    /// The zero force.
    pub fn zero() -> Self {
        Self {
            lin: Vector3::zeros(),
            ang: Vector3::zeros(),
        }
    }

    /// Sum.
    #[inline]
    pub fn add(&self, o: &Force) -> Force {
        Force {
            lin: self.lin + o.lin,
            ang: self.ang + o.ang,
        }
    }

    /// Difference.
    #[inline]
    pub fn sub(&self, o: &Force) -> Force {
        Force {
            lin: self.lin - o.lin,
            ang: self.ang - o.ang,
        }
    }

    /// From a 6-vector `[f; n]`.
    pub fn from_vector(v: &Vector6<f64>) -> Force {
        Force {
            lin: Vector3::new(v[0], v[1], v[2]),
            ang: Vector3::new(v[3], v[4], v[5]),
        }
    }
}

/// A rigid-body inertia (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass (m).
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass (kg m^2), symmetric.
    pub inertia_com: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    /// The inertia of no body (massless).
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
        }
    }

    /// The momentum `I m` of a body moving with `m`.
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        let lin = (m.lin - self.com.cross(&m.ang)) * self.mass;
        Force {
            lin,
            ang: self.inertia_com * m.ang + self.com.cross(&lin),
        }
    }

    /// The inertia of the two bodies welded together (parallel-axis theorem).
    pub fn add(&self, o: &Inertia) -> Inertia {
        let mass = self.mass + o.mass;
        if mass <= 0.0 {
            return Inertia {
                mass: 0.0,
                com: Vector3::zeros(),
                inertia_com: self.inertia_com + o.inertia_com,
            };
        }
        let com = (self.com * self.mass + o.com * o.mass) / mass;
        let d1 = self.com - com;
        let d2 = o.com - com;
        let shift = |d: &Vector3<f64>, m: f64| -> Matrix3<f64> {
            (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m
        };
        Inertia {
            mass,
            com,
            inertia_com: self.inertia_com
                + o.inertia_com
                + shift(&d1, self.mass)
                + shift(&d2, o.mass),
        }
    }

    /// The 6x6 spatial inertia matrix `[m E, -m [c]x; m [c]x, I_c - m [c]x [c]x]`.
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let c = skew(&self.com);
        let mut y = Matrix6::zeros();
        y.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * self.mass));
        y.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-c * self.mass));
        y.fixed_view_mut::<3, 3>(3, 0).copy_from(&(c * self.mass));
        y.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(self.inertia_com - c * c * self.mass));
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_se3() -> Se3 {
        Se3::from_xyz_rpy(&Vector3::new(0.3, -0.2, 0.5), &Vector3::new(0.4, -1.1, 2.0))
    }

    #[test]
    fn log3_inverts_the_rotation_about_an_axis() {
        for angle in [
            0.0,
            1e-12,
            0.3,
            2.0,
            std::f64::consts::PI - 1e-9,
            std::f64::consts::PI,
        ] {
            let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
            let w = log3(&rot_about_axis(&axis, angle));
            assert!((w - axis * angle).norm() < 1e-7, "angle {angle}: {w}");
        }
    }

    #[test]
    fn rpy_matches_elementary_rotations() {
        let rpy = Vector3::new(0.3, -0.7, 1.9);
        let r = rot_about_axis(&Vector3::z(), rpy.z)
            * rot_about_axis(&Vector3::y(), rpy.y)
            * rot_about_axis(&Vector3::x(), rpy.x);
        assert!((rot_from_rpy(&rpy) - r).norm() < 1e-14);
    }

    #[test]
    fn motion_and_force_actions_are_dual() {
        // The power m . f is frame-independent.
        let x = sample_se3();
        let m = Motion {
            lin: Vector3::new(1.0, 2.0, -0.5),
            ang: Vector3::new(-0.3, 0.8, 0.1),
        };
        let f = Force {
            lin: Vector3::new(4.0, -1.0, 2.0),
            ang: Vector3::new(0.2, 0.3, -0.9),
        };
        let p_b = m.dot_force(&f);
        let p_a = x.act_motion(&m).dot_force(&x.act_force(&f));
        assert!((p_a - p_b).abs() < 1e-12);
        let back = x.act_inv_motion(&x.act_motion(&m));
        assert!((back.to_vector() - m.to_vector()).norm() < 1e-12);
        let fb = x.act_inv_force(&x.act_force(&f));
        assert!((fb.lin - f.lin).norm() + (fb.ang - f.ang).norm() < 1e-12);
    }

    #[test]
    fn inertia_matrix_agrees_with_mul_motion_and_transform() {
        let y = Inertia {
            mass: 2.5,
            com: Vector3::new(0.1, -0.05, 0.2),
            inertia_com: Matrix3::new(0.3, 0.01, 0.02, 0.01, 0.25, -0.03, 0.02, -0.03, 0.2),
        };
        let m = Motion {
            lin: Vector3::new(0.5, -1.0, 0.25),
            ang: Vector3::new(1.0, 0.4, -0.6),
        };
        let f = y.mul_motion(&m);
        let fv = y.to_matrix() * m.to_vector();
        assert!(
            (fv - Vector6::new(f.lin.x, f.lin.y, f.lin.z, f.ang.x, f.ang.y, f.ang.z)).norm()
                < 1e-12
        );
        // Transforming the inertia commutes with transforming motion and momentum.
        let x = sample_se3();
        let f_a = x.act_inertia(&y).mul_motion(&x.act_motion(&m));
        let f_a2 = x.act_force(&f);
        assert!((f_a.lin - f_a2.lin).norm() + (f_a.ang - f_a2.ang).norm() < 1e-12);
        // X_f Y X_f^T is the same transform in matrix form.
        let xf = x.force_matrix();
        let ya = xf * y.to_matrix() * xf.transpose();
        assert!((ya - x.act_inertia(&y).to_matrix()).norm() < 1e-12);
    }

    #[test]
    fn adding_inertias_adds_momenta() {
        let a = Inertia {
            mass: 1.0,
            com: Vector3::new(0.2, 0.0, 0.0),
            inertia_com: Matrix3::identity() * 0.01,
        };
        let b = Inertia {
            mass: 3.0,
            com: Vector3::new(-0.1, 0.3, 0.1),
            inertia_com: Matrix3::identity() * 0.02,
        };
        let m = Motion {
            lin: Vector3::new(0.1, 0.2, 0.3),
            ang: Vector3::new(-1.0, 0.5, 2.0),
        };
        let s = a.add(&b).mul_motion(&m);
        let t = a.mul_motion(&m).add(&b.mul_motion(&m));
        assert!((s.lin - t.lin).norm() + (s.ang - t.ang).norm() < 1e-12);
    }
}
