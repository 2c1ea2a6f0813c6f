//! Contacts: a point fixed on a body, a surface it is held on or touches, and a contact law.

use crate::spatial::Vec3;
use serde::{Deserialize, Serialize};

/// A surface given by a signed distance `C(r)` (positive outside) and its derivatives, paper Eq (2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Surface {
    /// The plane through `point` with unit `normal` (the paper's table: y = 0, normal +y).
    Plane {
        /// A point of the plane (m).
        point: [f64; 3],
        /// Its normal (normalized when used), pointing out of the surface.
        normal: [f64; 3],
    },
    /// A sphere; `C` is the distance to its surface, positive outside.
    Sphere {
        /// Centre (m).
        center: [f64; 3],
        /// Radius (m).
        radius: f64,
    },
    /// A bounded rectangle (a table top): the plane through its centre `point` with unit `normal`,
    /// `half_size[0]` either side of `point` along `axis` (projected into the plane) and
    /// `half_size[1]` along `normal x axis`. `C` is the plane's; a closed contact opens when the
    /// point crosses an edge ([`Surface::edge_margin`]).
    Rectangle {
        /// Centre (m).
        point: [f64; 3],
        /// Normal, pointing out of the table top.
        normal: [f64; 3],
        /// Direction of the first side (projected into the plane).
        axis: [f64; 3],
        /// Half-lengths along `axis` and `normal x axis` (m).
        half_size: [f64; 2],
    },
    /// A cylinder (a rail): `C` is the distance to the surface, positive outside, of the infinite
    /// cylinder of `radius` about the line through `point` along `axis`.
    Cylinder {
        /// A point of the axis (m).
        point: [f64; 3],
        /// Direction of the axis.
        axis: [f64; 3],
        /// Radius (m).
        radius: f64,
    },
}

/// A surface whose parameters describe no surface.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SurfaceError {
    /// A plane with a non-finite point or a zero normal.
    #[error("plane needs a finite `point` and a finite nonzero `normal`")]
    Plane,
    /// A sphere with a non-finite centre or a radius not above zero.
    #[error("sphere needs a finite `center` and `radius` > 0")]
    Sphere,
    /// A rectangle with a non-finite point or axis, or a zero normal.
    #[error("rectangle needs a finite `point`, `axis` and a finite nonzero `normal`")]
    Rectangle,
    /// A rectangle whose axis is parallel to its normal.
    #[error("rectangle `axis` must not be parallel to its `normal` (it gives the direction of half_size[0] in the plane)")]
    RectangleAxis,
    /// A rectangle whose half-lengths (m) are not finite and positive.
    #[error("rectangle `half_size` = {0:?} must be two finite lengths > 0 (m)")]
    RectangleHalfSize([f64; 2]),
    /// A cylinder with a non-finite point or a zero axis.
    #[error("cylinder needs a finite `point` and a finite nonzero `axis`")]
    Cylinder,
    /// A cylinder whose radius (m) is not finite and positive.
    #[error("cylinder `radius` = {0} must be finite and > 0 (m)")]
    CylinderRadius(f64),
}

impl SurfaceError {
    /// Always [`crate::ErrorKind::Input`].
    pub fn kind(&self) -> crate::ErrorKind {
        crate::ErrorKind::Input
    }
}

impl Surface {
    /// The paper's table, `y = height`, normal +y.
    pub fn table(height: f64) -> Surface {
        Surface::Plane { point: [0.0, height, 0.0], normal: [0.0, 1.0, 0.0] }
    }

    /// Check the surface's numbers: finite, unit-able normals and axes, positive sizes; the message names the field.
    pub fn validate(&self) -> Result<(), SurfaceError> {
        match *self {
            Surface::Plane { point, normal } => {
                let n = Vec3::from(normal);
                if !(point.iter().all(|x| x.is_finite()) && n.iter().all(|x| x.is_finite()) && n.norm() > 1e-12) {
                    return Err(SurfaceError::Plane);
                }
            }
            Surface::Sphere { center, radius } => {
                if !(center.iter().all(|x| x.is_finite()) && radius.is_finite() && radius > 0.0) {
                    return Err(SurfaceError::Sphere);
                }
            }
            Surface::Rectangle { point, normal, axis, half_size } => {
                let (n, a) = (Vec3::from(normal), Vec3::from(axis));
                if !(point.iter().chain(&normal).chain(&axis).all(|x| x.is_finite()) && n.norm() > 1e-12) {
                    return Err(SurfaceError::Rectangle);
                }
                if (a - n.normalize() * n.normalize().dot(&a)).norm() <= 1e-9 * a.norm().max(1e-300) {
                    return Err(SurfaceError::RectangleAxis);
                }
                if !half_size.iter().all(|h| h.is_finite() && *h > 0.0) {
                    return Err(SurfaceError::RectangleHalfSize(half_size));
                }
            }
            Surface::Cylinder { point, axis, radius } => {
                if !(point.iter().chain(&axis).all(|x| x.is_finite()) && Vec3::from(axis).norm() > 1e-12) {
                    return Err(SurfaceError::Cylinder);
                }
                if !(radius.is_finite() && radius > 0.0) {
                    return Err(SurfaceError::CylinderRadius(radius));
                }
            }
        }
        Ok(())
    }

    /// The rectangle's in-plane unit axes `(u, v)`: `axis` projected into the plane, `n x u`.
    #[inline]
    fn rectangle_axes(normal: [f64; 3], axis: [f64; 3]) -> (Vec3, Vec3, Vec3) {
        let n = Vec3::from(normal).normalize();
        let a = Vec3::from(axis);
        let u = (a - n * n.dot(&a)).normalize();
        (n, u, n.cross(&u))
    }

    /// The cylinder's radial vector: the part of `r - point` across the unit axis.
    #[inline]
    fn radial(point: [f64; 3], axis: [f64; 3], r: &Vec3) -> Vec3 {
        let a = Vec3::from(axis).normalize();
        let d = r - Vec3::from(point);
        d - a * a.dot(&d)
    }

    /// How far inside the surface's edges the point's projection is (m): for a rectangle,
    /// `min(half_size[0] - |u|, half_size[1] - |v|)` in its in-plane coordinates (negative past an
    /// edge); unbounded surfaces have no edge (`+inf`).
    #[inline]
    pub fn edge_margin(&self, r: &Vec3) -> f64 {
        match *self {
            Surface::Rectangle { point, normal, axis, half_size } => {
                let (_, u, v) = Surface::rectangle_axes(normal, axis);
                let d = r - Vec3::from(point);
                (half_size[0] - u.dot(&d).abs()).min(half_size[1] - v.dot(&d).abs())
            }
            _ => f64::INFINITY,
        }
    }

    /// Whether the surface has edges at which a contact ends.
    pub fn is_bounded(&self) -> bool {
        matches!(self, Surface::Rectangle { .. })
    }

    /// Signed distance `C(r)`.
    #[inline]
    pub fn distance(&self, r: &Vec3) -> f64 {
        match *self {
            Surface::Plane { point, normal } => {
                let n = Vec3::from(normal).normalize();
                n.dot(&(r - Vec3::from(point)))
            }
            Surface::Sphere { center, radius } => (r - Vec3::from(center)).norm() - radius,
            Surface::Rectangle { point, normal, .. } => Surface::Plane { point, normal }.distance(r),
            Surface::Cylinder { point, axis, radius } => Surface::radial(point, axis, r).norm() - radius,
        }
    }

    /// `dC/dr` (unit for both shipped surfaces, so f_n is in newtons, paper Eq 1).
    #[inline]
    pub fn gradient(&self, r: &Vec3) -> Vec3 {
        match *self {
            Surface::Plane { normal, .. } => Vec3::from(normal).normalize(),
            Surface::Sphere { center, .. } => {
                let d = r - Vec3::from(center);
                let len = d.norm();
                if len > 0.0 { d / len } else { Vec3::y() }
            }
            Surface::Rectangle { normal, .. } => Vec3::from(normal).normalize(),
            Surface::Cylinder { point, axis, .. } => {
                let d = Surface::radial(point, axis, r);
                let len = d.norm();
                if len > 0.0 { d / len } else { tangent_basis(&Vec3::from(axis).normalize()).0 }
            }
        }
    }

    /// The unit normal `dC/dr / |dC/dr|`, `|dC/dr|` and the signed distance `C / |dC/dr|` at
    /// `r` in one pass (what [`Surface::gradient`] and [`Surface::distance`] give).
    #[inline]
    pub fn normal_and_gap(&self, r: &Vec3) -> (Vec3, f64, f64) {
        match *self {
            Surface::Plane { point, normal } => {
                let n = Vec3::from(normal).normalize();
                (n, 1.0, n.dot(&(r - Vec3::from(point))))
            }
            Surface::Sphere { center, radius } => {
                let d = r - Vec3::from(center);
                let len = d.norm();
                let n = if len > 0.0 { d / len } else { Vec3::y() };
                (n, 1.0, len - radius)
            }
            Surface::Rectangle { point, normal, .. } => Surface::Plane { point, normal }.normal_and_gap(r),
            Surface::Cylinder { point, axis, radius } => {
                let d = Surface::radial(point, axis, r);
                let len = d.norm();
                let n = if len > 0.0 { d / len } else { tangent_basis(&Vec3::from(axis).normalize()).0 };
                (n, 1.0, len - radius)
            }
        }
    }

    /// `v^T (d^2 C / dr^2) v`, the curvature part of `C-ddot` (paper Eq 3). For the cylinder,
    /// `d^2 C / dr^2 = (I - a a^T - n n^T) / rho` with `rho` the distance to the axis `a` and `n`
    /// the radial unit vector, so the term is `(|v_perp|^2 - (n . v)^2) / rho`, `v_perp` the
    /// velocity across the axis.
    #[inline]
    pub fn curvature(&self, r: &Vec3, v: &Vec3) -> f64 {
        match *self {
            Surface::Plane { .. } | Surface::Rectangle { .. } => 0.0,
            Surface::Cylinder { point, axis, .. } => {
                let d = Surface::radial(point, axis, r);
                let len = d.norm();
                if len > 0.0 {
                    let a = Vec3::from(axis).normalize();
                    let vp = v - a * a.dot(v);
                    (vp.norm_squared() - (d / len).dot(v).powi(2)) / len
                } else {
                    0.0
                }
            }
            Surface::Sphere { center, .. } => {
                let d = r - Vec3::from(center);
                let len = d.norm();
                if len > 0.0 {
                    let n = d / len;
                    (v.norm_squared() - n.dot(v).powi(2)) / len
                } else {
                    0.0
                }
            }
        }
    }
}

/// How the surface acts on the point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContactLaw {
    /// The paper's model: bilateral `C = 0`, friction `f_t = mu f_n` against the sliding velocity,
    /// the direction regularised as `v_t / sqrt(|v_t|^2 + slip_eps^2)`.
    Paper,
    /// Unilateral Coulomb contact: opens when `f_n` would turn negative, closes with an inelastic
    /// impact, sticks inside the friction cone and slips on its edge.
    Coulomb,
}

/// A contact of a body point with a surface.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// Name: labels the contact's recorded columns and events.
    pub name: String,
    /// The body carrying the point.
    pub body: usize,
    /// The point in body coordinates.
    pub point: Vec3,
    /// The surface it leans on.
    pub surface: Surface,
    /// The paper's bilateral law or unilateral Coulomb friction.
    pub law: ContactLaw,
    /// Friction ratio `f_t / f_n` (the paper's K of Sec 4.2).
    pub mu: f64,
    /// Paper law: sliding speed (m/s) below which the friction direction is smoothed.
    pub slip_eps: f64,
}

/// State of one contact between events.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// Paper law: always closed, friction regularised.
    Bilateral,
    /// Not touching.
    Open,
    /// Closed, no sliding: normal and tangential velocity constrained, anchored at `anchor`.
    Stick {
        /// Where the point is held (world, m).
        anchor: Vec3,
    },
    /// Closed, sliding along (about) `dir`, friction `mu f_n` against the sliding velocity.
    Slip {
        /// Unit sliding direction in the tangent plane.
        dir: Vec3,
    },
}

impl Mode {
    /// Whether the contact's rows are in the system (every mode but open).
    pub fn is_closed(&self) -> bool {
        !matches!(self, Mode::Open)
    }
    /// The mode's name in events and reports.
    pub fn name(&self) -> &'static str {
        match self {
            Mode::Bilateral => "bilateral",
            Mode::Open => "open",
            Mode::Stick { .. } => "stick",
            Mode::Slip { .. } => "slip",
        }
    }
}

/// A constant wrench on a body point (the hand's tool pressing on the paper): `force` (N) and
/// `torque` (N m) in the world frame. Its generalized force is `tau_ext = J^T f + J_w^T tau`, with
/// `J` the point's linear Jacobian and `J_w` the body's angular one; its power `f . v + tau . w`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExternalWrench {
    /// The body the wrench acts on.
    pub body: usize,
    /// Point of application in body coordinates.
    pub point: Vec3,
    /// Force in the world frame (N).
    pub force: Vec3,
    /// Torque in the world frame (N m).
    pub torque: Vec3,
}

impl ExternalWrench {
    /// `tau_ext` into `out`. Needs the kinematics of the state ([`crate::algorithms::forward_kinematics`]).
    pub fn generalized_force(&self, model: &crate::model::Model, data: &crate::model::Data, out: &mut nalgebra::DVector<f64>) {
        out.fill(0.0);
        let x = crate::algorithms::point_position(data, self.body, &self.point);
        let mut next = Some(self.body);
        while let Some(j) = next {
            next = model.parents[j];
            let axis = data.o_rot[j] * model.joints[j].axis;
            out[j] = match model.joints[j].kind {
                crate::model::JointKind::Revolute => self.force.dot(&axis.cross(&(x - data.o_pos[j]))) + self.torque.dot(&axis),
                crate::model::JointKind::Prismatic => self.force.dot(&axis),
            };
        }
    }

    /// Power of the wrench (W). Needs the velocities of the state ([`crate::algorithms::update_kinematics`]).
    pub fn power(&self, data: &crate::model::Data) -> f64 {
        let v = crate::algorithms::point_velocity(data, self.body, &self.point);
        let w = data.o_rot[self.body] * data.v[self.body].w;
        self.force.dot(&v) + self.torque.dot(&w)
    }
}

/// Two unit vectors spanning the plane orthogonal to `n`.
pub fn tangent_basis(n: &Vec3) -> (Vec3, Vec3) {
    let pick = if n.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
    let t1 = (pick - n * n.dot(&pick)).normalize();
    (t1, n.cross(&t1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_curvature_matches_second_difference_of_distance() {
        let s = Surface::Sphere { center: [0.1, -0.2, 0.3], radius: 0.5 };
        let r = Vec3::new(0.4, 0.3, 0.1);
        let v = Vec3::new(0.3, -0.7, 0.2);
        let h = 1e-4;
        let c = |t: f64| s.distance(&(r + v * t));
        let fd = (c(h) - 2.0 * c(0.0) + c(-h)) / (h * h);
        assert!((fd - s.curvature(&r, &v)).abs() < 1e-6);
        let g = s.gradient(&r);
        let fdg = (c(1e-6) - c(-1e-6)) / 2e-6;
        assert!((fdg - g.dot(&v)).abs() < 1e-8);
    }

    /// Gradient and curvature of `s` at `r` along `v` against central differences of `C`.
    fn check_derivatives(s: &Surface, r: Vec3, v: Vec3) {
        let h = 1e-4;
        let c = |t: f64| s.distance(&(r + v * t));
        let fd = (c(h) - 2.0 * c(0.0) + c(-h)) / (h * h);
        assert!((fd - s.curvature(&r, &v)).abs() < 1e-6 * (1.0 + fd.abs()), "{s:?}: curvature {} vs {fd}", s.curvature(&r, &v));
        let fdg = (c(1e-6) - c(-1e-6)) / 2e-6;
        assert!((fdg - s.gradient(&r).dot(&v)).abs() < 1e-8, "{s:?}: gradient");
        // The full gradient, one axis at a time.
        for e in [Vec3::x(), Vec3::y(), Vec3::z()] {
            let fde = (s.distance(&(r + e * 1e-6)) - s.distance(&(r - e * 1e-6))) / 2e-6;
            assert!((fde - s.gradient(&r).dot(&e)).abs() < 1e-8, "{s:?}: gradient along {e:?}");
        }
        let (n, g, gap) = s.normal_and_gap(&r);
        let grad = s.gradient(&r);
        assert!((n - grad / grad.norm()).norm() < 1e-15 && (g - grad.norm()).abs() < 1e-15);
        assert!((gap - s.distance(&r) / grad.norm()).abs() < 1e-15);
    }

    #[test]
    fn cylinder_gradient_and_curvature_match_differences_of_distance() {
        let s = Surface::Cylinder { point: [0.1, -0.2, 0.3], axis: [0.3, 1.0, -0.5], radius: 0.25 };
        for (r, v) in [
            (Vec3::new(0.4, 0.3, 0.1), Vec3::new(0.3, -0.7, 0.2)),
            (Vec3::new(-0.5, 0.9, 0.0), Vec3::new(-1.1, 0.2, 0.9)),
            (Vec3::new(0.1, -0.2, 0.6), Vec3::new(0.0, 0.0, 1.0)),
        ] {
            check_derivatives(&s, r, v);
        }
        // On a cylinder about z of radius R, a velocity around it gives |v|^2 / R, one along it 0.
        let z = Surface::Cylinder { point: [0.0; 3], axis: [0.0, 0.0, 2.0], radius: 0.5 };
        let r = Vec3::new(0.5, 0.0, 0.7);
        assert!((z.curvature(&r, &Vec3::new(0.0, 3.0, 0.0)) - 9.0 / 0.5).abs() < 1e-12);
        assert!(z.curvature(&r, &Vec3::new(0.0, 0.0, 3.0)).abs() < 1e-15);
        assert!((z.distance(&Vec3::new(0.0, 0.8, -4.0)) - 0.3).abs() < 1e-15);
    }

    #[test]
    fn rectangle_is_its_plane_and_its_edge_margin_is_the_distance_to_the_nearest_edge() {
        let s = Surface::Rectangle { point: [0.2, 0.1, -0.3], normal: [0.0, 2.0, 0.0], axis: [1.0, 0.5, 1.0], half_size: [0.4, 0.1] };
        check_derivatives(&s, Vec3::new(0.4, 0.3, 0.1), Vec3::new(0.3, -0.7, 0.2));
        let p = Surface::Plane { point: [0.2, 0.1, -0.3], normal: [0.0, 2.0, 0.0] };
        let r = Vec3::new(0.5, 0.7, -0.2);
        assert_eq!(s.distance(&r), p.distance(&r));
        assert_eq!(s.curvature(&r, &Vec3::new(1.0, 2.0, 3.0)), 0.0);
        // u = (x + z)/sqrt 2 about the centre, v = n x u = (z - x)/sqrt 2 (n = +y).
        let k = std::f64::consts::FRAC_1_SQRT_2;
        let at = |u: f64, v: f64, h: f64| Vec3::new(0.2 + k * (u - v), 0.1 + h, -0.3 + k * (u + v));
        assert!((s.edge_margin(&at(0.1, 0.02, 0.5)) - 0.08).abs() < 1e-15);
        assert!((s.edge_margin(&at(-0.35, 0.0, 0.0)) - 0.05).abs() < 1e-15);
        assert!((s.edge_margin(&at(0.45, 0.0, 0.0)) + 0.05).abs() < 1e-15);
        assert!((s.edge_margin(&at(0.0, -0.13, 0.0)) + 0.03).abs() < 1e-15);
        assert_eq!(p.edge_margin(&r), f64::INFINITY);
        assert!(s.validate().is_ok());
        let parallel = Surface::Rectangle { point: [0.0; 3], normal: [0.0, 1.0, 0.0], axis: [0.0, -3.0, 0.0], half_size: [1.0, 1.0] };
        assert!(parallel.validate().unwrap_err().to_string().contains("parallel"));
        let flat = Surface::Rectangle { point: [0.0; 3], normal: [0.0, 1.0, 0.0], axis: [1.0, 0.0, 0.0], half_size: [1.0, 0.0] };
        assert!(flat.validate().unwrap_err().to_string().contains("half_size"));
        assert!(Surface::Cylinder { point: [0.0; 3], axis: [0.0; 3], radius: 1.0 }.validate().is_err());
    }

    #[test]
    fn tangent_basis_is_orthonormal() {
        for n in [Vec3::y(), Vec3::x(), Vec3::new(0.3, -0.4, 0.866).normalize()] {
            let (t1, t2) = tangent_basis(&n);
            assert!(t1.dot(&n).abs() < 1e-15 && t2.dot(&n).abs() < 1e-15 && t1.dot(&t2).abs() < 1e-15);
            assert!((t1.norm() - 1.0).abs() < 1e-15 && (t2.norm() - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn normal_and_gap_is_gradient_and_distance_in_one_pass() {
        let r = Vec3::new(0.4, 0.3, 0.1);
        for s in [Surface::Sphere { center: [0.1, -0.2, 0.3], radius: 0.5 }, Surface::Plane { point: [0.0, 0.1, 0.0], normal: [0.3, 2.0, -0.4] }] {
            let (n, g, gap) = s.normal_and_gap(&r);
            let grad = s.gradient(&r);
            assert!((n - grad / grad.norm()).norm() < 1e-15 && (g - grad.norm()).abs() < 1e-15);
            assert!((gap - s.distance(&r) / grad.norm()).abs() < 1e-15);
        }
    }
}
