//! `brace run` writes only where it is told: `--json` alone writes nothing, a folder holding an
//! earlier run has exactly that run's files replaced, and the shortest accepted run has metrics.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn scratch(test: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("run_out").join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn brace(cwd: &Path, args: &[&str]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_brace")).args(args).current_dir(cwd).output().unwrap();
    assert!(out.status.success(), "brace {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    out
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    v.sort();
    v
}

fn scenario() -> String {
    repo().join("scenarios/paper/sec4.1-braced.toml").display().to_string()
}

#[test]
fn json_without_out_writes_no_file() {
    let cwd = scratch("json");
    let out = brace(&cwd, &["run", &scenario(), "--json", "--set", "duration=0.05"]);
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["name"], "sec4.1-braced");
    assert!(listing(&cwd).is_empty(), "wrote {:?}", listing(&cwd));
}

#[test]
fn the_shortest_accepted_run_has_two_rows_and_an_efficiency() {
    // duration * output_rate = 1: t = 0 and t = 0.01 s; one row less is refused (docs/errors.md).
    let cwd = scratch("shortest");
    let out = brace(&cwd, &["run", &scenario(), "--json", "--set", "duration=0.01"]);
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let eta = summary["energy"]["efficiency"].as_f64().expect("efficiency is a number");
    assert!(eta.is_finite(), "{eta}");
    let refused = Command::new(env!("CARGO_BIN_EXE_brace")).args(["run", &scenario(), "--json", "--set", "duration=0.0099"]).current_dir(&cwd).output().unwrap();
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("records one row"));
}

#[test]
fn a_second_run_into_a_folder_replaces_the_first_runs_files_only() {
    let base = scratch("rerun");
    let dir = base.join("d");
    let d = dir.display().to_string();
    brace(&base, &["run", &scenario(), "--out", &d, "--set", "duration=0.05"]);
    let first = listing(&dir);
    assert!(first.iter().any(|f| f.ends_with(".png")), "plots: {first:?}");
    let manifest = std::fs::read_to_string(dir.join(".brace-run")).unwrap();
    let mut listed: Vec<&str> = manifest.lines().collect();
    listed.sort();
    let written: Vec<&str> = first.iter().map(String::as_str).filter(|f| *f != ".brace-run").collect();
    assert_eq!(listed, written, "the manifest lists every file the run wrote");

    // A file of the user's, and a tampered manifest line pointing outside the folder.
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    std::fs::write(base.join("victim.txt"), "outside").unwrap();
    std::fs::write(dir.join(".brace-run"), format!("{manifest}../victim.txt\n")).unwrap();
    brace(&base, &["run", &scenario(), "--out", &d, "--no-plots", "--set", "duration=0.05"]);
    let second = listing(&dir);
    assert_eq!(second, [".brace-run", "notes.txt", "summary.json", "timeseries.csv"], "stale plots removed, the user's file kept");
    assert!(base.join("victim.txt").exists(), "nothing outside the folder is removed");
    assert_eq!(std::fs::read_to_string(dir.join(".brace-run")).unwrap(), "summary.json\ntimeseries.csv\n");
}

#[test]
fn optimize_json_without_out_writes_no_file() {
    let cwd = scratch("optimize-json");
    let s = repo().join("scenarios/paper/sec4.3-middle-r0.25.toml").display().to_string();
    let out = brace(&cwd, &["optimize", &s, "--vary", "brace.x=0.55..0.65", "--grid", "3", "--tol", "0.1", "--with", "duration=0.5", "--json"]);
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(j["optimum"]["brace.x"].as_f64().is_some());
    assert!(listing(&cwd).is_empty(), "wrote {:?}", listing(&cwd));
}
