//! The MuJoCo testbed is a faithful world: the pinch presses with 2.06 / 2.54 N, holds without
//! creep at rest and under 30 % of the friction limit, slides with μ_true within 1 % of the
//! measured normal forces (and those within 2.5 % of the pinch model's) in every direction,
//! and executes the §IX-A plan at μ_true = μ_plan (at 500 Hz, T₁ on a control tick) to
//! within what a 2 % friction error and the plan's own μ-sensitivity explain.
use mujoco_rs::prelude::*;
use nalgebra::Vector3;
use slidegrasp::planning::{Phase, PlanRequest, plan};
use slidegrasp::simulation::{
    ExecutionOptions, ExecutionReport, Integrator, JointReference, KEYFRAME_Q, RefPoint, Testbed,
    TestbedParams, execute,
};

const Q: [f64; 3] = KEYFRAME_Q;

fn hold(tb: &mut Testbed, steps: usize) -> (f64, f64) {
    let q = Vector3::from(Q);
    let (mut top, mut bottom) = (0.0, 0.0);
    for k in 0..steps {
        if k % 2 == 0 {
            tb.control(&q, &Vector3::zeros(), &Vector3::zeros(), 2500.0, 100.0);
        }
        tb.step();
        let (a, b) = tb.pad_normal_forces();
        top += a;
        bottom += b;
    }
    (top / steps as f64, bottom / steps as f64)
}

#[test]
fn the_model_file_is_current_and_holds_the_plate_in_stock_mujoco() {
    let params = TestbedParams::default();
    let file = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/wam146_pinch.xml"
    ))
    .unwrap();
    assert_eq!(
        file,
        params.mjcf(Some(Q)),
        "models/wam146_pinch.xml is stale: run `slidegrasp model --out models/wam146_pinch.xml --force`"
    );
    let model = MjModel::from_xml_string(&file).unwrap();
    let mut data = model.make_data();
    data.reset_keyframe(0).unwrap();
    let q0 = data.qpos().to_vec();
    for _ in 0..1000 {
        data.step();
    }
    let q1 = data.qpos().to_vec();
    // arm and plate x/y/θ unchanged; vertically the pads settle into the plate by MuJoCo's
    // soft-contact depth (measured 1.1 mm for the top finger, 0.5 mm for the plate)
    for i in [0, 1, 2, 4, 5, 6] {
        assert!(
            (q1[i] - q0[i]).abs() < 1e-6,
            "qpos[{i}] moved {} ",
            q1[i] - q0[i]
        );
    }
    assert!(
        q1[7].abs() < 2e-3 && q1[3].abs() < 2e-3,
        "plate and top finger stay in the pinch: {q1:?}"
    );
}

#[test]
fn static_grasp_normal_forces_and_no_creep() {
    let params = TestbedParams::default();
    let (f1, f2) = (params.pinch.f_n1().abs(), params.pinch.f_n2());
    for r_b in [
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(-0.011, -0.022, 2.86),
        Vector3::new(0.03, 0.0, 1.0),
    ] {
        let mut tb = Testbed::new(&params).unwrap();
        tb.place(&Vector3::from(Q), &r_b);
        hold(&mut tb, 200);
        let r0 = tb.relative_pose();
        let (top, bottom) = hold(&mut tb, 1000);
        assert!((top / f1 - 1.0).abs() < 0.02, "top pad {top} N vs {f1}");
        assert!(
            (bottom / f2 - 1.0).abs() < 0.02,
            "bottom pad {bottom} N vs {f2}"
        );
        let creep = 1e3 * (tb.relative_pose() - r0).xy().norm(); // mm over 1 s
        eprintln!(
            "at rest at {:?}: {top:.4} / {bottom:.4} N, creep {creep:.5} mm/s",
            r_b.as_slice()
        );
        assert!(creep < 0.05, "creep {creep} mm/s at {r_b}");
    }
}

#[test]
fn no_creep_while_the_hand_accelerates_at_30_percent_of_the_friction_limit() {
    let params = TestbedParams::default();
    let arm = slidegrasp::arm::Planar3R::new(params.arm.clone()).unwrap();
    // joint 1 accelerates then decelerates: pad acceleration ≈ 0.3 μ Σf_N / m
    let limit = params.mu_true * (params.pinch.f_n1().abs() + params.pinch.f_n2()) / params.pinch.m;
    let reach = arm.forward(&Vector3::from(Q)).xy().norm();
    let alpha = 0.28 * limit / reach;
    let r_b = Vector3::new(-0.011, -0.022, 2.86);
    let dt = 0.002;
    let points: Vec<RefPoint> = (0..=250)
        .map(|k| {
            let t = k as f64 * dt;
            let (acc, w, dq) = if t < 0.25 {
                (alpha, alpha * t, 0.5 * alpha * t * t)
            } else {
                let u = t - 0.25;
                (
                    -alpha,
                    alpha * (0.25 - u),
                    alpha * (0.03125 + 0.25 * u - 0.5 * u * u),
                )
            };
            let q = Vector3::new(Q[0] + dq, Q[1], Q[2]);
            RefPoint {
                t,
                phase: Phase::Stick1,
                q,
                qd: Vector3::new(w, 0.0, 0.0),
                qdd: Vector3::new(acc, 0.0, 0.0),
                q_f: arm.forward(&q),
                r_b,
            }
        })
        .collect();
    let reference = JointReference::from_points(points).unwrap();
    let mut tb = Testbed::new(&params).unwrap();
    let rep = execute(
        &mut tb,
        &reference,
        &ExecutionOptions {
            hold: 0.0,
            ..ExecutionOptions::default()
        },
    )
    .unwrap();
    let moved = rep.creep_stick1[0];
    assert!(moved / 0.5 < 0.05, "creep {moved} mm over 0.5 s");
}

#[test]
fn sliding_friction_matches_mu_true_in_every_direction() {
    // A plate set sliding at 0.3 m/s in the still hand, in six directions: the deceleration
    // over the slide from 0.25 to 0.05 m/s gives the friction coefficient against the pads'
    // measured normal forces (μ_true within 1 %; measured −0.67…+0.45 %). Those forces dip
    // while the plate slides free: MuJoCo's soft contacts part as they slide and the press
    // slide, undamped (`simulation::PRESS_DAMPING`), follows with the pad's inertia; they
    // stay within 2.5 % of eq. 27/37 (measured −2.35 %), so the friction force is within
    // 3 % of μ_true's (measured −1.9…−3.0 %, at 0° and 180° at the bound). `cargo test --release --test testbed sliding
    // -- --nocapture` prints them.
    let params = TestbedParams::default();
    let sum_n = params.pinch.f_n1().abs() + params.pinch.f_n2();
    for k in 0..6 {
        let b = k as f64 * std::f64::consts::PI / 3.0;
        let mut tb = Testbed::new(&params).unwrap();
        tb.place(&Vector3::from(Q), &Vector3::new(0.0, 0.0, 0.3));
        hold(&mut tb, 300);
        tb.set_relative_velocity(&Vector3::new(0.3 * b.cos(), 0.3 * b.sin(), 0.0));
        // (time, slip speed, the pads' summed normal force)
        let mut slide = Vec::new();
        let q = Vector3::from(Q);
        for s in 0..200 {
            if s % 2 == 0 {
                tb.control(&q, &Vector3::zeros(), &Vector3::zeros(), 2500.0, 100.0);
            }
            tb.step();
            let (top, bottom) = tb.pad_normal_forces();
            slide.push((tb.time(), tb.relative_velocity().xy().norm(), top + bottom));
        }
        // deceleration averaged over the slide from 0.25 to 0.05 m/s (single steps chatter)
        let mid: Vec<_> = slide
            .iter()
            .filter(|(_, v, _)| *v < 0.25 && *v > 0.05)
            .collect();
        let (t0, v0, _) = mid[0];
        let (t1, v1, _) = mid[mid.len() - 1];
        let force = (v0 - v1) / (t1 - t0) * params.pinch.m;
        let normal = mid.iter().map(|s| s.2).sum::<f64>() / mid.len() as f64;
        let (mu_eff, n_dev) = (force / normal, normal / sum_n - 1.0);
        let f_dev = force / (params.mu_true * sum_n) - 1.0;
        eprintln!(
            "sliding at {:.0}°: μ_eff / μ_true − 1 = {:+.2} %, normal force {:+.2} %, friction force {:+.2} %",
            b.to_degrees(),
            100.0 * (mu_eff / params.mu_true - 1.0),
            100.0 * n_dev,
            100.0 * f_dev
        );
        let at = b.to_degrees();
        assert!(
            (mu_eff / params.mu_true - 1.0).abs() < 0.01,
            "direction {at:.0}°: μ_eff = {mu_eff}"
        );
        assert!(
            n_dev.abs() < 0.025,
            "direction {at:.0}°: normal force {normal} N"
        );
        assert!(
            f_dev.abs() < 0.03,
            "direction {at:.0}°: friction force {force} N"
        );
        assert!(slide.last().unwrap().1 < 1e-3, "slide stops");
    }
}

#[test]
fn one_shot_section_ix_a_with_exact_friction_slides_as_planned() {
    // At the paper's 500 Hz, with the plan's samples aligned so that T₁ falls on a control
    // tick (`align_slide_start`, the default). This test prints its figures: `cargo test
    // --release --test testbed one_shot -- --nocapture`.
    let req = PlanRequest::section_ix_a();
    let p = plan(&req).unwrap();
    let reference = JointReference::from_plan(&p);
    let mut tb = Testbed::new(&TestbedParams::default()).unwrap();
    let opts = ExecutionOptions::default();
    let rep = execute(&mut tb, &reference, &opts).unwrap();
    eprintln!(
        "one shot at 500 Hz, rk4: {:.2} mm / {:.2} deg, slides {:.2} of {:.2} mm",
        rep.final_error_mm, rep.final_error_deg, rep.slide_mm[0], rep.slide_mm[1]
    );
    // One shot at μ_true = μ_plan misses by less than a friction error of 2 % explains: the
    // pads slide with μ_true against normal forces within 2.5 % of the model's (the test
    // above), and the plan's final grasp moves by |∂r/∂μ| per unit μ (its own sensitivity,
    // from the forward model).
    let d = p.sensitivity.d_r_final_d_mu.unwrap();
    let d_xy = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let bound_mm = 1e3 * d_xy * 0.02 * req.params.mu;
    let bound_deg = d[2].abs().to_degrees() * 0.02 * req.params.mu;
    assert!(
        rep.final_error_mm <= bound_mm && rep.final_error_deg <= bound_deg.max(0.5),
        "{} mm (bound {bound_mm}) {} deg (bound {bound_deg})",
        rep.final_error_mm,
        rep.final_error_deg
    );
    // RK4 integrates the slide to the plan's length within 1 % (a first-order step lags the
    // friction that turns within it: `implicitfast` at the same 1 ms falls > 4 % short)
    let short = |r: &ExecutionReport| 1.0 - r.slide_mm[0] / r.slide_mm[1];
    assert!(short(&rep).abs() < 0.01, "slides {:?} mm", rep.slide_mm);
    let mut euler = Testbed::new(&TestbedParams {
        integrator: Integrator::Implicitfast,
        ..TestbedParams::default()
    })
    .unwrap();
    let first_order = execute(&mut euler, &reference, &opts).unwrap();
    eprintln!(
        "implicitfast: {:.2} mm, slides {:.2} mm",
        first_order.final_error_mm, first_order.slide_mm[0]
    );
    assert!(
        short(&first_order) > 0.04,
        "slides {:?} mm",
        first_order.slide_mm
    );
    // the hand follows the plan to a fraction of a millimetre
    assert!(
        rep.tracking_mean_abs[0] < 0.5
            && rep.tracking_mean_abs[1] < 0.5
            && rep.tracking_mean_abs[2] < 0.1,
        "{:?}",
        rep.tracking_mean_abs
    );
    assert!(
        rep.creep_stick1[0] < 0.01,
        "no slip before T1: {:?}",
        rep.creep_stick1
    );
    // a world 1/16 less frictional overshoots by centimetres: the loop, not one shot, is the bar
    let mut tb = Testbed::new(&TestbedParams {
        mu_true: 0.15,
        ..TestbedParams::default()
    })
    .unwrap();
    let over = execute(&mut tb, &reference, &ExecutionOptions::default()).unwrap();
    assert!(
        over.final_error_mm > 5.0 && over.slide_mm[0] > over.slide_mm[1],
        "{over:?}"
    );
}

#[test]
fn bad_testbed_parameters_are_errors() {
    let e = Testbed::new(&TestbedParams {
        mu_true: -0.1,
        ..TestbedParams::default()
    })
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("mu_true"), "{e}");
    let e = Testbed::new(&TestbedParams {
        timestep: 0.002,
        ..TestbedParams::default()
    })
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("timestep") && e.contains("0.001"), "{e}");
    let e = JointReference::from_csv("t,phase\n0,stick1\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing column"), "{e}");
}

#[test]
fn the_soft_sphere_pads_meet_the_soft_finger_limit_surface() {
    use slidegrasp::simulation::{PadModel, ProbeOptions, identify_limit_surface_with};
    let params = TestbedParams {
        pad_model: PadModel::SoftSphere,
        ..TestbedParams::default()
    };
    // compared at the twist the plate realized, every steady slip of the soft-sphere pads at
    // γ = 0 meets A(0)'s wrench: measured 0.38° and 0.18 % worst (the servo leaves the
    // translation ~60 % short of its command, the rotation ~4 %; judged at the commanded
    // twist the mixed slips were 14.2-15.2° off)
    let probes = identify_limit_surface_with(&params, 0.0, &ProbeOptions::default()).unwrap();
    assert!(probes.len() >= 8 + 2 + 24);
    for p in &probes {
        assert!(
            p.radial_error.abs() < 0.005 && p.direction_error_deg < 0.5,
            "{}: {} {}°",
            p.kind,
            p.radial_error,
            p.direction_error_deg
        );
        if p.kind.starts_with("COR") {
            assert!(p.commanded_direction_error_deg > 10.0, "{}", p.kind);
        }
    }
    // with half the servo gain the plate lags further, the pure translations stick (the servo
    // cannot overcome μΣf_N within its command), and the mixed slips still meet the model
    // at their realized twist: measured 0.32° worst
    let soft = ProbeOptions {
        servo_tau: 0.004,
        ..ProbeOptions::default()
    };
    for p in identify_limit_surface_with(&params, 0.0, &soft).unwrap() {
        if p.kind.starts_with("COR") {
            assert!(
                p.radial_error.abs() < 0.005 && p.direction_error_deg < 0.5,
                "{}: {} {}°",
                p.kind,
                p.radial_error,
                p.direction_error_deg
            );
        }
    }
}

#[test]
fn the_pressure_patch_shears_pad_2_as_the_numeric_limit_surface() {
    use slidegrasp::simulation::{PadModel, identify_limit_surface};
    let params = TestbedParams {
        pad_model: PadModel::PressurePatch,
        ..TestbedParams::default()
    };
    let (f1, f2) = (params.pinch.f_n1().abs(), params.pinch.f_n2());
    for r_b in [Vector3::new(0.0, 0.0, 0.0), Vector3::new(0.03, 0.0, 1.0)] {
        let mut tb = Testbed::new(&params).unwrap();
        tb.place(&Vector3::from(Q), &r_b);
        hold(&mut tb, 300);
        let r0 = tb.relative_pose();
        let (top, bottom) = hold(&mut tb, 1000);
        let creep = 1e3 * (tb.relative_pose() - r0).xy().norm();
        eprintln!(
            "pressure patch at {:?}: {top:.4} / {bottom:.4} N, creep {creep:.5} mm/s",
            r_b.as_slice()
        );
        assert!(
            (top / f1 - 1.0).abs() < 0.02 && (bottom / f2 - 1.0).abs() < 0.02,
            "{top} {bottom}"
        );
        assert!(creep < 0.05, "creep {creep} mm/s at {r_b}");
    }
    let sphere = TestbedParams {
        pad_model: PadModel::SoftSphere,
        ..TestbedParams::default()
    };
    let sphere = identify_limit_surface(&sphere, 0.02).unwrap();
    let patch = identify_limit_surface(&params, 0.02).unwrap();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let dirs: Vec<f64> = patch
        .iter()
        .map(|p| p.numeric_direction_error_deg)
        .collect();
    let worst_radial = patch
        .iter()
        .map(|p| p.numeric_radial_error.abs())
        .fold(0.0, f64::max);
    // measured 2.01° mean and 3.2 % worst against the integrated surface at γ = 0.02 m
    assert!(
        mean(&dirs) < 3.0 && worst_radial < 0.05,
        "{} {worst_radial}",
        mean(&dirs)
    );
    // a slide along x′ meets pad 2's κ moment (eq. 47): the patch within 1°, the sphere pads
    // (no shear) 5.5° off
    for (s, p) in sphere.iter().zip(&patch) {
        if p.kind == "translation 0 deg" || p.kind == "translation 180 deg" {
            assert!(
                p.numeric_direction_error_deg < 1.0 && s.numeric_direction_error_deg > 4.0,
                "{}: patch {}°, sphere {}°",
                p.kind,
                p.numeric_direction_error_deg,
                s.numeric_direction_error_deg
            );
        }
    }
}

#[test]
fn the_default_pads_are_the_sheared_sphere_and_meet_a_gamma() {
    use slidegrasp::simulation::{PadModel, identify_limit_surface};
    let params = TestbedParams::default();
    assert_eq!(params.pad_model, PadModel::ShearedSphere);
    let (f1, f2) = (params.pinch.f_n1().abs(), params.pinch.f_n2());
    let mut tb = Testbed::new(&params).unwrap();
    tb.place(&Vector3::from(Q), &Vector3::new(0.03, 0.0, 1.0));
    hold(&mut tb, 300);
    let r0 = tb.relative_pose();
    let (top, bottom) = hold(&mut tb, 1000);
    let creep = 1e3 * (tb.relative_pose() - r0).xy().norm();
    assert!(
        (top / f1 - 1.0).abs() < 0.02 && (bottom / f2 - 1.0).abs() < 0.02 && creep < 0.05,
        "{top} {bottom} N, creep {creep} mm/s"
    );
    // pad 2's ellipsoid at its centre of pressure is A(γ): measured 0.42° mean, 0.86° and
    // 0.39 % worst at γ = 0.02 m (the soft spheres at the pad centre: 4.51°, 7.25°, 6.5 %).
    // Issue 26's targets: mean direction error ≤ 2° at γ = 0 and ≤ 5° at 0.02 m, radial
    // ≤ 5 % at both; every probe is held to tighter bounds than those.
    for (gamma, mean_target) in [(0.0, 2.0), (0.02, 5.0)] {
        let probes = identify_limit_surface(&params, gamma).unwrap();
        let mean = probes.iter().map(|p| p.direction_error_deg).sum::<f64>() / probes.len() as f64;
        eprintln!("default pads at γ = {gamma} m: {mean:.2}° mean");
        assert!(mean <= mean_target, "γ {gamma}: {mean}° mean");
        for p in &probes {
            assert!(
                p.direction_error_deg < 1.5 && p.radial_error.abs() < 0.01,
                "γ {gamma}, {}: {}° {}",
                p.kind,
                p.direction_error_deg,
                p.radial_error
            );
        }
    }
}

#[test]
fn the_patch_pad_model_is_an_independent_check() {
    use slidegrasp::simulation::{PadModel, identify_limit_surface};
    let params = TestbedParams {
        pad_model: PadModel::Patch,
        ..TestbedParams::default()
    };
    let mut tb = Testbed::new(&params).unwrap();
    tb.place(&Vector3::from(Q), &Vector3::new(0.01, -0.01, 0.5));
    hold(&mut tb, 300);
    let (top, bottom) = hold(&mut tb, 500);
    assert!(
        (top / params.pinch.f_n1().abs() - 1.0).abs() < 0.02
            && (bottom / params.pinch.f_n2() - 1.0).abs() < 0.02,
        "{top} {bottom}"
    );
    let probes = identify_limit_surface(&params, 0.0).unwrap();
    for p in &probes {
        if p.kind.starts_with("translation") {
            assert!(
                p.radial_error.abs() < 0.01,
                "{}: {}",
                p.kind,
                p.radial_error
            );
        }
        if p.kind.starts_with("rotation") {
            // seven points over-predict torsion (measured +21.8 % vs c = 0.63, +15.1 % vs the
            // uniform disk's 2a/3): MuJoCo's soft cone lifts the faster-sliding ring's normal
            // force (simulation::PRESSURE_PATCH_SOLREF)
            assert!(
                p.radial_error > 0.1 && p.radial_error < 0.35,
                "{}: {}",
                p.kind,
                p.radial_error
            );
        }
    }
}

#[test]
fn the_hand_meets_the_planned_velocity_across_the_acceleration_jumps() {
    // The plate is stuck until T₁ and, once sliding, keeps any velocity error the hand had
    // then; so at the control tick after each acceleration jump (T₁, T₁+T₂) the joint
    // velocities' tracking error must not change across it by the jump times the time since
    // it (what a held q̈(t) leaves: up to the jump times a control period). A 1.9 mm
    // correction, where that matters most (measured with q̈(t) held: the error stepped by
    // 0.17 rad/s across T₁, and the plate slid 1.4 mm too far).
    let req = PlanRequest {
        r_init: Vector3::new(0.01309, 0.00004, 180.02f64.to_radians()),
        r_goal: Vector3::new(0.015, 0.0, std::f64::consts::PI),
        params: slidegrasp::pinch::PinchParams {
            mu: 0.1517,
            ..Default::default()
        },
        ..PlanRequest::section_ix_a()
    };
    let p = plan(&req).unwrap();
    let reference = JointReference::from_plan(&p);
    let mut tb = Testbed::new(&TestbedParams {
        mu_true: 0.15,
        ..TestbedParams::default()
    })
    .unwrap();
    let rep = execute(&mut tb, &reference, &ExecutionOptions::default()).unwrap();
    let knots = [
        (p.lead_in + p.vars.t1, Phase::Stick1, Phase::Slide),
        (
            p.lead_in + p.vars.t1 + p.vars.t2,
            Phase::Slide,
            Phase::Stick2,
        ),
    ];
    for (knot, from, to) in knots {
        // the last sample of the phase before the jump and the first of the one after (a
        // sample at the knot, or within 1e-6 of an interval of it, opens the later phase)
        let before = p.samples.iter().rev().find(|s| s.phase == from).unwrap();
        let after = p.samples.iter().find(|s| s.phase == to).unwrap();
        let jump = (after.joints.qdd - before.joints.qdd).amax();
        let period = 1.0 / ExecutionOptions::default().control_rate;
        let error =
            |s: &slidegrasp::simulation::SimSample| Vector3::from(s.qd) - reference.at(s.t).qd;
        let k = rep.samples.iter().position(|s| s.t > knot + 1e-9).unwrap();
        let step = (error(&rep.samples[k]) - error(&rep.samples[k - 1])).amax();
        assert!(
            step <= 0.1 * jump * period,
            "joint speed error changed by {step} rad/s across the jump of {jump} rad/s^2 at {knot}"
        );
    }
}

#[test]
fn a_run_mujoco_declares_unstable_is_an_error_not_a_result() {
    // Links of 1 mg without armature under a 10⁶ s⁻² position gain: MuJoCo meets a huge
    // acceleration, resets its state and goes on, and the reset plate reported a final
    // error of 0.0 mm.
    let p = plan(&PlanRequest::section_ix_a()).unwrap();
    let params = TestbedParams {
        link_mass: [1e-6; 3],
        joint_armature: [0.0; 3],
        joint_damping: [0.0; 3],
        ..TestbedParams::default()
    };
    let mut tb = Testbed::new(&params).unwrap();
    let opts = ExecutionOptions {
        kp: 1e6,
        kd: 2e3,
        ..ExecutionOptions::default()
    };
    let e = execute(&mut tb, &JointReference::from_plan(&p), &opts)
        .expect_err("an unstable run must not report a grasp")
        .to_string();
    assert!(e.contains("unstable") && e.contains("reset"), "{e}");
    // the same testbed at gains it can take runs: `place` clears MuJoCo's warnings
    let gentle = ExecutionOptions {
        kp: 400.0,
        kd: 40.0,
        ..ExecutionOptions::default()
    };
    let rep = execute(&mut tb, &JointReference::from_plan(&p), &gentle);
    assert!(rep.is_ok(), "{rep:?}");
}

#[test]
fn a_limit_surface_probe_mujoco_declares_unstable_is_an_error() {
    // The same 1 mg links under identify-ls's fixed gains: MuJoCo resets the state, and the
    // probes reported radial errors of 10⁵-10⁶ as measurements.
    use slidegrasp::simulation::identify_limit_surface;
    let params = TestbedParams {
        link_mass: [1e-6; 3],
        joint_armature: [0.0; 3],
        joint_damping: [0.0; 3],
        ..TestbedParams::default()
    };
    let e = identify_limit_surface(&params, 0.0)
        .expect_err("an unstable probe must not report a wrench")
        .to_string();
    assert!(
        e.contains("probe 'translation 0 deg'") && e.contains("unstable") && e.contains("reset"),
        "{e}"
    );
}
