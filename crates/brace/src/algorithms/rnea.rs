//! Recursive Newton-Euler inverse dynamics, paper Eq (27).

use super::planar::{forward_kinematics as planar_fk, rnea as planar_rnea};
use crate::model::{Data, Model};
use crate::spatial::{Force, Motion};
use nalgebra::DVector;

/// The two passes of RNEA over the transforms already in `data.xup`: `tau = M qdd + h + g`
/// (links alone), gravity included when `with_gravity`. Result in `data.tau`.
pub(crate) fn rnea_passes(model: &Model, data: &mut Data, qd: Option<&DVector<f64>>, qdd: &DVector<f64>, with_gravity: bool) {
    let n = model.nv();
    let a0 = if with_gravity { Motion::new(Default::default(), -model.gravity) } else { Motion::ZERO };
    for i in 0..n {
        let s = data.s[i];
        let (v_parent, a_parent) = if i == 0 { (Motion::ZERO, a0) } else { (data.v[i - 1], data.a[i - 1]) };
        let xup = &data.xup[i];
        let (v, a) = match qd {
            Some(qd) => {
                let vj = s.scale(qd[i]);
                let v = xup.apply_motion(&v_parent) + vj;
                (v, xup.apply_motion(&a_parent) + s.scale(qdd[i]) + v.cross_motion(&vj))
            }
            None => (Motion::ZERO, xup.apply_motion(&a_parent) + s.scale(qdd[i])),
        };
        let inertia = &model.bodies[i].inertia;
        let mut f = inertia.mul_motion(&a);
        if qd.is_some() {
            f += v.cross_force(&inertia.mul_motion(&v));
        }
        data.v[i] = v;
        data.a[i] = a;
        data.f[i] = f;
    }
    for i in (0..n).rev() {
        data.tau[i] = data.s[i].dot(&data.f[i]);
        if i > 0 {
            let fp = data.xup[i].inv_apply_force(&data.f[i]);
            data.f[i - 1] += fp;
        }
    }
}

/// Inverse dynamics of the links alone, `tau = M(q) qdd + h(q, qd) + g(q)`, into `data.tau`.
/// A planar chain ([`Data::is_planar`]) runs on planar vectors and leaves the world poses in `data`
/// (not the joint transforms, body velocities or accelerations).
pub fn rnea<'a>(model: &Model, data: &'a mut Data, q: &DVector<f64>, qd: &DVector<f64>, qdd: &DVector<f64>) -> &'a DVector<f64> {
    if data.planar {
        crate::linalg::with_size!(model.nv(), planar_fk, model, data, q.as_slice());
        let mut tau = std::mem::take(&mut data.tau);
        crate::linalg::with_size!(model.nv(), planar_rnea, model, data, qd.as_slice(), Some(qdd.as_slice()), true, tau.as_mut_slice());
        data.tau = tau;
        return &data.tau;
    }
    super::kinematics::joint_transforms(model, data, q);
    rnea_passes(model, data, Some(qd), qdd, true);
    &data.tau
}

/// Inverse dynamics with the motor terms of paper Eq (27):
/// `tau~ = M qdd + h + g + J_m qdd + (D + D_m) qd`, into `data.tau`.
pub fn rnea_with_motors<'a>(
    model: &Model,
    data: &'a mut Data,
    q: &DVector<f64>,
    qd: &DVector<f64>,
    qdd: &DVector<f64>,
) -> &'a DVector<f64> {
    rnea(model, data, q, qd, qdd);
    for i in 0..model.nv() {
        data.tau[i] += model.jm[i] * qdd[i] + model.damping_total[i] * qd[i];
    }
    &data.tau
}

/// `h(q, qd) + g(q)` (links alone) into `out`. Leaves the kinematics of `(q, qd)` in `data`
/// (as [`super::update_kinematics`]).
pub fn nonlinear_effects(model: &Model, data: &mut Data, q: &DVector<f64>, qd: &DVector<f64>, out: &mut DVector<f64>) {
    super::update_kinematics(model, data, q, qd);
    bias_from_kinematics(model, data, qd, out);
}

/// `h + g` from the velocities already in `data` ([`super::velocity_kinematics`]): the RNEA at
/// `qdd = 0` without recomputing the kinematics. Overwrites `data.a` and `data.f`.
pub(crate) fn bias_from_kinematics(model: &Model, data: &mut Data, qd: &DVector<f64>, out: &mut DVector<f64>) {
    if data.planar {
        return super::planar::bias(model, data, qd, out);
    }
    crate::linalg::with_size!(model.nv(), bias_passes, model, data, out.as_mut_slice())
}

/// The two passes of [`bias_from_kinematics`], the parent's acceleration and the child's force
/// carried in locals rather than through memory.
#[inline(always)]
fn bias_passes(n: usize, model: &Model, data: &mut Data, out: &mut [f64]) {
    let (xup, c, v, s, single) = (&data.xup[..n], &data.c[..n], &data.v[..n], &data.s[..n], &data.s_single[..n]);
    let (acc, force) = (&mut data.a[..n], &mut data.f[..n]);
    let bodies = &model.bodies[..n];
    let mut a = Motion::new(Default::default(), -model.gravity);
    for i in 0..n {
        a = xup[i].apply_motion(&a) + c[i];
        let inertia = &bodies[i].inertia;
        acc[i] = a;
        force[i] = inertia.mul_motion(&a) + v[i].cross_force(&inertia.mul_motion(&v[i]));
    }
    let mut carry = Force::ZERO;
    for i in (0..n).rev() {
        let f = force[i] + carry;
        force[i] = f;
        out[i] = match single[i] {
            Some((k, sign)) => sign * f.coord(k),
            None => s[i].dot(&f),
        };
        carry = xup[i].inv_apply_force(&f);
    }
}

/// `g(q)` into `out`.
pub fn gravity_torques(model: &Model, data: &mut Data, q: &DVector<f64>, out: &mut DVector<f64>) {
    super::kinematics::joint_transforms(model, data, q);
    let mut zero = std::mem::take(&mut data.tmp);
    zero.fill(0.0);
    rnea_passes(model, data, None, &zero, true);
    data.tmp = zero;
    out.copy_from(&data.tau);
}
