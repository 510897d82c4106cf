//! The planner's own model as the controller's plant: the pinch's sliding dynamics (§VI,
//! App. B) at the world's μ and the applied top force, stepped under the planned hand motion
//! plus the controller's correction.
use nalgebra::Vector3;

use super::controller::{FeedbackSummary, SlideController};
use super::options::{ActuationKind, FeedbackMode, FeedbackOptions};
use super::reference::SlideReference;
use super::sensing::{ForceFinger, VisionSensor, world_relative};
use crate::dynamics::{
    GraspModel, HandState, ObjectState, forward_sliding, grasp_error, relative_twist, stuck_object,
};
use crate::error::Result;
use crate::pinch::{PinchGrasp, PinchParams};
use crate::planning::Plan;

/// The plate in a model pinch.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelWorld {
    params: PinchParams,
    object: ObjectState,
    /// The grasp while it sticks.
    stuck: Option<Vector3<f64>>,
}

impl ModelWorld {
    /// The plate stuck at body-frame grasp `r_b` in a hand at `hand`, in a world of `params`
    /// (its μ is the world's).
    pub fn new(params: PinchParams, hand: &HandState, r_b: &Vector3<f64>) -> Self {
        Self {
            params,
            object: stuck_object(hand, r_b).0,
            stuck: Some(*r_b),
        }
    }

    /// The body-frame grasp for a hand at `q_f`.
    pub fn grasp(&self, q_f: &Vector3<f64>) -> Vector3<f64> {
        self.object.relative_pose(q_f)
    }

    /// `ḋ = q̇_f − q̇_o` for a hand moving as `hand`.
    pub fn relative_rate(&self, hand: &HandState) -> Vector3<f64> {
        hand.qd - self.object.qd
    }

    /// One step of `dt` from hand state `h0` to `h1`, the top pad pressed with `force` (N):
    /// sticking holds while the grasp can (the plate then rides with the hand); sliding is a
    /// semi-implicit Euler step of eq. 16, and the plate re-sticks where the relative twist
    /// reverses.
    pub fn step(&mut self, h0: &HandState, h1: &HandState, force: f64, dt: f64) -> Result<()> {
        let params = PinchParams {
            s: -force * self.params.l / self.params.l_s,
            ..self.params
        };
        let grasp = PinchGrasp::new(params)?;
        if let Some(r_b) = self.stuck {
            let object = stuck_object(h0, &r_b).0;
            if !forward_sliding(&grasp, &object, h0)?.sliding {
                self.object = stuck_object(h1, &r_b).0;
                return Ok(());
            }
            self.object = object;
            self.stuck = None;
        }
        let m = grasp.mass_matrix();
        let (_, nu0) = relative_twist(&self.object, &h0.q, &h0.qd);
        let acc = forward_sliding(&grasp, &self.object, h0)?;
        self.object.qd += acc.qdd_o * dt;
        self.object.q += self.object.qd * dt;
        let (_, nu1) = relative_twist(&self.object, &h1.q, &h1.qd);
        // (at the onset step ν₀ = 0: the slip has only begun)
        if nu0.norm() > 1e-9 && nu1.dot(&(m * nu0)) <= 0.0 {
            let r_b = self.object.relative_pose(&h1.q);
            self.object = stuck_object(h1, &r_b).0;
            self.stuck = Some(r_b);
        }
        Ok(())
    }
}

/// The outcome of [`run_model_world`].
#[derive(Debug, Clone, PartialEq)]
pub struct ModelRun {
    /// The final grasp.
    pub final_r_b: Vector3<f64>,
    /// Its error to the plan's goal (mm, deg).
    pub error: [f64; 2],
    /// What the feedback did (`None` in mode `none`).
    pub summary: Option<FeedbackSummary>,
}

/// Executes `plan` in a model world at `mu_true` with the feedback of `options` (sensing
/// noise seeded by `seed`), steps of 0.1 ms, and a 0.1 s hold after the motion.
pub fn run_model_world(
    plan: &Plan,
    options: &FeedbackOptions,
    mu_true: f64,
    seed: u64,
) -> Result<ModelRun> {
    options.validate()?;
    let dt = 1e-4;
    let traj = plan.trajectory();
    let total = traj.total();
    let lead_in = plan.lead_in;
    let planned = |t: f64| {
        let tt = (t - lead_in).clamp(0.0, total);
        let mut h = traj.point(traj.phase_at(tt), tt).hand;
        if t - lead_in >= total {
            h.qd = Vector3::zeros();
            h.qdd = Vector3::zeros();
        }
        h
    };
    let params = PinchParams {
        mu: mu_true,
        ..plan.request.params
    };
    let reference = SlideReference::from_plan(plan, 5e-4);
    let mut world = ModelWorld::new(params, &planned(0.0), &plan.request.r_init);
    let gyration = (params.inertia / params.m).sqrt();
    let d0 = world_relative(&plan.request.r_init, planned(0.0).q.z);
    let mut controller = SlideController::new(reference.clone(), *options, 0.0, &d0, gyration);
    let mut sensor = VisionSensor::new(&options.sensing, 0.0, seed);
    let mut finger = ForceFinger::new(options.actuation, reference.press_force);
    let (mut dx, mut dv) = (Vector3::zeros(), Vector3::zeros());
    let active = options.mode != FeedbackMode::None;
    let n = ((reference.end + 0.1) / dt).round() as usize;
    for k in 0..n {
        let t = k as f64 * dt;
        let cmd = controller.command();
        let u = if active {
            cmd.hand_accel
        } else {
            Vector3::zeros()
        };
        let force = if options.actuation.kind == ActuationKind::Force {
            finger.step(cmd.force, dt)
        } else {
            reference.press_force
        };
        let mut h0 = planned(t);
        h0.q += dx;
        h0.qd += dv;
        h0.qdd += u;
        dx += dv * dt + u * (0.5 * dt * dt);
        dv += u * dt;
        let mut h1 = planned(t + dt);
        h1.q += dx;
        h1.qd += dv;
        world.step(&h0, &h1, force, dt)?;
        if !active {
            continue;
        }
        controller.record_step(t, dt, &u, force);
        let now = t + dt;
        sensor.observe(now, &world.grasp(&h1.q), h1.q.z, &world.relative_rate(&h1));
        while let Some(m) = sensor.ready(now) {
            controller.measure(&m, now);
        }
    }
    let end = planned(reference.end + 0.1).q + dx;
    let r = world.grasp(&end);
    let goal = plan.request.r_goal;
    Ok(ModelRun {
        final_r_b: r,
        error: grasp_error(&r, &goal),
        summary: active.then(|| controller.summary()),
    })
}
