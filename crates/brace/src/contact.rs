//! Contacts: a point fixed on a body, a surface it is held on or touches, and a contact law.

use crate::spatial::Vec3;
use serde::{Deserialize, Serialize};

/// A surface given by a signed distance `C(r)` (positive outside) and its derivatives, paper Eq (2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Surface {
    /// The plane through `point` with unit `normal` (the paper's table: y = 0, normal +y).
    Plane { point: [f64; 3], normal: [f64; 3] },
    /// A sphere; `C` is the distance to its surface, positive outside.
    Sphere { center: [f64; 3], radius: f64 },
}

impl Surface {
    /// The paper's table, `y = height`, normal +y.
    pub fn table(height: f64) -> Surface {
        Surface::Plane { point: [0.0, height, 0.0], normal: [0.0, 1.0, 0.0] }
    }

    pub fn validate(&self) -> Result<(), String> {
        match *self {
            Surface::Plane { point, normal } => {
                let n = Vec3::from(normal);
                if !(point.iter().all(|x| x.is_finite()) && n.iter().all(|x| x.is_finite()) && n.norm() > 1e-12) {
                    return Err("plane needs a finite `point` and a finite nonzero `normal`".into());
                }
            }
            Surface::Sphere { center, radius } => {
                if !(center.iter().all(|x| x.is_finite()) && radius.is_finite() && radius > 0.0) {
                    return Err("sphere needs a finite `center` and `radius` > 0".into());
                }
            }
        }
        Ok(())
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
        }
    }

    /// `v^T (d^2 C / dr^2) v`, the curvature part of `C-ddot` (paper Eq 3).
    #[inline]
    pub fn curvature(&self, r: &Vec3, v: &Vec3) -> f64 {
        match *self {
            Surface::Plane { .. } => 0.0,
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
    pub name: String,
    pub body: usize,
    /// The point in body coordinates.
    pub point: Vec3,
    pub surface: Surface,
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
    Stick { anchor: Vec3 },
    /// Closed, sliding along (about) `dir`, friction `mu f_n` against the sliding velocity.
    Slip { dir: Vec3 },
}

impl Mode {
    pub fn is_closed(&self) -> bool {
        !matches!(self, Mode::Open)
    }
    pub fn name(&self) -> &'static str {
        match self {
            Mode::Bilateral => "bilateral",
            Mode::Open => "open",
            Mode::Stick { .. } => "stick",
            Mode::Slip { .. } => "slip",
        }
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
