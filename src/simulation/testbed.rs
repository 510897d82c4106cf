//! Executing a planned joint trajectory in MuJoCo and measuring the grasp.
use std::time::Instant;

use mujoco_rs::prelude::*;
use nalgebra::{Matrix3, Vector3};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;

use super::friction_map::PadFriction;
use super::model::{PadModel, TestbedParams};
use super::reference::JointReference;
use crate::arm::Planar3R;
use crate::dynamics::{grasp_error, wrap_angle};
use crate::error::{Error, Result, check};
use crate::feedback::{
    ActuationKind, FeedbackMode, FeedbackOptions, FeedbackSample, FeedbackSummary, ForceFinger,
    SlideController, SlideReference, VisionSensor, world_relative,
};

/// The simulated robot, gripper and plate.
pub struct Testbed {
    data: MjData<Box<MjModel>>,
    params: TestbedParams,
    arm: Planar3R,
    plate_qpos: usize,
    plate_dof: usize,
    press_qpos: usize,
    pad_top: Vec<i32>,
    pad_bottom: Vec<i32>,
    nv: usize,
    full_m: Vec<f64>,
    /// [`PadModel::ShearedSphere`]: the bottom sphere's geom, the ratio `−f_g/f_N2` that puts
    /// it at pad 2's centre of pressure, and its height.
    pressure_centre: Option<(usize, f64, f64)>,
    /// The friction map's pattern and the pads' geoms with their friction at μ_true.
    friction_map: Option<PadFriction>,
}

pub(super) fn mj_err(what: &str, e: impl std::fmt::Display) -> Error {
    Error::SolverFailed {
        solver: "MuJoCo",
        status: format!("{what}: {e}"),
    }
}

impl Testbed {
    /// Builds the model from `params` and loads it.
    pub fn new(params: &TestbedParams) -> Result<Self> {
        params.validate()?;
        let model = MjModel::from_xml_string(&params.mjcf(None))
            .map_err(|e| mj_err("loading the generated MJCF", e))?;
        let id = |t: MjtObjBase, name: &str| {
            model
                .name_to_id(t, name)
                .ok_or_else(|| mj_err("model", format!("no {name}")))
        };
        let jx = id(MjtObjBase::mjOBJ_JOINT, "plate_x")?;
        let jp = id(MjtObjBase::mjOBJ_JOINT, "finger_press")?;
        // a pad is one geom `pad_top` or several `pad_top_k` (the patch model)
        let geoms = |prefix: &str| -> Vec<i32> {
            std::iter::once(prefix.to_string())
                .chain((0..16).map(|k| format!("{prefix}_{k}")))
                .filter_map(|n| model.name_to_id(MjtObjBase::mjOBJ_GEOM, &n))
                .map(|i| i as i32)
                .collect()
        };
        let (pad_top, pad_bottom) = (geoms("pad_top"), geoms("pad_bottom"));
        if pad_top.is_empty() || pad_bottom.is_empty() {
            return Err(mj_err("model", "no pad geoms"));
        }
        let plate_qpos = model.jnt_qposadr()[jx] as usize;
        let plate_dof = model.jnt_dofadr()[jx] as usize;
        let press_qpos = model.jnt_qposadr()[jp] as usize;
        let nv = model.ffi().nv as usize;
        let pressure_centre = (params.pad_model == PadModel::ShearedSphere).then(|| {
            let g = pad_bottom[0] as usize;
            let p = &params.pinch;
            (g, -p.f_g() / p.f_n2(), model.geom_pos()[g][2])
        });
        let friction_map = params.friction_map.map(|m| {
            let base = pad_top
                .iter()
                .chain(&pad_bottom)
                .map(|&g| (g as usize, model.geom_friction()[g as usize]))
                .collect();
            PadFriction {
                pattern: m.pattern(),
                base,
            }
        });
        let data = MjData::new(Box::new(model));
        Ok(Self {
            friction_map,
            data,
            params: params.clone(),
            arm: Planar3R::new(params.arm.clone())?,
            plate_qpos,
            plate_dof,
            press_qpos,
            pad_top,
            pad_bottom,
            nv,
            full_m: vec![0.0; nv * nv],
            pressure_centre,
        })
    }

    /// The parameters it was built from.
    pub fn params(&self) -> &TestbedParams {
        &self.params
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.data.time()
    }

    /// Puts the arm at rest at `q` and the plate at rest at body-frame grasp `r_b` in the pinch.
    pub fn place(&mut self, q: &Vector3<f64>, r_b: &Vector3<f64>) {
        self.data.reset();
        let phi = -r_b.z;
        let (s, c) = phi.sin_cos();
        // plate CM in the hand frame: p = −R(φ) r_xy
        let px = -(c * r_b.x - s * r_b.y);
        let py = -(s * r_b.x + c * r_b.y);
        let (pq, fq) = (self.plate_qpos, self.press_qpos);
        let qpos = self.data.qpos_mut();
        qpos[..3].copy_from_slice(q.as_slice());
        qpos[fq] = 0.0;
        qpos[pq] = px;
        qpos[pq + 1] = py;
        qpos[pq + 2] = phi;
        qpos[pq + 3] = 0.0;
        self.data.qvel_mut().fill(0.0);
        let press = -self.params.press_force();
        self.data.ctrl_mut()[3] = press;
        self.follow_pressure_centre();
        self.data.forward();
    }

    /// [`PadModel::ShearedSphere`]: moves the bottom pad's sphere to pad 2's centre of pressure
    /// for the plate's CM at `p` (hand frame, the pad centre at the origin). The plate's moment
    /// balance about the pad centre (eq. 33-34: pad 1's load through the centre, the weight
    /// `f_g` at the CM) puts pad 2's resultant at `−(f_g/f_N2) p`, 19 % of the way towards the
    /// CM for Table II; the soft-finger ellipsoid acting there is the sheared A(γ) of eq. 45-50
    /// exactly (`m_z = m_{z,e} + κ f_{x,e}` is the moment of its force about the pad centre).
    fn follow_pressure_centre(&mut self) {
        if let Some((g, ratio, z)) = self.pressure_centre {
            let q = self.data.qpos();
            let (px, py) = (q[self.plate_qpos], q[self.plate_qpos + 1]);
            // SAFETY: only a geom's position changes; no size, count or address does
            unsafe { self.data.model_mut() }.geom_pos_mut()[g] = [ratio * px, ratio * py, z];
        }
    }

    /// Arm joint positions and velocities.
    pub fn joints(&self) -> (Vector3<f64>, Vector3<f64>) {
        let q = self.data.qpos();
        let v = self.data.qvel();
        (
            Vector3::new(q[0], q[1], q[2]),
            Vector3::new(v[0], v[1], v[2]),
        )
    }

    /// The body-frame grasp `r_fᴮ` (pad centre relative to the plate) from the plate's joints.
    pub fn relative_pose(&self) -> Vector3<f64> {
        let q = self.data.qpos();
        let (px, py, phi) = (
            q[self.plate_qpos],
            q[self.plate_qpos + 1],
            q[self.plate_qpos + 2],
        );
        let (s, c) = phi.sin_cos();
        // r = R(φ)ᵀ(−p), r_θ = −φ
        Vector3::new(-(c * px + s * py), -(-s * px + c * py), -phi)
    }

    /// Sets the plate's velocity relative to the hand (hand-frame axes, `[ẋ, ẏ, θ̇]`), as an
    /// impulse would; used to measure the sliding friction.
    pub fn set_relative_velocity(&mut self, v: &Vector3<f64>) {
        let d = self.plate_dof;
        let qvel = self.data.qvel_mut();
        qvel[d] = v.x;
        qvel[d + 1] = v.y;
        qvel[d + 2] = v.z;
    }

    /// Servoes the plate's relative velocity to `v` (as [`Testbed::set_relative_velocity`]) by
    /// a generalized force with time constant `tau` (s), for this step; returns that force
    /// (N, N, N·m about the plate CM, hand axes). In steady sliding it balances the friction.
    pub fn servo_plate(&mut self, v: &Vector3<f64>, tau: f64) -> Vector3<f64> {
        let d = self.plate_dof;
        let (m, i) = (self.params.pinch.m, self.params.pinch.inertia);
        let e = v - self.relative_velocity();
        let f = Vector3::new(m * e.x / tau, m * e.y / tau, i * e.z / tau);
        let applied = self.data.qfrc_applied_mut();
        applied[d] = f.x;
        applied[d + 1] = f.y;
        applied[d + 2] = f.z;
        f
    }

    /// `ḋ`, the rate of the hand's pose relative to the plate in world axes
    /// (`d = q_f − q_o = −R(θ_f) p`, `θ_d = −φ` for the plate at `p`, `φ` in the hand frame):
    /// what a slip sensor at the pads measures.
    pub fn relative_rate(&self) -> Vector3<f64> {
        let q = self.data.qpos();
        let (px, py) = (q[self.plate_qpos], q[self.plate_qpos + 1]);
        let v = self.relative_velocity();
        let (q_arm, qd_arm) = self.joints();
        let hand = self.arm.forward(&q_arm);
        let w = (self.arm.jacobian(&q_arm) * qd_arm).z;
        // ḋ_xy = −R(θ_f)(ω S p + ṗ) with S p = (−p_y, p_x)
        let (s, c) = hand.z.sin_cos();
        let (ax, ay) = (-w * py + v.x, w * px + v.y);
        Vector3::new(-(c * ax - s * ay), -(s * ax + c * ay), -v.z)
    }

    /// The plate's velocity relative to the hand (hand-frame axes): `[ẋ, ẏ, θ̇]`.
    pub fn relative_velocity(&self) -> Vector3<f64> {
        let v = self.data.qvel();
        Vector3::new(
            v[self.plate_dof],
            v[self.plate_dof + 1],
            v[self.plate_dof + 2],
        )
    }

    /// Normal forces on the top and bottom pads (N), summed over their contacts this step.
    pub fn pad_normal_forces(&self) -> (f64, f64) {
        let (mut top, mut bottom) = (0.0, 0.0);
        for (i, c) in self.data.contact().iter().enumerate() {
            let f = self.data.contact_force(i)[0];
            let is = |ids: &[i32]| ids.contains(&c.geom1) || ids.contains(&c.geom2);
            if is(&self.pad_top) {
                top += f;
            } else if is(&self.pad_bottom) {
                bottom += f;
            }
        }
        (top, bottom)
    }

    /// Computed-torque control of the arm to `(q_d, q̇_d, q̈_d)` with gains `kp`, `kd`, from the
    /// mass matrix and bias forces of the last step; torques clamp at the motor limits.
    pub fn control(
        &mut self,
        q_d: &Vector3<f64>,
        qd_d: &Vector3<f64>,
        qdd_d: &Vector3<f64>,
        kp: f64,
        kd: f64,
    ) {
        let (q, qd) = self.joints();
        let _ = self.data.full_m(&mut self.full_m);
        let nv = self.nv;
        let m = Matrix3::from_fn(|i, j| self.full_m[i * nv + j]);
        let bias = self.data.qfrc_bias();
        let passive = self.data.qfrc_passive();
        let acc = qdd_d + (q_d - q) * kp + (qd_d - qd) * kd;
        let tau = m * acc
            + Vector3::new(
                bias[0] - passive[0],
                bias[1] - passive[1],
                bias[2] - passive[2],
            );
        let lim = self.params.torque_limit;
        let ctrl = self.data.ctrl_mut();
        for i in 0..3 {
            ctrl[i] = tau[i].clamp(-lim[i], lim[i]);
        }
    }

    /// One MuJoCo step (pad 2's sphere at its centre of pressure for
    /// [`PadModel::ShearedSphere`]; at the friction map's μ where the pads are, if there is a map).
    pub fn step(&mut self) {
        self.follow_pressure_centre();
        self.apply_friction_map();
        self.data.step();
    }

    /// Scales the pads' geom friction (sliding and torsional, both ∝ μ) to the friction map's
    /// μ at the pad centre's position on the plate: one μ for the whole contact, as MuJoCo has
    /// one friction per contact pair.
    fn apply_friction_map(&mut self) {
        let Some(map) = &self.friction_map else {
            return;
        };
        let r = self.relative_pose();
        let f = map.pattern.factor(r.x, r.y);
        // SAFETY: only friction values change; no size, index or address of the model does.
        let model = unsafe { self.data.model_mut() };
        let friction = model.geom_friction_mut();
        for (g, mu0) in &map.base {
            friction[*g] = [mu0[0] * f, mu0[1] * f, mu0[2]];
        }
    }

    /// MuJoCo's instability warning since the last [`Testbed::place`], if any: on a NaN,
    /// infinite or huge position, velocity or acceleration it resets the state and goes on,
    /// so a run that raised one has no result.
    pub fn instability(&self) -> Option<String> {
        [
            (MjtWarning::mjWARN_BADQPOS, "position"),
            (MjtWarning::mjWARN_BADQVEL, "velocity"),
            (MjtWarning::mjWARN_BADQACC, "acceleration"),
        ]
        .into_iter()
        .find_map(|(w, what)| {
            let stat = &self.data.warning()[w as usize];
            (stat.number > 0)
                .then(|| format!("NaN, infinite or huge {what} at DOF {}", stat.lastinfo))
        })
    }

    /// The hand pose from the simulated joints (forward kinematics of the 3R arm).
    pub fn hand_pose(&self) -> Vector3<f64> {
        self.arm.forward(&self.joints().0)
    }

    /// Presses the top pad with `force` (N) from the next step on (a force-controlled finger).
    pub fn set_press_force(&mut self, force: f64) {
        self.data.ctrl_mut()[3] = -force;
    }

    /// Resets the press motor's command (after `place`).
    fn press(&mut self) {
        self.data.ctrl_mut()[3] = -self.params.press_force();
    }
}

/// The longest rest before or after the motion (s): each is simulated and recorded step by
/// step (a settle of 10⁹ s would abort on allocating its samples).
pub const MAX_REST: f64 = 10.0;

/// How to execute.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExecutionOptions {
    /// Hold still with the plate placed before the motion (s).
    pub settle: f64,
    /// Hold still after the motion (s).
    pub hold: f64,
    /// Control rate (Hz); the paper's loop ran at 500.
    pub control_rate: f64,
    /// Position gain of the computed-torque law (1/s²).
    pub kp: f64,
    /// Velocity gain (1/s).
    pub kd: f64,
    /// Standard deviation of the simulated vision measurement of `r_fᴮ` (mm; the angle gets
    /// the same number in degrees/10). 0 disables it.
    pub vision_mm: f64,
    /// Seed of the vision noise.
    pub seed: u64,
}

impl Default for ExecutionOptions {
    fn default() -> Self {
        Self {
            settle: 0.3,
            hold: 0.3,
            control_rate: 500.0,
            kp: 2500.0,
            kd: 100.0,
            vision_mm: 0.0,
            seed: 1,
        }
    }
}

/// One recorded control tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SimSample {
    /// Time since the motion started (s; negative while settling).
    pub t: f64,
    /// Simulated grasp `r_fᴮ` (true, noise-free).
    pub r_b: [f64; 3],
    /// Planned grasp at this time.
    pub r_b_planned: [f64; 3],
    /// Simulated hand pose (FK of the simulated joints).
    pub hand: [f64; 3],
    /// Planned hand pose.
    pub hand_planned: [f64; 3],
    /// Simulated joint positions.
    pub q: [f64; 3],
    /// Simulated joint velocities.
    pub qd: [f64; 3],
    /// Pad normal forces (top, bottom), N.
    pub normal: [f64; 2],
    /// What the in-motion feedback measured and commanded, if it ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feedback: Option<FeedbackSample>,
}

impl ExecutionReport {
    /// The executed hand motion from the motion start to the end of the hold, as the
    /// simulated joints moved it (pose and twist by forward kinematics at the control ticks).
    pub fn executed_hand(&self, arm: &Planar3R) -> Result<crate::dynamics::SampledHand> {
        let s: Vec<&SimSample> = self.samples.iter().filter(|s| s.t >= -1e-12).collect();
        let mut t = Vec::with_capacity(s.len());
        let mut states = Vec::with_capacity(s.len());
        for x in &s {
            let js = crate::arm::JointState {
                q: Vector3::from(x.q),
                qd: Vector3::from(x.qd),
                qdd: Vector3::zeros(),
            };
            t.push(x.t.max(0.0));
            states.push(arm.hand_state(&js));
        }
        crate::dynamics::SampledHand::new(t, states)
    }
}

/// What an execution measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExecutionReport {
    /// Measured grasp after settling (with vision noise if enabled).
    pub initial_r_b: [f64; 3],
    /// Planned final grasp.
    pub planned_final_r_b: [f64; 3],
    /// Simulated final grasp, true.
    pub final_r_b: [f64; 3],
    /// Simulated final grasp as measured (with vision noise if enabled).
    pub measured_final_r_b: [f64; 3],
    /// |planned − simulated| final position (mm), true state.
    pub final_error_mm: f64,
    /// |planned − simulated| final angle (deg), true state.
    pub final_error_deg: f64,
    /// Hand tracking error during the motion: mean |e| per axis (mm, mm, deg).
    pub tracking_mean_abs: [f64; 3],
    /// … and its standard deviation.
    pub tracking_std: [f64; 3],
    /// Grasp change during the first sticking phase (mm, deg).
    pub creep_stick1: [f64; 2],
    /// Grasp change during the second sticking phase and the hold (mm, deg).
    pub creep_stick2: [f64; 2],
    /// Simulated vs planned grasp change during the slide (mm, mm).
    pub slide_mm: [f64; 2],
    /// MuJoCo steps taken.
    pub steps: usize,
    /// Wall time (ms).
    pub sim_ms: f64,
    /// What the in-motion feedback did, if it ran.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feedback: Option<FeedbackSummary>,
    /// Recorded control ticks.
    pub samples: Vec<SimSample>,
}

/// Places the plate at the reference's initial grasp, settles, tracks the joint reference at
/// the control rate, holds, and measures.
pub fn execute(
    testbed: &mut Testbed,
    reference: &JointReference,
    opts: &ExecutionOptions,
) -> Result<ExecutionReport> {
    let start = reference.at(0.0).r_b;
    execute_from(testbed, reference, opts, &start)
}

/// [`execute`] with the plate placed at `start_r_b` (the true grasp, which a noisy
/// measurement may have put elsewhere than the plan's initial grasp).
pub fn execute_from(
    testbed: &mut Testbed,
    reference: &JointReference,
    opts: &ExecutionOptions,
    start_r_b: &Vector3<f64>,
) -> Result<ExecutionReport> {
    execute_with_feedback(testbed, reference, opts, start_r_b, None)
}

/// Feedback during an execution: the plan it compares against and the controller's settings.
#[derive(Debug, Clone)]
pub struct FeedbackSetup {
    /// The plan's relative motion and friction on the execution's clock.
    pub reference: SlideReference,
    /// Sensing, actuation and mode.
    pub options: FeedbackOptions,
    /// Seed of the in-motion vision noise.
    pub seed: u64,
}

/// [`execute_from`] with in-motion feedback ([`crate::feedback`]) when `feedback` is given
/// and its mode is not `none`; without it the execution is exactly [`execute_from`]'s.
pub fn execute_with_feedback(
    testbed: &mut Testbed,
    reference: &JointReference,
    opts: &ExecutionOptions,
    start_r_b: &Vector3<f64>,
    feedback: Option<&FeedbackSetup>,
) -> Result<ExecutionReport> {
    let per_tick = validate(testbed, reference, opts, start_r_b)?;
    let start = Instant::now();
    let dt = testbed.params().timestep;
    let tick = per_tick as f64 * dt;
    let first = reference.at(0.0);
    testbed.place(&first.q, start_r_b);
    testbed.press();
    let mut loop_fb = match feedback {
        Some(f) if f.options.mode != FeedbackMode::None => {
            f.options.validate()?;
            Some(InMotion::new(testbed, f)?)
        }
        _ => None,
    };
    let total = reference.duration();
    let n_settle = (opts.settle / tick).round() as i64;
    let n_motion = (total / tick).ceil() as i64;
    let n_hold = (opts.hold / tick).round() as i64;
    let mut samples = Vec::with_capacity((n_settle + n_motion + n_hold + 1) as usize);
    let mut steps = 0usize;
    for k in -n_settle..=(n_motion + n_hold) {
        let t = k as f64 * tick;
        let rp = reference.at(t.clamp(0.0, total));
        let (qd_d, qdd_d) = if t < 0.0 || t >= total {
            (Vector3::zeros(), Vector3::zeros())
        } else {
            // The feed-forward is held for a tick, so it is the tick's mean acceleration: the
            // planned velocity is then met at the next tick even where the planned
            // acceleration jumps inside the tick (at T₁ and T₁+T₂). The plate is still stuck
            // just before T₁ and keeps, once sliding, any velocity error the hand had then:
            // holding q̈(t) instead would leave up to Δq̈·tick of it.
            let t_next = (t + tick).min(total);
            (rp.qd, (reference.at(t_next).qd - rp.qd) / (t_next - t))
        };
        let (q_d, qd_d, qdd_d) = match &mut loop_fb {
            Some(f) if t >= 0.0 => f.corrected(testbed, &rp.q, &qd_d, &qdd_d),
            _ => (rp.q, qd_d, qdd_d),
        };
        testbed.control(&q_d, &qd_d, &qdd_d, opts.kp, opts.kd);
        let mut s = sample(testbed, t, &rp)?;
        s.feedback = loop_fb.as_ref().map(|f| f.controller.trace());
        samples.push(s);
        for j in 0..per_tick {
            if let Some(f) = loop_fb.as_mut().filter(|_| t >= 0.0) {
                f.before_step(testbed, dt);
                testbed.step();
                f.after_step(testbed, t + j as f64 * dt, dt);
            } else {
                testbed.step();
            }
            steps += 1;
        }
        if let Some(w) = testbed.instability() {
            return Err(mj_err(
                "simulation",
                format!(
                    "unstable by t = {:.3} s ({w}); MuJoCo reset its state",
                    t + tick
                ),
            ));
        }
    }
    let mut report = summarize(testbed, reference, opts, samples)?;
    report.steps = steps;
    report.feedback = loop_fb.map(|f| f.controller.summary());
    report.sim_ms = start.elapsed().as_secs_f64() * 1e3;
    Ok(report)
}

/// Checks the options and the reference; returns the simulation steps per control tick.
fn validate(
    testbed: &Testbed,
    reference: &JointReference,
    opts: &ExecutionOptions,
    start_r_b: &Vector3<f64>,
) -> Result<usize> {
    check::finite_all("start grasp", start_r_b.as_slice())?;
    check::within("settle", opts.settle, 0.0, MAX_REST)?;
    check::within("hold", opts.hold, 0.0, MAX_REST)?;
    let (lo, hi) = crate::planning::RATE_RANGE;
    check::within("control_rate", opts.control_rate, lo, hi)?;
    check::positive("kp", opts.kp)?;
    check::non_negative("kd", opts.kd)?;
    check::non_negative("vision_mm", opts.vision_mm)?;
    reference.check_motion(&testbed.params().arm)?;
    let dt = testbed.params().timestep;
    // a tick is a whole number of simulation steps
    let steps_per_tick = 1.0 / (opts.control_rate * dt);
    if !check::is_whole(steps_per_tick) {
        return Err(Error::InvalidInput {
            field: "control_rate".into(),
            value: format!("{} Hz", opts.control_rate),
            limit: format!(
                "1/timestep divided by a whole number: {} Hz / k (timestep {dt} s)",
                1.0 / dt
            ),
        });
    }
    Ok(steps_per_tick.round() as usize)
}

/// The control tick's record.
fn sample(testbed: &Testbed, t: f64, rp: &super::reference::RefPoint) -> Result<SimSample> {
    let (top, bottom) = testbed.pad_normal_forces();
    let r = testbed.relative_pose();
    if !r.iter().all(|v| v.is_finite()) {
        return Err(mj_err("simulation", "state became non-finite"));
    }
    Ok(SimSample {
        t,
        r_b: [r.x, r.y, r.z],
        r_b_planned: [rp.r_b.x, rp.r_b.y, rp.r_b.z],
        hand: testbed.hand_pose().into(),
        hand_planned: rp.q_f.into(),
        q: testbed.joints().0.into(),
        qd: testbed.joints().1.into(),
        normal: [top, bottom],
        feedback: None,
    })
}

/// The feedback's state inside one execution: sensor, finger, controller and the hand
/// correction integrated so far (task space, world axes).
struct InMotion {
    controller: SlideController,
    sensor: VisionSensor,
    finger: ForceFinger,
    force_control: bool,
    hand: bool,
    offset: Vector3<f64>,
    velocity: Vector3<f64>,
    /// The correction the last control tick applied (task space).
    applied: Vector3<f64>,
    force: f64,
}

impl InMotion {
    fn new(testbed: &Testbed, f: &FeedbackSetup) -> Result<Self> {
        let d0 = world_relative(&testbed.relative_pose(), testbed.hand_pose().z);
        let p = &testbed.params().pinch;
        let gyration = (p.inertia / p.m).sqrt();
        let force = testbed.params().press_force();
        Ok(Self {
            controller: SlideController::new(f.reference.clone(), f.options, 0.0, &d0, gyration),
            // the in-motion camera's noise is its own stream: the loop's final measurement
            // (seeded by the execution's seed) stays what it is without feedback
            sensor: VisionSensor::new(&f.options.sensing, 0.0, f.seed),
            finger: ForceFinger::new(f.options.actuation, force),
            force_control: f.options.actuation.kind == ActuationKind::Force,
            hand: f.options.mode.hand(),
            offset: Vector3::zeros(),
            velocity: Vector3::zeros(),
            applied: Vector3::zeros(),
            force,
        })
    }

    /// The joint reference moved by the hand correction, `δq = J⁻¹δx`, `δq̇ = J⁻¹δẋ`,
    /// `δq̈ = J⁻¹u`, the accelerations clamped to Table I; keeps the correction that the
    /// clamped accelerations realize, `J (q̈_c − q̈)`, as the one applied.
    fn corrected(
        &mut self,
        testbed: &Testbed,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        qdd: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        self.applied = Vector3::zeros();
        if !self.hand {
            return (*q, *qd, *qdd);
        }
        let j = testbed.arm.jacobian(q);
        let Some(j_inv) = j.try_inverse() else {
            return (*q, *qd, *qdd);
        };
        let u = self.controller.command().hand_accel;
        let lim = testbed.params().arm.qdd_max;
        let qdd_c = qdd + j_inv * u;
        let qdd_c = Vector3::from_fn(|i, _| qdd_c[i].clamp(-lim[i], lim[i]));
        self.applied = j * (qdd_c - qdd);
        (q + j_inv * self.offset, qd + j_inv * self.velocity, qdd_c)
    }

    fn before_step(&mut self, testbed: &mut Testbed, dt: f64) {
        if self.force_control {
            self.force = self.finger.step(self.controller.command().force, dt);
            testbed.set_press_force(self.force);
        }
    }

    fn after_step(&mut self, testbed: &Testbed, t: f64, dt: f64) {
        let u = self.applied;
        self.offset += self.velocity * dt + u * (0.5 * dt * dt);
        self.velocity += u * dt;
        self.controller.record_step(t, dt, &u, self.force);
        let now = t + dt;
        self.sensor.observe(
            now,
            &testbed.relative_pose(),
            testbed.hand_pose().z,
            &testbed.relative_rate(),
        );
        while let Some(m) = self.sensor.ready(now) {
            self.controller.measure(&m, now);
        }
    }
}

/// The report's measurements from the recorded ticks and the final state.
fn summarize(
    testbed: &Testbed,
    reference: &JointReference,
    opts: &ExecutionOptions,
    samples: Vec<SimSample>,
) -> Result<ExecutionReport> {
    let total = reference.duration();
    let (t1, t2) = reference.phase_boundaries();
    let r_at = |t: f64| -> Option<Vector3<f64>> {
        samples
            .iter()
            .find(|s| s.t >= t - 1e-9)
            .map(|s| Vector3::from(s.r_b))
    };
    let r0 = r_at(0.0).unwrap_or_default();
    let r1 = r_at(t1).unwrap_or(r0);
    let r2 = r_at(t2).unwrap_or(r1);
    let r_end = testbed.relative_pose();
    let planned_end = reference.at(total).r_b;
    let planned_start = reference.at(0.0).r_b;
    let e = grasp_error(&planned_end, &r_end);
    let (mean_abs, std) = tracking(&samples, total);
    // vision noise on what the loop gets to see
    let mut rng = rand::rngs::StdRng::seed_from_u64(opts.seed);
    let noise =
        Normal::new(0.0, (opts.vision_mm * 1e-3).max(1e-300)).map_err(|e| mj_err("noise", e))?;
    let noise_th = Normal::new(0.0, (opts.vision_mm * 0.1f64.to_radians()).max(1e-300))
        .map_err(|e| mj_err("noise", e))?;
    let mut measure = |r: &Vector3<f64>| -> [f64; 3] {
        if opts.vision_mm > 0.0 {
            [
                r.x + noise.sample(&mut rng),
                r.y + noise.sample(&mut rng),
                r.z + noise_th.sample(&mut rng),
            ]
        } else {
            [r.x, r.y, r.z]
        }
    };
    let slide_planned = reference.at(t2).r_b - planned_start;
    let slide_sim = r2 - r1;
    Ok(ExecutionReport {
        initial_r_b: measure(&r0),
        planned_final_r_b: planned_end.into(),
        final_r_b: r_end.into(),
        measured_final_r_b: measure(&r_end),
        final_error_mm: e[0],
        final_error_deg: e[1],
        tracking_mean_abs: mean_abs,
        tracking_std: std,
        creep_stick1: grasp_error(&r1, &r0),
        creep_stick2: grasp_error(&r_end, &r2),
        slide_mm: [1e3 * slide_sim.xy().norm(), 1e3 * slide_planned.xy().norm()],
        steps: 0,
        sim_ms: 0.0,
        feedback: None,
        samples,
    })
}

/// Hand tracking error over the motion `[0, total]`: mean |e| and its standard deviation per
/// axis (mm, mm, deg).
fn tracking(samples: &[SimSample], total: f64) -> ([f64; 3], [f64; 3]) {
    let motion: Vec<&SimSample> = samples
        .iter()
        .filter(|s| s.t >= 0.0 && s.t <= total)
        .collect();
    let mut mean = [0.0; 3];
    let mut sq = [0.0; 3];
    for s in &motion {
        let d = [
            1e3 * (s.hand[0] - s.hand_planned[0]),
            1e3 * (s.hand[1] - s.hand_planned[1]),
            wrap_angle(s.hand[2] - s.hand_planned[2]).to_degrees(),
        ];
        for i in 0..3 {
            mean[i] += d[i].abs();
            sq[i] += d[i] * d[i];
        }
    }
    let n = motion.len().max(1) as f64;
    let mean_abs = mean.map(|m| m / n);
    let std = [0, 1, 2].map(|i| (sq[i] / n - (mean[i] / n).powi(2)).max(0.0).sqrt());
    (mean_abs, std)
}
