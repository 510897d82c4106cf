//! The `slidegrasp` binary: one JSON object per `--json` run, exit code 2 with a one-line
//! message naming the value and its limit for bad input, never a panic.
mod common;
use common::run_cli as run;

fn json(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = run(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    assert_eq!(out.lines().count(), 1, "one JSON line: {out}");
    serde_json::from_str(&out).unwrap()
}

#[test]
fn one_dof_json_holds_the_phase_times_and_residuals() {
    let v = json(&[
        "one-dof",
        "--a-f",
        "1.7",
        "--a-o",
        "1",
        "--a",
        "0.4",
        "--d-goal",
        "-0.1",
        "--mu-ratio",
        "1.2",
        "--iterations",
        "4",
        "--json",
    ]);
    for k in ["t1", "t2", "t3", "t4"] {
        assert!(v[k].as_f64().unwrap() > 0.0, "{k}");
    }
    // T1 from eq. 5 with d = 0.1
    let t1 = 1.7 / 0.4 * (0.1f64 * 1.4 / (2.0 * 2.1 * 0.7)).sqrt();
    assert!((v["t1"].as_f64().unwrap() - t1).abs() < 1e-12);
    let its = v["iterations"].as_array().unwrap();
    assert_eq!(its.len(), 4);
    let r: Vec<f64> = its.iter().map(|x| x.as_f64().unwrap()).collect();
    for (k, e) in r.iter().enumerate() {
        assert!(
            e.abs() <= 0.1 * 0.5f64.powi(k as i32 + 1) * (1.0 + 1e-9),
            "{r:?}"
        );
    }
    assert!((v["theorem1"]["rho_guaranteed"].as_f64().unwrap() - 0.5).abs() < 1e-9);
}

#[test]
fn limit_surface_json_holds_the_fit() {
    let v = json(&["limit-surface", "--gamma", "0.02", "--json"]);
    let a = v["a_matrix"].as_array().unwrap();
    assert_eq!(a.len(), 3);
    assert!(a.iter().all(|row| row.as_array().unwrap().len() == 3));
    assert!((v["f_n"].as_f64().unwrap() - 2.539_023_5).abs() < 1e-6);
    let kappa = v["kappa"].as_f64().unwrap();
    assert!((kappa - 0.4802 * 0.02 / 2.539_023_529).abs() < 1e-9);
    let fit = &v["fit"];
    let (mean, min, max) = (
        fit["mean"].as_f64().unwrap(),
        fit["min"].as_f64().unwrap(),
        fit["max"].as_f64().unwrap(),
    );
    assert!(
        min < mean && mean < max && min > -0.07 && max < 0.07,
        "{fit}"
    );
    let v1 = json(&[
        "limit-surface",
        "--gamma",
        "0.02",
        "--finger",
        "1",
        "--json",
    ]);
    assert_eq!(v1["kappa"].as_f64().unwrap(), 0.0);
    assert!((v1["f_n"].as_f64().unwrap() - 2.058_823_5).abs() < 1e-6);
}

#[test]
fn bad_input_exits_2_with_a_one_line_message() {
    let cases: &[(&[&str], &[&str])] = &[
        (
            &[
                "one-dof", "--a-f", "0.9", "--a-o", "1", "--a", "0.4", "--d-goal", "0.1",
            ],
            &["a-f", "0.9", "a-o"],
        ),
        (
            &[
                "one-dof", "--a-f", "2", "--a-o", "1", "--a", "0.4", "--d-goal", "0",
            ],
            &["d-goal", "nonzero"],
        ),
        (
            &[
                "one-dof", "--a-f", "2", "--a-o", "1", "--a", "0.4", "--d-goal", "NaN",
            ],
            &["d-goal", "NaN", "finite"],
        ),
        (
            &[
                "one-dof", "--a-f", "inf", "--a-o", "1", "--a", "0.4", "--d-goal", "0.1",
            ],
            &["a-f", "inf", "finite"],
        ),
        (
            &[
                "one-dof", "--a-f", "2", "--a-o", "1", "--a", "1.5", "--d-goal", "0.1",
            ],
            &["a-o", "> a"],
        ),
        (
            // refused, not executed to an achieved displacement of 0 with exit 0
            &[
                "one-dof", "--a-f", "1e300", "--a-o", "1", "--a", "0.4", "--d-goal", "0.1",
            ],
            &["a-f", "1e300", "within [0.000001, 1000000]"],
        ),
        (
            &[
                "one-dof",
                "--a-f",
                "2",
                "--a-o",
                "1",
                "--a",
                "0.4",
                "--d-goal",
                "0.1",
                "--mu-ratio",
                "-1",
            ],
            &["mu-ratio"],
        ),
        (
            &[
                "one-dof", "--a-f", "2", "--a-o", "1", "--a", "0.4", "--d-goal", "0.1", "--bogus",
            ],
            &["--bogus"],
        ),
        (
            &["limit-surface", "--gamma", "0.04"],
            &["gamma", "0.04", "gamma_max", "0.033575"],
        ),
        (&["limit-surface", "--gamma", "-0.01"], &["gamma", ">= 0"]),
        (
            &["limit-surface", "--gamma", "0.01", "--radius", "-0.01"],
            &["radius", "> 0"],
        ),
        (
            &["limit-surface", "--gamma", "0.01", "--mass", "-1"],
            &["mass", "> 0"],
        ),
        (
            &["limit-surface", "--gamma", "0.01", "--mu", "NaN"],
            &["mu", "finite"],
        ),
        (
            &["limit-surface", "--gamma", "0.01", "--mu", "1e300"],
            &["mu", "within [0.001, 10]"],
        ),
        (
            &["limit-surface", "--gamma", "0.01", "--finger", "3"],
            &["finger", "3"],
        ),
        (&["limit-surface"], &["--gamma"]),
        (&["frobnicate"], &["frobnicate"]),
    ];
    for (args, needles) in cases {
        let (code, out, err) = run(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(out.is_empty(), "{args:?}: nothing on stdout");
        assert_eq!(
            err.trim_end().lines().count(),
            1,
            "{args:?}: one line: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        for n in *needles {
            assert!(err.contains(n), "{args:?}: {err:?} should name {n:?}");
        }
    }
}

#[test]
fn help_explains_units() {
    let (code, out, _) = run(&["one-dof", "--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("m/s²") && out.contains("(m)"), "{out}");
    let (code, out, _) = run(&["limit-surface", "--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("(m)") && out.contains("γ_max"), "{out}");
}

#[test]
fn out_file_is_not_overwritten_unless_forced() {
    let dir = std::env::temp_dir().join(format!("slidegrasp-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("points.csv");
    std::fs::write(&path, "mine\n").unwrap();
    let p = path.to_str().unwrap();
    let (code, _, err) = run(&["limit-surface", "--gamma", "0.01", "--out", p]);
    assert_eq!(code, 2);
    assert!(err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "mine\n");
    let (code, _, err) = run(&["limit-surface", "--gamma", "0.01", "--out", p, "--force"]);
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(&path).unwrap();
    assert!(csv.starts_with("f_x,f_y,m_z,radial_error\n"));
    assert_eq!(csv.lines().count(), 1 + 1490);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn plan_json_and_csv_for_the_section_ix_a_case() {
    let dir = std::env::temp_dir().join(format!("slidegrasp-plan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("plan.csv");
    let v = json(&[
        "plan",
        "--init",
        "-0.011,-0.022,164",
        "--goal",
        "0,0,180",
        "--out",
        csv.to_str().unwrap(),
        "--json",
    ]);
    for k in [
        "status",
        "t1",
        "t2",
        "t3",
        "solve_ms",
        "max_utilization",
        "forward_error_mm",
        "forward_error_deg",
        "sensitivity",
    ] {
        assert!(!v[k].is_null(), "{k} in {v}");
    }
    assert!(v["forward_error_mm"].as_f64().unwrap() < 0.1);
    assert!(v["max_utilization"].as_f64().unwrap() <= 0.9 + 1e-6);
    assert!(v["sensitivity"]["mu_minus"]["error_mm"].as_f64().unwrap() > 0.0);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("t,phase,x_o,y_o,theta_o,x_f,y_f,theta_f,q1,q2,q3")
    );
    let phases: std::collections::BTreeSet<&str> =
        lines.map(|l| l.split(',').nth(1).unwrap()).collect();
    assert_eq!(
        phases.into_iter().collect::<Vec<_>>(),
        ["slide", "stick1", "stick2"]
    );
    // the CSV is not overwritten without --force
    let (code, _, err) = run(&[
        "plan",
        "--init",
        "-0.011,-0.022,164",
        "--goal",
        "0,0,180",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn plan_warm_from_an_earlier_plans_json_and_bad_warm_files() {
    let dir = std::env::temp_dir().join(format!("slidegrasp-warm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (code, out, err) = run(&[
        "plan",
        "--init",
        "-0.011,-0.022,164",
        "--goal",
        "0,0,180",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let first = dir.join("first.json");
    std::fs::write(&first, &out).unwrap();
    // a neighbour 2.8 mm and 2° away, cold and warm from the file: the same plan length in
    // fewer iterations (measured 15 + 3 against 77 + 3)
    let near = [
        "plan",
        "--init",
        "-0.013,-0.020,166",
        "--goal",
        "0,0,180",
        "--json",
    ];
    let cold = json(&near);
    let mut args = near.to_vec();
    args.extend(["--warm-from", first.to_str().unwrap()]);
    let warm = json(&args);
    let its = |v: &serde_json::Value| v["iterations"].as_u64().unwrap();
    assert!(
        2 * its(&warm) < its(&cold),
        "{} vs {}",
        its(&warm),
        its(&cold)
    );
    let t = |v: &serde_json::Value| v["t_total"].as_f64().unwrap();
    assert!((t(&warm) - t(&cold)).abs() < 1e-3 * t(&cold));
    assert!(warm["forward_error_mm"].as_f64().unwrap() < 0.1);
    // files that hold no usable warm start: exit 2, naming the file and the field
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let with = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut w = v.clone();
        f(&mut w);
        w.to_string()
    };
    // H₀₀ < 0: symmetric still, not positive definite
    let not_pd = with(&|w| w["warm_start"]["hessian"][0][0] = serde_json::json!(-1.0));
    for (name, text, expect) in [
        ("missing.json", None, "No such file"),
        (
            "text.json",
            Some("plan: T1 = 0.05 s".to_string()),
            "plan --json",
        ),
        (
            "no-warm.json",
            Some(with(&|w| w["warm_start"] = serde_json::Value::Null)),
            "warm_start.vars",
        ),
        (
            "short.json",
            Some(with(&|w| {
                w["warm_start"]["vars"] = serde_json::json!([0.1, 0.2])
            })),
            "15 design variables",
        ),
        (
            "ragged.json",
            Some(with(&|w| {
                w["warm_start"]["hessian"][3] = serde_json::json!([1.0])
            })),
            "rows of different lengths",
        ),
        ("not-pd.json", Some(not_pd), "positive definite"),
    ] {
        let path = dir.join(name);
        if let Some(text) = &text {
            std::fs::write(&path, text).unwrap();
        }
        let mut args = near.to_vec();
        args.extend(["--warm-from", path.to_str().unwrap()]);
        let (code, _, err) = run(&args);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(
            err.contains("warm-from") && err.contains(name) && err.contains(expect),
            "{name}: {err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn plan_bad_input_and_infeasible_goals() {
    let (code, _, err) = run(&["plan", "--init", "0,0", "--goal", "0,0,180"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--init") && err.contains("three numbers"),
        "{err}"
    );
    let (code, _, err) = run(&["plan", "--init", "0,0,180", "--goal", "0.05,0,180"]);
    assert_eq!(code, 2);
    assert!(err.contains("goal") && err.contains("gamma_max"), "{err}");
    // a value far from 1 is printed in exponent form (1e300 to four places would be 306
    // characters long)
    let (code, _, err) = run(&["plan", "--init", "1e300,0,180", "--goal", "0,0,180"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("[1.0000e300, 0.0000] m (gamma = 1.0000e300 m)") && err.len() < 200,
        "{err}"
    );
    // the paper's measured μ: no plan
    let repos_034 = [
        "plan",
        "--init",
        "-0.011,-0.022,164",
        "--goal",
        "0,0,180",
        "--mu",
        "0.34",
    ];
    let (code, _, err) = run(&repos_034);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("no feasible plan") && err.contains("violated"),
        "{err}"
    );
    // with --json the verdict is a JSON object on stdout as well
    let (code, out, err) = run(&[&repos_034[..], &["--json"]].concat());
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("no feasible plan"), "{err}");
    assert_eq!(out.lines().count(), 1, "one JSON line: {out}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "infeasible", "{v}");
    assert!(v["violation"].as_f64().unwrap() > 0.01, "{v}");
    let binding = v["binding"].as_str().unwrap();
    assert!(
        binding.contains("WAM joint") && err.contains(binding),
        "{v}"
    );
    let (code, _, err) = run(&["plan", "--init", "0,0,nan", "--goal", "0,0,180"]);
    assert_eq!(code, 2, "{err}");
    // a sampling rate whose samples would not fit in memory (or miss whole phases) is an
    // error before any planning, not an allocation failure
    for rate in ["1e9", "10"] {
        let (code, _, err) = run(&[
            "plan",
            "--init",
            "0,0,180",
            "--goal",
            "0.015,0,180",
            "--rate",
            rate,
        ]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("rate") && err.contains("100000"), "{err}");
    }
}

#[test]
fn simulate_a_plan_csv_and_bad_plan_files() {
    let dir = std::env::temp_dir().join(format!("slidegrasp-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let plan = dir.join("plan.csv");
    let planned = json(&[
        "plan",
        "--init",
        "0,0,180",
        "--goal",
        "0.015,0,180",
        "--out",
        plan.to_str().unwrap(),
        "--json",
    ]);
    let v = json(&["simulate", "--plan", plan.to_str().unwrap(), "--json"]);
    let e = v["final_error_mm"].as_f64().unwrap();
    // At matched friction the plan lands closer than the forward model says it would in a
    // world 5 % off (its own sensitivity, 2.68-2.93 mm): the testbed's friction is within 2 %
    // of μ_true's (tests/testbed.rs). Measured 0.56 mm with T1 on a control tick, 1.97 mm at
    // the worst phase of T1 within a tick (docs/scenarios.md, "Control ticks").
    let sens = &planned["sensitivity"];
    let band = sens["mu_minus"]["error_mm"]
        .as_f64()
        .unwrap()
        .min(sens["mu_plus"]["error_mm"].as_f64().unwrap());
    assert!(
        e < band,
        "matched friction lands within the ±5 % band: {e} vs {band}"
    );
    let v2 = json(&[
        "simulate",
        "--plan",
        plan.to_str().unwrap(),
        "--mu-true",
        "0.14",
        "--json",
    ]);
    assert!(
        v2["final_error_mm"].as_f64().unwrap() > e,
        "less friction, more overshoot"
    );
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "t,phase\n0,stick1\n").unwrap();
    let (code, _, err) = run(&["simulate", "--plan", bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("missing column"), "{err}");
    let (code, _, err) = run(&["simulate", "--plan", dir.join("nope.csv").to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = run(&[
        "simulate",
        "--plan",
        plan.to_str().unwrap(),
        "--mu-true",
        "-1",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("mu-true"), "{err}");
    // a control tick shorter than the 1 ms simulation step, or not a whole number of steps
    for rate in ["5000", "600"] {
        let (code, _, err) = run(&[
            "simulate",
            "--plan",
            plan.to_str().unwrap(),
            "--control-rate",
            rate,
        ]);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains("control_rate") && err.contains("1000 Hz / k"),
            "{err}"
        );
    }
    // out of range: MuJoCo's step (1e-7 s divides the tick, but 10⁷ steps a second of
    // motion), a tick of 1000 s (a whole number of 1 ms steps, and it was run), a μ of 10⁹
    for (flag, value, range) in [
        ("--timestep", "0.002", "[0.00001, 0.001]"),
        ("--timestep", "1e-7", "[0.00001, 0.001]"),
        ("--control-rate", "1e-3", "[100, 100000]"),
        ("--mu-true", "1e9", "[0.001, 10]"),
        ("--press-damping", "-1", "[0, 100]"),
        ("--press-damping", "1e3", "[0, 100]"),
        ("--integrator", "euler", "rk4, implicitfast"),
    ] {
        let (code, _, err) = run(&["simulate", "--plan", plan.to_str().unwrap(), flag, value]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(&flag[2..]) && err.contains(range), "{err}");
    }
    // a reference that is not a motion of the arm: q1 at 50 rad (MuJoCo's joint-limit forces
    // blew up and reset its state; it reported a 28 m miss with exit 0), and a 1 rad jump of
    // q1 between two samples with the speeds unchanged (executed as a best effort)
    let text = std::fs::read_to_string(&plan).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let q1 = header.iter().position(|c| *c == "q1").unwrap();
    let edited = |edit: &dyn Fn(usize, f64) -> f64| -> String {
        text.lines()
            .enumerate()
            .map(|(k, line)| {
                if k == 0 {
                    return line.to_string();
                }
                let mut f: Vec<String> = line.split(',').map(String::from).collect();
                f[q1] = edit(k, f[q1].parse().unwrap()).to_string();
                f.join(",")
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    for (name, text, says) in [
        ("far.csv", edited(&|_, _| 50.0), "range"),
        (
            "jump.csv",
            edited(&|k, q| if k == 50 { q + 1.0 } else { q }),
            "position step",
        ),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let (code, _, err) = run(&["simulate", "--plan", path.to_str().unwrap()]);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(
            err.contains("q1 (WAM joint 1)") && err.contains(says),
            "{name}: {err}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn model_and_identify_ls() {
    let v = json(&["model", "--json"]);
    assert!(
        v["mjcf"]
            .as_str()
            .unwrap()
            .contains("<key name=\"pinch_at_rest\"")
    );
    // the default pads: pad 2's sphere at its centre of pressure, A(γ) within 1.5° and 1 %
    let v = json(&["identify-ls", "--json"]);
    assert_eq!(v["pad_model"], "sheared-sphere", "{v}");
    assert!(v["radial_error"]["max_abs"].as_f64().unwrap() < 0.01);
    assert!(v["direction_error_deg"]["max_abs"].as_f64().unwrap() < 1.5);
    // the spheres at the pad centres are A(0) itself at γ = 0
    let v = json(&["identify-ls", "--pad-model", "soft-sphere", "--json"]);
    assert!(v["radial_error"]["max_abs"].as_f64().unwrap() < 0.01);
    assert!(v["direction_error_deg"]["max_abs"].as_f64().unwrap() < 0.5);
    // the sphere pads' ellipsoid (c = 0.63) against the integrated uniform disk (2a/3)
    let numeric_rotation = v["numeric"]["radial_error"]["max_abs"].as_f64().unwrap();
    assert!(numeric_rotation > 0.03 && numeric_rotation < 0.1, "{v}");
    let probes = v["probes"].as_array().unwrap();
    assert!(probes.len() >= 34);
    assert_eq!(probes[0]["commanded_twist"].as_array().unwrap().len(), 3);
    assert_eq!(probes[0]["realized_twist"].as_array().unwrap().len(), 3);
    let (code, _, err) = run(&["identify-ls", "--gamma", "0.05"]);
    assert_eq!(code, 2);
    assert!(err.contains("gamma_max"), "{err}");
    let (code, _, err) = run(&["identify-ls", "--servo-tau", "0.5"]);
    assert_eq!(code, 2);
    assert!(err.contains("servo-tau") && err.contains("0.05"), "{err}");
}
