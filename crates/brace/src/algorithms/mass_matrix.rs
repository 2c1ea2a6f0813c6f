//! The joint-space mass matrix, two ways: the paper's unit-vector method (Eq 28-30), which runs
//! inverse dynamics once per column, and Featherstone's composite-rigid-body algorithm (CRBA).
//! Both write the full symmetric matrix into `data.mass`.

use super::rnea::rnea_passes;
use crate::model::{Data, Model};
use nalgebra::DVector;

/// Whether a mass matrix includes the reflected rotor inertia `J_m` on its diagonal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotorInertia {
    /// `M(q)` of the links alone.
    Exclude,
    /// `M_J = M(q) + J_m` of paper Eq (26).
    Include,
}

/// Paper Eq (30): column `i` of `M_J` is the inverse dynamics `p(q, 0, e_i, 0)`. The motor term
/// `J_m e_i` of Eq (27) enters once, here, when `motors` is `Include` (never add it again).
pub fn mass_matrix_unit_vector(model: &Model, data: &mut Data, q: &DVector<f64>, motors: MotorInertia) {
    super::kinematics::forward_kinematics(model, data, q);
    let n = model.nv();
    let mut e = std::mem::take(&mut data.tmp);
    e.fill(0.0);
    for i in 0..n {
        e[i] = 1.0;
        rnea_passes(model, data, None, &e, false);
        if motors == MotorInertia::Include {
            data.tau[i] += model.jm[i];
        }
        data.mass.set_column(i, &data.tau);
        e[i] = 0.0;
    }
    data.tmp = e;
}

/// Composite-rigid-body algorithm: `M(q)` of the links alone into `data.mass`.
pub fn crba(model: &Model, data: &mut Data, q: &DVector<f64>) {
    super::kinematics::joint_transforms(model, data, q);
    crba_from_kinematics(model, data);
}

/// CRBA over the transforms already in `data`.
pub(crate) fn crba_from_kinematics(model: &Model, data: &mut Data) {
    crate::linalg::with_size!(model.nv(), crba_passes, model, data)
}

#[inline(always)]
fn crba_passes(n: usize, model: &Model, data: &mut Data) {
    let (ld, mass) = (data.mass.nrows(), data.mass.as_mut_slice());
    let (xup, s, ic) = (&data.xup[..n], &data.s[..n], &mut data.ic[..n]);
    for i in 0..n {
        ic[i] = model.bodies[i].inertia;
    }
    for i in (1..n).rev() {
        let up = xup[i].inv_apply_inertia(&ic[i]);
        ic[i - 1] = ic[i - 1] + up;
    }
    for i in 0..n {
        let mut f = ic[i].mul_motion(&s[i]);
        mass[i * ld + i] = s[i].dot(&f);
        for j in (0..i).rev() {
            f = xup[j + 1].inv_apply_force(&f);
            let mij = s[j].dot(&f);
            mass[i * ld + j] = mij;
            mass[j * ld + i] = mij;
        }
    }
}
