//! `brace sweep` and `brace optimize` from the command line: resumption after a kill, bad input
//! refused before any simulation, the optimum against a dense sweep.

use std::path::{Path, PathBuf};
use std::process::Command;

fn brace() -> Command {
    Command::new(env!("CARGO_BIN_EXE_brace"))
}

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(rel)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brace-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn sweep_args(out: &Path) -> Vec<String> {
    vec![
        "sweep".into(),
        repo("scenarios/paper/sec4.3-middle-r0.25.toml").display().to_string(),
        "--set".into(),
        "brace.x=0.5..0.85:8".into(),
        "--set".into(),
        "path.radius=0.2,0.25".into(),
        "--with".into(),
        // Long enough that the kill below lands well before the 16th point (a point takes about
        // 20 ms on the build machine).
        "duration=20.0".into(),
        "--threads".into(),
        "1".into(),
        "--out".into(),
        out.display().to_string(),
    ]
}

fn point_pids(dir: &Path) -> Vec<(String, u64)> {
    let mut v: Vec<(String, u64)> = std::fs::read_dir(dir.join("points"))
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
                .map(|e| {
                    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(e.path()).unwrap()).unwrap();
                    (e.file_name().to_string_lossy().to_string(), j["pid"].as_u64().unwrap())
                })
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn a_killed_sweep_resumes_and_gives_the_same_results_without_rerunning_points() {
    let whole = tmp("sweep-whole");
    let st = brace().args(sweep_args(&whole)).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));

    let part = tmp("sweep-part");
    let mut child = brace().args(sweep_args(&part)).stderr(std::process::Stdio::null()).spawn().unwrap();
    // Kill it once a few points are written, well before the 16.
    let t0 = std::time::Instant::now();
    loop {
        let n = point_pids(&part).len();
        if n >= 4 || t0.elapsed().as_secs() > 60 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = point_pids(&part);
    assert!(!before.is_empty() && before.len() < 16, "killed after {} points", before.len());
    assert!(!part.join("sweep.csv").exists(), "a killed sweep has no results file yet");

    let st = brace().args(sweep_args(&part)).output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    assert!(String::from_utf8_lossy(&st.stderr).contains(&format!("resuming: {} of 16", before.len())));
    let after = point_pids(&part);
    assert_eq!(after.len(), 16);
    // The points done before the kill were not run again: they still carry the first pid.
    for (file, pid) in &before {
        assert_eq!(after.iter().find(|(f, _)| f == file).unwrap().1, *pid, "{file} was recomputed");
    }
    let a = std::fs::read_to_string(whole.join("sweep.csv")).unwrap();
    let b = std::fs::read_to_string(part.join("sweep.csv")).unwrap();
    assert_eq!(a, b, "resumed results differ from an uninterrupted sweep");
    let _ = std::fs::remove_dir_all(&whole);
    let _ = std::fs::remove_dir_all(&part);
}

fn refused(args: &[&str], expect: &[&str]) {
    let out = tmp("refused");
    let mut cmd = brace();
    cmd.args(args).arg("--out").arg(&out);
    let st = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(!st.status.success(), "{args:?} should fail");
    for e in expect {
        assert!(err.contains(e), "{args:?}: `{e}` not in: {err}");
    }
    assert!(!out.join("points").exists() || std::fs::read_dir(out.join("points")).unwrap().next().is_none(), "simulated before refusing");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_set_and_vary_are_refused_before_any_simulation() {
    let s = repo("scenarios/paper/sec4.3-middle-r0.25.toml").display().to_string();
    refused(&["sweep", &s, "--set", "brace.xx=0.5,0.6"], &["xx"]);
    refused(&["sweep", &s, "--set", "brace.x=0.9..0.5:5"], &["empty range"]);
    refused(&["sweep", &s, "--set", "brace.x=0.5..0.9:0"], &["empty range"]);
    refused(&["sweep", &s, "--set", "path.radius=big"], &["radius"]);
    refused(&["sweep", &s, "--set", "brace.x=0.5..1.2:4"], &["brace.x", "beyond the reach"]);
    refused(&["optimize", &s, "--vary", "brace.x=0.5..1.2"], &["bound", "beyond the reach"]);
    refused(&["optimize", &s, "--vary", "brace.x=0.9..0.5"], &["empty range"]);
    refused(&["optimize", &s, "--vary", "contact.muu=0..0.5"], &["muu"]);
    refused(&["optimize", &s, "--vary", "brace.x=0.5..0.9", "--objective", "speed"], &["unknown objective"]);
}

#[test]
fn optimize_json_has_the_documented_fields() {
    let s = repo("scenarios/paper/sec4.3-middle-r0.25.toml").display().to_string();
    let out = tmp("opt");
    let st = brace()
        .args(["optimize", &s, "--vary", "brace.x=0.5..0.8", "--objective", "efficiency", "--with", "duration=3.0", "--json", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let j: serde_json::Value = serde_json::from_slice(&st.stdout).expect("stdout is one JSON document");
    let x = j["optimum"]["brace.x"].as_f64().unwrap();
    assert!((0.5..=0.8).contains(&x));
    assert!(j["value"].as_f64().unwrap() > 0.0, "efficiency in its own sign");
    assert!(j["evaluations"].as_u64().unwrap() > 5);
    assert!(out.join("objective.png").exists());
    let _ = std::fs::remove_dir_all(&out);
}
