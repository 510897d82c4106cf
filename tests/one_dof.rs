//! §III: the analytic 1-DOF plan satisfies eq. 1-4, lands exactly with exact friction, and
//! iterated replanning converges at least as fast as ρᵏ under Theorem 1 (Fig. 5).
use slidegrasp::one_dof::{OneDofProblem, execute, forward, inverse, iterate, plan, theorem1};

const A_O: f64 = 1.0;

fn problem(d_goal: f64, a_f: f64) -> OneDofProblem {
    OneDofProblem {
        a_f,
        a_o: A_O,
        a: 0.4 * A_O,
        d_goal,
    }
}

#[test]
fn theorem1_paper_example_rho_min_one_sixth_and_a_f_1_7() {
    // §III-D: ε = 0.2, a = 0.4 a_o ⇒ 0.167 < ρ < 1, and ρ = 0.5 needs a_f ≥ 1.7 a_o.
    let rho_min = theorem1::rho_min(0.2, A_O, 0.4).unwrap();
    assert!((rho_min - 1.0 / 6.0).abs() < 1e-15, "{rho_min}");
    let a_f = theorem1::a_f_min(0.2, A_O, 0.4, 0.5).unwrap();
    assert!((a_f - 1.7).abs() < 1e-12, "{a_f}");
    let rho = theorem1::rho_guaranteed(0.2, A_O, 0.4, 1.7)
        .unwrap()
        .unwrap();
    assert!((rho - 0.5).abs() < 1e-12, "{rho}");
    let (lo, hi) = theorem1::a_range(0.2, A_O).unwrap();
    assert_eq!(lo, 0.0);
    assert!((hi - 0.8).abs() < 1e-15);
    assert!(
        theorem1::a_range(0.7, A_O).is_err(),
        "ε ≥ 2/3 has no feasible a"
    );
    assert!(
        theorem1::a_f_min(0.2, A_O, 0.4, 0.1).is_err(),
        "ρ below ρ_min"
    );
}

#[test]
fn plan_satisfies_eq_1_to_4_for_both_signs() {
    for d_goal in [0.05, -0.05, 1e-4, -2.0] {
        let p = problem(d_goal, 2.5);
        let pl = plan(&p).unwrap();
        let (a, a_f, a_o) = (p.a, p.a_f, p.a_o);
        let d = d_goal.abs();
        assert!(
            (2.0 * a * pl.t1 - a_f * pl.t2).abs() < 1e-12 * (1.0 + d),
            "eq. 1"
        );
        assert!(
            (a_o * (pl.t2 + pl.t3) - a * (2.0 * pl.t1 - pl.t3)).abs() < 1e-12,
            "eq. 2"
        );
        let d3 = 0.5 * (a_f - a_o) * (pl.t2 * pl.t2 + pl.t2 * pl.t3);
        assert!((d3 - d).abs() < 1e-12 * d, "eq. 3");
        assert!((pl.t4 - (pl.t1 - pl.t3)).abs() < 1e-15, "eq. 4");
        assert!(pl.t4 > 0.0);
    }
}

#[test]
fn exact_friction_lands_exactly_and_finger_returns_to_rest_at_start() {
    for d_goal in [0.1, -0.1, 0.003] {
        let pl = plan(&problem(d_goal, 1.7)).unwrap();
        let ex = execute(&pl, A_O).unwrap();
        assert!(
            (ex.d_actual - d_goal).abs() < 1e-14,
            "{} vs {d_goal}",
            ex.d_actual
        );
        assert!(
            ex.finger_q.abs() < 1e-14 && ex.finger_v.abs() < 1e-14,
            "{ex:?}"
        );
        assert!(
            (ex.t_rest - pl.total()).abs() < 1e-14,
            "no slip after the plan"
        );
        // slip starts at T1 and stops at T1 + T2 + T3
        assert_eq!(ex.events.len(), 2, "{:?}", ex.events);
        assert!((ex.events[0] - pl.t1).abs() < 1e-14);
        assert!((ex.events[1] - (pl.t1 + pl.t2 + pl.t3)).abs() < 1e-12);
    }
}

#[test]
fn iterations_converge_within_rho_k_at_both_friction_extremes() {
    // Fig. 5: ε = 0.2, a = 0.4 a_o, a_f = 1.7 a_o ⇒ ρ = 0.5.
    let rho: f64 = 0.5;
    for ratio in [0.8, 1.2] {
        let d0 = 0.1;
        let its = iterate(&problem(d0, 1.7), ratio, 8).unwrap();
        assert_eq!(its.len(), 8);
        for (k, it) in its.iter().enumerate() {
            let bound = rho.powi(k as i32 + 1) * d0;
            assert!(
                it.residual.abs() <= bound * (1.0 + 1e-9),
                "μ ratio {ratio}, iteration {}: |e| = {} > ρ^k d0 = {bound}",
                k + 1,
                it.residual
            );
        }
    }
    // Overestimated friction (0.8) overshoots, sign alternates; underestimated undershoots.
    let over = iterate(&problem(0.1, 1.7), 0.8, 2).unwrap();
    assert!(over[0].residual < 0.0 && over[1].residual > 0.0);
    let under = iterate(&problem(0.1, 1.7), 1.2, 2).unwrap();
    assert!(under[0].residual > 0.0 && under[1].residual > 0.0);
}

#[test]
fn worst_case_errors_match_appendix_a_eq_22_23() {
    let (a, a_f, d) = (0.4, 1.7, 0.1);
    let a_eps = 0.2 * A_O;
    let pl = plan(&problem(d, a_f)).unwrap();
    let d2 = (a + a_f) * a_eps * d / ((a_f - A_O) * (a + A_O + a_eps));
    let d3 = (a + a_f) * a_eps * d / ((a_f - A_O) * (a + A_O - a_eps));
    let under = execute(&pl, 1.2 * A_O).unwrap();
    let over = execute(&pl, 0.8 * A_O).unwrap();
    assert!((d - under.d_actual - d2).abs() < 1e-14, "eq. 22");
    assert!((over.d_actual - d - d3).abs() < 1e-14, "eq. 23");
}

#[test]
fn forward_and_inverse_dynamics_are_consistent() {
    // Slipping: inverse then forward returns the requested relative acceleration.
    for (d_dot, d_ddot) in [(0.3, 0.7), (-0.2, 0.4), (0.0, 0.5), (0.0, -0.9)] {
        let qdd_f = inverse(A_O, d_dot, d_ddot).unwrap();
        assert!((forward(A_O, d_dot, qdd_f) - d_ddot).abs() < 1e-15);
    }
    assert_eq!(forward(A_O, 0.0, 0.99), 0.0, "sticks below a_o");
    assert_eq!(inverse(A_O, 0.0, 0.0), None);
    // Friction opposes slip: the object decelerates relative to the finger.
    assert_eq!(forward(A_O, 1.0, 0.0), -A_O);
}

#[test]
fn bad_problems_are_errors_naming_the_limit() {
    let e = plan(&problem(0.1, 0.9)).unwrap_err().to_string();
    assert!(e.contains("a-f") && e.contains("a-o"), "{e}");
    let e = plan(&problem(0.0, 1.7)).unwrap_err().to_string();
    assert!(e.contains("d-goal"), "{e}");
    let e = plan(&problem(f64::NAN, 1.7)).unwrap_err().to_string();
    assert!(e.contains("d-goal") && e.contains("finite"), "{e}");
}
