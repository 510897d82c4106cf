//! Limit-surface identification in simulation: the plate is servoed through steady relative
//! twists against a still hand and the time-averaged friction wrench is compared with the
//! models of the pinch limit surface (pads 1 and 2) at the twist the plate *realized*,
//! time-averaged over the same window, at the pad centre in frame 𝓕′: the sheared ellipsoid
//! A(γ) (eq. 44-52) and the numerically integrated pad friction (eq. 39-43).
//!
//! The servo is a proportional velocity law (force `m e/τ`, torque `I e/τ`), so in steady
//! sliding the plate lags its command by `τ M⁻¹ f` — for the default τ = 2 ms about half the
//! commanded translation and a few percent of the rotation. The centre of rotation then moves,
//! and a comparison at the commanded twist measures the servo, not the friction (it put the
//! soft-sphere pads' mixed slips 14-15° off A(γ)); each probe reports both twists and both
//! comparisons.
use nalgebra::{Matrix2, Vector2, Vector3};
use serde::Serialize;

use super::model::{KEYFRAME_Q, TestbedParams};
use super::testbed::{Testbed, mj_err};
use crate::error::{Result, check};
use crate::friction::{Contact, GraspLimitSurface};
use crate::pinch::{Finger, PinchParams, limit_surface_local, numeric_sliding_wrench};

/// One probe: a steady relative twist and the wrench it met.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LsProbe {
    /// What the probe is (translation, pad-centre rotation, COR at l).
    pub kind: String,
    /// Commanded twist of the pads relative to the plate at the pad centre, 𝓕′ (m/s, m/s,
    /// rad/s).
    pub commanded_twist: [f64; 3],
    /// The twist that happened: the same, time-averaged over the measuring window.
    pub realized_twist: [f64; 3],
    /// Mean distance from the plate's CM to the pad centre over the window (m); the plate
    /// drifts from the nominal γ while it slides.
    pub gamma_realized: f64,
    /// Time-averaged friction wrench on the plate about the pad centre, 𝓕′ (N, N, N·m).
    pub measured: [f64; 3],
    /// A(γ)'s sliding wrench `Σ Γᵢ(ν)` at the realized twist.
    pub model: [f64; 3],
    /// The numerically integrated pad friction (eq. 39-43, pads 1 and 2) at the realized twist.
    pub numeric: [f64; 3],
    /// Radial error against A(γ): the measured wrench's utilization of the model LS, minus 1.
    pub radial_error: f64,
    /// Angle between measured and A(γ) wrench at the realized twist, in the normalised space
    /// `(f_x/μΣf_N, f_y/μΣf_N, m_z/(c a μ Σf_N))` (deg).
    pub direction_error_deg: f64,
    /// |measured| / |numeric| − 1 in the same normalised space.
    pub numeric_radial_error: f64,
    /// Angle between measured and numeric wrench (deg), normalised as above.
    pub numeric_direction_error_deg: f64,
    /// Angle between measured and A(γ) wrench at the *commanded* twist (deg): what the probe
    /// reported before it compared at the realized twist.
    pub commanded_direction_error_deg: f64,
    /// Angle between A(γ)'s and the numeric wrench at the realized twist (deg): the paper's
    /// own approximation error (eq. 44-52 against eq. 39-43) on this probe.
    pub approximation_error_deg: f64,
}

/// How the probes drive the plate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ProbeOptions {
    /// Commanded sliding speed of the pad centre (m/s; rotations `speed/a`).
    pub speed: f64,
    /// Time constant of the velocity servo (s): force `m e/τ`, torque `I e/τ`.
    pub servo_tau: f64,
    /// Settling time before the window (s).
    pub transient: f64,
    /// Averaging window (s).
    pub window: f64,
}

impl Default for ProbeOptions {
    fn default() -> Self {
        Self {
            speed: 0.05,
            servo_tau: 0.002,
            transient: 0.02,
            window: 0.04,
        }
    }
}

/// Servo time constants the probe accepts (s): from a MuJoCo step to 50 ms.
pub const SERVO_TAU_RANGE: (f64, f64) = (1e-3, 0.05);

impl ProbeOptions {
    /// Checks the fields for a plant stepping at `dt` (s).
    pub fn validate(&self, dt: f64) -> Result<&Self> {
        check::within("speed", self.speed, 1e-4, 1.0)?;
        check::within(
            "servo_tau",
            self.servo_tau,
            SERVO_TAU_RANGE.0,
            SERVO_TAU_RANGE.1,
        )?;
        check::within("transient", self.transient, 0.0, 1.0)?;
        check::within("window", self.window, 10.0 * dt, 1.0)?;
        Ok(self)
    }
}

/// What the probe needs of a simulated plate: a still hand holding the pads at its origin
/// and the plate sliding between them on planar joints relative to the hand.
pub(crate) trait ProbePlant {
    /// The step (s).
    fn dt(&self) -> f64;
    /// Puts the plate at rest with the pad centre at `(0, γ)` in its frame (plate axes = hand
    /// axes) and lets the contacts settle.
    fn start(&mut self, gamma: f64) -> Result<()>;
    /// Sets the plate's velocity relative to the hand at its CM (hand axes, `[ẋ, ẏ, θ̇]`).
    fn set_velocity(&mut self, v: &Vector3<f64>);
    /// The plate's velocity relative to the hand at its CM (hand axes).
    fn velocity(&self) -> Vector3<f64>;
    /// The plate's CM position and angle in the hand frame.
    fn pose(&self) -> Vector3<f64>;
    /// One step with the servo force toward plate velocity `v`; returns that force (N, N,
    /// N·m about the CM, hand axes).
    fn servo_step(&mut self, v: &Vector3<f64>, tau: f64) -> Vector3<f64>;
    /// An error if the run measured nothing (`kind` names the probe).
    fn check(&self, kind: &str) -> Result<()>;
}

/// The MuJoCo testbed as a probe plant: the arm is held at the keyframe pose by computed
/// torque at 500 Hz.
struct MujocoPlant {
    tb: Testbed,
    k: usize,
}

impl MujocoPlant {
    fn hold(&mut self) {
        if self.k.is_multiple_of(2) {
            let q = Vector3::from(KEYFRAME_Q);
            self.tb
                .control(&q, &Vector3::zeros(), &Vector3::zeros(), 2500.0, 100.0);
        }
        self.k += 1;
    }
}

impl ProbePlant for MujocoPlant {
    fn dt(&self) -> f64 {
        self.tb.params().timestep
    }

    fn start(&mut self, gamma: f64) -> Result<()> {
        self.tb
            .place(&Vector3::from(KEYFRAME_Q), &Vector3::new(0.0, gamma, 0.0));
        self.k = 0;
        for _ in 0..200 {
            self.hold();
            self.tb.step();
        }
        Ok(())
    }

    fn set_velocity(&mut self, v: &Vector3<f64>) {
        self.tb.set_relative_velocity(v);
    }

    fn velocity(&self) -> Vector3<f64> {
        self.tb.relative_velocity()
    }

    fn pose(&self) -> Vector3<f64> {
        // r_b = −R(φ)ᵀ p, r_θ = −φ (Testbed::relative_pose)
        let r = self.tb.relative_pose();
        let phi = -r.z;
        let (s, c) = phi.sin_cos();
        Vector3::new(-(c * r.x - s * r.y), -(s * r.x + c * r.y), phi)
    }

    fn servo_step(&mut self, v: &Vector3<f64>, tau: f64) -> Vector3<f64> {
        self.hold();
        let f = self.tb.servo_plate(v, tau);
        self.tb.step();
        f
    }

    fn check(&self, kind: &str) -> Result<()> {
        // a probe MuJoCo declared unstable (it reset the state) measured nothing
        match self.tb.instability() {
            Some(w) => Err(mj_err(
                &format!("limit-surface probe '{kind}'"),
                format!("unstable ({w}); MuJoCo reset its state"),
            )),
            None => Ok(()),
        }
    }
}

fn pinch_gls(p: &PinchParams, gamma: f64) -> Result<GraspLimitSurface> {
    GraspLimitSurface::new(vec![
        Contact {
            r_f: Vector2::zeros(),
            ls: limit_surface_local(p, Finger::One, gamma)?,
        },
        Contact {
            r_f: Vector2::zeros(),
            ls: limit_surface_local(p, Finger::Two, gamma)?,
        },
    ])
}

/// The numerically integrated friction of both pads at twist `nu` (𝓕′, pad centre).
fn numeric_pinch(p: &PinchParams, gamma: f64, nu: &Vector3<f64>) -> Result<Vector3<f64>> {
    Ok(numeric_sliding_wrench(p, Finger::One, gamma, nu)?
        + numeric_sliding_wrench(p, Finger::Two, gamma, nu)?)
}

/// The probe twists: translations in 8 directions, ± rotation about the pad centre, and
/// centres of rotation at 0.5a, a, 2a in 4 directions, both senses.
fn probes(a: f64, speed: f64) -> Vec<(String, Vector3<f64>)> {
    let mut out = Vec::new();
    for k in 0..8 {
        let b = k as f64 * std::f64::consts::FRAC_PI_4;
        out.push((
            format!("translation {:.0} deg", b.to_degrees()),
            Vector3::new(speed * b.cos(), speed * b.sin(), 0.0),
        ));
    }
    for s in [1.0, -1.0] {
        out.push((
            format!("rotation about the pad centre ({s:+})"),
            Vector3::new(0.0, 0.0, s * speed / a),
        ));
    }
    for l in [0.5 * a, a, 2.0 * a] {
        for k in 0..4 {
            let b = k as f64 * std::f64::consts::FRAC_PI_2 + 0.3;
            let c = Vector2::new(l * b.cos(), l * b.sin());
            for s in [1.0, -1.0] {
                let w = s * speed / l.max(a);
                out.push((
                    format!("COR at {:.2} a, {:.0} deg ({s:+})", l / a, b.to_degrees()),
                    Vector3::new(w * c.y, -w * c.x, w),
                ));
            }
        }
    }
    out
}

/// Angle of 𝓕′'s x′ axis in the hand frame for the plate at `pose`: y′ points from the CM to
/// the pad centre (the hand's origin). At nominal γ = 0 that direction is undefined and 𝓕′
/// turns with the plate (A(0) is isotropic in force, so only the moment's sign matters).
fn frame_angle(pose: &Vector3<f64>, nominal_gamma: f64) -> f64 {
    if nominal_gamma > 0.0 {
        (-pose.y).atan2(-pose.x) - std::f64::consts::FRAC_PI_2
    } else {
        pose.z
    }
}

/// The pads' twist relative to the plate at the pad centre, hand axes, from the plate's
/// velocity `v` at its CM `p` (hand frame): minus the plate's velocity at the hand origin.
fn pad_twist(v: &Vector3<f64>, p: &Vector2<f64>) -> Vector3<f64> {
    // plate velocity at the origin: v + ω ẑ × (0 − p) = (v_x + ω p_y, v_y − ω p_x)
    Vector3::new(-(v.x + v.z * p.y), -(v.y - v.z * p.x), -v.z)
}

/// The plate velocity at its CM `p` for pad twist `nu` (hand axes): the inverse of
/// [`pad_twist`].
fn plate_velocity(nu: &Vector3<f64>, p: &Vector2<f64>) -> Vector3<f64> {
    let w = -nu.z;
    Vector3::new(-nu.x - w * p.y, -nu.y + w * p.x, w)
}

/// `[x, y, z]` with `(x, y)` rotated by `-angle` (hand axes into axes turned by `angle`).
fn into_frame(v: &Vector3<f64>, angle: f64) -> Vector3<f64> {
    let (s, c) = angle.sin_cos();
    Vector3::new(c * v.x + s * v.y, -s * v.x + c * v.y, v.z)
}

/// Runs the identification in MuJoCo at pad distance `gamma` (m) from the plate's CM with the
/// default probe.
pub fn identify_limit_surface(params: &TestbedParams, gamma: f64) -> Result<Vec<LsProbe>> {
    identify_limit_surface_with(params, gamma, &ProbeOptions::default())
}

/// [`identify_limit_surface`] with the probe's servo and timing given.
pub fn identify_limit_surface_with(
    params: &TestbedParams,
    gamma: f64,
    opts: &ProbeOptions,
) -> Result<Vec<LsProbe>> {
    params.validate()?;
    let mut plant = MujocoPlant {
        tb: Testbed::new(params)?,
        k: 0,
    };
    let p = PinchParams {
        mu: params.mu_true,
        ..params.pinch
    };
    run_probes(&mut plant, &p, gamma, opts)
}

/// The probes on `plant`, whose pads have friction coefficient `p.mu`.
pub(crate) fn run_probes(
    plant: &mut dyn ProbePlant,
    p: &PinchParams,
    gamma: f64,
    opts: &ProbeOptions,
) -> Result<Vec<LsProbe>> {
    p.validate()?;
    check::finite("gamma", gamma)?;
    p.check_gamma(gamma)?;
    let dt = plant.dt();
    opts.validate(dt)?;
    let gls = pinch_gls(p, gamma)?;
    let sum_n = p.f_n1().abs() + p.f_n2();
    let (s1, s3) = (p.mu * sum_n, p.c * p.a * p.mu * sum_n);
    let norm = |f: &Vector3<f64>| Vector3::new(f.x / s1, f.y / s1, f.z / s3);
    let angle = |x: &Vector3<f64>, y: &Vector3<f64>| {
        let (a, b) = (norm(x), norm(y));
        (a.dot(&b) / (a.norm() * b.norm()))
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    };
    let n_transient = (opts.transient / dt).round() as usize;
    let n_average = (opts.window / dt).round() as usize;
    let mass = Matrix2::from_diagonal(&Vector2::new(p.m, p.m));
    let mut out = Vec::new();
    for (kind, nu) in probes(p.a, opts.speed) {
        plant.start(gamma)?;
        let p0 = plant.pose().xy();
        plant.set_velocity(&plate_velocity(&nu, &p0));
        let (mut twist, mut wrench, mut gamma_sum) = (Vector3::zeros(), Vector3::zeros(), 0.0);
        for k in 0..(n_transient + n_average) {
            // command the twist at the pad centre where the plate is now
            let pose = plant.pose();
            let pc = pose.xy();
            let v0 = plant.velocity();
            let applied = plant.servo_step(&plate_velocity(&nu, &pc), opts.servo_tau);
            if k < n_transient {
                continue;
            }
            let v1 = plant.velocity();
            // friction on the plate at its CM: momentum change minus the servo's impulse
            let acc = (v1 - v0) / dt;
            let f_xy = mass * acc.xy() - applied.xy();
            let m_cm = p.inertia * acc.z - applied.z;
            // moment about the pad centre (the hand's origin): m_cm + p × f
            let f = Vector3::new(f_xy.x, f_xy.y, m_cm + pc.x * f_xy.y - pc.y * f_xy.x);
            let psi = frame_angle(&pose, gamma);
            wrench += into_frame(&f, psi);
            twist += into_frame(&pad_twist(&(0.5 * (v0 + v1)), &pc), psi);
            gamma_sum += pc.norm();
        }
        plant.check(&kind)?;
        let n = n_average as f64;
        let (measured, realized) = (wrench / n, twist / n);
        let model = gls.sliding_wrench(&realized);
        let numeric = numeric_pinch(p, gamma, &realized)?;
        let s = gls.utilization(&measured)?.s;
        out.push(LsProbe {
            kind,
            commanded_twist: nu.into(),
            realized_twist: realized.into(),
            gamma_realized: gamma_sum / n,
            measured: measured.into(),
            model: model.into(),
            numeric: numeric.into(),
            radial_error: s - 1.0,
            direction_error_deg: angle(&measured, &model),
            numeric_radial_error: norm(&measured).norm() / norm(&numeric).norm() - 1.0,
            numeric_direction_error_deg: angle(&measured, &numeric),
            commanded_direction_error_deg: angle(&measured, &gls.sliding_wrench(&nu)),
            approximation_error_deg: angle(&model, &numeric),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A plate whose friction is exactly A(γ)'s maximum-dissipation wrench at the pads' twist
    /// (in the instantaneous 𝓕′, at the current γ), integrated explicitly in substeps; below
    /// `EPS` of normalised slip speed the wrench is scaled down (a stuck plate creeps instead
    /// of chattering).
    struct EllipsoidPlate {
        p: PinchParams,
        dt: f64,
        nominal_gamma: f64,
        pose: Vector3<f64>,
        vel: Vector3<f64>,
    }

    const EPS: f64 = 1e-3;
    const SUBSTEPS: usize = 20;

    impl EllipsoidPlate {
        fn friction(&self) -> Vector3<f64> {
            let pc = self.pose.xy();
            let psi = frame_angle(&self.pose, self.nominal_gamma);
            let nu = into_frame(&pad_twist(&self.vel, &pc), psi);
            let g = pc.norm().min(self.p.gamma_max());
            let gls = pinch_gls(&self.p, g).unwrap();
            let speed = Vector3::new(nu.x, nu.y, self.p.a * nu.z).norm();
            let f = gls.sliding_wrench(&nu) * (speed / EPS).min(1.0);
            // back to hand axes, moment about the CM: m_cm = m_pad − p × f
            let fh = into_frame(&f, -psi);
            Vector3::new(fh.x, fh.y, fh.z - (pc.x * fh.y - pc.y * fh.x))
        }
    }

    impl ProbePlant for EllipsoidPlate {
        fn dt(&self) -> f64 {
            self.dt
        }
        fn start(&mut self, gamma: f64) -> Result<()> {
            self.nominal_gamma = gamma;
            self.pose = Vector3::new(0.0, -gamma, 0.0);
            self.vel = Vector3::zeros();
            Ok(())
        }
        fn set_velocity(&mut self, v: &Vector3<f64>) {
            self.vel = *v;
        }
        fn velocity(&self) -> Vector3<f64> {
            self.vel
        }
        fn pose(&self) -> Vector3<f64> {
            self.pose
        }
        fn servo_step(&mut self, v: &Vector3<f64>, tau: f64) -> Vector3<f64> {
            let e = v - self.vel;
            let f = Vector3::new(
                self.p.m * e.x / tau,
                self.p.m * e.y / tau,
                self.p.inertia * e.z / tau,
            );
            let h = self.dt / SUBSTEPS as f64;
            for _ in 0..SUBSTEPS {
                let tot = f + self.friction();
                self.vel +=
                    Vector3::new(tot.x / self.p.m, tot.y / self.p.m, tot.z / self.p.inertia) * h;
                self.pose += self.vel * h;
            }
            f
        }
        fn check(&self, _kind: &str) -> Result<()> {
            Ok(())
        }
    }

    fn run(gamma: f64, tau: f64) -> Vec<LsProbe> {
        let p = PinchParams::default();
        let mut plant = EllipsoidPlate {
            p,
            dt: 0.001,
            nominal_gamma: gamma,
            pose: Vector3::zeros(),
            vel: Vector3::zeros(),
        };
        let opts = ProbeOptions {
            servo_tau: tau,
            ..ProbeOptions::default()
        };
        run_probes(&mut plant, &p, gamma, &opts).unwrap()
    }

    #[test]
    fn the_probe_is_exact_on_a_plate_whose_friction_is_the_ellipsoid() {
        for gamma in [0.0, 0.02] {
            for (tau, mixed_only) in [(0.002, false), (0.004, true)] {
                let probes = run(gamma, tau);
                let mut worst_commanded = 0.0f64;
                for p in &probes {
                    let mixed = p.kind.starts_with("COR");
                    if mixed_only && !mixed {
                        continue;
                    }
                    assert!(
                        p.direction_error_deg <= 0.5 && p.radial_error.abs() <= 0.005,
                        "γ {gamma}, τ {tau}, {}: {}° {}",
                        p.kind,
                        p.direction_error_deg,
                        p.radial_error
                    );
                    // the plate did slide, and lagged its command
                    let (c, r) = (
                        Vector3::from(p.commanded_twist),
                        Vector3::from(p.realized_twist),
                    );
                    assert!(r.norm() > 0.1 * c.norm(), "{}: {r:?} vs {c:?}", p.kind);
                    if mixed {
                        worst_commanded = worst_commanded.max(p.commanded_direction_error_deg);
                    }
                }
                let (worst_deg, worst_radial) = probes
                    .iter()
                    .filter(|p| !mixed_only || p.kind.starts_with("COR"))
                    .fold((0.0f64, 0.0f64), |(d, r), p| {
                        (d.max(p.direction_error_deg), r.max(p.radial_error.abs()))
                    });
                eprintln!(
                    "γ {gamma}, τ {tau}: {worst_deg:.3}°, {:.3} % worst; at the commanded \
                     twist {worst_commanded:.1}°",
                    100.0 * worst_radial
                );
                // the same wrenches judged at the commanded twist are far off: the servo's
                // lag, not the friction, is what that comparison measured
                assert!(
                    worst_commanded > 5.0,
                    "γ {gamma}, τ {tau}: {worst_commanded}°"
                );
            }
        }
    }

    #[test]
    fn pad_twist_and_plate_velocity_are_inverse() {
        let p = Vector2::new(0.003, -0.02);
        let nu = Vector3::new(0.01, -0.02, 1.5);
        let v = plate_velocity(&nu, &p);
        assert!((pad_twist(&v, &p) - nu).norm() < 1e-15);
        // a pure pad-centre rotation moves the CM on a circle about the pad centre
        let v = plate_velocity(&Vector3::new(0.0, 0.0, 1.0), &p);
        assert!(v.xy().dot(&p).abs() < 1e-15);
    }
}
