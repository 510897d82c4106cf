//! The SQP solves small problems with known answers: variable bounds hold exactly at the
//! solution whatever their asymmetry, a constrained optimum is met to the tolerances, and a
//! feasible run stops as stalled exactly when its progress falls below the stall tolerance,
//! and the Maratos example (a curved active constraint) converges with monotone and
//! nonmonotone acceptance alike; a Hessian model carried over from a solved problem reaches
//! the same optimum in fewer iterations (one of the wrong size is an error); a problem without
//! a feasible point ends infeasible at its least violation, sooner once the violation stays
//! flat.
use slidegrasp::Result;
use slidegrasp::planning::sqp::{self, Nlp, SqpOptions, SqpStatus};

/// `min (x₀ − 5)² + (x₁ + 5)² + (x₂ − 0.3)²` with `x₀ + x₂ ≤ 1` (`c = x₀ + x₂ − 1`).
struct Pull;

impl Nlp for Pull {
    fn evaluate(&self, x: &[f64]) -> Result<(f64, Vec<f64>)> {
        let f = (x[0] - 5.0).powi(2) + (x[1] + 5.0).powi(2) + (x[2] - 0.3).powi(2);
        Ok((f, vec![x[0] + x[2] - 1.0]))
    }
}

#[test]
fn asymmetric_bounds_hold_at_the_solution() {
    // the pull drives x₀ up to the constraint and x₁ down onto its lower bound
    let lower = [0.0, -0.5, -2.0];
    let upper = [2.0, 3.0, 1.0];
    let rep = sqp::solve(
        &Pull,
        &[0.5, 1.0, 0.0],
        &lower,
        &upper,
        &[1.0, 1.0, 1.0],
        &SqpOptions::default(),
    )
    .unwrap();
    assert_eq!(rep.status, SqpStatus::Converged, "{rep:?}");
    for i in 0..3 {
        assert!(
            rep.x[i] >= lower[i] - 1e-9 && rep.x[i] <= upper[i] + 1e-9,
            "x{i} = {} outside [{}, {}]",
            rep.x[i],
            lower[i],
            upper[i]
        );
    }
    // KKT by hand: x₁ = −0.5 (bound); on x₀ + x₂ = 1 the pull (5, 0.3) projects to
    // x₀ = (5 − 0.3 + 1)/2 = 2.85, beyond its bound 2, so x₀ = 2 and x₂ = 1 − x₀ = −1
    let expected = [2.0, -0.5, -1.0];
    for i in 0..3 {
        assert!(
            (rep.x[i] - expected[i]).abs() < 1e-5,
            "x = {:?}, expected {expected:?}",
            rep.x
        );
    }
}

/// `min x₀ + x₁` from far away, with no constraint active: each step moves at most the trust
/// region's cap (4 in scaled units), a small fraction of the objective.
struct Creep;

impl Nlp for Creep {
    fn evaluate(&self, x: &[f64]) -> Result<(f64, Vec<f64>)> {
        Ok((x[0] + x[1], vec![-1.0]))
    }
}

#[test]
fn a_creeping_objective_stalls_when_its_progress_is_below_the_tolerance() {
    let run = |stall_tol: f64| {
        sqp::solve(
            &Creep,
            &[1e4, 1e4],
            &[0.0, 0.0],
            &[2e4, 2e4],
            &[1.0, 1.0],
            &SqpOptions {
                stall_tol,
                max_iterations: 60,
                ..SqpOptions::default()
            },
        )
        .unwrap()
    };
    // ten steps of at most 8 in f lower it by at most 80 of 2e4 (0.4 %)
    let stalled = run(1e-2);
    assert_eq!(stalled.status, SqpStatus::Stalled, "{stalled:?}");
    assert!(stalled.iterations <= 20, "{stalled:?}");
    let kept_going = run(1e-3);
    assert_eq!(
        kept_going.status,
        SqpStatus::MaxIterations,
        "{kept_going:?}"
    );
    assert!(kept_going.objective < stalled.objective);
}

/// Powell's Maratos example as an inequality, `min 2(x₀² + x₁² − 1) − x₀` s.t.
/// `x₀² + x₁² ≥ 1`: optimum (1, 0), f = −1, λ = 1.5, on a circle, so every step along the
/// active constraint leaves it by a second-order amount that a monotone ℓ₁ merit counts
/// against the step.
struct Maratos;

impl Nlp for Maratos {
    fn evaluate(&self, x: &[f64]) -> Result<(f64, Vec<f64>)> {
        let r2 = x[0] * x[0] + x[1] * x[1];
        Ok((2.0 * (r2 - 1.0) - x[0], vec![1.0 - r2]))
    }
}

#[test]
fn the_maratos_example_converges_to_its_optimum_monotone_or_not() {
    // from near the optimum and from the far side of the circle
    for angle in [0.8f64, 3.0] {
        for nonmonotone in [0, 3] {
            let rep = sqp::solve(
                &Maratos,
                &[angle.cos(), angle.sin()],
                &[-2.0, -2.0],
                &[2.0, 2.0],
                &[1.0, 1.0],
                &SqpOptions {
                    nonmonotone,
                    stall_tol: 0.0,
                    ..SqpOptions::default()
                },
            )
            .unwrap();
            assert_eq!(
                rep.status,
                SqpStatus::Converged,
                "{angle} {nonmonotone}: {rep:?}"
            );
            assert!(
                (rep.x[0] - 1.0).abs() < 1e-3 && rep.x[1].abs() < 1e-3,
                "{angle} {nonmonotone}: {rep:?}"
            );
            assert!(
                (rep.objective + 1.0).abs() < 1e-4,
                "{angle} {nonmonotone}: {rep:?}"
            );
        }
    }
}

/// `min −x₁` s.t. `1 + (x₀ − 1)² ≤ 0`: no feasible point; the violation is least, 1, on the
/// line x₀ = 1, along which the objective falls without end (the planner's stuck starts:
/// the least violation reached, the objective still moving).
struct Unreachable;

impl Nlp for Unreachable {
    fn evaluate(&self, x: &[f64]) -> Result<(f64, Vec<f64>)> {
        Ok((-x[1], vec![1.0 + (x[0] - 1.0).powi(2)]))
    }
}

#[test]
fn a_start_stuck_at_its_least_violation_is_abandoned_once_the_violation_stays_flat() {
    let run = |abandon_stall: usize| {
        sqp::solve(
            &Unreachable,
            &[-1.5, 0.0],
            &[-2.0, -1e4],
            &[2.0, 1e4],
            &[1.0, 1.0],
            &SqpOptions {
                abandon_stall,
                ..SqpOptions::default()
            },
        )
        .unwrap()
    };
    let quick = run(10);
    let slow = run(0);
    for rep in [&quick, &slow] {
        assert_eq!(rep.status, SqpStatus::Infeasible, "{rep:?}");
        // it ends at the least violation, the binding row named
        assert!((rep.max_violation - 1.0).abs() < 1e-3, "{rep:?}");
        assert!((rep.x[0] - 1.0).abs() < 0.03, "{rep:?}");
        assert_eq!(rep.binding, 0);
    }
    // the flat violation ends the run ten iterations after it settled (to 1 %: |x₀ − 1| <
    // 0.1), not at the `abandon_after` limit
    let limit = SqpOptions::default().abandon_after;
    assert_eq!(slow.iterations, limit + 1, "{slow:?}");
    assert!(quick.iterations <= 25, "{quick:?}");
}

/// `min 100(x₀ − 1)² + (x₁ − 2)²`: curvatures 200 and 2, which a Hessian model started at `I`
/// has to learn.
struct Valley;

impl Nlp for Valley {
    fn evaluate(&self, x: &[f64]) -> Result<(f64, Vec<f64>)> {
        Ok((
            100.0 * (x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2),
            vec![x[0] + x[1] - 10.0],
        ))
    }
}

#[test]
fn a_warm_hessian_from_a_solved_problem_converges_in_fewer_iterations_to_the_same_optimum() {
    let solve = |x0: &[f64], hessian| {
        sqp::solve_warm(
            &Valley,
            x0,
            &[-5.0, -5.0],
            &[5.0, 5.0],
            &[1.0, 1.0],
            &SqpOptions::default(),
            hessian,
        )
        .unwrap()
    };
    let first = solve(&[-2.0, 4.0], None);
    assert_eq!(first.status, SqpStatus::Converged, "{first:?}");
    // the learned model holds the valley's curvature ratio
    let ratio = first.hessian[(0, 0)] / first.hessian[(1, 1)];
    assert!(ratio > 10.0, "B = {}", first.hessian);
    // measured: 4 iterations warm, 6 cold
    let start = [1.4, 2.6];
    let cold = solve(&start, None);
    let warm = solve(&start, Some(&first.hessian));
    for rep in [&cold, &warm] {
        assert_eq!(rep.status, SqpStatus::Converged, "{rep:?}");
        assert!(
            (rep.x[0] - 1.0).abs() < 1e-4 && (rep.x[1] - 2.0).abs() < 1e-4,
            "{rep:?}"
        );
    }
    assert!(
        warm.iterations < cold.iterations,
        "warm {} vs cold {} iterations",
        warm.iterations,
        cold.iterations
    );
}

#[test]
fn a_warm_hessian_of_the_wrong_size_is_an_error_naming_it() {
    let h = nalgebra::DMatrix::<f64>::identity(3, 3);
    let e = sqp::solve_warm(
        &Valley,
        &[0.0, 0.0],
        &[-5.0, -5.0],
        &[5.0, 5.0],
        &[1.0, 1.0],
        &SqpOptions::default(),
        Some(&h),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("hessian") && e.contains("2 × 2"), "{e}");
}
