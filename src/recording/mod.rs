//! Rerun recordings of the closed loop, as a [`LoopObserver`]: the planner, the simulator and
//! the loop know nothing of Rerun.
//!
//! Timelines: `iteration` (sequence) and `sim_time` (seconds, iterations laid end to end).
//! Entities:
//! * `scene/arm` (link polyline), `scene/pads`, `scene/plate` — the 3D scene over sim time;
//! * `grasp/{planned,actual}/{x_mm,y_mm,theta_deg}` — planned vs simulated `r_fᴮ` (Fig. 14/16);
//! * `trajectory/{q_f,q_o}/{x,y,theta}` — the planned hand and object motion (Fig. 12);
//! * `joints/{q,qd,qdd}{1,2,3}` and `joints/{qd,qdd}{1,2,3}_limit` (Fig. 13);
//! * `friction/utilization` — sticking phases;
//! * `limit_surface/pad1`, `limit_surface/pad2` — the current grasp's ellipsoids in
//!   `(f_x, f_y, m_z / (c a))` (N), frame 𝓕′;
//! * `feedback/measured_deviation/{x_mm,y_mm,theta_deg}`, `feedback/{force_n,rho}`,
//!   `feedback/hand_accel/{x,y,theta}` — what the in-motion feedback measured and commanded,
//!   when it ran;
//! * `loop/{error_mm,error_deg,mu_plan,mu_estimate}` on the iteration timeline.
use nalgebra::{SymmetricEigen, Vector3};

use crate::arm::ArmConfig;
use crate::feedback::FeedbackSample;
use crate::pinch::{Finger, PinchParams, limit_surface_local};
use crate::planning::Plan;
use crate::scenario::{IterationRecord, LoopObserver};
use crate::simulation::ExecutionReport;

/// Logs every iteration of a scenario to a Rerun recording.
pub struct RerunObserver {
    rec: rerun::RecordingStream,
    arm: ArmConfig,
    pinch: PinchParams,
    offset: f64,
}

impl RerunObserver {
    /// An observer logging to `rec`, for a loop with this arm and pinch.
    pub fn new(rec: rerun::RecordingStream, arm: ArmConfig, pinch: PinchParams) -> Self {
        Self {
            rec,
            arm,
            pinch,
            offset: 0.0,
        }
    }

    /// The stream (to flush it).
    pub fn stream(&self) -> &rerun::RecordingStream {
        &self.rec
    }

    fn scalar(&self, path: &str, v: f64) {
        // a failed log call only loses that sample; the loop must not depend on the viewer
        let _ = self.rec.log(path, &rerun::Scalars::single(v));
    }

    fn scene(&self, q: &Vector3<f64>, hand: &Vector3<f64>, r_b: &Vector3<f64>) {
        let [l1, l2, l3] = self.arm.links;
        let [bx, by, bt] = self.arm.base;
        let (a1, a2, a3) = (bt + q.x, bt + q.x + q.y, bt + q.x + q.y + q.z);
        let p1 = [bx as f32, by as f32, 0.0];
        let p2 = [
            p1[0] + (l1 * a1.cos()) as f32,
            p1[1] + (l1 * a1.sin()) as f32,
            0.0,
        ];
        let p3 = [
            p2[0] + (l2 * a2.cos()) as f32,
            p2[1] + (l2 * a2.sin()) as f32,
            0.0,
        ];
        let p4 = [
            p3[0] + (l3 * a3.cos()) as f32,
            p3[1] + (l3 * a3.sin()) as f32,
            0.0,
        ];
        let _ = self.rec.log(
            "scene/arm",
            &rerun::LineStrips3D::new([[p1, p2, p3, p4]]).with_radii([0.02]),
        );
        let a = self.pinch.a as f32;
        let _ = self.rec.log(
            "scene/pads",
            &rerun::Points3D::new([
                [hand.x as f32, hand.y as f32, a + 0.003],
                [hand.x as f32, hand.y as f32, -a - 0.003],
            ])
            .with_radii([a]),
        );
        let th = hand.z - r_b.z;
        let (s, c) = th.sin_cos();
        let cm = [
            hand.x - (c * r_b.x - s * r_b.y),
            hand.y - (s * r_b.x + c * r_b.y),
        ];
        let quat = rerun::Quaternion::from_xyzw([
            0.0,
            0.0,
            (0.5 * th).sin() as f32,
            (0.5 * th).cos() as f32,
        ]);
        let _ = self.rec.log(
            "scene/plate",
            &rerun::Boxes3D::from_centers_and_half_sizes(
                [[cm[0] as f32, cm[1] as f32, 0.0]],
                [[0.06, 0.045, 0.0015]],
            )
            .with_quaternions([quat]),
        );
    }

    /// What the in-motion feedback measured and commanded.
    fn feedback(&self, f: &FeedbackSample) {
        for (axis, v) in ["x_mm", "y_mm", "theta_deg"]
            .iter()
            .zip(f.measured_deviation)
        {
            self.scalar(&format!("feedback/measured_deviation/{axis}"), v);
        }
        for (axis, v) in ["x", "y", "theta"].iter().zip(f.hand_accel) {
            self.scalar(&format!("feedback/hand_accel/{axis}"), v);
        }
        self.scalar("feedback/force_n", f.force);
        self.scalar("feedback/rho", f.rho);
    }

    fn ellipsoids(&self, r_b: &Vector3<f64>) {
        let gamma = r_b.xy().norm();
        let ca = self.pinch.c * self.pinch.a;
        for (path, finger) in [
            ("limit_surface/pad1", Finger::One),
            ("limit_surface/pad2", Finger::Two),
        ] {
            let Ok(ls) = limit_surface_local(&self.pinch, finger, gamma) else {
                continue;
            };
            // f' = S f with S = diag(1, 1, 1/(c a)): A' = S⁻¹ A S⁻¹, half axes 1/√λ along eigenvectors
            let s_inv = nalgebra::Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, ca));
            let eig = SymmetricEigen::new(s_inv * ls.a() * s_inv);
            let m = eig.eigenvectors;
            let half = eig.eigenvalues.map(|l| (1.0 / l.sqrt()) as f32);
            let rot = nalgebra::Rotation3::from_matrix_unchecked(if m.determinant() < 0.0 {
                -m
            } else {
                m
            });
            let q = nalgebra::UnitQuaternion::from_rotation_matrix(&rot);
            let quat =
                rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]);
            let _ = self.rec.log(
                path,
                &rerun::Ellipsoids3D::from_half_sizes([[half.x, half.y, half.z]])
                    .with_quaternions([quat]),
            );
        }
    }
}

impl LoopObserver for RerunObserver {
    fn iteration(&mut self, record: &IterationRecord, plan: &Plan, execution: &ExecutionReport) {
        let rec = &self.rec;
        rec.set_time_sequence("iteration", record.iteration as i64);
        self.scalar("loop/error_mm", record.error[0]);
        self.scalar("loop/error_deg", record.error[1]);
        self.scalar("loop/mu_plan", record.mu_plan);
        self.scalar("loop/mu_estimate", record.mu_estimate);
        self.ellipsoids(&Vector3::new(
            record.initial[0],
            record.initial[1],
            record.initial[2].to_radians(),
        ));
        let limits = (self.arm.qd_max, self.arm.qdd_max);
        for s in &plan.samples {
            rec.set_duration_secs("sim_time", self.offset + s.t);
            self.scalar("grasp/planned/x_mm", 1e3 * s.r_b.x);
            self.scalar("grasp/planned/y_mm", 1e3 * s.r_b.y);
            self.scalar("grasp/planned/theta_deg", s.r_b.z.to_degrees());
            for (name, v) in [("q_f", s.q_f), ("q_o", s.q_o)] {
                self.scalar(&format!("trajectory/{name}/x"), v.x);
                self.scalar(&format!("trajectory/{name}/y"), v.y);
                self.scalar(&format!("trajectory/{name}/theta"), v.z);
            }
            for i in 0..3 {
                self.scalar(&format!("joints/q{}", i + 1), s.joints.q[i]);
                self.scalar(&format!("joints/qd{}", i + 1), s.joints.qd[i]);
                self.scalar(&format!("joints/qdd{}", i + 1), s.joints.qdd[i]);
                self.scalar(&format!("joints/qd{}_limit", i + 1), limits.0[i]);
                self.scalar(&format!("joints/qdd{}_limit", i + 1), limits.1[i]);
            }
            if let Some(u) = s.utilization {
                self.scalar("friction/utilization", u);
            }
        }
        for s in &execution.samples {
            rec.set_duration_secs("sim_time", self.offset + s.t);
            self.scalar("grasp/actual/x_mm", 1e3 * s.r_b[0]);
            self.scalar("grasp/actual/y_mm", 1e3 * s.r_b[1]);
            self.scalar("grasp/actual/theta_deg", s.r_b[2].to_degrees());
            if let Some(f) = &s.feedback {
                self.feedback(f);
            }
            self.scene(
                &Vector3::from(s.q),
                &Vector3::from(s.hand),
                &Vector3::from(s.r_b),
            );
        }
        let last = execution.samples.last().map(|s| s.t).unwrap_or(0.0);
        self.offset += last + 0.5;
    }
}
