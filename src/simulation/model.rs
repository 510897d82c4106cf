//! The MJCF model of the testbed, generated from the physical parameters.
//!
//! Kinematic tree: world → link 1 (hinge z, WAM joint 1) → link 2 (hinge z, joint 4) → link 3
//! (hinge z, joint 6) → hand (rotated by `tool_angle`, origin at the pads' contact centre on the
//! plate's mid-plane). The hand holds the bottom pad rigidly, the top pad on a slide joint along
//! the pad normal pressed by a constant-force motor (`f_N1 = (L_S/L)|S|`, gravity-compensated
//! so the press is exact), and the plate, whose planar joints (x, y, θ) and a vertical slide are
//! expressed *relative to the hand* (MuJoCo's contact constraint omits the centripetal term, so
//! a world-frame plate in a spinning grasp creeps outward). Parent–child collisions are enabled
//! (`filterparent` off) so the hand's bottom pad touches its child plate.
//!
//! Pads (the default, [`PadModel::ShearedSphere`]): one sphere of radius a per pad, condim 4,
//! elliptic cones, `friction = "μ c·a·μ 0"`, which reproduces the soft-finger ellipsoid of
//! eq. 44 (force `μ f_N`, torsion `c a μ f_N`); the testbed moves pad 2's sphere to its centre
//! of pressure every step, which gives it the κ-shear of eq. 45-48, so pad 2 is A(γ). The
//! `pressure-patch` pads ([`PadModel::PressurePatch`]) follow the pressure distribution itself
//! through the plate's tilt.
use serde::{Deserialize, Serialize};

use crate::arm::ArmConfig;
use crate::error::{Result, check};
use crate::pinch::MU_RANGE;
use crate::pinch::PinchParams;

/// MuJoCo's integrator of the simulated world.
///
/// The plate slides under forces that change within a step (each pad's friction turns with
/// the relative twist), and a first-order step lags them: with `implicitfast` at 1 ms the
/// matched-μ §IX-A shot slides 23.1 of its planned 24.6 mm and needs 0.125 ms steps to come
/// within 0.5 mm; with `rk4` it slides 24.56 mm at 1 ms and the same at 0.5 ms
/// (docs/testbed.md, "The integrator").
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Fourth-order Runge–Kutta (MuJoCo's `RK4`), the default.
    #[default]
    Rk4,
    /// MuJoCo's `implicitfast`: semi-implicit Euler with implicit joint damping.
    Implicitfast,
}

impl Integrator {
    /// The MJCF `option/@integrator` value.
    fn mjcf(self) -> &'static str {
        match self {
            Integrator::Rk4 => "RK4",
            Integrator::Implicitfast => "implicitfast",
        }
    }
}

/// How each pad touches the plate.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum PadModel {
    /// One sphere of radius a, condim 4: the soft-finger ellipsoid (force μf_N, torsion
    /// c a μ f_N) at one contact point, both at the pad centres: A(0) at every γ.
    SoftSphere,
    /// Seven spheres of radius a/4 (one at the centre, six on a ring at 7a/9, which gives the
    /// uniform disk's mean lever arm 2a/3), condim 3: torsion comes from the spread of the
    /// contact points, an independent check on the soft-sphere model.
    Patch,
    /// [`PRESSURE_PATCH_POINTS`] point contacts per pad (condim 3, equal areas, second moment
    /// of the disk, mean lever arm 2a/3), the plate free to tilt on two hinges and the top pad
    /// on a pivot at its contact centre. The pivot makes pad 1's pressure uniform (its normal
    /// force passes through the pivot, eq. 28); the rigid bottom pad then carries the plate's
    /// weight moment, and its equally stiff points under the rigid tilting plate load linearly
    /// with position: pad 2's `p₂ = C₂ + k y′` (eq. 29, 34-36) at the current γ and y′, so its
    /// friction shears with γ as the numerically integrated limit surface does (eq. 39-43).
    PressurePatch,
    /// The soft spheres of [`PadModel::SoftSphere`], the bottom one moved at every step to pad
    /// 2's centre of pressure (from the plate's moment balance at its current grasp): the
    /// ellipsoid acting there is A(γ), the κ-shear of eq. 45-48 included. The default.
    #[default]
    ShearedSphere,
}

/// Default viscous damping of the top pad's press slide (N·s/m): none, so that the pad
/// presses with the spring's force alone, `f_N1 = (L_S/L)|S|` (eq. 27), as the pinch model
/// assumes. MuJoCo's soft contacts part while they slide, so the plate and the top pad ride up
/// and down during a slide; a damped slide turns that motion into force: with 2 N·s/m the
/// pads' normal forces run above eq. 27/37 while the hand speeds up, and at matched μ the
/// §IX-A first shot misses by 1.12 mm instead of 0.43 mm (docs/testbed.md, "The press
/// slide").
pub const PRESS_DAMPING: f64 = 0.0;

/// The largest press-slide damping accepted (N·s/m): 50× the value whose normal-force
/// excursions are described at [`PRESS_DAMPING`].
pub const PRESS_DAMPING_MAX: f64 = 100.0;

/// Point contacts per pad of [`PadModel::PressurePatch`]: four rings of four.
pub const PRESSURE_PATCH_POINTS: usize = 16;

/// Contact time constant of the pressure patch's points (s; MuJoCo's default), used instead of
/// `solref_time` (the pads' geoms take priority over the plate's).
///
/// MuJoCo's soft elliptic cone lifts a sliding contact's normal force in proportion to its
/// contact damping times its slip speed, so several points under one rigid plate shift load
/// towards the faster-sliding ones: with `solref_time` (2 ms, mixed with the plate's 20 ms)
/// and MuJoCo's default impedance, a rotation about the pad centre met 25 % more torsion than
/// the points' loads give (the inner ring of pad 2 unloaded). A softer contact, 20 ms and a
/// constant impedance of 0.5, leaves +3 % (`identify-ls --pad-model pressure-patch`).
pub const PRESSURE_PATCH_SOLREF: f64 = 0.02;

/// Constant contact impedance of the pressure patch's points (see [`PRESSURE_PATCH_SOLREF`]):
/// with no dependence on depth, equally pressed points are equally stiff.
pub const PRESSURE_PATCH_IMPEDANCE: f64 = 0.5;

/// The contact points of [`PadModel::PressurePatch`] on a pad of radius `a`: four rings of four
/// equally spaced points, ring j at the root mean square radius of the j-th of four equal-area
/// annuli (so the points share the disk's area equally and have its second moment `πa⁴/4` per
/// unit pressure), scaled by 0.99 so the mean radius is the uniform disk's mean lever arm 2a/3
/// (the pure torsion of eq. 40); the rings are turned by 22.5° each, giving 16 directions.
pub fn pressure_patch_points(a: f64) -> Vec<[f64; 2]> {
    let rms: Vec<f64> = (1..=4).map(|j| ((2 * j - 1) as f64 / 8.0).sqrt()).collect();
    let scale = (2.0 / 3.0) / (rms.iter().sum::<f64>() / 4.0);
    let mut out = Vec::with_capacity(PRESSURE_PATCH_POINTS);
    for (j, r) in rms.iter().enumerate() {
        for k in 0..4 {
            let t = k as f64 * std::f64::consts::FRAC_PI_2 + j as f64 * std::f64::consts::PI / 8.0;
            out.push([scale * a * r * t.cos(), scale * a * r * t.sin()]);
        }
    }
    out
}

/// MuJoCo steps the testbed accepts (s): at most 1 ms (docs/scenarios.md, "MuJoCo's step"), at
/// least 10 µs (a second of motion is then 10⁵ steps; a scenario at 10⁻⁹ s ran past a
/// two-minute timeout).
pub const TIMESTEP_RANGE: (f64, f64) = (1e-5, 1e-3);

/// The arm pose (rad) of the keyframe in `models/wam146_pinch.xml`.
pub const KEYFRAME_Q: [f64; 3] = [-0.5, 1.5, 0.5];

/// Everything the generated model depends on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TestbedParams {
    /// Plate and gripper (its `mu` is ignored; see `mu_true`).
    pub pinch: PinchParams,
    /// The friction coefficient of the simulated world.
    pub mu_true: f64,
    /// The arm.
    pub arm: ArmConfig,
    /// Simulation step (s), ≤ 1 ms.
    pub timestep: f64,
    /// MuJoCo's integrator.
    pub integrator: Integrator,
    /// Pad contact model.
    pub pad_model: PadModel,
    /// Contact `solref` time constant (s); ≥ 2 timesteps.
    pub solref_time: f64,
    /// Plate thickness (m).
    pub plate_thickness: f64,
    /// MuJoCo's noslip iterations (remove sticking creep; `identify-ls --noslip 0` meets the
    /// same sliding wrenches).
    pub noslip_iterations: u32,
    /// MuJoCo's `impratio` (friction-to-normal impedance ratio of elliptic cones).
    pub impratio: f64,
    /// Viscous damping of the top pad's press slide (N·s/m); see [`PRESS_DAMPING`].
    pub press_damping: f64,
    /// Link masses (kg).
    pub link_mass: [f64; 3],
    /// Joint damping (N·m·s/rad).
    pub joint_damping: [f64; 3],
    /// Joint armature (kg·m²).
    pub joint_armature: [f64; 3],
    /// Torque limits of the joint motors (N·m).
    pub torque_limit: [f64; 3],
    /// μ varying over the plate around `mu_true` (none: constant μ).
    pub friction_map: Option<super::FrictionMap>,
}

impl Default for TestbedParams {
    fn default() -> Self {
        Self {
            pinch: PinchParams::default(),
            mu_true: 0.16,
            arm: ArmConfig::default(),
            timestep: 0.001,
            integrator: Integrator::default(),
            pad_model: PadModel::default(),
            solref_time: 0.002,
            plate_thickness: 0.003,
            noslip_iterations: 5,
            impratio: 10.0,
            press_damping: PRESS_DAMPING,
            link_mass: [6.0, 2.5, 0.8],
            joint_damping: [0.5, 0.3, 0.05],
            joint_armature: [0.2, 0.1, 0.02],
            torque_limit: [400.0, 200.0, 50.0],
            friction_map: None,
        }
    }
}

impl TestbedParams {
    /// Checks the fields (names as in scenario files).
    pub fn validate(&self) -> Result<&Self> {
        self.pinch.validate()?;
        self.arm.validate()?;
        check::within("mu_true", self.mu_true, MU_RANGE.0, MU_RANGE.1)?;
        check::within(
            "timestep",
            self.timestep,
            TIMESTEP_RANGE.0,
            TIMESTEP_RANGE.1,
        )?;
        check::greater_than(
            "solref_time",
            self.solref_time,
            "2 timestep",
            2.0 * self.timestep - 1e-15,
        )?;
        check::positive("plate_thickness", self.plate_thickness)?;
        check::positive("impratio", self.impratio)?;
        check::within("press_damping", self.press_damping, 0.0, PRESS_DAMPING_MAX)?;
        if let Some(m) = &self.friction_map {
            m.validate()?;
        }
        for i in 0..3 {
            check::positive(&format!("link_mass[{i}]"), self.link_mass[i])?;
            check::non_negative(&format!("joint_damping[{i}]"), self.joint_damping[i])?;
            check::non_negative(&format!("joint_armature[{i}]"), self.joint_armature[i])?;
            check::positive(&format!("torque_limit[{i}]"), self.torque_limit[i])?;
        }
        Ok(self)
    }

    /// The press force on the top pad, `(L_S/L)|S|` (N).
    pub fn press_force(&self) -> f64 {
        self.pinch.f_n1().abs()
    }

    /// One pad's geoms (`up`: the top pad) for the pad model.
    fn pad_geoms(&self, name: &str, up: bool, rgba: &str) -> String {
        let (a, h, mu, sr) = (
            self.pinch.a,
            self.plate_thickness,
            self.mu_true,
            self.solref_time,
        );
        let torsion = self.pinch.c * a * mu;
        let side = if up { 1.0 } else { -1.0 };
        match self.pad_model {
            PadModel::SoftSphere | PadModel::ShearedSphere => format!(
                r#"<geom name="{name}" type="sphere" pos="0 0 {z}" size="{a}" mass="0.02" condim="4" friction="{mu} {torsion} 0" solref="{sr} 1" contype="2" conaffinity="1" rgba="{rgba}"/>"#,
                z = side * (0.5 * h + a),
            ),
            PadModel::Patch => {
                let rs = 0.25 * a;
                let ring = 7.0 / 9.0 * a;
                (0..7)
                    .map(|k| {
                        let (x, y) = if k == 0 {
                            (0.0, 0.0)
                        } else {
                            let t = (k - 1) as f64 * std::f64::consts::FRAC_PI_3;
                            (ring * t.cos(), ring * t.sin())
                        };
                        format!(
                            r#"<geom name="{name}_{k}" type="sphere" pos="{x} {y} {z}" size="{rs}" mass="0.003" condim="3" friction="{mu} 0 0" solref="{sr} 1" contype="2" conaffinity="1" rgba="{rgba}"/>"#,
                            z = side * (0.5 * h + rs)
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("\n              ")
            }
            PadModel::PressurePatch => {
                // the top pad's points sit in its pivot body, whose origin is the contact
                // centre on the plate's top face
                let rs = 0.125 * a;
                let z = if up { rs } else { -(0.5 * h + rs) };
                let m = 0.02 / PRESSURE_PATCH_POINTS as f64;
                pressure_patch_points(a)
                    .iter()
                    .enumerate()
                    .map(|(k, [x, y])| {
                        format!(
                            r#"<geom name="{name}_{k}" type="sphere" pos="{x} {y} {z}" size="{rs}" mass="{m}" condim="3" friction="{mu} 0 0" priority="1" solref="{PRESSURE_PATCH_SOLREF} 1" solimp="{PRESSURE_PATCH_IMPEDANCE} {PRESSURE_PATCH_IMPEDANCE} 0.001" contype="2" conaffinity="1" rgba="{rgba}"/>"#
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("\n                ")
            }
        }
    }

    /// The top pad's geoms, and the plate's tilt joints: the pressure patch puts the top pad on
    /// a pivot (hinges about x and y at its contact centre) and lets the plate tilt about its CM.
    fn top_pad_and_tilt(&self) -> (String, &'static str) {
        let h = self.plate_thickness;
        let tilting = self.pad_model == PadModel::PressurePatch;
        let pad_top = if tilting {
            // the slide carries the pivot: it needs a mass of its own (gravity-compensated)
            format!(
                r#"<inertial pos="0 0 0" mass="0.005" diaginertia="1e-7 1e-7 1e-7"/>
          <body name="pad_top_pivot" pos="0 0 {z}" gravcomp="1">
            <joint name="pad_top_pivot_x" type="hinge" axis="1 0 0" armature="1e-4" damping="1e-3"/>
            <joint name="pad_top_pivot_y" type="hinge" axis="0 1 0" armature="1e-4" damping="1e-3"/>
            {geoms}
          </body>"#,
                z = 0.5 * h,
                geoms = self.pad_geoms("pad_top", true, "0.9 0.4 0.2 1")
            )
        } else {
            self.pad_geoms("pad_top", true, "0.9 0.4 0.2 1")
        };
        let plate_tilt = if tilting {
            r#"
          <joint name="plate_tilt_x" type="hinge" axis="1 0 0"/>
          <joint name="plate_tilt_y" type="hinge" axis="0 1 0"/>"#
        } else {
            ""
        };
        (pad_top, plate_tilt)
    }

    /// The keyframe element holding the plate at rest in the pinch with the arm at `q`.
    fn keyframe_xml(&self, keyframe: Option<[f64; 3]>) -> String {
        let tilting = self.pad_model == PadModel::PressurePatch;
        // the keyframe's qpos: the arm, then zeros for the press, pivot and plate joints
        let n_zeros = if tilting { 9 } else { 5 };
        keyframe
            .map(|q| {
                format!(
                    r#"
  <keyframe>
    <key name="pinch_at_rest" qpos="{} {} {}{}" ctrl="0 0 0 {}"/>
  </keyframe>"#,
                    q[0],
                    q[1],
                    q[2],
                    " 0".repeat(n_zeros),
                    -self.press_force()
                )
            })
            .unwrap_or_default()
    }

    /// MJCF text. `keyframe` adds a keyframe holding the plate at rest in the pinch with the
    /// arm at `q` (and the press applied), for MuJoCo's own viewer.
    pub fn mjcf(&self, keyframe: Option<[f64; 3]>) -> String {
        let p = &self.pinch;
        let [l1, l2, l3] = self.arm.links;
        let h = self.plate_thickness;
        let g = p.g;
        let (gy, gz) = (-g * p.alpha.sin(), -g * p.alpha.cos());
        let izz = p.inertia;
        let ixy = 0.5 * izz + 1e-9;
        let cap = |l: f64, r: f64, m: f64| {
            format!(
                r#"<geom type="capsule" fromto="0 0 0 {l} 0 0" size="{r}" mass="{m}" contype="0" conaffinity="0" rgba="0.6 0.6 0.65 1"/>"#
            )
        };
        let joint = |name: &str, i: usize| {
            format!(
                r#"<joint name="{name}" type="hinge" axis="0 0 1" range="{} {}" damping="{}" armature="{}"/>"#,
                self.arm.q_min[i], self.arm.q_max[i], self.joint_damping[i], self.joint_armature[i]
            )
        };
        let [bx, by, bt] = self.arm.base;
        let (pad_top, plate_tilt) = self.top_pad_and_tilt();
        let key = self.keyframe_xml(keyframe);
        format!(
            r#"<mujoco model="slidegrasp WAM 1/4/6 pinch">
  <!-- Generated by slidegrasp (src/simulation/model.rs) from the paper's Table I/II values. -->
  <compiler angle="radian"/>
  <option timestep="{dt}" gravity="0 {gy} {gz}" cone="elliptic" impratio="{imp}" noslip_iterations="{noslip}" integrator="{integrator}">
    <flag filterparent="disable"/>
  </option>
  <custom>
    <numeric name="qd_max" data="{qd0} {qd1} {qd2}"/>
    <numeric name="qdd_max" data="{qdd0} {qdd1} {qdd2}"/>
  </custom>
  <worldbody>
    <light pos="0 0 2" dir="0 0 -1"/>
    <body name="link1" pos="{bx} {by} 0" euler="0 0 {bt}">
      {j1}
      {c1}
      <body name="link2" pos="{l1} 0 0">
        {j2}
        {c2}
        <body name="link3" pos="{l2} 0 0">
          {j3}
          {c3}
          <body name="hand" pos="{l3} 0 0" euler="0 0 {tool}">
            <site name="contact_centre" pos="0 0 0" size="0.003"/>
            {pad_bottom}
            <body name="finger_top" pos="0 0 0" gravcomp="1">
              <joint name="finger_press" type="slide" axis="0 0 1" damping="{press_damping}"/>
              {pad_top}
            </body>
            <body name="plate" pos="0 0 0">
              <joint name="plate_x" type="slide" axis="1 0 0"/>
              <joint name="plate_y" type="slide" axis="0 1 0"/>
              <joint name="plate_theta" type="hinge" axis="0 0 1"/>
              <joint name="plate_z" type="slide" axis="0 0 1"/>{plate_tilt}
              <inertial pos="0 0 0" mass="{m}" diaginertia="{ixy} {ixy} {izz}"/>
              <geom name="plate" type="box" size="0.06 0.045 {hh}" friction="0 0 0" contype="1" conaffinity="2" mass="0" rgba="0.9 0.9 0.3 0.8"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="tau1" joint="joint1" ctrlrange="{t0n} {t0}"/>
    <motor name="tau4" joint="joint4" ctrlrange="{t1n} {t1}"/>
    <motor name="tau6" joint="joint6" ctrlrange="{t2n} {t2}"/>
    <motor name="press" joint="finger_press" ctrlrange="-50 50"/>
  </actuator>{key}
</mujoco>
"#,
            dt = self.timestep,
            integrator = self.integrator.mjcf(),
            imp = self.impratio,
            press_damping = self.press_damping,
            noslip = self.noslip_iterations,
            qd0 = self.arm.qd_max[0],
            qd1 = self.arm.qd_max[1],
            qd2 = self.arm.qd_max[2],
            qdd0 = self.arm.qdd_max[0],
            qdd1 = self.arm.qdd_max[1],
            qdd2 = self.arm.qdd_max[2],
            j1 = joint("joint1", 0),
            j2 = joint("joint4", 1),
            j3 = joint("joint6", 2),
            c1 = cap(l1, 0.04, self.link_mass[0]),
            c2 = cap(l2, 0.03, self.link_mass[1]),
            c3 = cap(l3, 0.02, self.link_mass[2]),
            tool = self.arm.tool_angle,
            pad_bottom = self.pad_geoms("pad_bottom", false, "0.2 0.4 0.9 1"),
            pad_top = pad_top,
            hh = 0.5 * h,
            m = p.m,
            t0 = self.torque_limit[0],
            t1 = self.torque_limit[1],
            t2 = self.torque_limit[2],
            t0n = -self.torque_limit[0],
            t1n = -self.torque_limit[1],
            t2n = -self.torque_limit[2],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pressure_patch_points_have_the_disks_moments() {
        let a = 0.0254;
        let pts = pressure_patch_points(a);
        assert_eq!(pts.len(), PRESSURE_PATCH_POINTS);
        let n = pts.len() as f64;
        let mean_r = pts.iter().map(|p| p[0].hypot(p[1])).sum::<f64>() / n;
        assert!((mean_r / (2.0 * a / 3.0) - 1.0).abs() < 1e-12, "{mean_r}");
        // per unit pressure, each point stands for πa²/n: the second moment about any axis
        // through the centre is within 2 % of the disk's πa⁴/4, the first moment zero
        for t in [0.0, 0.4, 1.3] {
            let (s, c) = f64::sin_cos(t);
            let y = |p: &[f64; 2]| -s * p[0] + c * p[1];
            let m1: f64 = pts.iter().map(y).sum();
            let m2: f64 = pts.iter().map(|p| y(p).powi(2)).sum::<f64>() / n;
            assert!(m1.abs() < 1e-15, "{m1}");
            assert!((m2 / (a * a / 4.0) - 1.0).abs() < 0.02, "{m2}");
        }
        assert!(pts.iter().all(|p| p[0].hypot(p[1]) < a));
    }

    #[test]
    fn every_pad_model_loads_with_its_keyframe() {
        for pad_model in [
            PadModel::SoftSphere,
            PadModel::Patch,
            PadModel::PressurePatch,
            PadModel::ShearedSphere,
        ] {
            let p = TestbedParams {
                pad_model,
                ..TestbedParams::default()
            };
            let xml = p.mjcf(Some(KEYFRAME_Q));
            mujoco_rs::prelude::MjModel::from_xml_string(&xml)
                .unwrap_or_else(|e| panic!("{pad_model:?}: {e}"));
        }
    }
}
