//! The figures of one run: the hand's path against the desired one (paper Fig 3), e_x and e_y over
//! time (Figs 4-5), currents, voltages, contact forces, power and energy.

use crate::plot::{line_chart, multi_panel, xy_chart, Marker, Panel, Series, Style};
use crate::Result;
use brace::sim::{Axis, ContactQuantity, Quantity, Recorder};
use brace::study::RunOutput;
use std::path::Path;

/// What a figure reads from a recording: a quantity, a coordinate of a named point of the
/// model, or a quantity of a named contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Source<'a> {
    /// A recorded quantity.
    Quantity(Quantity),
    /// A world coordinate of the model's point of this name.
    Point(&'a str, Axis),
    /// A quantity of the contact of this name.
    Contact(&'a str, ContactQuantity),
}

impl From<Quantity> for Source<'_> {
    fn from(q: Quantity) -> Self {
        Source::Quantity(q)
    }
}

/// A recorded series (empty if the recording has none).
pub fn col<'a>(rec: &Recorder, s: impl Into<Source<'a>>) -> Vec<f64> {
    match s.into() {
        Source::Quantity(q) => rec.series(q),
        Source::Point(name, axis) => rec.point_series(name, axis),
        Source::Contact(name, cq) => rec.contact_series(name, cq),
    }
}

pub fn run_figures(dir: &Path, out: &RunOutput) -> Result<()> {
    let rec = &out.recorder;
    let s = &out.summary;
    let name = &s.name;
    let tag = if s.braced { "braced" } else { "unbraced" };
    let t = col(rec, Quantity::Time);
    let n = rec.joints();

    // Fig 3: the hand's path.
    let hand = |a| col(rec, Source::Point("hand", a));
    let (hx, hy, xd, yd) = (hand(Axis::X), hand(Axis::Y), col(rec, Quantity::HandXd), col(rec, Quantity::HandYd));
    let (ex_, ey_) = (col(rec, Source::Point("elbow", Axis::X)), col(rec, Source::Point("elbow", Axis::Y)));
    let mut markers = vec![];
    if !ex_.is_empty() {
        markers.push(Marker { label: "elbow at t = 0", x: ex_[0], y: ey_[0] });
    }
    xy_chart(
        &dir.join("path"),
        &format!("{name}: hand path ({tag})"),
        "x (m)",
        "y (m)",
        &[Series::new("desired r_d(t)", &xd, &yd).style(Style::Dashed), Series::new("hand r(t)", &hx, &hy)],
        &markers,
    )?;

    // Figs 4-5: tracking errors.
    let (ex, ey) = (col(rec, Quantity::Ex), col(rec, Quantity::Ey));
    multi_panel(
        &dir.join("errors"),
        &format!("{name}: hand tracking error, Eq (33) ({tag})"),
        &[
            Panel { title: "e_x(t) = x_d - x", x_label: "t (s)", y_label: "e_x (m)", series: vec![Series::new("e_x", &t, &ex)] },
            Panel { title: "e_y(t) = y_d - y", x_label: "t (s)", y_label: "e_y (m)", series: vec![Series::new("e_y", &t, &ey)] },
        ],
    )?;

    let per_joint = |q: fn(usize) -> Quantity| -> (Vec<String>, Vec<Vec<f64>>) {
        ((1..=n).map(|k| format!("joint {k}")).collect(), (0..n).map(|k| col(rec, q(k))).collect())
    };
    let (labels, currents) = per_joint(Quantity::Current);
    let series: Vec<Series> = labels.iter().zip(&currents).map(|(l, y)| Series::new(l, &t, y)).collect();
    line_chart(&dir.join("currents"), &format!("{name}: motor currents ({tag})"), "t (s)", "current i (A)", &series)?;
    let (_, volts) = per_joint(Quantity::Voltage);
    let series: Vec<Series> = labels.iter().zip(&volts).map(|(l, y)| Series::new(l, &t, y)).collect();
    line_chart(&dir.join("voltages"), &format!("{name}: motor voltages, Eq (31) ({tag})"), "t (s)", "voltage v (V)", &series)?;

    // Power and energy.
    let (_, taus) = per_joint(Quantity::Torque);
    let (_, qds) = per_joint(Quantity::Qd);
    let p_el: Vec<f64> = (0..t.len()).map(|r| (0..n).map(|k| volts[k][r] * currents[k][r]).sum()).collect();
    let p_mech: Vec<f64> = (0..t.len()).map(|r| (0..n).map(|k| taus[k][r] * qds[k][r]).sum()).collect();
    let (_, es) = per_joint(Quantity::Electrical);
    let (_, ws) = per_joint(Quantity::Work);
    let e_cum: Vec<f64> = (0..t.len()).map(|r| (0..n).map(|k| es[k][r]).sum()).collect();
    let w_cum: Vec<f64> = (0..t.len()).map(|r| (0..n).map(|k| ws[k][r]).sum()).collect();
    multi_panel(
        &dir.join("power"),
        &format!("{name}: power and energy ({tag})"),
        &[
            Panel {
                title: "power",
                x_label: "t (s)",
                y_label: "power (W)",
                series: vec![Series::new("electrical, sum v_i i_i", &t, &p_el), Series::new("mechanical, sum tau_i qd_i", &t, &p_mech)],
            },
            Panel {
                title: "energy, Eq (35)-(38)",
                x_label: "t (s)",
                y_label: "energy (J)",
                series: vec![Series::new("E_sum(t)", &t, &e_cum), Series::new("W_sum(t)", &t, &w_cum)],
            },
        ],
    )?;

    if let Some(c) = &s.contact {
        let mut fns = vec![];
        let names: Vec<String> = c.per_contact.iter().map(|p| p.name.clone()).collect();
        for nm in &names {
            fns.push((format!("f_n at {nm}"), col(rec, Source::Contact(nm, ContactQuantity::Fn)), format!("|f_t| at {nm}"), col(rec, Source::Contact(nm, ContactQuantity::Ft))));
        }
        let mut series = vec![];
        for (a, fa, b, fb) in &fns {
            series.push(Series::new(a, &t, fa));
            series.push(Series::new(b, &t, fb).style(Style::Dashed));
        }
        line_chart(&dir.join("contact-force"), &format!("{name}: contact forces"), "t (s)", "force (N)", &series)?;
    }
    Ok(())
}
