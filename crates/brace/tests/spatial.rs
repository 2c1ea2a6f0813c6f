//! Spatial arms (issue 12): the redundant IK near a singular pose, in whole runs.

mod common;

use brace::sim::SimError;
use brace::study::{run, Scenario};
use common::repo_path;

fn load(file: &str, overrides: &[(&str, &str)]) -> Scenario {
    let o: Vec<(String, String)> = overrides.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    Scenario::load(&repo_path(file), &o).unwrap_or_else(|e| panic!("{e}"))
}

/// Issue 12's failure: arm7, a point of link 4 braced on a plane, the hand on a 2 cm circle that
/// joints 5-7 follow only through a nearly singular pose. Before the redundant IK the damped
/// least squares of joints 5-7 drove joint 5 to hundreds of volts and the run crawled without
/// end; now it finishes in bounded work, within the motors' 48 V, with bounded desired rates.
#[test]
fn arm7_near_a_singular_pose_finishes_within_its_voltage_limits() {
    let s = load("scenarios/spatial/arm7-singular-circle.toml", &[]);
    assert!(s.ik.redundant().is_some(), "joints 5-7 of arm7 are solved by the redundant IK");
    let out = run(&s).unwrap_or_else(|e| panic!("{e}"));
    let sum = &out.summary;
    let limit = s.model.motors.iter().map(|m| m.unwrap().voltage_limit.unwrap()).fold(f64::INFINITY, f64::min);
    let peak = sum.motors.peak_voltage.iter().copied().fold(0.0, f64::max);
    eprintln!("peak voltage {peak:.2} V (limit {limit}), steps {} rejected {}, tracking max {:.4} / {:.4} m, ik shortfall {:.2e}",
        sum.integrator.steps, sum.integrator.rejected, sum.tracking.ex.max, sum.tracking.ey.max, sum.ik.max_shortfall);
    assert!(peak <= limit, "peak voltage {peak} V above the {limit} V limit");
    // Bounded work: 2 s of simulated time in a few thousand steps, few rejected (the crawl of
    // issue 12 took 24k steps for 5 ms).
    assert!(sum.integrator.steps < 20_000 && sum.integrator.rejected < sum.integrator.steps / 10, "{:?}", sum.integrator);
    // The desired joint rates stayed bounded: the IK never asked for a jump.
    let w = out.recorder.columns.len();
    let t_col = out.recorder.column_index("t").unwrap();
    let q5 = out.recorder.column_index("q5").unwrap();
    let rows = out.recorder.len();
    assert!((out.recorder.data[(rows - 1) * w + t_col] - s.file.duration).abs() < 1e-9, "the run reaches its end");
    for r in 1..rows {
        let dq = (out.recorder.data[r * w + q5] - out.recorder.data[(r - 1) * w + q5]).abs();
        assert!(dq < 0.05, "q5 jumps by {dq} rad in one 5 ms sample at row {r}");
    }
    // The hand follows the 2 cm circle to within its damping: millimetres, not centimetres.
    assert!(sum.tracking.ex.max < 0.01 && sum.tracking.ey.max < 0.01, "{:?}", sum.tracking);
}

/// When the hand truly cannot follow (here: a circle 10 cm out of the free joints' reach), the
/// run stops with the reason and the time, instead of crawling or clamping with a voltage jump.
#[test]
fn arm7_target_out_of_reach_stops_with_the_reason_and_the_time() {
    let s = load("scenarios/spatial/arm7-singular-circle.toml", &[("path.radius", "0.3"), ("reach_margin", "1.0")]);
    match run(&s) {
        Err(e @ SimError::IkStop { .. }) => {
            let SimError::IkStop { t, shortfall, .. } = e else { unreachable!() };
            assert!(t > 0.0 && t < s.file.duration, "t = {t}");
            assert!(shortfall > brace::study::scenario::DEFAULT_IK_STOP, "{shortfall}");
            let msg = e.to_string();
            assert!(msg.contains("cannot follow the path") && msg.contains("controller.ik_stop"), "{msg}");
        }
        Err(e) => panic!("expected the IK stop, got {e}"),
        Ok(out) => panic!("expected the IK stop, the run finished: {:?}", out.summary.ik),
    }
    // With the stop distance raised the same run goes on, the shortfall reported.
    let s = load("scenarios/spatial/arm7-singular-circle.toml", &[("path.radius", "0.3"), ("reach_margin", "1.0"), ("controller.ik_stop", "10"), ("duration", "0.3")]);
    let out = run(&s).unwrap_or_else(|e| panic!("{e}"));
    assert!(out.summary.ik.max_shortfall > 0.05 && out.summary.ik.clamped_time > 0.0, "{:?}", out.summary.ik);
}
