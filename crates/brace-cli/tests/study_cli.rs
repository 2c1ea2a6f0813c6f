//! `brace study FILE` (issue 12): a small study (2 x 2 map, 0.3 s runs) whose findings equal
//! separate `brace run`s of the same scenarios and points, with its report and figures written.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn brace(args: &[&str]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_brace")).args(args).output().unwrap();
    assert!(out.status.success(), "brace {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    out
}

/// `brace run --json` of a scenario with overrides: its summary.
fn run_json(file: &Path, sets: &[String]) -> serde_json::Value {
    let mut args = vec!["run".to_string(), file.display().to_string(), "--json".to_string()];
    for s in sets {
        args.push("--set".into());
        args.push(s.clone());
    }
    let a: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    serde_json::from_slice(&brace(&a).stdout).unwrap()
}

#[test]
fn a_small_study_equals_separate_runs_and_writes_its_report() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("study_cli");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let spatial = repo().join("scenarios/spatial");
    let (braced, unbraced) = (spatial.join("ur5-writing-braced-at.toml"), spatial.join("ur5-writing-unbraced.toml"));
    let study = dir.join("study.toml");
    std::fs::write(
        &study,
        format!(
            "braced = {:?}\nunbraced = {:?}\nduration = 0.3\n[map]\nu = [-0.468, -0.46]\nv = [-0.03, -0.023]\npoints = 2\n[optimize]\ngrid = 4\ntol = 1e-3\n",
            braced.display().to_string(),
            unbraced.display().to_string()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    brace(&["study", study.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let f: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("findings.json")).unwrap()).unwrap();

    // The braced and unbraced figures are those of `brace run` of the same files, to the bit.
    let d = vec!["duration=0.3".to_string()];
    let (sb, su) = (run_json(&braced, &d), run_json(&unbraced, &d));
    assert_eq!(f["braced"]["electrical_energy"], sb["energy"]["electrical_sum"]);
    assert_eq!(f["braced"]["electrical_per_joint"], sb["energy"]["electrical"]);
    assert_eq!(f["braced"]["tracking_ex_max"], sb["tracking"]["ex"]["max"]);
    assert_eq!(f["braced"]["contact_fn_mean"], sb["contact"]["fn_mean"]);
    assert_eq!(f["unbraced"]["electrical_energy"], su["energy"]["electrical_sum"]);
    assert_eq!(f["unbraced"]["copper_loss"], su["energy"]["copper_loss"]);
    let (eb, eu) = (sb["energy"]["electrical_sum"].as_f64().unwrap(), su["energy"]["electrical_sum"].as_f64().unwrap());
    assert_eq!(f["saved_energy"].as_f64().unwrap(), eu - eb);
    assert!(eu - eb > 0.5, "holding the forearm up for 0.3 s costs energy: {eu} vs {eb}");

    // Every map point is the run of `brace.at.0=u`, `brace.at.1=v`.
    let m = &f["map"];
    let (us, vs) = (m["u"].as_array().unwrap(), m["v"].as_array().unwrap());
    assert_eq!((us.len(), vs.len()), (2, 2));
    assert!(m["failed"].as_array().unwrap().is_empty(), "{}", m["failed"]);
    let mut energies = vec![];
    for (j, v) in vs.iter().enumerate() {
        for (i, u) in us.iter().enumerate() {
            let sets = vec![d[0].clone(), format!("brace.at.0={:?}", u.as_f64().unwrap()), format!("brace.at.1={:?}", v.as_f64().unwrap())];
            let s = run_json(&braced, &sets);
            assert_eq!(m["electrical_energy"][j][i], s["energy"]["electrical_sum"], "map point ({i}, {j})");
            assert_eq!(m["efficiency"][j][i], s["energy"]["efficiency"], "map point ({i}, {j})");
            energies.push(s["energy"]["electrical_sum"].as_f64().unwrap());
        }
    }
    // The places differ, and so do the energies; the best map point is the least of them.
    assert!(energies.iter().any(|e| *e != energies[0]), "{energies:?}");
    let least = energies.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(f["best_map_point"]["electrical_energy"].as_f64().unwrap(), least);

    // The optimum lies in the box and is the run at its own place.
    let o = &f["optimum"];
    assert!(o.get("error").is_none(), "{o}");
    let (ou, ov) = (o["u"].as_f64().unwrap(), o["v"].as_f64().unwrap());
    assert!((-0.468..=-0.46).contains(&ou) && (-0.03..=-0.023).contains(&ov), "{o}");
    let s = run_json(&braced, &[d[0].clone(), format!("brace.at.0={ou:?}"), format!("brace.at.1={ov:?}")]);
    assert_eq!(o["electrical_energy"], s["energy"]["electrical_sum"]);
    assert!(o["value"].as_f64().unwrap() <= least + 1e-3 * least.abs().max(1e-3), "the optimum {o} above the map's least {least}");

    // The report and its figures.
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("Bracing saves") && md.contains("Optimum of electrical_energy"), "{md}");
    assert!(std::fs::read_to_string(out.join("index.html")).unwrap().contains("<img"));
    for stem in ["top", "side", "errors", "currents", "contact", "energy-per-joint", "map-energy", "map-error"] {
        for ext in ["png", "svg"] {
            let p = out.join("figures").join(format!("{stem}.{ext}"));
            assert!(std::fs::metadata(&p).map(|m| m.len() > 1000).unwrap_or(false), "{} missing or empty", p.display());
        }
    }
}
