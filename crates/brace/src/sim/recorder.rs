//! The recorder: one row per output time, preallocated, so recording allocates nothing.

use super::System;
use crate::algorithms::point_position;
use crate::control::Controller;
use nalgebra::DVector;

/// Time series of a run: `columns` names, `data` row-major.
#[derive(Clone, Debug, Default)]
pub struct Recorder {
    pub columns: Vec<String>,
    pub data: Vec<f64>,
}

impl Recorder {
    pub fn new() -> Self {
        Recorder::default()
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        if self.columns.is_empty() { 0 } else { self.data.len() / self.columns.len() }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Index of a named column.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// One column as a vector (allocates: for analysis after the run).
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.column_index(name)?;
        let w = self.columns.len();
        Some(self.data.iter().skip(k).step_by(w).copied().collect())
    }

    /// Start a run of `rows` rows of these columns (checked against the recorder's bound by the
    /// caller).
    pub(super) fn start(&mut self, columns: Vec<String>, rows: usize) {
        self.columns = columns;
        self.data.clear();
        self.data.reserve(rows * self.columns.len());
    }
}

/// The column names of a run of `sys`.
pub(super) fn columns<C: Controller>(sys: &System<'_, C>) -> Vec<String> {
    let m = sys.model;
    let n = m.nv();
    let mut cols = vec!["t".to_string()];
    for (prefix, _) in [("q", 0), ("qd", 0), ("qdd", 0), ("i", 0), ("v", 0), ("tau", 0)] {
        for k in 0..n {
            cols.push(format!("{prefix}{}", k + 1));
        }
    }
    for c in sys.contacts {
        for s in ["fn", "ft", "ft_x", "ft_y", "ft_z", "contact_x", "contact_y", "contact_z", "gap", "slip_speed", "mode"] {
            cols.push(format!("{}_{s}", c.name));
        }
    }
    for p in &m.points {
        for s in ["x", "y", "z"] {
            cols.push(format!("{}_{s}", p.name));
        }
    }
    for s in ["hand_xd", "hand_yd", "ex", "ey", "ik_clamped", "ik_shortfall"] {
        cols.push(s.to_string());
    }
    // The quadratures, so that any interval's integrals are differences of two rows.
    for k in 0..n {
        cols.push(format!("W{}", k + 1));
    }
    for k in 0..n {
        cols.push(format!("E{}", k + 1));
    }
    for s in ["copper", "gear_loss", "joint_loss", "friction_work", "normal_work", "int_ex", "int_ex2", "int_ey", "int_ey2"] {
        cols.push(s.to_string());
    }
    for c in sys.contacts {
        cols.push(format!("{}_slip_distance", c.name));
        cols.push(format!("{}_fn_integral", c.name));
    }
    if sys.layout.external {
        cols.push("external_work".to_string());
    }
    for s in ["jump_impact_link", "jump_impact_rotor", "jump_projection_link", "jump_projection_rotor", "jump_projection_potential"] {
        cols.push(s.to_string());
    }
    cols
}

impl Recorder {

    pub(super) fn record<C: Controller>(&mut self, sys: &System<'_, C>, t: f64, y: &DVector<f64>) {
        let l = sys.layout;
        let n = l.n;
        let cd = &sys.cd;
        let d = &mut self.data;
        d.push(t);
        d.extend(y.rows_range(l.q()).iter());
        d.extend(y.rows_range(l.qd()).iter());
        d.extend(cd.qdd.iter());
        d.extend(cd.current.iter());
        d.extend(sys.u.iter());
        d.extend(cd.tau.iter());
        for (st, mode) in cd.contacts.iter().zip(&sys.modes) {
            let code = match mode {
                crate::contact::Mode::Bilateral => 0.0,
                crate::contact::Mode::Open => 1.0,
                crate::contact::Mode::Stick { .. } => 2.0,
                crate::contact::Mode::Slip { .. } => 3.0,
            };
            d.extend([st.f_n, st.f_t.norm(), st.f_t.x, st.f_t.y, st.f_t.z]);
            d.extend([st.position.x, st.position.y, st.position.z, st.gap, st.slip_speed, code]);
        }
        for p in &sys.model.points {
            let x = point_position(&sys.data, p.body, &p.position);
            d.extend([x.x, x.y, x.z]);
        }
        let (xd, yd, ex, ey) = match (sys.controller.hand_target(t), sys.hand) {
            (Some(target), Some((body, p))) => {
                let x = point_position(&sys.data, body, &p);
                (target.x, target.y, target.x - x.x, target.y - x.y)
            }
            _ => (f64::NAN, f64::NAN, f64::NAN, f64::NAN),
        };
        let status = sys.controller.status();
        d.extend([xd, yd, ex, ey, if status.clamped { 1.0 } else { 0.0 }, status.shortfall]);
        d.extend(y.rows_range(3 * n..l.len()).iter());
        let j = &sys.jumps;
        d.extend([j.impact_link, j.impact_rotor, j.projection_link, j.projection_rotor, j.projection_potential]);
    }
}
