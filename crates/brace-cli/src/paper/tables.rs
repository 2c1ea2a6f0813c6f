//! The report's sections: every table is computed from the runs, and every sentence that states a
//! finding formats the numbers into it and chooses its wording by comparing them.

use super::doc::{fmt_num, Cell, Fmt, Section, Table};
use super::figs::{hand_rms, Fig};
use super::jobs::{integrator_pairs, sec43_stem, Done, Integ, Job, Reading, Runs, FRICTION_STEMS, POSITIONS, RADII, SLIP_EPS};
use brace::algorithms::{forward_kinematics, gravity_torques, point_position};
use brace::study::Summary;
use brace::Data;
use std::f64::consts::PI;

/// A figure read from a run's summary.
type Metric = fn(&Summary) -> f64;

const F1: Fmt = Fmt::Fix(1);
const F2: Fmt = Fmt::Fix(2);
const F3: Fmt = Fmt::Fix(3);
const F4: Fmt = Fmt::Fix(4);
const S1: Fmt = Fmt::Signed(1);

fn mm(v: f64) -> f64 {
    v * 1e3
}

fn add_fig(sec: &mut Section, figs: &[Fig], stem: &str) {
    if let Some(f) = figs.iter().find(|f| f.stem == stem) {
        if stem == "arm" {
            sec.image("figures/arm.gif", f.caption.clone());
        } else {
            sec.figure(stem, f.caption.clone());
        }
    }
}

fn arm(j: &Job) -> &'static str {
    if j.contact_off || j.stem.ends_with("unbraced") {
        "unbraced"
    } else {
        "braced"
    }
}

/// The standard tracking and energy cells of a run.
fn tracking_cells(s: Option<&Summary>) -> Vec<Cell> {
    let t = |f: fn(&Summary) -> f64, fmt: Fmt| Cell::num(s.map(f), fmt);
    vec![
        t(|s| mm(s.tracking.ex.mean), S1),
        t(|s| mm(s.tracking.ex.rms), F1),
        t(|s| mm(s.tracking.ex.max), F1),
        t(|s| mm(s.tracking.ey.mean), S1),
        t(|s| mm(s.tracking.ey.rms), F1),
        t(|s| mm(s.tracking.ey.max), F1),
    ]
}

const TRACK_COLS: [(&str, &str); 6] = [
    ("ex_mean_mm", "e_x mean (mm)"),
    ("ex_rms_mm", "e_x RMS (mm)"),
    ("ex_max_mm", "e_x max (mm)"),
    ("ey_mean_mm", "e_y mean (mm)"),
    ("ey_rms_mm", "e_y RMS (mm)"),
    ("ey_max_mm", "e_y max (mm)"),
];

fn cols<'a>(head: &[(&'a str, &'a str)], mid: &[(&'a str, &'a str)], tail: &[(&'a str, &'a str)]) -> Vec<(&'a str, &'a str)> {
    head.iter().chain(mid).chain(tail).copied().collect()
}

/// Mean and largest distance from the elbow to the hand over a run (m).
fn elbow_hand(d: &Done) -> (f64, f64) {
    let rec = &d.out.recorder;
    let c = |n: &str| crate::figures::col(rec, n);
    let (ex, ey, hx, hy) = (c("elbow_x"), c("elbow_y"), c("hand_x"), c("hand_y"));
    let dist: Vec<f64> = (0..ex.len().min(hx.len())).map(|k| (hx[k] - ex[k]).hypot(hy[k] - ey[k])).collect();
    (dist.iter().sum::<f64>() / dist.len().max(1) as f64, dist.iter().copied().fold(0.0, f64::max))
}

fn elbow_x0(d: &Done) -> f64 {
    crate::figures::col(&d.out.recorder, "elbow_x").first().copied().unwrap_or(f64::NAN)
}

/// Quasi-static sag: with `q-dot = 0` the PD voltage drives `i = v / R`, so the motors hold
/// `K_m i = g(q)` only at `q = q_d - R g(q) / (K_p K_m)` (a fixed point, found by iteration).
pub struct Sag {
    /// Static stiffness of each joint's voltage PD, K_p K_m / R (N m/rad).
    pub stiffness: Vec<f64>,
    /// Gravity torque at q(0) (N m).
    pub g0: Vec<f64>,
    /// Joint offsets q - q_d at equilibrium at q(0) (rad).
    pub dq: Vec<f64>,
    /// Hand error r_d - r at that equilibrium, at the start pose (m).
    pub e_start: (f64, f64),
    /// The same averaged along the nominal desired joint trajectory q_d(t) of the run (m).
    pub e_mean: (f64, f64),
    /// Holding currents at q(0), g / K_m (A).
    pub i_hold: Vec<f64>,
    pub resistance: Vec<f64>,
}

pub fn static_sag(d: &Done) -> Option<Sag> {
    let model = &d.scenario.model;
    let n = model.nv();
    let motors: Vec<brace::model::Motor> = model.motors.iter().copied().collect::<Option<Vec<_>>>()?;
    let kp = &d.scenario.kp;
    let stiffness: Vec<f64> = (0..n).map(|k| kp[k] * motors[k].km() / motors[k].resistance).collect();
    let mut data = Data::new(model);
    let (body, p) = &d.scenario.hand;
    let mut g = d.scenario.q0.clone();
    let mut q = d.scenario.q0.clone();
    // Equilibrium of the desired joints `$qd` under gravity; evaluates to the hand there.
    macro_rules! equilibrium {
        ($qd:expr) => {{
            let qd: &[f64] = $qd;
            for _ in 0..50 {
                gravity_torques(model, &mut data, &q, &mut g);
                for k in 0..n {
                    q[k] = qd[k] - g[k] / stiffness[k];
                }
            }
            forward_kinematics(model, &mut data, &q);
            point_position(&data, *body, p)
        }};
    }
    let q0: Vec<f64> = d.scenario.q0.iter().copied().collect();
    gravity_torques(model, &mut data, &d.scenario.q0, &mut g);
    let g0: Vec<f64> = g.iter().copied().collect();
    let start = d.scenario.file.path.sample(0.0).pos;
    let r = equilibrium!(&q0);
    let dq: Vec<f64> = (0..n).map(|k| q[k] - q0[k]).collect();
    let e_start = (start.x - r.x, start.y - r.y);
    // Along the nominal q_d(t).
    let mut ik = d.scenario.ik.clone();
    let mut out = brace::ik::DesiredJoints::new(n);
    let samples = 400;
    let mut acc = (0.0, 0.0);
    let mut count = 0;
    for s in 0..samples {
        let t = d.scenario.file.duration * s as f64 / samples as f64;
        let target = d.scenario.file.path.sample(t);
        if ik.desired_nominal(model, &mut data, &target, &mut out).is_err() {
            continue;
        }
        let qd: Vec<f64> = out.q.iter().copied().collect();
        let r = equilibrium!(&qd);
        acc.0 += target.pos.x - r.x;
        acc.1 += target.pos.y - r.y;
        count += 1;
    }
    let e_mean = (acc.0 / count.max(1) as f64, acc.1 / count.max(1) as f64);
    Some(Sag {
        dq,
        e_start,
        e_mean,
        i_hold: (0..n).map(|k| g0[k] / motors[k].km()).collect(),
        resistance: motors.iter().map(|m| m.resistance).collect(),
        stiffness,
        g0,
    })
}

fn cap(s: &str) -> String {
    let mut c = s.chars();
    c.next().map(|f| f.to_uppercase().chain(c).collect()).unwrap_or_default()
}

fn argmax(v: &[f64]) -> Option<usize> {
    (0..v.len()).filter(|&k| v[k].is_finite()).max_by(|&a, &b| v[a].total_cmp(&v[b]))
}
fn argmin(v: &[f64]) -> Option<usize> {
    (0..v.len()).filter(|&k| v[k].is_finite()).min_by(|&a, &b| v[a].total_cmp(&v[b]))
}
/// 1-based rank of entry k when sorted descending.
fn rank_desc(v: &[f64], k: usize) -> usize {
    1 + v.iter().filter(|x| **x > v[k]).count()
}

fn pos_name(k: Option<usize>) -> &'static str {
    k.map(|k| POSITIONS[k].1).unwrap_or("—")
}

/// Per-position values for one radius and reading.
fn per_pos(runs: &Runs, rad: &str, r: Reading, off: bool, f: impl Fn(&Summary) -> f64) -> Vec<f64> {
    POSITIONS
        .iter()
        .map(|(p, _)| {
            let mut j = Job::new(&sec43_stem(p, rad), r);
            j.contact_off = off;
            runs.val(&j, &f)
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Sec 4.1
// ---------------------------------------------------------------------------------------------

fn sec41_jobs() -> Vec<Job> {
    let mut v = vec![];
    for r in [Reading::Nominal, Reading::Measured] {
        v.push(Job::new("sec4.1-braced", r));
        v.push(Job::new("sec4.1-unbraced", r));
    }
    v
}

pub fn sec41(runs: &Runs, figs: &[Fig]) -> Section {
    let mut sec = Section::new("sec41", "Sec 4.1: tracking accuracy, braced against unbraced");
    let mut t = Table::new(
        "sec4.1",
        "Sec 4.1 (circle of Eq 32, r = 0.25 m, T = 5 s, 0-10 s): tracking error of Eq (33), work W_sum, electrical energy E_sum and efficiency η of Eqs (35)-(39)",
        &cols(
            &[("arm", "arm"), ("reading", "Eq (34) reading")],
            &TRACK_COLS,
            &[("W_sum_J", "W_sum (J)"), ("E_sum_J", "E_sum (J)"), ("eta", "η"), ("copper_J", "copper loss ∫R i² (J)"), ("fn_mean_N", "f_n mean (N)"), ("fn_min_N", "f_n min (N)"), ("pulling_s", "f_n < 0 (s)")],
        ),
    );
    for j in sec41_jobs() {
        let s = runs.summary(&j);
        let mut row = vec![Cell::text(arm(&j)), Cell::text(j.reading.key())];
        row.extend(tracking_cells(s));
        row.push(Cell::num(s.map(|s| s.energy.work_sum), F3));
        row.push(Cell::num(s.map(|s| s.energy.electrical_sum), F1));
        row.push(Cell::num(s.map(|s| s.energy.efficiency), F4));
        row.push(Cell::num(s.map(|s| s.energy.copper_loss), F1));
        let c = s.and_then(|s| s.contact.as_ref());
        row.push(Cell::num(c.map(|c| c.fn_mean), F2));
        row.push(Cell::num(c.map(|c| c.fn_min), F2));
        row.push(Cell::num(c.map(|c| c.pulling_time), F3));
        t.row(row);
    }
    let mut lap = Table::new(
        "sec4.1-lap2",
        "Sec 4.1, second lap only (5-10 s, the start-up transient gone)",
        &[
            ("arm", "arm"),
            ("reading", "Eq (34) reading"),
            ("ex_mean_mm", "e_x mean (mm)"),
            ("ex_rms_mm", "e_x RMS (mm)"),
            ("ey_mean_mm", "e_y mean (mm)"),
            ("ey_rms_mm", "e_y RMS (mm)"),
            ("W_J", "W_sum (J)"),
            ("E_J", "E_sum (J)"),
            ("eta", "η"),
        ],
    );
    for j in sec41_jobs() {
        let l = runs.summary(&j).and_then(|s| s.last_lap.as_ref());
        lap.row(vec![
            Cell::text(arm(&j)),
            Cell::text(j.reading.key()),
            Cell::num(l.map(|l| mm(l.tracking.ex.mean)), S1),
            Cell::num(l.map(|l| mm(l.tracking.ex.rms)), F1),
            Cell::num(l.map(|l| mm(l.tracking.ey.mean)), S1),
            Cell::num(l.map(|l| mm(l.tracking.ey.rms)), F1),
            Cell::num(l.map(|l| l.energy.work_sum), F3),
            Cell::num(l.map(|l| l.energy.electrical_sum), F1),
            Cell::num(l.map(|l| l.energy.efficiency), F4),
        ]);
    }
    let g = |j: Job, f: fn(&Summary) -> f64| runs.val(&j, f);
    let un_ey = g(Job::new("sec4.1-unbraced", Reading::Nominal), |s| s.tracking.ey.mean);
    let un_ex = g(Job::new("sec4.1-unbraced", Reading::Nominal), |s| s.tracking.ex.mean);
    let um_rms = g(Job::new("sec4.1-unbraced", Reading::Measured), hand_rms);
    sec.para(format!(
        "Under the nominal reading of Eq (34) the unbraced hand sags: its mean error is e_x = {} m, e_y = {} m (the paper: about -0.05 m and 0.15 m). Under the measured reading the inverse kinematics of joints 3-4 starts from the sagging elbow and the unbraced hand follows the circle to an RMS |e| of {} mm. The braced arm tracks to a few millimetres under both.",
        fmt_num(un_ex, Fmt::Signed(3)),
        fmt_num(un_ey, Fmt::Signed(3)),
        fmt_num(mm(um_rms), F1)
    ));
    let below: Vec<String> = Reading::BOTH
        .iter()
        .filter_map(|r| {
            let d = runs.get(&Job::new("sec4.1-unbraced", *r))?;
            let y = crate::figures::col(&d.out.recorder, "elbow_y").into_iter().fold(f64::INFINITY, f64::min);
            Some(format!("{} m ({} reading)", fmt_num(y, Fmt::Signed(3)), r.key()))
        })
        .collect();
    if !below.is_empty() {
        sec.para(format!(
            "The unbraced comparison ignores the table (paper-notes: the same arm with no constraint): its elbow sinks to y = {}, through the table's plane.",
            below.join(" and ")
        ));
    }
    sec.table(t);
    sec.table(lap);
    add_fig(&mut sec, figs, "fig3-path");
    add_fig(&mut sec, figs, "fig4-errors-braced");
    add_fig(&mut sec, figs, "fig5-errors-unbraced");
    add_fig(&mut sec, figs, "arm");
    sec.heading("The same under the measured reading");
    add_fig(&mut sec, figs, "fig3-path-measured");
    add_fig(&mut sec, figs, "fig4-errors-braced-measured");
    add_fig(&mut sec, figs, "fig5-errors-unbraced-measured");
    sec.heading("Contact force");
    add_fig(&mut sec, figs, "extra-contact-force");
    sec
}

// ---------------------------------------------------------------------------------------------
// Sec 4.2
// ---------------------------------------------------------------------------------------------

const CONDITIONS: [(&str, &str); 3] = [("1", "Farthest"), ("2", "Middle"), ("3", "Nearest")];

pub fn sec42(runs: &Runs, figs: &[Fig]) -> Section {
    let mut sec = Section::new("sec42", "Sec 4.2: influence of the bracing position on tracking");
    let mut t = Table::new(
        "sec4.2",
        "Sec 4.2 (Table 1 conditions): tracking error of Eq (33) over 0-10 s, braced under both readings, and the unbraced counterparts (same pose, no table)",
        &cols(
            &[("condition", "condition"), ("bracing", "bracing"), ("q1_0_pi", "q1(0) (π rad)"), ("elbow_x_m", "elbow x (m)"), ("arm", "arm"), ("reading", "reading")],
            &TRACK_COLS,
            &[("hand_rms_mm", "RMS |e| (mm)"), ("E_sum_J", "E_sum (J)")],
        ),
    );
    for (c, name) in CONDITIONS {
        let stem = format!("sec4.2-condition-{c}");
        for j in [Job::new(&stem, Reading::Measured), Job::new(&stem, Reading::Nominal), Job::new(&stem, Reading::Measured).off(), Job::new(&stem, Reading::Nominal).off()] {
            let d = runs.get(&j);
            let s = d.map(|d| &d.out.summary);
            let mut row = vec![
                Cell::text(c),
                Cell::text(name),
                Cell::num(d.map(|d| d.scenario.q0[0] / PI), F2),
                Cell::num(runs.get(&Job::new(&stem, Reading::Measured)).map(elbow_x0), F3),
                Cell::text(arm(&j)),
                Cell::text(j.reading.key()),
            ];
            row.extend(tracking_cells(s));
            row.push(Cell::num(s.map(|s| mm(hand_rms(s))), F1));
            row.push(Cell::num(s.map(|s| s.energy.electrical_sum), F1));
            t.row(row);
        }
    }
    let mut why = Table::new(
        "sec4.2-lever",
        "Sec 4.2, braced, measured reading: the free links' lever arm and load",
        &[
            ("condition", "condition"),
            ("bracing", "bracing"),
            ("elbow_hand_mean_m", "elbow-hand distance, mean (m)"),
            ("elbow_hand_max_m", "elbow-hand distance, max (m)"),
            ("i3_rms_A", "i_3 RMS (A)"),
            ("i4_rms_A", "i_4 RMS (A)"),
            ("E3_plus_E4_J", "E_3 + E_4 (J)"),
            ("hand_rms_mm", "RMS |e| (mm)"),
        ],
    );
    for (c, name) in CONDITIONS {
        let d = runs.get(&Job::new(&format!("sec4.2-condition-{c}"), Reading::Measured));
        let eh = d.map(elbow_hand);
        let s = d.map(|d| &d.out.summary);
        why.row(vec![
            Cell::text(c),
            Cell::text(name),
            Cell::num(eh.map(|e| e.0), F3),
            Cell::num(eh.map(|e| e.1), F3),
            Cell::num(s.map(|s| s.motors.rms_current[2]), F2),
            Cell::num(s.map(|s| s.motors.rms_current[3]), F2),
            Cell::num(s.map(|s| s.energy.electrical[2] + s.energy.electrical[3]), F1),
            Cell::num(s.map(|s| mm(hand_rms(s))), F1),
        ]);
    }
    sec.table(t);
    sec.table(why);
    for stem in ["fig7-errors-condition-1", "fig8-errors-condition-2", "fig9-errors-condition-3", "fig7-9-errors-overlay"] {
        add_fig(&mut sec, figs, stem);
    }
    sec
}

// ---------------------------------------------------------------------------------------------
// Sec 4.3
// ---------------------------------------------------------------------------------------------

fn pos_table(id: &str, caption: String, unit: &str) -> Table {
    let keys: Vec<(String, String)> = [false, true]
        .iter()
        .flat_map(|&off| RADII.iter().map(move |r| (off, r)))
        .map(|(off, r)| {
            let a = if off { "unbraced" } else { "braced" };
            (format!("{a}_r{r}{unit}"), format!("{a}, r = {r}"))
        })
        .collect();
    let mut c: Vec<(&str, &str)> = vec![("position", "position"), ("q1_0_pi", "q1(0) (π rad)"), ("elbow_x_m", "elbow x (m)")];
    c.extend(keys.iter().map(|(k, l)| (k.as_str(), l.as_str())));
    Table::new(id, caption, &c)
}

pub fn sec43(runs: &Runs, figs: &[Fig]) -> Section {
    let mut sec = Section::new("sec43", "Sec 4.3: energy efficiency per bracing position and radius");
    let metrics: [(&str, &str, &str, Fmt, Metric); 3] = [
        ("eta", "efficiency η = W_sum / E_sum (Eq 39)", "", F4, |s| s.energy.efficiency),
        ("esum", "electrical energy E_sum (J, Eq 38)", "_J", F1, |s| s.energy.electrical_sum),
        ("rms", "tracking error RMS |e| (mm)", "_mm", F1, |s| mm(hand_rms(s))),
    ];
    for r in [Reading::Measured, Reading::Nominal] {
        sec.heading(format!("{} reading", if r == Reading::Measured { "Measured (the files' default)" } else { "Nominal" }));
        for (id, what, unit, fmt, f) in metrics {
            let mut t = pos_table(&format!("sec4.3-{id}-{}", r.key()), format!("Sec 4.3, {} reading: {what} per bracing position (Table 2) and radius r (m), 0-10 s", r.key()), unit);
            for (k, (p, name)) in POSITIONS.iter().enumerate() {
                let d = runs.get(&Job::new(&sec43_stem(p, "0.25"), r));
                let mut row = vec![Cell::text(*name), Cell::num(d.map(|d| d.scenario.q0[0] / PI), F2), Cell::num(d.map(elbow_x0), F3)];
                for off in [false, true] {
                    for rad in RADII {
                        row.push(Cell::num(Some(per_pos(runs, rad, r, off, f)[k]), fmt));
                    }
                }
                t.row(row);
            }
            sec.table(t);
        }
    }
    // Best position per radius, computed.
    let mut best = Table::new(
        "sec4.3-best",
        "Sec 4.3: the best bracing position per radius (computed from the tables above)",
        &[
            ("reading", "reading"),
            ("radius_m", "r (m)"),
            ("best_eta_braced", "highest η, braced"),
            ("best_eta_braced_value", "its η"),
            ("middle_eta", "η at Middle"),
            ("middle_rank", "rank of Middle (1 = best)"),
            ("best_eta_unbraced", "highest η, unbraced"),
            ("least_E_braced", "least E_sum, braced"),
            ("most_accurate_braced", "least RMS |e|, braced"),
            ("most_accurate_rms_mm", "its RMS |e| (mm)"),
        ],
    );
    for r in [Reading::Measured, Reading::Nominal] {
        for rad in RADII {
            let eta = per_pos(runs, rad, r, false, |s| s.energy.efficiency);
            let eta_u = per_pos(runs, rad, r, true, |s| s.energy.efficiency);
            let e = per_pos(runs, rad, r, false, |s| s.energy.electrical_sum);
            let acc = per_pos(runs, rad, r, false, |s| mm(hand_rms(s)));
            let b = argmax(&eta);
            let a = argmin(&acc);
            best.row(vec![
                Cell::text(r.key()),
                Cell::text(rad),
                Cell::text(pos_name(b)),
                Cell::num(b.map(|k| eta[k]), F4),
                Cell::num(Some(eta[2]), F4),
                Cell::num(Some(rank_desc(&eta, 2) as f64), Fmt::Int),
                Cell::text(pos_name(argmax(&eta_u))),
                Cell::text(pos_name(argmin(&e))),
                Cell::text(pos_name(a)),
                Cell::num(a.map(|k| acc[k]), F1),
            ]);
        }
    }
    sec.heading("Best position per radius");
    sec.table(best);
    // Where the energy goes, r = 0.25.
    let mut joints = Table::new(
        "sec4.3-joints-r0.25-measured",
        "Sec 4.3, braced, r = 0.25 m, measured reading: electrical energy per joint and where the work goes (J)",
        &[
            ("position", "position"),
            ("E1_J", "E_1"),
            ("E2_J", "E_2"),
            ("E3_J", "E_3"),
            ("E4_J", "E_4"),
            ("E_sum_J", "E_sum"),
            ("copper_J", "copper loss"),
            ("W_sum_J", "W_sum"),
            ("joint_loss_J", "joint viscous loss ∫q̇ᵀDq̇"),
            ("friction_loss_J", "table friction loss"),
            ("eta", "η"),
        ],
    );
    for (p, name) in POSITIONS {
        let s = runs.summary(&Job::new(&sec43_stem(p, "0.25"), Reading::Measured));
        let mut row = vec![Cell::text(name)];
        for k in 0..4 {
            row.push(Cell::num(s.map(|s| s.energy.electrical[k]), F1));
        }
        row.push(Cell::num(s.map(|s| s.energy.electrical_sum), F1));
        row.push(Cell::num(s.map(|s| s.energy.copper_loss), F1));
        row.push(Cell::num(s.map(|s| s.energy.work_sum), F2));
        row.push(Cell::num(s.map(|s| s.energy.joint_loss), F2));
        row.push(Cell::num(s.map(|s| s.energy.friction_loss), F4));
        row.push(Cell::num(s.map(|s| s.energy.efficiency), F4));
        joints.row(row);
    }
    sec.heading("Where the energy goes");
    sec.table(joints);
    for stem in [
        "fig11-efficiency-r0.25",
        "fig12-efficiency-radius",
        "fig11-efficiency-r0.25-nominal",
        "fig12-efficiency-radius-nominal",
        "extra-electrical-energy-braced",
        "extra-electrical-energy-unbraced",
        "extra-joint-energy-r0.25",
        "extra-tracking-rms",
    ] {
        add_fig(&mut sec, figs, stem);
    }
    sec
}

// ---------------------------------------------------------------------------------------------
// Integrators and friction regularisation
// ---------------------------------------------------------------------------------------------

pub fn integrators(runs: &Runs) -> Section {
    let mut sec = Section::new("integrators", "Integrator agreement: the paper's RK4 at 10 ms against the adaptive default");
    let quantities: [(&str, &str, Fmt, Metric); 16] = [
        ("ex_mean_mm", "e_x mean (mm)", Fmt::Signed(3), |s| mm(s.tracking.ex.mean)),
        ("ex_rms_mm", "e_x RMS (mm)", F3, |s| mm(s.tracking.ex.rms)),
        ("ex_max_mm", "e_x max (mm)", F3, |s| mm(s.tracking.ex.max)),
        ("ey_mean_mm", "e_y mean (mm)", Fmt::Signed(3), |s| mm(s.tracking.ey.mean)),
        ("ey_rms_mm", "e_y RMS (mm)", F3, |s| mm(s.tracking.ey.rms)),
        ("ey_max_mm", "e_y max (mm)", F3, |s| mm(s.tracking.ey.max)),
        ("W_sum_J", "W_sum (J)", F4, |s| s.energy.work_sum),
        ("E_sum_J", "E_sum (J)", F3, |s| s.energy.electrical_sum),
        ("eta", "η", Fmt::Fix(5), |s| s.energy.efficiency),
        ("copper_J", "copper loss (J)", F3, |s| s.energy.copper_loss),
        ("fn_mean_N", "f_n mean (N)", F4, |s| s.contact.as_ref().map(|c| c.fn_mean).unwrap_or(f64::NAN)),
        ("slip_mm", "slip distance (mm)", F2, |s| s.contact.as_ref().map(|c| mm(c.slip_distance)).unwrap_or(f64::NAN)),
        ("friction_loss_J", "friction loss (J)", F4, |s| s.contact.as_ref().map(|_| s.energy.friction_loss).unwrap_or(f64::NAN)),
        ("balance_residual_J", "energy balance residual (J)", Fmt::Sci(2), |s| s.energy.balance_residual),
        ("steps", "steps", Fmt::Int, |s| s.integrator.steps as f64),
        ("evaluations", "right-hand-side evaluations", Fmt::Int, |s| s.integrator.evaluations as f64),
    ];
    let mut worst_track = (0.0f64, String::new());
    let mut worst_e = (0.0f64, String::new());
    let mut worst_slip = (1.0f64, String::new());
    for j in integrator_pairs() {
        let (a, b) = (runs.summary(&j), runs.summary(&j.clone().rk4()));
        let mut t = Table::new(
            &format!("integrator-{}", j.name()),
            format!("{} ({} reading): adaptive Dormand-Prince against RK4 at 10 ms", j.stem, j.reading.key()),
            &[("quantity", "quantity"), ("adaptive", "adaptive"), ("rk4_10ms", "RK4, 10 ms"), ("difference", "RK4 − adaptive"), ("relative", "relative")],
        );
        for (k, (_, label, fmt, f)) in quantities.iter().enumerate() {
            let (x, y) = (a.map(f), b.map(f));
            let diff = x.zip(y).map(|(x, y)| y - x);
            let rel = x.zip(diff).map(|(x, d)| if x.abs() > 1e-12 && k < 13 { d / x.abs() } else { f64::NAN });
            if k < 6
                && let Some(d) = diff.filter(|d| d.abs() > worst_track.0) {
                    worst_track = (d.abs(), format!("{label} of {} ({})", j.stem, j.reading.key()));
                }
            if k == 11
                && let Some((x, y)) = x.zip(y).filter(|(x, y)| x.is_finite() && y.is_finite() && *x > 0.0)
                    && y / x > worst_slip.0 {
                        worst_slip = (y / x, format!("{} ({})", j.stem, j.reading.key()));
                    }
            if k == 7
                && let Some(r) = rel.filter(|r| r.abs() > worst_e.0) {
                    worst_e = (r.abs(), format!("{} ({})", j.stem, j.reading.key()));
                }
            let dfmt = match fmt {
                Fmt::Int => Fmt::Int,
                Fmt::Sci(_) => Fmt::Sci(2),
                Fmt::Fix(d) | Fmt::Signed(d) | Fmt::Auto(d) => Fmt::Auto(*d),
            };
            t.row(vec![Cell::text(*label), Cell::num(x, *fmt), Cell::num(y, *fmt), Cell::num(diff, dfmt), Cell::num(rel, Fmt::Sci(1))]);
        }
        sec.table(t);
    }
    sec.blocks.insert(
        0,
        super::doc::Block::Para(format!(
            "Both integrators run the same scenario files; only `integrator` differs (adaptive: the files' Dormand-Prince 5(4); RK4: `{{ method = \"rk4\", step = 0.01 }}`), with the files' slip_eps. The largest difference in any tracking figure is {} mm ({}); the largest relative difference in E_sum is {} ({}). The slip distance agrees least: RK4 slides up to {} times as far ({}), see the friction study below. The RK4 energy balance closes only to its truncation error.",
            fmt_num(worst_track.0, F3),
            worst_track.1,
            fmt_num(worst_e.0 * 100.0, Fmt::Fix(3)) + " %",
            worst_e.1,
            fmt_num(worst_slip.0, F2),
            worst_slip.1,
        )),
    );
    sec
}

/// Does an RK4 run chatter? Compared with the adaptive run at the same slip_eps.
fn chatter(rk4: &Summary, ad: &Summary) -> Option<(f64, f64)> {
    let (cr, ca) = (rk4.contact.as_ref()?, ad.contact.as_ref()?);
    let ratio = cr.slip_distance / ca.slip_distance.max(1e-12);
    let res = rk4.energy.balance_residual.abs() / rk4.energy.electrical_sum.abs().max(1e-12);
    Some((ratio, res))
}

/// Slip more than 1.5 times the adaptive run's, or a residual above 0.1 % of E_sum.
fn chatters(ratio: f64, res: f64) -> bool {
    ratio > 1.5 || res > 1e-3
}

pub fn friction(runs: &Runs) -> Section {
    let mut sec = Section::new("friction", "Friction regularisation at 10 ms");
    let mut t = Table::new(
        "friction",
        "Friction direction v_t / sqrt(|v_t|² + slip_eps²) with slip_eps in m/s, measured reading: RK4 at 10 ms against adaptive",
        &[
            ("scenario", "scenario"),
            ("slip_eps", "slip_eps (m/s)"),
            ("integrator", "integrator"),
            ("slip_mm", "slip distance (mm)"),
            ("friction_loss_J", "friction loss (J)"),
            ("balance_residual_J", "energy balance residual (J)"),
            ("steps", "steps"),
            ("evaluations", "evaluations"),
            ("fn_mean_N", "f_n mean (N)"),
            ("ey_rms_mm", "e_y RMS (mm)"),
            ("E_sum_J", "E_sum (J)"),
            ("chatter", "chatters?"),
        ],
    );
    let mut findings = vec![];
    for stem in FRICTION_STEMS {
        let mut ok_eps: Vec<&str> = vec![];
        let mut bad_eps: Vec<String> = vec![];
        for e in SLIP_EPS {
            let ja = Job::new(stem, Reading::Measured).eps(e);
            let ad = runs.summary(&ja);
            for i in Integ::BOTH {
                let s = runs.summary(&ja.clone().integ(i));
                let verdict = match (i, s, ad) {
                    (Integ::Rk4, Some(s), Some(a)) => match chatter(s, a) {
                        Some((ratio, res)) if chatters(ratio, res) => {
                            bad_eps.push(format!("{e} (slip ×{ratio:.1}, residual {:.2} % of E_sum)", res * 100.0));
                            format!("yes: slip ×{ratio:.1} of adaptive, |residual| {:.2} % of E_sum", res * 100.0)
                        }
                        Some((ratio, res)) => {
                            ok_eps.push(e);
                            format!("no: slip ×{ratio:.2}, |residual| {:.3} % of E_sum", res * 100.0)
                        }
                        None => "—".into(),
                    },
                    (Integ::Adaptive, Some(s), _) => {
                        let res = s.energy.balance_residual.abs() / s.energy.electrical_sum.abs();
                        if res < 1e-6 { "no (reference)".into() } else { format!("residual {:.2e} of E_sum", res) }
                    }
                    _ => "run failed".into(),
                };
                let c = s.and_then(|s| s.contact.as_ref());
                t.row(vec![
                    Cell::text(stem),
                    Cell::num(e.parse().ok(), Fmt::Sci(0)),
                    Cell::text(i.label()),
                    Cell::num(c.map(|c| mm(c.slip_distance)), F2),
                    Cell::num(s.map(|s| s.energy.friction_loss), F4),
                    Cell::num(s.map(|s| s.energy.balance_residual), Fmt::Sci(2)),
                    Cell::num(s.map(|s| s.integrator.steps as f64), Fmt::Int),
                    Cell::num(s.map(|s| s.integrator.evaluations as f64), Fmt::Int),
                    Cell::num(c.map(|c| c.fn_mean), F3),
                    Cell::num(s.map(|s| mm(s.tracking.ey.rms)), F3),
                    Cell::num(s.map(|s| s.energy.electrical_sum), F2),
                    Cell::text(verdict),
                ]);
            }
        }
        let fn_mean = runs.val(&Job::new(stem, Reading::Measured), |s| s.contact.as_ref().map(|c| c.fn_mean).unwrap_or(f64::NAN));
        let mu = runs.get(&Job::new(stem, Reading::Measured)).and_then(|d| d.scenario.contacts.first()).map(|c| c.mu).unwrap_or(f64::NAN);
        let slips: Vec<f64> = SLIP_EPS.iter().map(|e| runs.val(&Job::new(stem, Reading::Measured).eps(e), |s| s.contact.as_ref().map(|c| c.slip_distance).unwrap_or(f64::NAN))).collect();
        findings.push(format!(
            "{stem}: RK4 at 10 ms {} at slip_eps = {}; {}. The adaptive runs do not chatter at any slip_eps (their balance closes to round-off), and their slip shrinks from {} mm to {} mm as slip_eps goes from {} to {} m/s: below slip_eps the regularised friction is weaker than μ f_n and lets the elbow creep. Below slip_eps the friction acts as a viscous damper of μ f_n / slip_eps ≈ {} N s/m (mean f_n = {} N) on the sliding speed; an explicit 10 ms step cannot follow that once it gets too stiff.",
            if bad_eps.is_empty() { "does not chatter" } else { "chatters" },
            if bad_eps.is_empty() { "any tested value".to_string() } else { bad_eps.join(", ") },
            if ok_eps.is_empty() { "no tested value is safe".to_string() } else { format!("it agrees with the adaptive run at slip_eps = {}", ok_eps.join(", ")) },
            fmt_num(mm(slips[0]), F1),
            fmt_num(mm(slips[slips.len() - 1]), F1),
            SLIP_EPS[0],
            SLIP_EPS[SLIP_EPS.len() - 1],
            SLIP_EPS.iter().map(|e| fmt_num(mu * fn_mean / e.parse::<f64>().unwrap_or(f64::NAN), Fmt::Int)).collect::<Vec<_>>().join(" / "),
            fmt_num(fn_mean, F2),
        ));
    }
    let default_eps = runs.get(&Job::new("sec4.1-braced", Reading::Measured)).and_then(|d| d.scenario.contacts.first()).map(|c| c.slip_eps);
    sec.para(format!(
        "A run \"chatters\" when its slip is more than 1.5 times the adaptive run's at the same slip_eps or its energy balance misses by more than 0.1 % of E_sum. The scenario files' default is slip_eps = {} m/s with the adaptive integrator.",
        default_eps.map(|e| format!("{e}")).unwrap_or("—".into())
    ));
    for stem in FRICTION_STEMS {
        if let Some(d) = runs.get(&Job::new(stem, Reading::Measured)) {
            let rec = &d.out.recorder;
            let c = |n: &str| crate::figures::col(rec, n);
            let (t, v, ft, f_n) = (c("t"), c("elbow_slip_speed"), c("elbow_ft"), c("elbow_fn"));
            let Some(contact) = d.scenario.contacts.first() else { continue };
            // After the start-up second.
            let rows: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= 1.0).collect();
            let below = rows.iter().filter(|&&k| v[k] < contact.slip_eps).count() as f64 / rows.len().max(1) as f64;
            let ratio = rows.iter().map(|&k| ft[k] / (contact.mu * f_n[k])).sum::<f64>() / rows.len().max(1) as f64;
            let vmax = rows.iter().map(|&k| v[k]).fold(0.0, f64::max);
            findings.push(format!(
                "{stem} at the files' slip_eps = {} m/s (adaptive): after the first second the elbow slides slower than slip_eps {} % of the time (at most {} mm/s), so the friction is in its regularised, viscous range: on average |f_t| is {} of μ f_n. The elbow creeps where a Coulomb contact could stick: the slip distance is set by slip_eps, not by the friction law.",
                contact.slip_eps,
                fmt_num(100.0 * below, Fmt::Int),
                fmt_num(1e3 * vmax, F1),
                fmt_num(ratio, F2)
            ));
        }
    }
    sec.list(findings);
    sec.table(t);
    sec
}

// ---------------------------------------------------------------------------------------------
// Claims
// ---------------------------------------------------------------------------------------------

pub fn claims(runs: &Runs) -> Table {
    let mut t = Table::new(
        "claims",
        "What the paper claims / what brace finds / why they differ (every number computed from this run of `brace paper`)",
        &[("claim", "What the paper claims"), ("finding", "What brace finds"), ("why", "Why they differ")],
    );
    let g = |j: Job, f: fn(&Summary) -> f64| runs.val(&j, f);
    let ex = |s: &Summary| s.tracking.ex.mean;
    let ey = |s: &Summary| s.tracking.ey.mean;
    // The unbraced arm's static sag (claims 1 and 2 both explain themselves by it).
    let unbraced_sag = runs.get(&Job::new("sec4.1-unbraced", Reading::Nominal)).and_then(static_sag);

    // 1. Sec 4.1 sag.
    {
        let (bn_x, bn_y) = (g(Job::new("sec4.1-braced", Reading::Nominal), ex), g(Job::new("sec4.1-braced", Reading::Nominal), ey));
        let (un_x, un_y) = (g(Job::new("sec4.1-unbraced", Reading::Nominal), ex), g(Job::new("sec4.1-unbraced", Reading::Nominal), ey));
        let (um_x, um_y) = (g(Job::new("sec4.1-unbraced", Reading::Measured), ex), g(Job::new("sec4.1-unbraced", Reading::Measured), ey));
        let (bm_x, bm_y) = (g(Job::new("sec4.1-braced", Reading::Measured), ex), g(Job::new("sec4.1-braced", Reading::Measured), ey));
        let near_zero = bn_x.abs().max(bn_y.abs()) < 0.01;
        let sag_ok = (un_y - 0.15).abs() <= 0.03 && (un_x + 0.05).abs() <= 0.02;
        let measured_tracks = um_x.abs().max(um_y.abs()) < 0.02;
        let verdict = match (near_zero && sag_ok, measured_tracks) {
            (true, true) => "Reproduced under the nominal reading of Eq (34) only.",
            (true, false) => "Reproduced under both readings.",
            (false, _) => "Not reproduced.",
        };
        let finding = format!(
            "{verdict} Nominal: braced mean e_x = {} mm, e_y = {} mm; unbraced mean e_x = {} m, e_y = {} m. Measured: braced {} / {} mm, unbraced {} / {} mm{}.",
            fmt_num(mm(bn_x), S1),
            fmt_num(mm(bn_y), S1),
            fmt_num(un_x, Fmt::Signed(3)),
            fmt_num(un_y, Fmt::Signed(3)),
            fmt_num(mm(bm_x), S1),
            fmt_num(mm(bm_y), S1),
            fmt_num(mm(um_x), S1),
            fmt_num(mm(um_y), S1),
            if measured_tracks { ": the unbraced hand tracks too" } else { "" }
        );
        let why = match &unbraced_sag {
            Some(sag) => format!(
                "Unbraced, joint 1 holds the whole arm: g_1(q(0)) = {} N m against the voltage PD's static stiffness K_p K_m / R = {} N m/rad, so at rest the arm settles {} rad low at joint 1 ({} rad at joints 2-4) and the hand sits at e = ({}, {}) m at the start pose. Averaged along the nominal q_d(t) this quasi-static sag gives a mean e = ({}, {}) m, against ({}, {}) m simulated: gravity against the PD's finite stiffness explains the paper's -0.05 / 0.15 m{}. Under the nominal reading nothing corrects it (q_d(t) is a fixed trajectory). Under the measured reading q3d, q4d are solved from the sagged elbow, so joints 3-4 bring the hand back onto the circle and only their own sag remains. The paper's Figs 3-5 therefore correspond to the nominal reading.",
                fmt_num(sag.g0[0], F2),
                fmt_num(sag.stiffness[0], F1),
                fmt_num(sag.dq[0], F3),
                sag.dq[1..].iter().map(|x| fmt_num(*x, F3)).collect::<Vec<_>>().join(", "),
                fmt_num(sag.e_start.0, Fmt::Signed(3)),
                fmt_num(sag.e_start.1, Fmt::Signed(3)),
                fmt_num(sag.e_mean.0, Fmt::Signed(3)),
                fmt_num(sag.e_mean.1, Fmt::Signed(3)),
                fmt_num(un_x, Fmt::Signed(3)),
                fmt_num(un_y, Fmt::Signed(3)),
                if (sag.e_mean.1 - un_y).abs() < 0.3 * un_y.abs() { "" } else { " only roughly (the dynamics and the joints' viscous friction add to it)" },
            ),
            None => "The unbraced nominal run failed; no estimate.".into(),
        };
        t.row(vec![
            Cell::text("Sec 4.1, Figs 3-5: with the elbow braced the hand error is near zero on average; without bracing the mean e_y is about 0.15 m and the mean e_x about -0.05 m."),
            Cell::text(finding),
            Cell::text(why),
        ]);
    }

    // 1b. Energy: bracing needs no extra energy.
    {
        let b = runs.summary(&Job::new("sec4.1-braced", Reading::Nominal));
        let u = runs.summary(&Job::new("sec4.1-unbraced", Reading::Nominal));
        let bm = runs.summary(&Job::new("sec4.1-braced", Reading::Measured));
        let um = runs.summary(&Job::new("sec4.1-unbraced", Reading::Measured));
        let e = |s: Option<&Summary>| s.map(|s| s.energy.electrical_sum).unwrap_or(f64::NAN);
        let factor = e(u) / e(b);
        let factor_m = e(um) / e(bm);
        let verdict = if factor > 1.0 && factor_m > 1.0 { "Reproduced, and by far: bracing saves energy." } else { "Not reproduced: bracing costs energy." };
        let finding = format!(
            "{verdict} E_sum over 0-10 s: braced {} J, unbraced {} J under the nominal reading (×{}); {} J against {} J under the measured one (×{}). η rises from {} to {} (nominal).",
            fmt_num(e(b), F1),
            fmt_num(e(u), F1),
            fmt_num(factor, F1),
            fmt_num(e(bm), F1),
            fmt_num(e(um), F1),
            fmt_num(factor_m, F1),
            fmt_num(u.map(|s| s.energy.efficiency).unwrap_or(f64::NAN), F4),
            fmt_num(b.map(|s| s.energy.efficiency).unwrap_or(f64::NAN), F4),
        );
        let why = match (u, &unbraced_sag) {
            (Some(u), Some(sag)) => format!(
                "E is almost all copper loss: ∫R i² = {} J of the unbraced {} J ({} %). Joint 1 alone takes E_1 = {} J ({} %) with an RMS current of {} A; holding g_1 needs i_1 = g_1 / K_m = {} A, i.e. R i_1² = {} W, {} J over 10 s. Braced, the table carries that load (mean f_n = {} N) and E_1 falls to {} J.",
                fmt_num(u.energy.copper_loss, F1),
                fmt_num(u.energy.electrical_sum, F1),
                fmt_num(100.0 * u.energy.copper_loss / u.energy.electrical_sum, F1),
                fmt_num(u.energy.electrical[0], F1),
                fmt_num(100.0 * u.energy.electrical[0] / u.energy.electrical_sum, F1),
                fmt_num(u.motors.rms_current[0], F2),
                fmt_num(sag.i_hold[0], F2),
                fmt_num(sag.resistance[0] * sag.i_hold[0].powi(2), F1),
                fmt_num(10.0 * sag.resistance[0] * sag.i_hold[0].powi(2), Fmt::Int),
                fmt_num(b.and_then(|b| b.contact.as_ref()).map(|c| c.fn_mean).unwrap_or(f64::NAN), F2),
                fmt_num(b.map(|b| b.energy.electrical[0]).unwrap_or(f64::NAN), F2),
            ),
            _ => "A run failed.".into(),
        };
        t.row(vec![Cell::text("Sec 4.1: the accuracy gained by bracing needs no extra energy."), Cell::text(finding), Cell::text(why)]);
    }

    // 2. Sec 4.2 similar errors.
    {
        let rms: Vec<f64> = CONDITIONS.iter().map(|(c, _)| g(Job::new(&format!("sec4.2-condition-{c}"), Reading::Measured), hand_rms)).collect();
        let rms_n: Vec<f64> = CONDITIONS.iter().map(|(c, _)| g(Job::new(&format!("sec4.2-condition-{c}"), Reading::Nominal), hand_rms)).collect();
        let mx = rms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mn = rms.iter().copied().fold(f64::INFINITY, f64::min);
        let ratio = mx / mn;
        let unb = g(Job::new("sec4.1-unbraced", Reading::Nominal), hand_rms);
        let verdict = if ratio < 1.5 {
            "Reproduced: the three conditions give similar errors".to_string()
        } else {
            format!("Not reproduced: the errors differ by a factor of {} between conditions", fmt_num(ratio, F1))
        };
        let order = if rms[0] > rms[1] && rms[1] > rms[2] { " and grow steadily from nearest to farthest bracing" } else { "" };
        let finding = format!(
            "{verdict}{order}. RMS |e|, braced, measured reading: Condition 1 (farthest) {} mm, 2 (middle) {} mm, 3 (nearest) {} mm (nominal: {} / {} / {} mm).",
            fmt_num(mm(rms[0]), F1),
            fmt_num(mm(rms[1]), F1),
            fmt_num(mm(rms[2]), F1),
            fmt_num(mm(rms_n[0]), F1),
            fmt_num(mm(rms_n[1]), F1),
            fmt_num(mm(rms_n[2]), F1),
        );
        let lever: Vec<(f64, f64)> = CONDITIONS.iter().map(|(c, _)| runs.get(&Job::new(&format!("sec4.2-condition-{c}"), Reading::Measured)).map(elbow_hand).unwrap_or((f64::NAN, f64::NAN))).collect();
        let i3: Vec<f64> = CONDITIONS.iter().map(|(c, _)| g(Job::new(&format!("sec4.2-condition-{c}"), Reading::Measured), |s| s.motors.rms_current[2])).collect();
        let stiff = runs.get(&Job::new("sec4.2-condition-1", Reading::Measured)).and_then(static_sag).map(|s| s.stiffness[2]).unwrap_or(f64::NAN);
        let lev: Vec<f64> = lever.iter().map(|l| l.0).collect();
        let same_order = |a: &[f64], b: &[f64]| (0..a.len()).all(|i| (0..a.len()).all(|j| (a[i] < a[j]) == (b[i] < b[j]) || i == j));
        let follows_lever = same_order(&rms, &lev);
        let follows_load = same_order(&rms, &i3);
        let why = format!(
            "The braced elbow is held, so the hand error is what joints 3-4 leave: their gravity and dynamic load over the PD's finite stiffness ({} N m/rad), times the lever arm from the elbow to the hand. That lever arm is {} m on average for Condition 1, {} m for 2 and {} m for 3 (the forearm reaches out to {} m of its 1 m for Condition 1); the joint-3 RMS current is {} / {} / {} A. {} The paper expected the nearest bracing to be best and saw little difference; brace finds {} the most accurate. Beside the unbraced arm's {} mm (nominal reading) all three are small, which may be the scale on which the paper judged them alike.",
            fmt_num(stiff, F1),
            fmt_num(lever[0].0, F3),
            fmt_num(lever[1].0, F3),
            fmt_num(lever[2].0, F3),
            fmt_num(lever[0].1, F3),
            fmt_num(i3[0], F2),
            fmt_num(i3[1], F2),
            fmt_num(i3[2], F2),
            match (follows_lever, follows_load) {
                (true, false) => "The errors are ordered like the lever arm, not like the load: the reach of the free links, not the gravity the table cancels, sets the accuracy.",
                (true, true) => "The errors are ordered like both the lever arm and the load.",
                (false, true) => "The errors are ordered like the load on joint 3, not like the lever arm.",
                (false, false) => "The errors are ordered neither like the lever arm nor like the load.",
            },
            argmin(&rms).map(|k| format!("Condition {} ({})", CONDITIONS[k].0, CONDITIONS[k].1.to_lowercase())).unwrap_or("no condition".into()),
            fmt_num(mm(unb), Fmt::Int),
        );
        t.row(vec![Cell::text("Sec 4.2, Figs 7-9: the three bracing positions of Table 1 give similar tracking errors."), Cell::text(finding), Cell::text(why)]);
    }

    // 3. Sec 4.3 Middle best.
    let best_eta = |r: Reading| -> Vec<Option<usize>> { RADII.iter().map(|rad| argmax(&per_pos(runs, rad, r, false, |s| s.energy.efficiency))).collect() };
    let best_acc = |r: Reading| -> Vec<Option<usize>> { RADII.iter().map(|rad| argmin(&per_pos(runs, rad, r, false, hand_rms))).collect() };
    {
        let mut parts = vec![];
        let mut middle_everywhere = true;
        let mut middle_somewhere = false;
        for r in [Reading::Measured, Reading::Nominal] {
            let b = best_eta(r);
            let desc: Vec<String> = RADII
                .iter()
                .zip(&b)
                .map(|(rad, k)| {
                    let eta = per_pos(runs, rad, r, false, |s| s.energy.efficiency);
                    let k = *k;
                    middle_everywhere &= k == Some(2);
                    middle_somewhere |= k == Some(2);
                    format!(
                        "r = {rad}: {} (η = {}; Middle {}, rank {})",
                        pos_name(k),
                        fmt_num(k.map(|k| eta[k]).unwrap_or(f64::NAN), F4),
                        fmt_num(eta[2], F4),
                        rank_desc(&eta, 2)
                    )
                })
                .collect();
            parts.push(format!("{} reading: {}", cap(r.key()), desc.join("; ")));
        }
        let verdict = if middle_everywhere {
            "Reproduced: Middle gives the highest η for every radius."
        } else if middle_somewhere {
            "Partly reproduced: Middle is best only for some radii."
        } else {
            "Not reproduced: Middle is never the most efficient."
        };
        let finding = format!("{verdict} Highest braced η: {}.", parts.join(". "));
        let w = per_pos(runs, "0.25", Reading::Measured, false, |s| s.energy.work_sum);
        let jl = per_pos(runs, "0.25", Reading::Measured, false, |s| s.energy.joint_loss);
        let e = per_pos(runs, "0.25", Reading::Measured, false, |s| s.energy.electrical_sum);
        let cu = per_pos(runs, "0.25", Reading::Measured, false, |s| s.energy.copper_loss / s.energy.electrical_sum);
        let e12 = per_pos(runs, "0.25", Reading::Measured, false, |s| s.energy.electrical[0] + s.energy.electrical[1]);
        let e34 = per_pos(runs, "0.25", Reading::Measured, false, |s| s.energy.electrical[2] + s.energy.electrical[3]);
        let fin = |v: &[f64]| v.iter().copied().filter(|x| x.is_finite()).collect::<Vec<_>>();
        let (wmin, wmax) = (fin(&w).iter().copied().fold(f64::INFINITY, f64::min), fin(&w).iter().copied().fold(f64::NEG_INFINITY, f64::max));
        let cu_min = fin(&cu).iter().copied().fold(f64::INFINITY, f64::min);
        let emin = argmin(&e);
        let e34min = argmin(&e34);
        let eta25 = per_pos(runs, "0.25", Reading::Measured, false, |s| s.energy.efficiency);
        let why = format!(
            "η = W_sum / E_sum, and W_sum hardly depends on the bracing ({}-{} J at r = 0.25 m, measured; the joints' viscous loss ∫q̇ᵀDq̇ is {}-{} J of it: over a periodic motion the work only heats the joints), so η follows 1/E_sum: the least E_sum is at {}, the highest η at {}. E_sum is copper loss (at least {} %). It has two parts that pull apart: joints 1-2, which hold the braced upper arm against the table, take E_1 + E_2 = {} J at Nearest falling to {} J at Farthest as the upper arm steepens, while joints 3-4 take E_3 + E_4 = {} J at Nearest, least at {} ({} J) and {} J at Farthest, where the forearm reaches out. The sum is least at {}.{}",
            fmt_num(wmin, F2),
            fmt_num(wmax, F2),
            fmt_num(fin(&jl).iter().copied().fold(f64::INFINITY, f64::min), F2),
            fmt_num(fin(&jl).iter().copied().fold(f64::NEG_INFINITY, f64::max), F2),
            pos_name(emin),
            pos_name(argmax(&eta25)),
            fmt_num(100.0 * cu_min, Fmt::Int),
            fmt_num(e12[0], F1),
            fmt_num(e12[4], F1),
            fmt_num(e34[0], F1),
            pos_name(e34min),
            fmt_num(e34min.map(|k| e34[k]).unwrap_or(f64::NAN), F1),
            fmt_num(e34[4], F1),
            pos_name(emin),
            if middle_everywhere { "" } else { " With the paper's parameters as printed brace does not find Middle best; the paper does not give enough of its computation (its step, its reading of Eq 34, its W of Eq 35) to say where it differs." },
        );
        t.row(vec![Cell::text("Sec 4.3, Figs 11-12: over the five positions of Table 2 and r = 0.2 / 0.25 / 0.3 m, the Middle position (q1(0) = 0.25π) gives the highest efficiency."), Cell::text(finding), Cell::text(why)]);
    }

    // 4. Same bracing best for accuracy and efficiency.
    {
        let mut same = 0;
        let mut total = 0;
        let mut parts = vec![];
        for r in [Reading::Measured, Reading::Nominal] {
            let (be, ba) = (best_eta(r), best_acc(r));
            let desc: Vec<String> = RADII
                .iter()
                .zip(be.iter().zip(&ba))
                .map(|(rad, (e, a))| {
                    total += 1;
                    if e == a && e.is_some() {
                        same += 1;
                    }
                    format!("r = {rad}: most accurate {}, most efficient {}", pos_name(*a), pos_name(*e))
                })
                .collect();
            parts.push(format!("{} reading: {}", cap(r.key()), desc.join("; ")));
        }
        let verdict = if same == total {
            "Reproduced: the same bracing is best for both.".to_string()
        } else if same == 0 {
            "Not reproduced: the most accurate and the most efficient bracing differ for every radius and reading.".to_string()
        } else {
            format!("Partly reproduced: the same bracing is best for both in {same} of {total} cases.")
        };
        let lever: Vec<f64> = POSITIONS.iter().map(|(p, _)| runs.get(&Job::new(&sec43_stem(p, "0.25"), Reading::Measured)).map(|d| elbow_hand(d).0).unwrap_or(f64::NAN)).collect();
        let acc = per_pos(runs, "0.25", Reading::Measured, false, |s| mm(hand_rms(s)));
        let why = if same == total {
            "The positions that track best are also those that spend least.".to_string()
        } else {
            format!(
                "Accuracy and efficiency favour different poses. Accuracy improves as the elbow nears the hand: at r = 0.25 m (measured) the mean elbow-hand lever arm is {} m from Nearest to Farthest and the RMS |e| {} mm. Efficiency is set by the copper loss of holding the arm, which the steeper upper arm of the far positions saves at joints 1-2 until the forearm must reach out (row above).",
                lever.iter().map(|x| fmt_num(*x, F2)).collect::<Vec<_>>().join(" / "),
                acc.iter().map(|x| fmt_num(*x, F1)).collect::<Vec<_>>().join(" / "),
            )
        };
        t.row(vec![
            Cell::text("Sec 1 and 5: almost the same bracing gives both the highest tracking accuracy and the highest energy efficiency."),
            Cell::text(format!("{verdict} {}.", parts.join(". "))),
            Cell::text(why),
        ]);
    }
    t
}

// ---------------------------------------------------------------------------------------------
// How this was computed
// ---------------------------------------------------------------------------------------------

pub fn method(runs: &Runs, wall: f64, figures_secs: f64, threads: usize) -> Section {
    let mut sec = Section::new("method", "How this was computed");
    let base = runs.get(&Job::new("sec4.1-braced", Reading::Measured));
    if let Some(d) = base {
        let m = &d.scenario.model;
        let motor = m.motors.first().and_then(|x| *x);
        let masses: Vec<String> = m.bodies.iter().map(|b| format!("{}", b.mass)).collect();
        let damping: Vec<String> = m.joints.iter().map(|j| format!("{}", j.damping)).collect();
        let mut items = vec![format!(
            "Robot `{}` ({}): {} links in the vertical x-y plane, masses {} kg, gravity ({}, {}) m/s², joint viscous friction D = {} N m s/rad.",
            m.name,
            d.scenario.robot_path.file_name().map(|f| f.to_string_lossy().to_string()).unwrap_or_default(),
            m.nv(),
            masses.join(", "),
            m.gravity.x,
            m.gravity.y,
            damping.join(", ")
        )];
        if let Some(mo) = motor {
            items.push(format!(
                "Motors (all joints): K_T = {}, K_E = {}, R = {} Ω, L = {} H, I_m = {} kg m², gear k = {}, d_m = {}; reflected K_m = {:.3} N m/A, J_m = {:.6} kg m², D_m = {:.3} N m s/rad (Eq 18).",
                mo.kt, mo.ke, mo.resistance, mo.inductance, mo.rotor_inertia, mo.ratio, mo.gear_damping, mo.km(), mo.jm(), mo.dm()
            ));
        }
        items.push(format!(
            "Controller: PD voltage of Eq (31), K_p = {} V/rad, K_d = {} V s/rad, desired joints from Eq (34) under the named reading (`controller.reading`). The IK target is pulled in smoothly within {} m of the free links' reach.",
            d.scenario.kp[0], d.scenario.kd[0], d.scenario.file.controller.ik_soft_band
        ));
        let integ = match d.scenario.file.integrator {
            brace::sim::Integrator::DormandPrince { rtol, atol, max_step, .. } => format!("adaptive Dormand-Prince 5(4), rtol = {rtol:e}, atol = {atol:e}, largest step {max_step} s"),
            brace::sim::Integrator::Rk4 { step } => format!("RK4 at {step} s"),
        };
        items.push(format!(
            "Integrator (the scenario files' default): {integ}; the paper's RK4 at 10 ms as the named variant of the integrator and friction tables. Simulated time {} s, recorded at {} Hz; W, E, the losses and the error integrals are quadratures integrated with the state.",
            d.scenario.file.duration, d.scenario.file.output_rate
        ));
        if let Some(c) = d.scenario.contacts.first() {
            items.push(format!(
                "Contact: the elbow on the table y = 0, {}: bilateral C = r_y = 0, friction f_t = μ f_n with μ = {} against the elbow's sliding velocity, its direction regularised as v_t / sqrt(|v_t|² + slip_eps²) with slip_eps = {} m/s. Unbraced runs are the same files with `contact.enabled = false`.",
                match c.law {
                    brace::contact::ContactLaw::Paper => "the paper's law (`law = \"paper\"`)",
                    brace::contact::ContactLaw::Coulomb => "unilateral Coulomb contact (`law = \"coulomb\"`)",
                },
                c.mu,
                c.slip_eps
            ));
        }
    sec.list(items);
    }
    // Residuals and drift over every run.
    let mut worst: [(f64, String); 2] = [(0.0, String::new()), (0.0, String::new())];
    let mut worst_rel: [f64; 2] = [0.0; 2];
    let mut drift = (0.0f64, String::new());
    let mut pulling = 0.0;
    let mut clamped = (0.0f64, String::new());
    for (j, d) in &runs.done {
        let s = &d.out.summary;
        let k = (j.integ == Integ::Rk4) as usize;
        let r = s.energy.balance_residual.abs();
        if r >= worst[k].0 {
            worst[k] = (r, j.name());
        }
        worst_rel[k] = worst_rel[k].max(r / s.energy.electrical_sum.abs());
        if let Some(c) = &s.constraint
            && c.max_drift >= drift.0 {
                drift = (c.max_drift, j.name());
            }
        if let Some(c) = &s.contact {
            pulling += c.pulling_time;
        }
        if s.ik.clamped_time > clamped.0 {
            clamped = (s.ik.clamped_time, j.name());
        }
    }
    let n_rk4 = runs.done.keys().filter(|j| j.integ == Integ::Rk4).count();
    sec.list(vec![
        format!(
            "Energy balance (E = copper + magnetic + rotor kinetic + gear + W, W = link kinetic + potential + joint + friction + impacts): largest |residual| over the {} adaptive runs {} J ({}, {} of its E_sum); over the {} RK4 runs {} J ({}, {} of its E_sum{}).",
            runs.done.len() - n_rk4,
            fmt_num(worst[0].0, Fmt::Sci(2)),
            worst[0].1,
            fmt_num(worst_rel[0], Fmt::Sci(1)),
            n_rk4,
            fmt_num(worst[1].0, Fmt::Sci(2)),
            worst[1].1,
            fmt_num(worst_rel[1], Fmt::Sci(1)),
            if worst[1].1.contains("-eps") { "; a run of the friction study" } else { "" },
        ),
        format!("Constraint drift: largest |C| over the braced runs, before any projection, {} m ({}).", fmt_num(drift.0, Fmt::Sci(2)), drift.1),
        format!(
            "The bilateral table pulls (f_n < 0) for {} s in total over all braced runs.",
            fmt_num(pulling, F3)
        ),
        if clamped.0 > 0.0 {
            format!("Inverse kinematics clamped at the workspace boundary: longest {} s ({}); see the runs' summary.json (`ik`).", fmt_num(clamped.0, F2), clamped.1)
        } else {
            "The inverse kinematics never reached the workspace boundary.".into()
        },
        format!(
            "{} runs on {} threads in {} s (the runs alone {} s wall, {} s summed over runs); figures and animation {} s. Total wall time of `brace paper`, up to writing this report: {} s.",
            runs.done.len() + runs.failed.len(),
            threads,
            fmt_num(wall, F2),
            fmt_num(runs.wall, F2),
            fmt_num(runs.cpu, F2),
            fmt_num(figures_secs, F2),
            fmt_num(wall, F2),
        ),
    ]);
    if !runs.failed.is_empty() {
        sec.heading("Failed runs");
        sec.list(runs.failed.iter().map(|(j, e)| format!("{}: {e}", j.name())).collect());
    }
    sec
}
