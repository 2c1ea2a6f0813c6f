//! Contacts in 3D: a point anywhere on a spatial arm's link braced on a plane, a table top with
//! edges and a rail, a payload and a force at the hand, each against a case solved by hand or an
//! invariant (the energy balance, the constraint drift).

mod common;

use brace::algorithms::{crba, forward_kinematics, gravity_torques, point_position, ConstrainedOptions};
use brace::contact::{Contact, ContactLaw, ExternalWrench, Surface};
use brace::control::{ConstantInput, InputFn};
use brace::model::{load_robot, parse_sidecar, parse_urdf, Data};
use brace::sim::{simulate, Integrator, Recorder, SimOptions, System};
use brace::spatial::{Mat3, Vec3};
use brace::study::scenario::Scenario;
use brace::Model;
use nalgebra::DVector;

fn tight(duration: f64) -> SimOptions {
    SimOptions {
        integrator: Integrator::DormandPrince { rtol: 1e-11, atol: 1e-13, max_step: 0.005, max_steps: 400_000 },
        duration,
        output_rate: 200.0,
        projection: false,
        dynamics: ConstrainedOptions { baumgarte: 0.0, ..Default::default() },
    }
}

fn arm7() -> Model {
    load_robot(&common::repo_path("scenarios/robots/arm7.urdf")).unwrap()
}

/// arm7 at a bent pose, the point 0.1 m along link 4 a little above a horizontal plane (z up),
/// pulled onto it by a PD torque about a lower pose: a touchdown (an impact), then sliding in the
/// tangent plane and sticking, under a payload on link 7 and a force and torque at its origin.
#[test]
fn arm7_braced_on_a_plane_closes_its_energy_balance_with_friction_payload_hand_force_and_impacts() {
    let mut model = arm7();
    let hand = model.body_index("link7").unwrap();
    let forearm = model.body_index("link4").unwrap();
    let pi = Mat3::new(2e-3, 1e-4, 0.0, 1e-4, 1.5e-3, 2e-4, 0.0, 2e-4, 1e-3);
    model.add_payload(hand, 0.5, Vec3::new(0.01, 0.0, 0.05), pi);
    let n = model.nv();
    let q0 = DVector::from_vec(vec![0.3, 0.9, 0.2, 1.2, 0.1, -0.4, 0.2]);
    let point = Vec3::new(0.0, 0.0, 0.1);
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &q0);
    let r0 = point_position(&data, forearm, &point);
    println!("r0 {r0:?} hand {:?}", point_position(&data, hand, &Vec3::zeros()));
    let table = Surface::Plane { point: [0.0, 0.0, r0.z - 0.002], normal: [0.0, 0.0, 1.0] };
    let contacts = [Contact { name: "forearm".into(), body: forearm, point, surface: table, law: ContactLaw::Coulomb, mu: 0.3, slip_eps: 1e-3 }];
    let mut g0 = DVector::zeros(n);
    gravity_torques(&model, &mut data, &q0, &mut g0);
    let mut qref = q0.clone();
    qref[1] += 0.15;
    let (kp, kd) = (40.0, 4.0);
    let ctrl = InputFn(move |_t: f64, q: &DVector<f64>, qd: &DVector<f64>, u: &mut DVector<f64>| {
        for k in 0..q.len() {
            u[k] = g0[k] + kp * (qref[k] - q[k]) - kd * qd[k];
        }
    });
    let wrench = ExternalWrench { body: hand, point: Vec3::zeros(), force: Vec3::new(2.0, -1.0, -5.0), torque: Vec3::new(0.0, 0.3, -0.1) };
    let o = tight(std::env::var("DUR").map(|s| s.parse().unwrap()).unwrap_or(1.0));
    let mut sys = System::new(&model, &contacts, o.dynamics, ctrl, None).with_external(Some(wrench));
    let mut rec = Recorder::new();
    let zero = DVector::zeros(n);
    let y0 = {
        let mut y = DVector::zeros(sys.layout.len());
        y.rows_range_mut(0..n).copy_from(&q0);
        y
    };
    let e0 = sys.energies(&y0);
    let (y, stats) = simulate(&mut sys, &o, &q0, &zero, &zero, &mut rec).unwrap_or_else(|e| panic!("{e}"));
    println!("events {:?}\nsteps {} rejected {} gap {:e}", stats.events, stats.steps, stats.rejected, stats.max_gap);
    let l = sys.layout;
    let e1 = sys.energies(&y);
    let work: f64 = y.rows_range(l.work()).sum();
    let external = y[l.external_work()];
    let (joint, friction, normal) = (y[l.joint_loss()], -y[l.friction_work()], y[l.normal_work()]);
    let j = stats.jumps;
    let dk = e1.link_kinetic - e0.link_kinetic - j.impact_link - j.projection_link;
    let dp = e1.potential - e0.potential - j.projection_potential;
    let residual = work + external - (dk + dp + joint + friction - normal);
    let scale = work.abs() + external.abs() + dk.abs() + dp.abs() + joint + friction.abs() + (j.impact_link).abs();
    println!("work {work} ext {external} dk {dk} dp {dp} joint {joint} friction {friction} normal {normal} impact {} residual {residual:e} rel {:e}", j.impact_link, residual / scale);
    assert!(stats.events.iter().any(|e| e.from == "open" && e.energy_loss > 0.0), "a touchdown with an impact: {:?}", stats.events);
    assert!(j.impact_link < 0.0);
    assert!(friction > 0.0 && external.abs() > 1e-3, "friction {friction}, external {external}");
    assert!(residual.abs() <= 1e-8 * scale, "energy balance: residual {residual:e} of {scale:e}");
    assert!(stats.max_gap <= 1e-9, "drift {:e} m", stats.max_gap);
    // Friction power never positive, at every recorded row (f_t . v from the recorded state) and
    // over every interval between rows (its quadrature never rises).
    let col = |c: &str| rec.column(c).unwrap();
    let (fx, fy, fz, fw) = (col("forearm_ft_x"), col("forearm_ft_y"), col("forearm_ft_z"), col("friction_work"));
    let (qs, qds): (Vec<Vec<f64>>, Vec<Vec<f64>>) = ((1..=n).map(|k| col(&format!("q{k}"))).collect(), (1..=n).map(|k| col(&format!("qd{k}"))).collect());
    let mut worst = f64::NEG_INFINITY;
    let mut sliding = 0;
    for r in 0..rec.len() {
        let q = DVector::from_fn(n, |k, _| qs[k][r]);
        let qd = DVector::from_fn(n, |k, _| qds[k][r]);
        brace::algorithms::update_kinematics(&model, &mut data, &q, &qd);
        let v = brace::algorithms::point_velocity(&data, forearm, &point);
        let p = Vec3::new(fx[r], fy[r], fz[r]).dot(&v);
        worst = worst.max(p);
        sliding += usize::from(p < -1e-6);
        if r > 0 {
            assert!(fw[r] <= fw[r - 1] + 1e-15, "friction work rises between rows {} and {r}", r - 1);
        }
    }
    println!("largest friction power {worst:e} W, {sliding} sliding rows");
    assert!(worst <= 1e-12, "friction power {worst:e} W > 0");
    assert!(sliding > 10, "the point slides for a while ({sliding} rows)");
    assert!(stats.events.iter().filter(|e| e.to == "stick").count() >= 2 && stats.events.iter().any(|e| e.from == "stick" && e.to == "slip"));
    assert!(stats.steps + stats.rejected < 20_000, "bounded work: {} steps, {} rejected", stats.steps, stats.rejected);
}
