//! `brace sweep SCENARIO --set KEY=VALUES ...`: the Cartesian product of the values, in parallel,
//! resumable; sweep.csv, sweep.json and plots.

use crate::plot::{heat_map, line_chart, Series, Style};
use crate::run::{overrides, write_atomic};
use anyhow::{bail, Context, Result};
use brace::study::sweep::{check_points, parse_axis, points, run_sweep, to_csv, to_json, Axis, Row};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    scenario: PathBuf,
    /// KEY=VALUES: `a..b:n` (n points), `a,b,c` or one value; repeat for a product.
    #[arg(long = "set", value_name = "KEY=VALUES", required = true)]
    set: Vec<String>,
    /// Fixed overrides applied to every point (KEY=VALUE).
    #[arg(long = "with", value_name = "KEY=VALUE")]
    with: Vec<String>,
    /// Sweep the unbraced arm (contact.enabled = false).
    #[arg(long)]
    unbraced: bool,
    /// Output directory (default out/sweep-NAME); a killed sweep resumes from it.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = crate::args::threads)]
    threads: Option<usize>,
    /// Print sweep.json on stdout.
    #[arg(long)]
    json: bool,
    /// Metrics to plot against the first parameter.
    #[arg(long = "plot", default_values_t = ["energy.efficiency".to_string(), "tracking.rms".to_string(), "energy.electrical_sum".to_string()])]
    plot: Vec<String>,
}

pub fn run(a: Args) -> Result<()> {
    let axes: Vec<Axis> = a.set.iter().map(|s| parse_axis(s).map_err(anyhow::Error::msg)).collect::<Result<_>>()?;
    let mut keys: Vec<&str> = axes.iter().map(|x| x.key.as_str()).collect();
    keys.sort();
    if keys.windows(2).any(|w| w[0] == w[1]) {
        bail!("--set names the same key twice");
    }
    let base = overrides(&a.with, a.unbraced)?;
    let pts = points(&axes);
    if let Some(t) = a.threads {
        rayon::ThreadPoolBuilder::new().num_threads(t).build_global().ok();
    }
    // Every point is checked before any simulation runs.
    let scenarios = check_points(&a.scenario, &base, &pts).map_err(anyhow::Error::msg)?;
    let name = scenarios.first().map(|s| s.name()).unwrap_or_default();
    let dir = a.out.clone().unwrap_or_else(|| PathBuf::from("out").join(format!("sweep-{name}")));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let spec = serde_json::json!({"scenario": a.scenario.display().to_string(), "set": a.set, "with": base});
    let spec_path = dir.join("sweep-spec.json");
    if let Ok(old) = std::fs::read_to_string(&spec_path) {
        let old: serde_json::Value = serde_json::from_str(&old).unwrap_or_default();
        if old != spec {
            bail!("{} holds a different sweep ({}); give another --out or remove it", dir.display(), spec_path.display());
        }
    }
    write_atomic(&spec_path, serde_json::to_string_pretty(&spec)?.as_bytes())?;
    let done = (0..pts.len()).filter(|&i| brace::study::sweep::read_row(&brace::study::sweep::point_path(&dir, i)).is_some()).count();
    let pb = ProgressBar::new(pts.len() as u64);
    pb.set_style(ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} points, {elapsed} elapsed, eta {eta}").unwrap().progress_chars("=> "));
    pb.set_message(format!("sweep {name}"));
    pb.set_position(done as u64);
    if done > 0 {
        eprintln!("resuming: {done} of {} points already done", pts.len());
    }
    let rows = run_sweep(&scenarios, &pts, Some(&dir), &|_: &Row| pb.inc(1)).map_err(anyhow::Error::msg)?;
    pb.finish_and_clear();
    write_atomic(&dir.join("sweep.csv"), to_csv(&axes, &rows).as_bytes())?;
    let json = to_json(&axes, &rows);
    write_atomic(&dir.join("sweep.json"), serde_json::to_string_pretty(&json)?.as_bytes())?;
    plots(&dir, &name, &axes, &rows, &a.plot)?;
    if a.json {
        crate::print_stdout(&serde_json::to_string_pretty(&json)?)?;
    } else {
        eprintln!("{} points: {}", rows.len(), dir.join("sweep.csv").display());
    }
    Ok(())
}

/// The paper's five bracing positions (Table 2) on the brace.x axis.
pub fn paper_positions() -> Vec<(&'static str, f64)> {
    [("Nearest", 0.15), ("Near", 0.2), ("Middle", 0.25), ("Far", 0.3), ("Farthest", 0.35)]
        .into_iter()
        .map(|(n, q1)| (n, (q1 * std::f64::consts::PI).cos()))
        .collect()
}

fn plots(dir: &Path, name: &str, axes: &[Axis], rows: &[Row], metrics: &[String]) -> Result<()> {
    let Some(x_axis) = axes.first() else { return Ok(()) };
    let Some(xs) = &x_axis.numbers else { return Ok(()) };
    let groups = axes.get(1).map_or(1, |a| a.values.len());
    let inner: usize = axes.iter().skip(1).map(|a| a.values.len()).product();
    for m in metrics {
        // One line per value of the second parameter (further parameters: their first value).
        let mut lines: Vec<(String, Vec<f64>)> = vec![];
        for g in 0..groups {
            let label = axes.get(1).map_or(m.clone(), |a| format!("{} = {}", a.key, a.values[g]));
            let stride = inner / groups.max(1);
            let ys: Vec<f64> = (0..xs.len()).map(|i| rows[i * inner + g * stride].metric(m)).collect();
            lines.push((label, ys));
        }
        let mut marks: Vec<(f64, f64)> = vec![];
        if x_axis.key == "brace.x" {
            // The paper's five positions (Table 2), marked on every curve.
            let inside: Vec<f64> = paper_positions().into_iter().map(|(_, x)| x).filter(|x| *x >= xs[0] && *x <= *xs.last().unwrap()).collect();
            for (_, ys) in &lines {
                marks.extend(inside.iter().map(|&x| (x, interp(xs, ys, x))));
            }
        }
        let (mx, my): (Vec<f64>, Vec<f64>) = marks.into_iter().unzip();
        let mut series: Vec<Series> = lines.iter().map(|(l, y)| Series::new(l, xs, y)).collect();
        if !mx.is_empty() {
            series.push(Series::new("the paper's five positions (Table 2)", &mx, &my).style(Style::Points));
        }
        let file = m.replace('.', "_");
        line_chart(&dir.join(format!("sweep-{file}")), &format!("{name}: {m} against {}", x_axis.key), &axis_label(&x_axis.key), &metric_label(m), &series)?;
        if let (Some(y_axis), 2) = (axes.get(1), axes.len()) {
            if let Some(ys) = &y_axis.numbers {
                let z: Vec<Vec<f64>> = (0..ys.len()).map(|j| (0..xs.len()).map(|i| rows[i * ys.len() + j].metric(m)).collect()).collect();
                heat_map(&dir.join(format!("heat-{file}")), &format!("{name}: {m}"), &axis_label(&x_axis.key), &axis_label(&y_axis.key), &metric_label(m), xs, ys, &z)?;
            }
        }
    }
    Ok(())
}

/// Linear interpolation of a sampled curve.
pub fn interp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let i = xs.partition_point(|&v| v < x).clamp(1, xs.len() - 1);
    let t = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
    ys[i - 1] + t * (ys[i] - ys[i - 1])
}

pub fn axis_label(key: &str) -> String {
    match key {
        "brace.x" => "bracing position x (m)".into(),
        "path.radius" => "circle radius r (m)".into(),
        "contact.mu" => "friction ratio mu".into(),
        k => k.to_string(),
    }
}

pub fn metric_label(m: &str) -> String {
    match m {
        "energy.efficiency" => "efficiency eta".into(),
        "energy.electrical_sum" => "electrical energy E_sum (J)".into(),
        "energy.work_sum" => "work W_sum (J)".into(),
        "tracking.rms" => "RMS tracking error (m)".into(),
        m if m.starts_with("tracking") => format!("{m} (m)"),
        m => m.to_string(),
    }
}
