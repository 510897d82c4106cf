//! The project-local MuJoCo links and runs: a ball dropped from rest falls as g t²/2.
use mujoco_rs::prelude::*;

const FALLING_BALL: &str = r#"
<mujoco>
  <option timestep="0.001" gravity="0 0 -9.81" integrator="RK4"/>
  <worldbody>
    <body name="ball" pos="0 0 1">
      <joint type="slide" axis="0 0 1"/>
      <geom type="sphere" size="0.01" mass="1"/>
    </body>
  </worldbody>
</mujoco>
"#;

#[test]
fn mjcf_string_loads_and_steps_under_gravity() {
    let model = MjModel::from_xml_string(FALLING_BALL).expect("MJCF loads");
    let mut data = model.make_data();
    let z0 = data.qpos()[0];
    for _ in 0..500 {
        data.step();
    }
    let t = data.time();
    let fallen = z0 - data.qpos()[0];
    assert!((t - 0.5).abs() < 1e-9, "time {t}");
    let expected = 0.5 * 9.81 * t * t;
    assert!(
        (fallen - expected).abs() < 1e-6,
        "fell {fallen} m, expected {expected} m"
    );
}
