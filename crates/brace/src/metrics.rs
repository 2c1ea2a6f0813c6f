//! The summary of a run: tracking error (paper Eq 33), work and electrical energy (Eq 35-38),
//! efficiency (Eq 39), both energy balances, motor demands, contact forces, drift.
//! Integrals come from the quadratures integrated with the dynamics; maxima and peaks from the
//! recorded series.

use crate::sim::{Energies, Layout, Recorder, RunStats};
use serde::Serialize;

/// Version of the summary layout (docs/summary.md).
pub const SCHEMA_VERSION: u32 = 1;

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Stat {
    /// Time-weighted mean (m).
    pub mean: f64,
    /// Time-weighted root mean square (m).
    pub rms: f64,
    /// Largest |e| over the recorded samples (m).
    pub max: f64,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Tracking {
    pub ex: Stat,
    pub ey: Stat,
}

impl Tracking {
    /// RMS of the error's length, `sqrt(rms(e_x)^2 + rms(e_y)^2)` (m).
    pub fn rms(&self) -> f64 {
        (self.ex.rms.powi(2) + self.ey.rms.powi(2)).sqrt()
    }
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Energy {
    /// `W_i`, Eq (35), per joint (J).
    pub work: Vec<f64>,
    /// `E_i`, Eq (36), per joint (J).
    pub electrical: Vec<f64>,
    pub work_sum: f64,
    pub electrical_sum: f64,
    /// `eta = W_sum / E_sum`, Eq (39).
    pub efficiency: f64,
    /// Integral of R i^2 (J).
    pub copper_loss: f64,
    /// Integral of D_m q-dot^2 (J).
    pub gear_loss: f64,
    /// Integral of q-dot^T D q-dot (J).
    pub joint_loss: f64,
    /// Energy dissipated by friction at the contacts (J, >= 0 while f_n >= 0).
    pub friction_loss: f64,
    /// Work of the normal forces (J): only through the constraint drift.
    pub normal_work: f64,
    /// Kinetic energy lost at impacts (J).
    pub impact_loss: f64,
    /// Work done on the arm by the external wrench at the hand (`hand_force`), when there is one (J).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub external_work: Option<f64>,
    /// Changes of the stored energies (J).
    pub magnetic_change: f64,
    pub rotor_kinetic_change: f64,
    pub link_kinetic_change: f64,
    pub potential_change: f64,
    /// Electrical energy minus every term it is spent on (J): copper, magnetic, rotor, gear,
    /// joint, contact friction, normal work, link kinetic and potential energy, impacts.
    pub balance_residual: f64,
    /// `E - (copper + magnetic + rotor kinetic + gear + W)` (J).
    pub electrical_residual: f64,
    /// `W (+ external work) - (link kinetic + potential + joint + friction - normal work + impacts)` (J).
    pub link_residual: f64,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Motors {
    pub peak_current: Vec<f64>,
    pub rms_current: Vec<f64>,
    pub peak_voltage: Vec<f64>,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ContactSummary {
    pub name: String,
    pub fn_min: f64,
    pub fn_mean: f64,
    pub fn_max: f64,
    /// Time with f_n < 0: the paper's bilateral table pulling (s).
    pub pulling_time: f64,
    /// Distance the point slid along the surface (m).
    pub slip_distance: f64,
    pub friction_loss: f64,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ContactTotals {
    /// The least f_n over all contacts (N).
    pub fn_min: f64,
    pub fn_mean: f64,
    pub fn_max: f64,
    pub pulling_time: f64,
    pub slip_distance: f64,
    pub per_contact: Vec<ContactSummary>,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Constraint {
    /// Largest |C| over the run before any projection (m).
    pub max_drift: f64,
    /// Largest |C-dot| (m/s).
    pub max_drift_rate: f64,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Ik {
    /// Time the IK target was out of reach and clamped (s), and the largest shortfall (m).
    pub clamped_time: f64,
    pub max_shortfall: f64,
}

/// Metrics over one interval of a run.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Interval {
    pub t_start: f64,
    pub t_end: f64,
    pub tracking: Tracking,
    pub energy: Energy,
    pub motors: Motors,
    pub contact: Option<ContactTotals>,
    pub ik: Ik,
}

/// Build the metrics of `[t0, t1]` from the recorded rows (which carry the quadratures).
/// `energies(row)` gives the stored energies at a recorded row.
pub fn interval(
    rec: &Recorder,
    layout: &Layout,
    contact_names: &[String],
    stats: &RunStats,
    t0: f64,
    t1: f64,
    mut energies: impl FnMut(usize) -> Energies,
) -> Interval {
    let n = layout.n;
    let w = rec.columns.len();
    let col = |name: &str| rec.column_index(name).unwrap_or_else(|| panic!("recorder column {name}"));
    let rows = rec.len();
    let t = col("t");
    let row_at = |time: f64| -> usize {
        (0..rows).min_by(|&a, &b| (rec.data[a * w + t] - time).abs().total_cmp(&(rec.data[b * w + t] - time).abs())).unwrap_or(0)
    };
    let (r0, r1) = (row_at(t0), row_at(t1));
    let (t0, t1) = (rec.data[r0 * w + t], rec.data[r1 * w + t]);
    let dt = (t1 - t0).max(1e-300);
    let diff = |name: &str| {
        let c = col(name);
        rec.data[r1 * w + c] - rec.data[r0 * w + c]
    };
    let range = r0..=r1;
    let max_abs = |name: &str| {
        let c = col(name);
        range.clone().map(|r| rec.data[r * w + c].abs()).fold(0.0, f64::max)
    };
    let stat = |e: &str| {
        let mean = diff(&format!("int_{e}")) / dt;
        let ms = diff(&format!("int_{e}2")) / dt;
        Stat { mean, rms: ms.max(0.0).sqrt(), max: max_abs(e) }
    };
    let tracking = Tracking { ex: stat("ex"), ey: stat("ey") };

    let work: Vec<f64> = (1..=n).map(|k| diff(&format!("W{k}"))).collect();
    let electrical: Vec<f64> = (1..=n).map(|k| diff(&format!("E{k}"))).collect();
    let work_sum: f64 = work.iter().sum();
    let electrical_sum: f64 = electrical.iter().sum();
    let (e0, e1) = (energies(r0), energies(r1));
    let whole = t0 <= 1e-12;
    let (j_il, j_ir) = (diff("jump_impact_link"), diff("jump_impact_rotor"));
    let (j_pl, j_pr, j_pp) = (diff("jump_projection_link"), diff("jump_projection_rotor"), diff("jump_projection_potential"));
    let impact_loss = -(j_il + j_ir);
    let copper = diff("copper");
    let gear = diff("gear_loss");
    let joint = diff("joint_loss");
    let friction_loss = -diff("friction_work");
    let normal_work = diff("normal_work");
    let magnetic_change = e1.magnetic - e0.magnetic;
    let rotor_change = e1.rotor_kinetic - e0.rotor_kinetic;
    let link_change = e1.link_kinetic - e0.link_kinetic;
    let potential_change = e1.potential - e0.potential;
    let electrical_residual =
        electrical_sum - (copper + magnetic_change + (rotor_change - j_ir - j_pr) + gear + work_sum);
    let external_work = rec.column_index("external_work").map(|_| diff("external_work"));
    let mut link_residual = work_sum
        - ((link_change - j_il - j_pl) + (potential_change - j_pp) + joint
            + friction_loss
            - normal_work);
    if let Some(w) = external_work {
        link_residual += w;
    }
    let energy = Energy {
        // Eq (39) is a ratio of work done to energy drawn: without net energy drawn (the motors
        // returned energy, gravity or an external force doing the work) it has no meaning.
        efficiency: if electrical_sum > 0.0 { work_sum / electrical_sum } else { f64::NAN },
        work,
        electrical,
        work_sum,
        electrical_sum,
        copper_loss: copper,
        gear_loss: gear,
        joint_loss: joint,
        friction_loss,
        normal_work,
        impact_loss,
        external_work,
        magnetic_change,
        rotor_kinetic_change: rotor_change,
        link_kinetic_change: link_change,
        potential_change,
        balance_residual: electrical_residual + link_residual,
        electrical_residual,
        link_residual,
    };

    let series_rms = |name: &str| {
        let c = col(name);
        let mut acc = 0.0;
        for r in r0..r1 {
            let (a, b) = (rec.data[r * w + c], rec.data[(r + 1) * w + c]);
            let h = rec.data[(r + 1) * w + t] - rec.data[r * w + t];
            acc += 0.5 * h * (a * a + b * b);
        }
        (acc / dt).sqrt()
    };
    let motors = Motors {
        peak_current: (1..=n).map(|k| max_abs(&format!("i{k}"))).collect(),
        rms_current: (1..=n).map(|k| series_rms(&format!("i{k}"))).collect(),
        peak_voltage: (1..=n).map(|k| max_abs(&format!("v{k}"))).collect(),
    };

    let contact = if contact_names.is_empty() {
        None
    } else {
        let per: Vec<ContactSummary> = contact_names
            .iter()
            .enumerate()
            .map(|(c, name)| {
                let fnc = col(&format!("{name}_fn"));
                let mode = col(&format!("{name}_mode"));
                let closed: Vec<f64> = range.clone().filter(|&r| rec.data[r * w + mode] != 1.0).map(|r| rec.data[r * w + fnc]).collect();
                ContactSummary {
                    name: name.clone(),
                    fn_min: closed.iter().copied().fold(f64::INFINITY, f64::min),
                    fn_mean: diff(&format!("{name}_fn_integral")) / dt,
                    fn_max: closed.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                    pulling_time: if whole { stats.pulling_time.get(c).copied().unwrap_or(0.0) } else { pulling_in(rec, fnc, t, r0, r1) },
                    slip_distance: diff(&format!("{name}_slip_distance")),
                    // The quadrature sums the contacts: a per-contact figure only for one contact.
                    friction_loss: if contact_names.len() == 1 { friction_loss } else { f64::NAN },
                }
            })
            .collect();
        Some(ContactTotals {
            fn_min: per.iter().map(|p| p.fn_min).fold(f64::INFINITY, f64::min),
            fn_mean: per.iter().map(|p| p.fn_mean).sum::<f64>() / per.len() as f64,
            fn_max: per.iter().map(|p| p.fn_max).fold(f64::NEG_INFINITY, f64::max),
            pulling_time: per.iter().map(|p| p.pulling_time).sum(),
            slip_distance: per.iter().map(|p| p.slip_distance).sum(),
            per_contact: per,
        })
    };
    let clamped = col("ik_clamped");
    let short = col("ik_shortfall");
    let mut clamped_time = 0.0;
    for r in r0..r1 {
        let h = rec.data[(r + 1) * w + t] - rec.data[r * w + t];
        clamped_time += 0.5 * h * (rec.data[r * w + clamped] + rec.data[(r + 1) * w + clamped]);
    }
    let ik = Ik { clamped_time, max_shortfall: range.clone().map(|r| rec.data[r * w + short]).fold(0.0, f64::max) };
    Interval { t_start: t0, t_end: t1, tracking, energy, motors, contact, ik }
}

/// Time with f_n < 0 within recorded rows (linear between samples).
fn pulling_in(rec: &Recorder, fnc: usize, t: usize, r0: usize, r1: usize) -> f64 {
    let w = rec.columns.len();
    let mut acc = 0.0;
    for r in r0..r1 {
        let (a, b) = (rec.data[r * w + fnc], rec.data[(r + 1) * w + fnc]);
        let h = rec.data[(r + 1) * w + t] - rec.data[r * w + t];
        acc += if a < 0.0 && b < 0.0 {
            h
        } else if a < 0.0 || b < 0.0 {
            h * a.min(b).abs() / (a - b).abs().max(1e-300)
        } else {
            0.0
        };
    }
    acc
}
