//! A scenario's Rerun recording holds the scene, planned vs actual grasp, trajectories,
//! joints with limits, friction utilization, limit-surface ellipsoids and per-iteration loop
//! figures; and `scenario` writes a `.rrd` next to its report without being asked to.
use std::collections::BTreeSet;
use std::process::Command;

use slidegrasp::recording::RerunObserver;
use slidegrasp::scenario::{Scenario, run};

#[test]
fn the_recording_holds_the_expected_entities() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/matched.toml");
    let s = Scenario::from_toml(&std::fs::read_to_string(path).unwrap(), "matched").unwrap();
    let (rec, storage) = rerun::RecordingStreamBuilder::new("slidegrasp-test")
        .memory()
        .unwrap();
    let mut observer = RerunObserver::new(rec, s.arm.clone(), s.pinch);
    let report = run(&s, &mut observer).unwrap();
    assert!(
        report.success && !report.iterations.is_empty(),
        "{report:#?}"
    );
    let mut entities = BTreeSet::new();
    for msg in storage.take() {
        if let rerun::log::LogMsg::ArrowMsg(_, arrow) = msg {
            for (k, v) in arrow.batch.schema().metadata() {
                if k.contains("entity_path") {
                    entities.insert(v.trim_start_matches('/').to_string());
                }
            }
        }
    }
    for e in [
        "scene/arm",
        "scene/pads",
        "scene/plate",
        "grasp/planned/x_mm",
        "grasp/actual/x_mm",
        "grasp/actual/theta_deg",
        "trajectory/q_f/x",
        "trajectory/q_o/theta",
        "joints/q1",
        "joints/qd2",
        "joints/qdd3",
        "joints/qd1_limit",
        "joints/qdd3_limit",
        "friction/utilization",
        "limit_surface/pad1",
        "limit_surface/pad2",
        "loop/error_mm",
        "loop/mu_estimate",
    ] {
        assert!(entities.contains(e), "missing {e} in {entities:?}");
    }
}

#[test]
fn scenario_writes_an_rrd_next_to_its_report() {
    let dir = std::env::temp_dir().join(format!("slidegrasp-rrd-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let report = dir.join("out.json");
    let out = Command::new(env!("CARGO_BIN_EXE_slidegrasp"))
        .args([
            "scenario",
            concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/matched.toml"),
            "--report",
            report.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rrd = std::fs::read(dir.join("out.rrd")).unwrap();
    assert!(
        rrd.len() > 10_000 && rrd.starts_with(b"RR"),
        "{} bytes",
        rrd.len()
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(json["success"], true);
    // a second run does not overwrite the first recording
    let out = Command::new(env!("CARGO_BIN_EXE_slidegrasp"))
        .args([
            "scenario",
            concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/matched.toml"),
            "--report",
            report.to_str().unwrap(),
            "--force",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(dir.join("out-1.rrd").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
