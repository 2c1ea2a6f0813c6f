//! `brace study FILE` (issue 12): the spatial study of a braced scenario against its unbraced twin,
//! with a map of the electrical energy over the braced point's place on the table (`brace.at`) and
//! the optimum found there by `brace optimize`'s minimiser.
//!
//! The study file (TOML; paths relative to it):
//! ```toml
//! braced = "ur5-writing-braced-at.toml"   # a scenario with `brace.at = [u, v]`
//! unbraced = "ur5-writing-unbraced.toml"
//! duration = 5.0                          # optional: both scenarios' duration (s)
//! [map]                                   # the grid of brace.at: u and v ranges (m), points per axis
//! u = [-0.472, -0.456]
//! v = [-0.0345, -0.0185]
//! points = 5
//! [optimize]                              # optional: minimise over the same box
//! objective = "electrical_energy"
//! grid = 9
//! tol = 1e-4
//! ```
//! Layout of the output folder: `index.html`, `report.md`, `findings.json`, `figures/*.png|svg`.

use crate::files::{create_dir, write_atomic};
use crate::paper::doc::{Cell, Doc, Fmt, Section, Table};
use crate::plot::{bar_chart, heat_map, line_chart, multi_panel, xy_chart, Marker, Panel, Series, Style};
use crate::{Error, Result};
use brace::study::optimize::{optimize_scenario, Objective, Var};
use brace::study::{run, RunOutput, Scenario};
use rayon::prelude::*;
use serde::Deserialize;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The study file as written.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    pub braced: String,
    pub unbraced: String,
    #[serde(default)]
    pub duration: Option<f64>,
    pub map: MapSpec,
    #[serde(default)]
    pub optimize: Option<OptimizeSpec>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapSpec {
    pub u: [f64; 2],
    pub v: [f64; 2],
    pub points: usize,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptimizeSpec {
    #[serde(default = "energy")]
    pub objective: String,
    #[serde(default = "nine")]
    pub grid: usize,
    #[serde(default = "tol")]
    pub tol: f64,
}

fn energy() -> String {
    "electrical_energy".into()
}
fn nine() -> usize {
    9
}
fn tol() -> f64 {
    1e-4
}

/// The overrides of the map's cell at `(u, v)`, as the study runs it (and `brace run --set` would).
pub fn cell_overrides(base: &[(String, String)], u: f64, v: f64) -> Vec<(String, String)> {
    let mut o = base.to_vec();
    o.push(("brace.at.0".into(), format!("{u:?}")));
    o.push(("brace.at.1".into(), format!("{v:?}")));
    o
}

/// The map's nodes on one axis.
pub fn nodes(range: [f64; 2], points: usize) -> Vec<f64> {
    if points == 1 {
        return vec![0.5 * (range[0] + range[1])];
    }
    (0..points).map(|k| range[0] + (range[1] - range[0]) * k as f64 / (points - 1) as f64).collect()
}

fn bad(path: &Path, m: String) -> Error {
    Error::Library(format!("study {}: {m}", path.display()))
}

/// Read and check a study file.
pub fn read(path: &Path) -> Result<StudyFile> {
    let text = std::fs::read_to_string(path).map_err(|e| bad(path, format!("cannot read: {e}")))?;
    let f: StudyFile = toml::from_str(&text).map_err(|e| bad(path, format!("{e}")))?;
    let m = &f.map;
    for (k, r) in [("map.u", m.u), ("map.v", m.v)] {
        if !(r[0].is_finite() && r[1].is_finite() && r[0] < r[1]) {
            return Err(bad(path, format!("{k} = {r:?} must be [lo, hi] with lo < hi (m)")));
        }
    }
    if !(1..=50).contains(&m.points) {
        return Err(bad(path, format!("map.points = {} must be 1 to 50 (points per axis)", m.points)));
    }
    if let Some(d) = f.duration
        && !(d.is_finite() && d > 0.0)
    {
        return Err(bad(path, format!("duration = {d} must be positive (s)")));
    }
    if let Some(o) = &f.optimize {
        Objective::parse(&o.objective).map_err(|e| bad(path, format!("optimize.objective: {e}")))?;
    }
    Ok(f)
}

/// A recorded column.
fn col(out: &RunOutput, name: &str) -> Vec<f64> {
    out.recorder.column(name).unwrap_or_default()
}

/// The figures of one run of the study, in numbers.
fn run_numbers(out: &RunOutput, s: &Scenario) -> Value {
    let sum = &out.summary;
    let e = &sum.energy;
    json!({
        "electrical_energy": e.electrical_sum,
        "electrical_per_joint": e.electrical,
        "copper_loss": e.copper_loss,
        "efficiency": e.efficiency,
        "balance_residual": e.balance_residual,
        "tracking_ex_max": sum.tracking.ex.max,
        "tracking_ey_max": sum.tracking.ey.max,
        "tracking_rms": sum.tracking.rms(),
        "hand_error_3d_max": hand_error_3d(out, s),
        "contact_fn_mean": sum.contact.as_ref().map(|c| c.fn_mean),
        "slip_distance": sum.contact.as_ref().map(|c| c.slip_distance),
        "q0": s.q0.as_slice(),
    })
}

/// Largest distance in 3D of the hand point from the path's target over the run (m).
fn hand_error_3d(out: &RunOutput, s: &Scenario) -> f64 {
    let hand = &s.file.controller.hand;
    let (t, x, y, z) = (col(out, "t"), col(out, &format!("{hand}_x")), col(out, &format!("{hand}_y")), col(out, &format!("{hand}_z")));
    (0..t.len().min(z.len())).map(|r| (brace::spatial::Vec3::new(x[r], y[r], z[r]) - s.file.path.sample(t[r]).pos).norm()).fold(0.0, f64::max)
}

/// Run the study of `study` into `out`; returns the findings (also in `findings.json`).
pub fn write(study: &Path, out: &Path, log: &(dyn Fn(&str) + Sync)) -> Result<Value> {
    let t0 = Instant::now();
    let f = read(study)?;
    let dir = study.parent().unwrap_or(Path::new(".")).to_path_buf();
    let (bpath, upath): (PathBuf, PathBuf) = (dir.join(&f.braced), dir.join(&f.unbraced));
    let base: Vec<(String, String)> = f.duration.map(|d| vec![("duration".to_string(), format!("{d:?}"))]).unwrap_or_default();
    let fig = out.join("figures");
    create_dir(&fig)?;
    let load = |p: &Path, o: &[(String, String)]| Scenario::load(p, o).map_err(|e| Error::Library(e.to_string()));
    let (sb, su) = (load(&bpath, &base)?, load(&upath, &base)?);
    if sb.file.brace.as_ref().and_then(|b| b.at).is_none() {
        return Err(bad(study, format!("braced = {:?} must place its braced point by `brace.at = [u, v]` (the map varies it)", f.braced)));
    }
    let sim = |s: &Scenario| run(s).map_err(|e| Error::Library(format!("{}: {e}", s.source)));
    let (rb, ru) = rayon::join(|| sim(&sb), || sim(&su));
    let (rb, ru) = (rb?, ru?);
    log(&format!("brace study: braced and unbraced runs in {:.2} s", t0.elapsed().as_secs_f64()));

    // The map over brace.at.
    let (us, vs) = (nodes(f.map.u, f.map.points), nodes(f.map.v, f.map.points));
    let cells: Vec<(usize, usize)> = (0..vs.len()).flat_map(|j| (0..us.len()).map(move |i| (i, j))).collect();
    let results: Vec<(f64, f64, f64, Option<String>)> = cells
        .par_iter()
        .map(|&(i, j)| {
            let o = cell_overrides(&base, us[i], vs[j]);
            match Scenario::load(&bpath, &o).map_err(|e| e.to_string()).and_then(|s| run(&s).map(|r| (s, r)).map_err(|e| e.to_string())) {
                Ok((s, r)) => (r.summary.energy.electrical_sum, r.summary.energy.efficiency, hand_error_3d(&r, &s), None),
                Err(e) => (f64::NAN, f64::NAN, f64::NAN, Some(e)),
            }
        })
        .collect();
    let grid = |k: usize| -> Vec<Vec<f64>> {
        (0..vs.len()).map(|j| (0..us.len()).map(|i| [results[j * us.len() + i].0, results[j * us.len() + i].1, results[j * us.len() + i].2][k]).collect()).collect()
    };
    let (e_map, eta_map, err_map) = (grid(0), grid(1), grid(2));
    let failed: Vec<String> = results.iter().filter_map(|r| r.3.clone()).collect();
    log(&format!("  map: {} points ({} failed) in {:.2} s", results.len(), failed.len(), t0.elapsed().as_secs_f64()));

    // The optimum over the map's box.
    let optimum = f.optimize.as_ref().map(|o| {
        let vars = [Var { key: "brace.at.0".into(), lo: f.map.u[0], hi: f.map.u[1] }, Var { key: "brace.at.1".into(), lo: f.map.v[0], hi: f.map.v[1] }];
        let objective = Objective::parse(&o.objective).expect("checked by read");
        optimize_scenario(&bpath, &base, &vars, &objective, o.grid, o.tol)
    });
    log(&format!("  optimum in {:.2} s", t0.elapsed().as_secs_f64()));

    // Figures.
    figures(&fig, &sb, &rb, &su, &ru)?;
    let cm = |v: &[f64]| -> Vec<f64> { v.to_vec() };
    heat_map(&fig.join("map-energy"), "electrical energy over the braced point's place (brace.at)", "u (m)", "v (m)", "electrical energy (J)", &cm(&us), &cm(&vs), &e_map)?;
    heat_map(&fig.join("map-error"), "largest 3D pen error over the braced point's place", "u (m)", "v (m)", "pen error (m)", &cm(&us), &cm(&vs), &err_map)?;

    // Findings.
    let (nb, nu) = (run_numbers(&rb, &sb), run_numbers(&ru, &su));
    let (eb, eu) = (rb.summary.energy.electrical_sum, ru.summary.energy.electrical_sum);
    let best_cell = results.iter().enumerate().filter(|(_, r)| r.0.is_finite()).min_by(|a, b| a.1 .0.total_cmp(&b.1 .0)).map(|(k, r)| {
        json!({"u": us[k % us.len()], "v": vs[k / us.len()], "electrical_energy": r.0, "efficiency": r.1, "hand_error_3d_max": r.2})
    });
    let opt_json = match &optimum {
        None => Value::Null,
        Some(Ok(o)) => json!({
            "objective": o.objective, "u": o.x[0], "v": o.x[1], "value": o.value, "evaluations": o.evaluations, "method": o.method,
            "electrical_energy": o.summary.energy.electrical_sum, "tracking_ex_max": o.summary.tracking.ex.max, "tracking_ey_max": o.summary.tracking.ey.max,
        }),
        Some(Err(e)) => json!({"error": e.to_string()}),
    };
    let findings = json!({
        "study": study.display().to_string(),
        "braced": nb,
        "unbraced": nu,
        "saved_energy": eu - eb,
        "saved_percent": if eu != 0.0 { 100.0 * (eu - eb) / eu } else { f64::NAN },
        "map": {"u": us, "v": vs, "electrical_energy": e_map, "efficiency": eta_map, "hand_error_3d_max": err_map, "failed": failed},
        "best_map_point": best_cell,
        "optimum": opt_json,
        "wall_seconds": t0.elapsed().as_secs_f64(),
    });
    write_atomic(&out.join("findings.json"), serde_json::to_string_pretty(&findings).map_err(|e| Error::Library(e.to_string()))?.as_bytes())?;
    let doc = report(&f, &findings, &sb);
    write_atomic(&out.join("report.md"), doc.markdown().as_bytes())?;
    write_atomic(&out.join("index.html"), doc.html().as_bytes())?;
    log(&format!("  written in {:.2} s", t0.elapsed().as_secs_f64()));
    Ok(findings)
}

/// Top and side views, errors, currents, contact force and cone usage, energy per joint.
fn figures(fig: &Path, sb: &Scenario, rb: &RunOutput, su: &Scenario, ru: &RunOutput) -> Result<()> {
    let hand = &sb.file.controller.hand;
    let t = col(rb, "t");
    let target: Vec<brace::spatial::Vec3> = t.iter().map(|&t| sb.file.path.sample(t).pos).collect();
    let (tx, ty, tz): (Vec<f64>, Vec<f64>, Vec<f64>) = (target.iter().map(|p| p.x).collect(), target.iter().map(|p| p.y).collect(), target.iter().map(|p| p.z).collect());
    let h = |r: &RunOutput, a: &str| col(r, &format!("{hand}_{a}"));
    let (bx, by, bz, ux, uy, uz) = (h(rb, "x"), h(rb, "y"), h(rb, "z"), h(ru, "x"), h(ru, "y"), h(ru, "z"));
    for (stem, title, yl, ty_, byv, uyv) in [("top", "hand path, top view (x, y)", "y (m)", &ty, &by, &uy), ("side", "hand path, side view (x, z)", "z (m)", &tz, &bz, &uz)] {
        xy_chart(
            &fig.join(stem),
            title,
            "x (m)",
            yl,
            &[Series::new("target", &tx, ty_).style(Style::Dashed), Series::new("braced", &bx, byv), Series::new("unbraced", &ux, uyv)],
            &[] as &[Marker],
        )?;
    }
    let err3 = |r: &RunOutput, s: &Scenario| -> (Vec<f64>, Vec<f64>) {
        let t = col(r, "t");
        let (x, y, z) = (h(r, "x"), h(r, "y"), h(r, "z"));
        let e = (0..t.len()).map(|k| (brace::spatial::Vec3::new(x[k], y[k], z[k]) - s.file.path.sample(t[k]).pos).norm()).collect();
        (t, e)
    };
    let ((tb, ebv), (tu, euv)) = (err3(rb, sb), err3(ru, su));
    line_chart(&fig.join("errors"), "hand error |r - r_d| in 3D", "t (s)", "error (m)", &[Series::new("braced", &tb, &ebv), Series::new("unbraced", &tu, &euv)])?;
    let n = sb.model.nv();
    let names: Vec<String> = (1..=n).map(|k| format!("joint {k}")).collect();
    let cur = |r: &RunOutput| -> Vec<Vec<f64>> { (1..=n).map(|k| col(r, &format!("i{k}"))).collect() };
    let (cb, cu) = (cur(rb), cur(ru));
    multi_panel(
        &fig.join("currents"),
        "motor currents",
        &[
            Panel { title: "braced", x_label: "t (s)", y_label: "i (A)", series: names.iter().zip(&cb).map(|(l, y)| Series::new(l, &tb, y)).collect() },
            Panel { title: "unbraced", x_label: "t (s)", y_label: "i (A)", series: names.iter().zip(&cu).map(|(l, y)| Series::new(l, &tu, y)).collect() },
        ],
    )?;
    if let Some(c) = sb.contacts.first() {
        let (fnv, ftv) = (col(rb, &format!("{}_fn", c.name)), col(rb, &format!("{}_ft", c.name)));
        let usage: Vec<f64> = fnv.iter().zip(&ftv).map(|(n, t)| if c.mu * n > 0.0 { t.abs() / (c.mu * n) } else { f64::NAN }).collect();
        multi_panel(
            &fig.join("contact"),
            &format!("contact at `{}`", c.name),
            &[
                Panel { title: "normal and friction force", x_label: "t (s)", y_label: "force (N)", series: vec![Series::new("f_n", &tb, &fnv), Series::new("|f_t|", &tb, &ftv).style(Style::Dashed)] },
                Panel { title: "friction cone usage |f_t| / (mu f_n)", x_label: "t (s)", y_label: "usage", series: vec![Series::new("|f_t| / (mu f_n)", &tb, &usage)] },
            ],
        )?;
    }
    let cats: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    bar_chart(
        &fig.join("energy-per-joint"),
        "electrical energy per joint",
        "energy (J)",
        &cats,
        &[("braced", &rb.summary.energy.electrical), ("unbraced", &ru.summary.energy.electrical)],
    )?;
    Ok(())
}

fn num(v: &Value) -> Option<f64> {
    v.as_f64()
}

/// The report: the findings in numbers, then the figures with what each shows.
fn report(f: &StudyFile, fd: &Value, sb: &Scenario) -> Doc {
    let mut s = Section::new("findings", "Findings");
    let (b, u) = (&fd["braced"], &fd["unbraced"]);
    let mut t = Table::new("runs", "The braced run against the unbraced one", &[("quantity", ""), ("braced", ""), ("unbraced", "")]);
    for (k, label, fm) in [
        ("electrical_energy", "electrical energy (J)", Fmt::Fix(3)),
        ("copper_loss", "copper loss (J)", Fmt::Fix(3)),
        ("hand_error_3d_max", "largest 3D hand error (m)", Fmt::Sci(2)),
        ("tracking_rms", "tracking rms, in-plane (m)", Fmt::Sci(2)),
        ("balance_residual", "energy balance residual (J)", Fmt::Sci(1)),
        ("contact_fn_mean", "mean normal force (N)", Fmt::Fix(2)),
    ] {
        t.row(vec![Cell::text(label), Cell::num(num(&b[k]), fm), Cell::num(num(&u[k]), fm)]);
    }
    s.table(t);
    let mut items = vec![format!(
        "Bracing saves {:.3} J of {:.3} J ({:.1} %) over {} s.",
        num(&fd["saved_energy"]).unwrap_or(f64::NAN),
        num(&u["electrical_energy"]).unwrap_or(f64::NAN),
        num(&fd["saved_percent"]).unwrap_or(f64::NAN),
        sb.file.duration
    )];
    if let Some(p) = fd["best_map_point"].as_object() {
        items.push(format!(
            "Best map point: brace.at = [{:.4}, {:.4}] m, {:.4} J, largest 3D pen error {:.2e} m.",
            p["u"].as_f64().unwrap_or(f64::NAN),
            p["v"].as_f64().unwrap_or(f64::NAN),
            p["electrical_energy"].as_f64().unwrap_or(f64::NAN),
            p["hand_error_3d_max"].as_f64().unwrap_or(f64::NAN)
        ));
    }
    match fd["optimum"].as_object() {
        Some(o) if o.contains_key("error") => items.push(format!("The optimiser failed: {}", o["error"])),
        Some(o) => items.push(format!(
            "Optimum of {} over the map's box: brace.at = [{:.5}, {:.5}] m, {:.4} J ({} runs, {}); tracking ex/ey max {:.2e} / {:.2e} m there.",
            o["objective"].as_str().unwrap_or(""),
            o["u"].as_f64().unwrap_or(f64::NAN),
            o["v"].as_f64().unwrap_or(f64::NAN),
            o["electrical_energy"].as_f64().unwrap_or(f64::NAN),
            o["evaluations"],
            o["method"].as_str().unwrap_or(""),
            o["tracking_ex_max"].as_f64().unwrap_or(f64::NAN),
            o["tracking_ey_max"].as_f64().unwrap_or(f64::NAN)
        )),
        None => {}
    }
    let nf = fd["map"]["failed"].as_array().map(|a| a.len()).unwrap_or(0);
    if nf > 0 {
        items.push(format!("{nf} map points could not be run (grey cells); first: {}", fd["map"]["failed"][0]));
    }
    s.list(items);
    let mut v = Section::new("figures", "Figures");
    v.figure("top", "Top view (x, y) of the hand: the target path dashed, the braced and unbraced runs (they overlay when both track).");
    v.figure("side", "Side view (x, z): the pen lifts between strokes; a sag of the unbraced forearm would show here as a lower z.");
    v.figure("errors", "The hand's distance in 3D from its target over time.");
    v.figure("currents", "Motor currents, braced (top) and unbraced: braced, the table carries the forearm and the shoulder and elbow carry nothing.");
    v.figure("contact", "Normal force at the braced point and its friction cone usage |f_t| / (mu f_n) (1 = slipping).");
    v.figure("energy-per-joint", "Electrical energy per joint, braced against unbraced.");
    v.figure("map-energy", "Electrical energy of the braced run over the braced point's place brace.at = [u, v] on the table (grey: not reachable).");
    v.figure("map-error", "Largest 3D pen error over the same map.");
    Doc {
        title: "brace study: bracing a spatial arm".into(),
        intro: vec![format!(
            "Braced scenario `{}`, unbraced twin `{}`; map of brace.at over u in {:?}, v in {:?} m, {} points per axis.",
            f.braced, f.unbraced, f.map.u, f.map.v, f.map.points
        )],
        sections: vec![s, v],
    }
}
