//! The joint-space terms of a robot at one state, as `brace dynamics` prints them.

use crate::algorithms::{aba, crba, gravity_torques, nonlinear_effects, rnea};
use crate::model::{Data, Model};
use nalgebra::DVector;
use serde::Serialize;

/// Paper Eq (19) term by term: `(M + J_m) qdd + h + g + (D + D_m) qd = tau`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct DynamicsTerms {
    /// The joint names, in the order of every vector and matrix here.
    pub joints: Vec<String>,
    /// `M(q)` of the links alone, row-major.
    pub mass_matrix: Vec<Vec<f64>>,
    /// Diagonal of `J_m`.
    pub motor_inertia: Vec<f64>,
    /// `h(q, qd)`: Coriolis and centrifugal torques.
    pub coriolis: Vec<f64>,
    /// `g(q)`.
    pub gravity: Vec<f64>,
    /// `(D + D_m) qd`.
    pub damping: Vec<f64>,
    /// `M qdd + h + g` of the links alone (when `qdd` is given).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rnea: Option<Vec<f64>>,
    /// Forward dynamics of the whole model (when `tau` is given).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub qdd: Option<Vec<f64>>,
}

/// Check a state vector: length and finiteness, with the field named.
pub fn check_vector(field: &str, v: &[f64], n: usize) -> Result<DVector<f64>, String> {
    if v.len() != n {
        return Err(format!("{field} has {} values but the robot has {n} joints: give {n} comma-separated numbers", v.len()));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(format!("{field}[{i}] = {} is not finite", v[i]));
    }
    Ok(DVector::from_column_slice(v))
}

impl DynamicsTerms {
    /// Compute every term; `qd` defaults to zero. Errors name the bad vector.
    pub fn compute(
        model: &Model,
        q: &[f64],
        qd: Option<&[f64]>,
        qdd: Option<&[f64]>,
        tau: Option<&[f64]>,
    ) -> Result<DynamicsTerms, String> {
        let n = model.nv();
        let q = check_vector("q", q, n)?;
        let qd = match qd {
            Some(v) => check_vector("qd", v, n)?,
            None => DVector::zeros(n),
        };
        let qdd = qdd.map(|v| check_vector("qdd", v, n)).transpose()?;
        let tau = tau.map(|v| check_vector("tau", v, n)).transpose()?;
        let mut data = Data::new(model);
        crba(model, &mut data, &q);
        let mass_matrix = data.mass.row_iter().map(|r| r.iter().copied().collect()).collect();
        let mut g = DVector::zeros(n);
        gravity_torques(model, &mut data, &q, &mut g);
        let mut nle = DVector::zeros(n);
        nonlinear_effects(model, &mut data, &q, &qd, &mut nle);
        let coriolis = (&nle - &g).iter().copied().collect();
        let damping = model.damping_total.component_mul(&qd).iter().copied().collect();
        let rnea = qdd.map(|a| rnea(model, &mut data, &q, &qd, &a).iter().copied().collect());
        let qdd = tau.map(|t| aba(model, &mut data, &q, &qd, &t).iter().copied().collect());
        Ok(DynamicsTerms {
            joints: model.joints.iter().map(|j| j.name.clone()).collect(),
            mass_matrix,
            motor_inertia: model.jm.iter().copied().collect(),
            coriolis,
            gravity: g.iter().copied().collect(),
            damping,
            rnea,
            qdd,
        })
    }
}
