//! Run a scenario: build the controller and the system, simulate, summarise.

use super::scenario::{Scenario, ScenarioFile};
use crate::metrics::{interval, Constraint, ContactTotals, Energy, Ik, Interval, Motors, Tracking, SCHEMA_VERSION};
use crate::sim::{simulate, ContactEvent, Recorder, RunStats, SimError, SimOptions, System};
use crate::trajectory::Path;
use nalgebra::DVector;
use serde::Serialize;

/// The summary of one run (docs/summary.md), as `brace run --json` prints it.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Summary {
    pub schema_version: u32,
    pub brace_version: &'static str,
    pub name: String,
    pub braced: bool,
    pub tracking: Tracking,
    pub energy: Energy,
    pub motors: Motors,
    /// Null for a run without contact.
    pub contact: Option<ContactTotals>,
    pub constraint: Option<Constraint>,
    pub ik: Ik,
    /// The same figures over the last lap of the path (the second of the paper's two laps).
    pub last_lap: Option<Interval>,
    pub integrator: IntegratorStats,
    pub events: Vec<ContactEvent>,
    pub reach: Reach,
    pub scenario: Resolved,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct IntegratorStats {
    pub steps: usize,
    pub rejected: usize,
    pub evaluations: usize,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Reach {
    /// Largest shortfall of the path beyond reach at the nominal braced pose (m).
    pub max_shortfall: f64,
    /// Fraction of the run's path out of reach there.
    pub fraction: f64,
}

/// The scenario as run: the file after overrides, and what it resolved to.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Resolved {
    pub source: String,
    pub robot: String,
    pub q0: Vec<f64>,
    pub file: serde_json::Value,
}

/// A finished run.
pub struct RunOutput {
    pub summary: Summary,
    pub recorder: Recorder,
    pub stats: RunStats,
}

/// The period of a periodic path.
pub fn path_period(path: &Path) -> Option<f64> {
    match *path {
        Path::Circle { period, .. } | Path::Line { period, .. } | Path::FigureEight { period, .. } => Some(period),
        Path::Waypoints { .. } | Path::Strokes { .. } => None,
    }
}

/// Simulate a scenario and summarise it.
pub fn run(s: &Scenario) -> Result<RunOutput, SimError> {
    let model = &s.model;
    let n = model.nv();
    let f: &ScenarioFile = &s.file;
    let controller = s.controller();
    let opts = SimOptions { integrator: f.integrator, duration: f.duration, output_rate: f.output_rate, projection: f.projection, dynamics: f.dynamics };
    let mut sys = System::new(model, &s.contacts, f.dynamics, controller, Some(s.hand)).with_external(s.hand_wrench);
    let mut rec = Recorder::new();
    let zero = DVector::zeros(n);
    let (_, stats) = simulate(&mut sys, &opts, &s.q0, &zero, &zero, &mut rec)?;
    // Scenario::resolve refuses duration * output_rate < 1; a Scenario changed after it is
    // caught here, before the metrics index rows that do not exist.
    if rec.len() < 2 {
        return Err(SimError::Options(format!(
            "the run recorded {} row(s) and its metrics need two: give duration * output_rate >= 1 (duration = {} s, output_rate = {} Hz)",
            rec.len(),
            f.duration,
            f.output_rate
        )));
    }

    let layout = sys.layout;
    let names: Vec<String> = s.contacts.iter().map(|c| c.name.clone()).collect();
    let cols = ["q", "qd", "i"].map(|p| (1..=n).map(|k| rec.column_index(&format!("{p}{k}")).unwrap()).collect::<Vec<_>>());
    let w = rec.columns.len();
    let mut y = DVector::zeros(layout.len());
    let data = &rec.data;
    let mut energies = |row: usize| {
        for (block, c) in cols.iter().enumerate() {
            for k in 0..n {
                y[block * n + k] = data[row * w + c[k]];
            }
        }
        sys.energies(&y)
    };
    let whole = interval(&rec, &layout, &names, &stats, 0.0, f.duration, &mut energies);
    let last_lap = path_period(&f.path)
        .filter(|p| f.duration >= 2.0 * p - 1e-9)
        .map(|p| interval(&rec, &layout, &names, &stats, f.duration - p, f.duration, &mut energies));
    let braced = s.is_braced();
    let summary = Summary {
        schema_version: SCHEMA_VERSION,
        brace_version: env!("CARGO_PKG_VERSION"),
        name: s.name(),
        braced,
        tracking: whole.tracking,
        energy: whole.energy,
        motors: whole.motors,
        contact: whole.contact,
        constraint: braced.then_some(Constraint { max_drift: stats.max_gap, max_drift_rate: stats.max_gap_rate }),
        ik: whole.ik,
        last_lap,
        integrator: IntegratorStats { steps: stats.steps, rejected: stats.rejected, evaluations: stats.evaluations },
        events: stats.events.clone(),
        reach: Reach { max_shortfall: s.reach_shortfall, fraction: s.reach_fraction },
        scenario: Resolved {
            source: s.source.clone(),
            robot: s.robot_path.display().to_string(),
            q0: s.q0.iter().copied().collect(),
            file: serde_json::to_value(f).unwrap_or(serde_json::Value::Null),
        },
    };
    Ok(RunOutput { summary, recorder: rec, stats })
}
