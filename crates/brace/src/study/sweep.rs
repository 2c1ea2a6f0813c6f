//! Parameter sweeps: the Cartesian product of dotted-key value lists, every point checked before
//! any simulation runs, run in parallel, each finished point written atomically so a killed sweep
//! resumes where it stopped.

use super::run::{run, Summary};
use super::scenario::Scenario;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One swept key and its values (kept as text, written into the scenario as TOML values).
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub key: String,
    pub values: Vec<String>,
    /// Numeric values, when every value is a number (sorting, plotting, CSV).
    pub numbers: Option<Vec<f64>>,
}

/// Most points on one `a..b:n` axis (its values are formed as text before anything runs).
pub const MAX_AXIS_POINTS: usize = 10_000_000;

/// Parse `KEY=VALUES`: `a..b:n` (n points from a to b inclusive), `a,b,c`, or one value.
pub fn parse_axis(spec: &str) -> Result<Axis, String> {
    let (key, vals) = spec.split_once('=').ok_or_else(|| format!("`{spec}`: write KEY=VALUES, e.g. brace.x=0.45..0.90:46"))?;
    let key = key.trim().to_string();
    if key.is_empty() || key.split('.').any(|p| p.is_empty()) {
        return Err(format!("`{spec}`: `{key}` is not a dotted key (like brace.x or path.radius)"));
    }
    let vals = vals.trim();
    if vals.is_empty() {
        return Err(format!("`{spec}`: no values after `=`"));
    }
    let values: Vec<String> = if let Some((range, count)) = vals.split_once(':').filter(|(r, _)| r.contains("..")) {
        let (a, b) = range.split_once("..").unwrap();
        let a = crate::units::parse_scalar(a).map_err(|e| format!("`{spec}`: start of the range: {e}"))?;
        let b = crate::units::parse_scalar(b).map_err(|e| format!("`{spec}`: end of the range: {e}"))?;
        let n: usize = count.trim().parse().map_err(|_| format!("`{spec}`: `{count}` must be the number of points"))?;
        if n == 0 {
            return Err(format!("`{spec}`: an empty range (0 points)"));
        }
        if n > MAX_AXIS_POINTS {
            return Err(format!("`{spec}`: {n} points on one axis exceed the bound of {MAX_AXIS_POINTS}"));
        }
        if n == 1 {
            if a != b {
                return Err(format!("`{spec}`: one point cannot span {a}..{b}; give at least 2 points"));
            }
            vec![fmt_num(a)]
        } else {
            if !(b > a) {
                return Err(format!("`{spec}`: empty range {a}..{b}: the end must exceed the start"));
            }
            (0..n).map(|k| fmt_num(a + (b - a) * k as f64 / (n - 1) as f64)).collect()
        }
    } else if vals.contains("..") {
        return Err(format!("`{spec}`: a range needs a point count, e.g. {vals}:11"));
    } else {
        let v: Vec<String> = vals.split(',').map(|v| v.trim().to_string()).collect();
        if let Some(k) = v.iter().position(String::is_empty) {
            return Err(format!("`{spec}`: value {} of {} is empty (two commas in a row, or a comma at an end)", k + 1, v.len()));
        }
        v
    };
    if values.is_empty() {
        return Err(format!("`{spec}`: no values"));
    }
    let numbers: Option<Vec<f64>> = values.iter().map(|v| crate::units::parse_scalar(v).ok()).collect();
    let mut axis = Axis { key, values, numbers };
    // Sorted by value so rows come in a fixed order whatever order they were written in.
    if let Some(nums) = &axis.numbers {
        let mut idx: Vec<usize> = (0..nums.len()).collect();
        idx.sort_by(|&i, &j| nums[i].total_cmp(&nums[j]));
        axis.values = idx.iter().map(|&i| axis.values[i].clone()).collect();
        axis.numbers = Some(idx.iter().map(|&i| nums[i]).collect());
    } else {
        axis.values.sort();
    }
    Ok(axis)
}

fn fmt_num(x: f64) -> String {
    // Shortest text that reads back to the same f64.
    let s = format!("{x:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") { s } else { format!("{s}.0") }
}

/// One point of the sweep: its index in the fixed order and the overrides that make it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub index: usize,
    pub params: Vec<(String, String)>,
}

/// The Cartesian product of the axes, in lexicographic order of the axes as given.
pub fn points(axes: &[Axis]) -> Vec<Point> {
    let total: usize = axes.iter().map(|a| a.values.len()).product();
    (0..total)
        .map(|index| {
            let mut rem = index;
            let mut params = vec![(String::new(), String::new()); axes.len()];
            for (k, a) in axes.iter().enumerate().rev() {
                let m = a.values.len();
                params[k] = (a.key.clone(), a.values[rem % m].clone());
                rem /= m;
            }
            Point { index, params }
        })
        .collect()
}

/// A finished point: its parameters and the summary metrics.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Row {
    pub index: usize,
    pub params: Vec<(String, String)>,
    /// Flat metric name -> value.
    pub metrics: Vec<(String, f64)>,
    /// Process that computed it (resumption never recomputes a point).
    pub pid: u32,
}

impl Row {
    /// A metric by its flat name (NaN when the run has no such figure, e.g. no contact).
    pub fn metric(&self, name: &str) -> f64 {
        self.metrics.iter().find(|m| m.0 == name).map_or(f64::NAN, |m| m.1)
    }
}

/// The metrics of a sweep row, flat.
pub fn flat_metrics(s: &Summary) -> Vec<(String, f64)> {
    let mut v = vec![
        ("tracking.ex.mean".into(), s.tracking.ex.mean),
        ("tracking.ex.rms".into(), s.tracking.ex.rms),
        ("tracking.ex.max".into(), s.tracking.ex.max),
        ("tracking.ey.mean".into(), s.tracking.ey.mean),
        ("tracking.ey.rms".into(), s.tracking.ey.rms),
        ("tracking.ey.max".into(), s.tracking.ey.max),
        ("tracking.rms".into(), s.tracking.rms()),
        ("energy.work_sum".into(), s.energy.work_sum),
        ("energy.electrical_sum".into(), s.energy.electrical_sum),
        ("energy.efficiency".into(), s.energy.efficiency),
        ("energy.copper_loss".into(), s.energy.copper_loss),
        ("energy.friction_loss".into(), s.energy.friction_loss),
        ("energy.balance_residual".into(), s.energy.balance_residual),
    ];
    if let Some(c) = &s.contact {
        v.push(("contact.fn_min".into(), c.fn_min));
        v.push(("contact.fn_mean".into(), c.fn_mean));
        v.push(("contact.fn_max".into(), c.fn_max));
        v.push(("contact.pulling_time".into(), c.pulling_time));
        v.push(("contact.slip_distance".into(), c.slip_distance));
    }
    if let Some(c) = &s.constraint {
        v.push(("constraint.max_drift".into(), c.max_drift));
    }
    v.push(("ik.clamped_time".into(), s.ik.clamped_time));
    v
}

/// Check every point before any simulation: unknown keys, wrong types, poses out of reach.
pub fn check_points(scenario: &Path, base: &[(String, String)], pts: &[Point]) -> Result<Vec<Scenario>, String> {
    pts.par_iter()
        .map(|p| {
            let mut ov = base.to_vec();
            ov.extend(p.params.iter().cloned());
            Scenario::load(scenario, &ov).map_err(|e| {
                let at: Vec<String> = p.params.iter().map(|(k, v)| format!("{k}={v}")).collect();
                format!("at {}: {e}", at.join(" "))
            })
        })
        .collect()
}

/// Where a sweep keeps its finished points.
pub fn point_path(dir: &Path, index: usize) -> PathBuf {
    dir.join("points").join(format!("{index:06}.json"))
}

/// Run the points not yet in `dir/points` (all when `dir` is None), in parallel, calling
/// `on_done` after each. Returns every row, in order.
pub fn run_sweep(
    scenarios: &[Scenario],
    pts: &[Point],
    dir: Option<&Path>,
    on_done: &(dyn Fn(&Row) + Sync),
) -> Result<Vec<Row>, String> {
    if let Some(d) = dir {
        std::fs::create_dir_all(d.join("points")).map_err(|e| format!("creating {}: {e}", d.display()))?;
    }
    let pid = std::process::id();
    let results: Vec<Result<Row, String>> = pts
        .par_iter()
        .zip(scenarios.par_iter())
        .map(|(p, s)| {
            if let Some(d) = dir {
                if let Some(row) = read_row(&point_path(d, p.index)).filter(|r| r.params == p.params) {
                    return Ok(row);
                }
            }
            let out = run(s).map_err(|e| format!("point {} ({:?}): {e}", p.index, p.params))?;
            let row = Row { index: p.index, params: p.params.clone(), metrics: flat_metrics(&out.summary), pid };
            if let Some(d) = dir {
                let text = serde_json::to_string(&row).map_err(|e| e.to_string())?;
                write_atomic(&point_path(d, p.index), text.as_bytes())?;
            }
            on_done(&row);
            Ok(row)
        })
        .collect();
    results.into_iter().collect()
}

/// A finished point's row, if its file is complete.
pub fn read_row(path: &Path) -> Option<Row> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

/// Write via a temporary file and a rename: readers see the old file or the whole new one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|e| format!("writing {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("renaming {}: {e}", tmp.display()))
}

/// `sweep.csv`: one row per point, parameters then metrics.
pub fn to_csv(axes: &[Axis], rows: &[Row]) -> String {
    let mut out = String::new();
    let metric_names: Vec<String> = rows.iter().max_by_key(|r| r.metrics.len()).map(|r| r.metrics.iter().map(|m| m.0.clone()).collect()).unwrap_or_default();
    let header: Vec<String> = axes.iter().map(|a| a.key.clone()).chain(metric_names.iter().cloned()).collect();
    out.push_str(&header.join(","));
    out.push('\n');
    for r in rows {
        let mut cells: Vec<String> = r.params.iter().map(|(_, v)| csv_cell(v)).collect();
        for m in &metric_names {
            cells.push(r.metrics.iter().find(|x| &x.0 == m).map(|x| format!("{:?}", x.1)).unwrap_or_default());
        }
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

fn csv_cell(v: &str) -> String {
    if v.contains(',') || v.contains('"') { format!("\"{}\"", v.replace('"', "\"\"")) } else { v.to_string() }
}

/// `sweep.json`: `{"axes": [...], "rows": [{params..., metrics...}]}`.
pub fn to_json(axes: &[Axis], rows: &[Row]) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = rows
        .iter()
        .map(|r| {
            let mut m = serde_json::Map::new();
            for (k, v) in &r.params {
                let val = crate::units::parse_scalar(v).map(serde_json::Value::from).unwrap_or_else(|_| v.clone().into());
                m.insert(k.clone(), val);
            }
            for (k, v) in &r.metrics {
                m.insert(k.clone(), serde_json::Value::from(*v));
            }
            serde_json::Value::Object(m)
        })
        .collect();
    serde_json::json!({
        "axes": axes.iter().map(|a| serde_json::json!({"key": a.key, "values": a.values})).collect::<Vec<_>>(),
        "rows": rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse_ranges_lists_and_sort() {
        let a = parse_axis("brace.x=0.45..0.90:46").unwrap();
        assert_eq!(a.values.len(), 46);
        let n = a.numbers.unwrap();
        assert_eq!(n[0], 0.45);
        assert!((n[45] - 0.9).abs() < 1e-15);
        let b = parse_axis("path.radius=0.3,0.2,0.25").unwrap();
        assert_eq!(b.values, vec!["0.2", "0.25", "0.3"]);
        let c = parse_axis("controller.reading=nominal,measured").unwrap();
        assert!(c.numbers.is_none());
        for bad in ["brace.x", "brace.x=", "=1", "brace.x=1..0:5", "brace.x=0..1:0", "brace.x=0..1", "a..b=1", "brace.x=0..q:3"] {
            assert!(parse_axis(bad).is_err(), "{bad} should be rejected");
        }
    }

    #[test]
    fn points_are_the_cartesian_product_in_fixed_order() {
        let a = parse_axis("a=1,2").unwrap();
        let b = parse_axis("b=x,y,z").unwrap();
        let p = points(&[a, b]);
        assert_eq!(p.len(), 6);
        assert_eq!(p[0].params, vec![("a".into(), "1".into()), ("b".into(), "x".into())]);
        assert_eq!(p[5].params, vec![("a".into(), "2".into()), ("b".into(), "z".into())]);
        assert!(p.iter().enumerate().all(|(i, q)| q.index == i));
    }
}
