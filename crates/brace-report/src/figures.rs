//! The figures of one run: the hand's path against the desired one (paper Fig 3), e_x and e_y over
//! time (Figs 4-5), currents, voltages, contact forces, power and energy.

use crate::plot::{line_chart, multi_panel, xy_chart, Marker, Panel, Series, Style};
use crate::Result;
use brace::sim::Recorder;
use brace::study::RunOutput;
use std::path::Path;

/// A recorded column (empty if absent).
pub fn col(rec: &Recorder, name: &str) -> Vec<f64> {
    rec.column(name).unwrap_or_default()
}

/// Joint count of a recording.
fn joints(rec: &Recorder) -> usize {
    (1..).take_while(|k| rec.column_index(&format!("q{k}")).is_some()).count()
}

pub fn run_figures(dir: &Path, out: &RunOutput) -> Result<()> {
    let rec = &out.recorder;
    let s = &out.summary;
    let name = &s.name;
    let tag = if s.braced { "braced" } else { "unbraced" };
    let t = col(rec, "t");
    let n = joints(rec);

    // Fig 3: the hand's path.
    let (hx, hy, xd, yd) = (col(rec, "hand_x"), col(rec, "hand_y"), col(rec, "hand_xd"), col(rec, "hand_yd"));
    let (ex_, ey_) = (col(rec, "elbow_x"), col(rec, "elbow_y"));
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
    let (ex, ey) = (col(rec, "ex"), col(rec, "ey"));
    multi_panel(
        &dir.join("errors"),
        &format!("{name}: hand tracking error, Eq (33) ({tag})"),
        &[
            Panel { title: "e_x(t) = x_d - x", x_label: "t (s)", y_label: "e_x (m)", series: vec![Series::new("e_x", &t, &ex)] },
            Panel { title: "e_y(t) = y_d - y", x_label: "t (s)", y_label: "e_y (m)", series: vec![Series::new("e_y", &t, &ey)] },
        ],
    )?;

    let per_joint = |prefix: &str| -> (Vec<String>, Vec<Vec<f64>>) {
        ((1..=n).map(|k| format!("joint {k}")).collect(), (1..=n).map(|k| col(rec, &format!("{prefix}{k}"))).collect())
    };
    let (labels, currents) = per_joint("i");
    let series: Vec<Series> = labels.iter().zip(&currents).map(|(l, y)| Series::new(l, &t, y)).collect();
    line_chart(&dir.join("currents"), &format!("{name}: motor currents ({tag})"), "t (s)", "current i (A)", &series)?;
    let (_, volts) = per_joint("v");
    let series: Vec<Series> = labels.iter().zip(&volts).map(|(l, y)| Series::new(l, &t, y)).collect();
    line_chart(&dir.join("voltages"), &format!("{name}: motor voltages, Eq (31) ({tag})"), "t (s)", "voltage v (V)", &series)?;

    // Power and energy.
    let (_, taus) = per_joint("tau");
    let (_, qds) = per_joint("qd");
    let p_el: Vec<f64> = (0..t.len()).map(|r| (0..n).map(|k| volts[k][r] * currents[k][r]).sum()).collect();
    let p_mech: Vec<f64> = (0..t.len()).map(|r| (0..n).map(|k| taus[k][r] * qds[k][r]).sum()).collect();
    let (_, es) = per_joint("E");
    let (_, ws) = per_joint("W");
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
            fns.push((format!("f_n at {nm}"), col(rec, &format!("{nm}_fn")), format!("|f_t| at {nm}"), col(rec, &format!("{nm}_ft"))));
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
