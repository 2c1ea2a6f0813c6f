//! Typed errors and the scenario parsed once (issue 15): every error knows its kind by its type,
//! a cause stays reachable as `source()`, and a scenario document with overrides applied as
//! values resolves to the very scenario its text overrides give.

mod common;

use brace::study::scenario::{set_key, Override, ScenarioDoc, ScenarioProblem};
use brace::study::sweep::{Axis, Plan, SweepError};
use brace::study::{run, Scenario, ScenarioError};
use brace::ErrorKind;
use common::repo_path;
use proptest::prelude::*;
use std::error::Error as _;

const SCENARIO: &str = "scenarios/paper/sec4.3-middle-r0.25.toml";

fn pairs(p: &[(&str, &str)]) -> Vec<(String, String)> {
    p.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
}

#[test]
fn each_kind_of_failure_is_told_by_its_type() {
    // A file that is not there: Io, and the variant says so.
    let e = Scenario::load(&repo_path("scenarios/paper/nothing.toml"), &[]).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Io);
    assert!(matches!(e.problem, ScenarioProblem::Read(_)), "{e:?}");
    // A key that names no place in the file, and a value of the wrong type: Input.
    let e = Scenario::load(&repo_path(SCENARIO), &pairs(&[("brace..x", "0.5")])).unwrap_err();
    assert!(matches!(e.problem, ScenarioProblem::Key(_)) && e.kind() == ErrorKind::Input, "{e:?}");
    let e = Scenario::load(&repo_path(SCENARIO), &pairs(&[("contact.mu", "lots")])).unwrap_err();
    assert!(matches!(e.problem, ScenarioProblem::Value(_)) && e.kind() == ErrorKind::Input, "{e:?}");
    // A path out of reach: Input (the pose), not a numerical failure.
    let e = Scenario::load(&repo_path(SCENARIO), &pairs(&[("brace.x", "2.0")])).unwrap_err();
    assert!(matches!(e.problem, ScenarioProblem::Pose(_)), "{e:?}");
    // A simulation that blows up: Numerical.
    let s = Scenario::load(&repo_path(SCENARIO), &pairs(&[("integrator", "{method = \"rk4\", step = 0.2}")])).unwrap();
    let Err(e) = run(&s) else { panic!("a step of 0.2 s runs") };
    assert_eq!(e.kind(), ErrorKind::Numerical, "{e}");
}

#[test]
fn a_robot_that_does_not_load_is_the_source_of_the_scenario_error() {
    let e = Scenario::load(&repo_path(SCENARIO), &pairs(&[("robot", "\"no-such-robot.toml\"")])).unwrap_err();
    let ScenarioProblem::Robot(model) = &e.problem else { panic!("{e:?}") };
    assert_eq!(e.kind(), ErrorKind::Io);
    assert_eq!(model.kind(), ErrorKind::Io);
    // The chain: ScenarioError -> ScenarioProblem::Robot -> ModelError, each message holding the next.
    let problem = e.source().expect("the problem");
    let cause = problem.source().expect("the robot's error");
    assert_eq!(cause.to_string(), model.to_string());
    assert!(e.to_string().ends_with(&problem.to_string()) && problem.to_string().ends_with(&cause.to_string()), "{e}");
}

#[test]
fn a_sweep_point_keeps_its_scenario_error_and_its_kind() {
    let axis = Axis::from_sorted("brace.x", vec!["0.6".into(), "2.0".into()]);
    let plan = Plan::new(repo_path(SCENARIO), vec![], vec![axis]).unwrap();
    plan.load(0).unwrap();
    let e = plan.load(1).unwrap_err();
    let SweepError::Point { source, .. } = &e else { panic!("{e:?}") };
    assert!(matches!(source.problem, ScenarioProblem::Pose(_)), "{e:?}");
    assert_eq!(e.kind(), ErrorKind::Input);
}

#[test]
fn overrides_as_values_resolve_to_the_scenario_of_their_text() {
    let path = repo_path(SCENARIO);
    let doc = ScenarioDoc::read(&path).unwrap();
    let text = pairs(&[("brace.x", "0.62"), ("controller.reading", "nominal"), ("path.center", "[0.95, 0.5, 0.0]"), ("duration", "3")]);
    let values = [
        Override::float("brace.x", 0.62),
        Override::new("controller.reading", toml::Value::String("nominal".into())),
        Override::new("path.center", toml::Value::Array(vec![0.95.into(), 0.5.into(), 0.0.into()])),
        Override::new("duration", toml::Value::Integer(3)),
    ];
    let a = Scenario::load(&path, &text).unwrap();
    let b = doc.scenario(&values, None).unwrap();
    assert_eq!(a.q0, b.q0);
    assert_eq!((a.file.duration, a.reach_shortfall), (b.file.duration, b.reach_shortfall));
    assert_eq!(run(&a).unwrap().summary, run(&b).unwrap().summary);
    // A later override of a key wins, as with --set given twice.
    let twice = doc.scenario(&[Override::float("brace.x", 0.5), Override::float("brace.x", 0.62)], None).unwrap();
    assert_eq!(twice.q0, b.q0);
}

#[test]
fn a_plan_parses_its_scenario_once() {
    // The points of a plan come from one reading and one parse: a file changed (here removed)
    // after the first point does not change the others.
    let dir = std::env::temp_dir().join(format!("brace-parse-once-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = repo_path(SCENARIO);
    let text = std::fs::read_to_string(&src).unwrap();
    let robot_dir = src.parent().unwrap();
    // Relative paths of the copy: the robot file beside the original.
    let file = dir.join("s.toml");
    let robot_line = text.lines().find(|l| l.trim_start().starts_with("robot")).unwrap();
    let robot_rel: String = robot_line.split('"').nth(1).unwrap().to_string();
    let abs = robot_dir.join(&robot_rel).canonicalize().unwrap();
    std::fs::write(&file, text.replace(robot_line, &format!("robot = {:?}", abs.display().to_string()))).unwrap();
    let axis = Axis::from_sorted("brace.x", vec!["0.55".into(), "0.6".into(), "0.65".into()]);
    let plan = Plan::new(&file, pairs(&[("duration", "1.0")]), vec![axis]).unwrap();
    let first = plan.load(0).unwrap();
    std::fs::remove_file(&file).unwrap();
    let later = plan.load(2).unwrap();
    let direct = ScenarioDoc::parse("s.toml", &dir, &std::fs::read_to_string(&src).unwrap().replace(robot_line, &format!("robot = {:?}", abs.display().to_string())))
        .unwrap()
        .scenario(&[Override::parse("duration", "1.0"), Override::parse("brace.x", "0.65")], None)
        .unwrap();
    assert_eq!(later.q0, direct.q0);
    assert_ne!(first.q0, later.q0);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn set_key_refuses_what_is_not_a_place_in_the_file_with_the_fix() {
    let mut doc: toml::Value = toml::from_str::<toml::Table>("a = 1\n[b]\nc = [1, 2]\n").map(toml::Value::Table).unwrap();
    for (key, want) in [("a..b", "is not a dotted key"), ("b.c.5", "index 5 is beyond the 2 entries"), ("a.x", "`a` is a value, not a table"), ("b.d.0", "set the whole array")] {
        let e = set_key(&mut doc, key, "1").unwrap_err();
        assert!(matches!(e, ScenarioProblem::Key(_)) && e.to_string().contains(want), "{key}: {e}");
    }
    set_key(&mut doc, "b.c.1", "7").unwrap();
    assert_eq!(doc["b"]["c"][1].as_integer(), Some(7));
}

proptest! {
    /// The optimiser's values set directly are bit for bit the values its old `{x:?}` text parsed
    /// to, so its evaluations, trace and optimum are unchanged.
    #[test]
    fn a_float_set_directly_is_the_float_its_text_reads_as(x in proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO) {
        let direct = Override::float("brace.x", x);
        let text = Override::parse("brace.x", &format!("{x:?}"));
        let (Some(a), Some(b)) = (direct.value.as_float(), text.value.as_float()) else { panic!("{x:?}: {:?}", text.value) };
        prop_assert_eq!(a.to_bits(), b.to_bits());
    }
}

#[test]
fn scenario_errors_are_values_of_their_type() {
    // Compared and cloned as values (the sweep hands a point's error to every caller).
    let e = ScenarioError::new("x.toml", ScenarioProblem::Key("`a..b` is not a dotted key (like brace.x or path.radius)".into()));
    assert_eq!(e.clone(), e);
    assert_eq!(e.to_string(), "scenario x.toml: `a..b` is not a dotted key (like brace.x or path.radius)");
}
