//! A run's files: timeseries.csv, summary.json and its figures, each written atomically.

use crate::error::{Result, io};
use brace::study::RunOutput;
use std::path::Path;

/// Write to a temporary file beside `path`, then rename: a killed run leaves the old file or
/// the new one, never half of one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(io("writing", &tmp))?;
    std::fs::rename(&tmp, path).map_err(io("renaming", &tmp))
}

/// Create `dir` and its parents.
pub fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(io("creating", dir))
}

/// Write summary.json alone (atomically).
pub fn write_summary(dir: &Path, out: &RunOutput) -> Result<()> {
    create_dir(dir)?;
    write_atomic(&dir.join("summary.json"), serde_json::to_string_pretty(&out.summary)?.as_bytes())
}

/// Write timeseries.csv and summary.json (each atomically), and the plots.
pub fn write_run(dir: &Path, out: &RunOutput, plots: bool) -> Result<()> {
    create_dir(dir)?;
    let rec = &out.recorder;
    let mut csv = String::with_capacity(rec.data.len() * 12);
    csv.push_str(&rec.columns.join(","));
    csv.push('\n');
    let w = rec.columns.len();
    for row in rec.data.chunks(w) {
        let line: Vec<String> = row.iter().map(|x| format!("{x}")).collect();
        csv.push_str(&line.join(","));
        csv.push('\n');
    }
    write_atomic(&dir.join("timeseries.csv"), csv.as_bytes())?;
    write_summary(dir, out)?;
    if plots {
        crate::figures::run_figures(dir, out)?;
    }
    Ok(())
}
