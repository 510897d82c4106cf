//! The planning driver: request → guesses → SQP (coarse search, refinement) → dense
//! resampling → forward check and sensitivity.
use std::time::Instant;

use nalgebra::{DMatrix, Vector3};

use super::forward::{forward_check, sensitivity};
use super::guess::{GuessSettings, candidates};
use super::plan::{ForwardCheck, Plan, PlanSample, WarmStart};
use super::problem::{Problem, bounds_and_scale, utilization};
use super::request::{CoarseSearch, PlanRequest, PlannerOptions, validate};
use super::slide::SlideProfile;
use super::sqp::{self, Nlp, SqpOptions};
use super::trajectory::{DesignVars, Trajectory};
use crate::arm::Planar3R;
use crate::error::{Error, Result, check};
use crate::pinch::{PinchGrasp, PinchParams};

/// Plans the regrasp. Errors name the binding constraint when no plan exists.
pub fn plan(req: &PlanRequest) -> Result<Plan> {
    plan_from(req, None)
}

/// [`plan`], tried first from a related plan's solution and Hessian model
/// ([`Plan::warm_start`]): the coarse search from there, then the refinement, as for a cold
/// start. If that start fails, the cold starts follow as in [`plan`]. For a neighbour (a grasp
/// a few mm or degrees away, μ a few per cent off) it takes a fraction of the iterations,
/// mostly to the same plan; from a distant one it may end at a worse local optimum than the
/// cold starts would (docs/planner.md, "Warm starts").
pub fn plan_warm(req: &PlanRequest, warm: &WarmStart) -> Result<Plan> {
    plan_from(req, Some(warm))
}

/// Re-solves after a plan's output samples exceeded Table I's speeds or accelerations
/// ([`plan_from`]).
const GRID_RESOLVES: usize = 3;

/// What the tightened limits keep below the output grid's worst sample: the re-solve lands
/// within the true limit rather than on it.
const GRID_MARGIN: f64 = 1e-3;

/// [`solve`], checked on the output grid. The SQP keeps Table I's speeds and accelerations at
/// its 40 samples per phase, and the plan's samples at the control rate fall between them: on
/// random regrasps a few exceeded joint 1's 12 rad/s² by up to 0.02 rad/s², which the testbed
/// (rightly) refuses. A plan whose samples exceed a limit is solved again, warm, with that
/// joint's limit tightened by the excess (and [`GRID_MARGIN`]); after [`GRID_RESOLVES`] tries
/// the verdict names the joint. The plan keeps the request as asked.
fn plan_from(req: &PlanRequest, warm: Option<&WarmStart>) -> Result<Plan> {
    let mut tight = req.clone();
    let mut p = solve(req, warm)?;
    for _ in 0..GRID_RESOLVES {
        let excess = grid_ratios(&p, req);
        if !exceeds(&excess) {
            return Ok(as_requested(p, req, &excess));
        }
        for (i, &[v, a]) in excess.iter().enumerate() {
            if v > 1.0 {
                tight.arm.qd_max[i] *= (1.0 - GRID_MARGIN) / v;
            }
            if a > 1.0 {
                tight.arm.qdd_max[i] *= (1.0 - GRID_MARGIN) / a;
            }
        }
        p = solve(&tight, Some(&p.warm_start()))?;
    }
    let excess = grid_ratios(&p, req);
    if !exceeds(&excess) {
        return Ok(as_requested(p, req, &excess));
    }
    let (i, k, r) = (0..6)
        .map(|j| (j / 2, j % 2, excess[j / 2][j % 2]))
        .fold((0, 0, 0.0), |b, x| if x.2 > b.2 { x } else { b });
    let what = ["speed", "acceleration"][k];
    Err(Error::Infeasible {
        binding: format!(
            "{} {what} on the {} Hz output grid (Table I)",
            crate::arm::JOINT_NAMES[i],
            req.options.rate
        ),
        violation: r - 1.0,
    })
}

/// Whether any of [`grid_ratios`] exceeds 1 (beyond 10⁻⁶, the testbed's tolerance).
fn exceeds(ratios: &[[f64; 2]; 3]) -> bool {
    ratios.iter().flatten().any(|&x| x > 1.0 + 1e-6)
}

/// Per joint, the output samples' largest |q̇ᵢ|/q̇ᵢ,max and |q̈ᵢ|/q̈ᵢ,max against `req`'s limits.
fn grid_ratios(p: &Plan, req: &PlanRequest) -> [[f64; 2]; 3] {
    let mut r = [[0.0f64; 2]; 3];
    for s in &p.samples {
        for (i, ri) in r.iter_mut().enumerate() {
            ri[0] = ri[0].max(s.joints.qd[i].abs() / req.arm.qd_max[i]);
            ri[1] = ri[1].max(s.joints.qdd[i].abs() / req.arm.qdd_max[i]);
        }
    }
    r
}

/// `p` (solved under tightened limits) with the request as asked and its joint ratios `r`
/// against the limits asked.
fn as_requested(mut p: Plan, req: &PlanRequest, r: &[[f64; 2]; 3]) -> Plan {
    for k in 0..2 {
        p.max_joint_ratio[k] = r.iter().map(|x| x[k]).fold(0.0, f64::max);
    }
    p.request = req.clone();
    p
}

/// One solve of the request: the search, the dense samples, the forward check and sensitivity.
fn solve(req: &PlanRequest, warm: Option<&WarmStart>) -> Result<Plan> {
    let start = Instant::now();
    validate(req)?;
    let o = req.options;
    let model = PinchGrasp::new(req.params)?;
    let profile = SlideProfile::new(&model, &req.r_init, &req.r_goal, o.slide_intervals)?;
    let arm = Planar3R::new(req.arm.clone())?;
    let problem = Problem::new(req, &model, &profile, &arm)?;
    // the problem the starts are solved on: the full one or its coarse sampling
    let coarse_req = o.coarse.map(|c| PlanRequest {
        options: PlannerOptions {
            samples_per_phase: c.samples_per_phase,
            slide_intervals: c.slide_intervals,
            ..o
        },
        ..req.clone()
    });
    let coarse_profile = coarse_req
        .as_ref()
        .map(|r| SlideProfile::new(&model, &req.r_init, &req.r_goal, r.options.slide_intervals))
        .transpose()?;
    let coarse = coarse_req
        .as_ref()
        .zip(coarse_profile.as_ref())
        .map(|(r, pr)| Problem::new(r, &model, pr, &arm))
        .transpose()?;
    let search = coarse.as_ref().unwrap_or(&problem);
    let mut outcome = search_starts(req, warm, search, &problem)?;
    let Some(found) = outcome.found.take() else {
        return Err(no_plan_verdict(&problem, outcome)?);
    };
    let optimize_ms = start.elapsed().as_secs_f64() * 1e3;
    let Found {
        report: rep,
        refine_iterations,
        traj,
        forward,
    } = found;
    let vars = traj.vars;
    let dense = resample(req, &traj, &arm, &problem)?;
    let sensitivity = sensitivity(
        &traj,
        &req.params,
        &req.r_init,
        &req.r_goal,
        &forward.final_r_b,
        o.sensitivity_delta,
    );
    Ok(Plan {
        request: req.clone(),
        vars,
        status: rep.status,
        iterations: rep.iterations,
        refine_iterations,
        evaluations: outcome.evaluations,
        starts: outcome.starts,
        objective_value: rep.objective,
        solve_ms: start.elapsed().as_secs_f64() * 1e3,
        optimize_ms,
        max_utilization: dense.max_utilization,
        max_joint_ratio: dense.max_joint_ratio,
        lead_in: dense.lead_in,
        samples: dense.samples,
        forward,
        sensitivity,
        profile,
        hessian: rep.hessian,
    })
}

/// The first plan that passed its forward check.
struct Found<'p> {
    /// The SQP's answer on the full problem (with the search's iteration count when a
    /// coarse search preceded it).
    report: sqp::SqpReport,
    /// The refinement's iterations on the full problem (0 without a coarse search).
    refine_iterations: usize,
    traj: Trajectory<'p>,
    forward: ForwardCheck,
}

/// What the search over the starts ended with.
struct SearchOutcome<'p> {
    found: Option<Found<'p>>,
    /// The least violating end point (refined where it was refined), for the verdict.
    best: Option<sqp::SqpReport>,
    /// The closest of the feasible plans that failed their forward check (miss in units of
    /// the tolerances, error): the verdict if no start succeeds.
    rejected: Option<(f64, Error)>,
    /// The cold starts, least violating first, if the search reached them.
    cold: Option<Vec<(f64, DesignVars)>>,
    /// Starts tried.
    starts: usize,
    /// Function evaluations of all SQP runs.
    evaluations: usize,
}

/// The search: the warm start first, if any, then the cold ones (built only when reached),
/// each solved on `search` (refined on the full `problem` after a coarse search), until one
/// gives a plan that passes its forward check or `max_starts` cold starts were tried.
fn search_starts<'p>(
    req: &PlanRequest,
    warm: Option<&WarmStart>,
    search: &Problem<'_>,
    problem: &Problem<'p>,
) -> Result<SearchOutcome<'p>> {
    let o = req.options;
    let (lower, upper, scale) = bounds_and_scale();
    let mut out = SearchOutcome {
        found: None,
        best: None,
        rejected: None,
        cold: None,
        starts: 0,
        evaluations: 0,
    };
    let warm_starts = usize::from(warm.is_some());
    loop {
        let (g, hessian) = match warm {
            Some(w) if out.starts == 0 => (w.vars, Some(&w.hessian)),
            _ => match out
                .cold
                .get_or_insert_with(|| cold_starts(req, search, &lower))
                .get(out.starts - warm_starts)
            {
                Some(&(_, g)) if out.starts - warm_starts < o.max_starts => (g, None),
                _ => break,
            },
        };
        out.starts += 1;
        if std::env::var_os("SLIDEGRASP_SQP_TRACE").is_some() {
            trace_start(search, &g, out.starts)?;
        }
        // a start whose subproblems break down is abandoned, not the whole plan
        let Ok(rep) = sqp::solve_warm(search, &g.to_vec(), &lower, &upper, &scale, &o.sqp, hessian)
        else {
            continue;
        };
        out.evaluations += rep.evaluations;
        // a feasible end point is a plan even if optimality was not proven in time; on the
        // coarse problem it is refined on the full one, and a refinement that stays
        // violated moves the search on to the next start
        let end = match o.coarse {
            Some(c) if rep.max_violation <= o.sqp.feasibility_tol => {
                let Ok((r, its)) = refine(
                    problem,
                    &o,
                    c,
                    rep.x.clone(),
                    rep.hessian.clone(),
                    &mut out.evaluations,
                ) else {
                    continue;
                };
                (
                    sqp::SqpReport {
                        iterations: rep.iterations,
                        ..r
                    },
                    its,
                )
            }
            _ => (rep, 0),
        };
        if end.0.max_violation <= o.sqp.feasibility_tol {
            match check_plan(req, problem, end.0, end.1)? {
                Ok(found) => {
                    out.found = Some(found);
                    break;
                }
                Err((miss, e)) => {
                    // the verdict names the closest miss (in units of the tolerances)
                    if out.rejected.as_ref().is_none_or(|&(m, _)| miss < m) {
                        out.rejected = Some((miss, e));
                    }
                }
            }
            continue;
        }
        if out
            .best
            .as_ref()
            .is_none_or(|b| end.0.max_violation < b.max_violation)
        {
            out.best = Some(end.0);
        }
    }
    Ok(out)
}

/// The physics-based starts on `search`, least violating first.
fn cold_starts(req: &PlanRequest, search: &Problem<'_>, lower: &[f64]) -> Vec<(f64, DesignVars)> {
    let o = req.options;
    let p = &req.params;
    let sum_n = p.f_n1().abs() + p.f_n2();
    let accel_limit = 0.25 * (1.0 - o.margin) * p.mu * sum_n / p.m;
    let alpha_limit = 0.25 * (1.0 - o.margin) * p.c * p.a * p.mu * sum_n / p.inertia;
    let [l1, l2, l3] = req.arm.links;
    let home = Vector3::new(req.arm.base[0] + 0.75 * (l1 + l2), req.arm.base[1], 0.0);
    // A slide of T₂ swings the object's velocity by about a_f T₂ (a_f = μΣf_N/m, §VI-B),
    // so the symmetric guess enters it at a_f T₂/2, and its sticking phase travels
    // (a_f T₂/2)² / (2 accel_limit) to get there. With high friction that leaves the
    // arm's reach: at μ = 1.5 the guesses started 1.5 m from the base, every start kept
    // the relaxed kinematics' 10⁹-fold violations, and the verdict named one of those.
    // Both slides are shortened alike so that travel stays within half the reach (at the
    // Table II friction it is within it: nothing changes), and the sticking phases'
    // 0.3 s floor with them: once it binds (μ ≳ 0.3) it sets their length, and at μ = 5
    // the unscaled floor let a phase travel a metre, so that five of six starts of a 20°
    // rotation began at ~10⁷ times a limit.
    let a_f = p.mu * sum_n / p.m;
    let travel = 0.5 * (l1 + l2 + l3);
    let slides = [0.15, 0.25];
    let t2_fit = 2.0 * (2.0 * accel_limit * travel).sqrt() / a_f;
    let shrink = (t2_fit / slides[1]).min(1.0);
    let mut guesses = Vec::new();
    for t2 in slides {
        let t2 = (t2 * shrink).max(DesignVars::from_slice(lower).t2);
        guesses.extend(candidates(
            search.profile,
            &req.r_init,
            &req.r_goal,
            &GuessSettings {
                t2,
                accel_limit,
                alpha_limit,
                home,
                headings: o.headings.max(1),
                min_stick: 0.3 * shrink,
            },
        ));
    }
    // each heading also with the wrist joint centred in its range
    let centred: Vec<DesignVars> = guesses
        .iter()
        .map(|&g| search.centre_wrist_joint(g))
        .collect();
    guesses.extend(centred);
    // try the least-violating starts first
    let mut scored: Vec<(f64, DesignVars)> = guesses
        .drain(..)
        .filter_map(|g| {
            search
                .evaluate(&g.to_vec())
                .ok()
                .map(|(_, c)| (c.iter().fold(0.0f64, |m, &v| m.max(v)), g))
        })
        .collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    scored
}

/// Prints a start and its eight most violated constraints (`SLIDEGRASP_SQP_TRACE`).
fn trace_start(search: &Problem<'_>, g: &DesignVars, starts: usize) -> Result<()> {
    let (_, c, labels) = search.evaluate_labelled(&g.to_vec(), true)?;
    let mut idx: Vec<usize> = (0..c.len()).collect();
    idx.sort_by(|&a, &b| c[b].total_cmp(&c[a]));
    eprintln!("start {starts}: {:?}", g);
    for &j in idx.iter().take(8) {
        eprintln!("  {:+.3} {}", c[j], labels[j]);
    }
    Ok(())
}

/// The full problem from a coarse end point, repeated in rounds (each warm-started from the
/// last one's Hessian model) while the full sampling still finds it violated, up to the
/// search's iteration budget: (report, iterations).
fn refine(
    problem: &Problem<'_>,
    o: &PlannerOptions,
    c: CoarseSearch,
    mut x: Vec<f64>,
    mut hessian: DMatrix<f64>,
    evaluations: &mut usize,
) -> Result<(sqp::SqpReport, usize)> {
    let (lower, upper, scale) = bounds_and_scale();
    let mut max_iterations = c.refine_iterations;
    let mut its = 0;
    loop {
        let round = SqpOptions {
            max_iterations,
            ..o.sqp
        };
        let r = sqp::solve_warm(problem, &x, &lower, &upper, &scale, &round, Some(&hessian))?;
        *evaluations += r.evaluations;
        its += r.iterations;
        if r.max_violation <= o.sqp.feasibility_tol || its >= o.sqp.max_iterations {
            return Ok((r, its));
        }
        max_iterations = c.refine_iterations.max(10);
        (x, hessian) = (r.x, r.hessian);
    }
}

/// A feasible end point's forward check: the plan if it passes, else its miss (in units of
/// the tolerances) and the error that names it. A plan must pass its own forward check.
fn check_plan<'p>(
    req: &PlanRequest,
    problem: &Problem<'p>,
    report: sqp::SqpReport,
    refine_iterations: usize,
) -> Result<std::result::Result<Found<'p>, (f64, Error)>> {
    let o = req.options;
    let traj = Trajectory::new(
        problem.profile,
        &req.r_init,
        &req.r_goal,
        DesignVars::from_slice(&report.x),
    );
    let forward = forward_check(&traj, req.params, &req.r_init, &req.r_goal)?;
    if forward.error_mm <= o.forward_tolerance_mm && forward.error_deg <= o.forward_tolerance_deg {
        return Ok(Ok(Found {
            report,
            refine_iterations,
            traj,
            forward,
        }));
    }
    let miss = (forward.error_mm / o.forward_tolerance_mm)
        .max(forward.error_deg / o.forward_tolerance_deg);
    Ok(Err((
        miss,
        Error::ForwardCheckFailed {
            error_mm: forward.error_mm,
            error_deg: forward.error_deg,
            limit_mm: o.forward_tolerance_mm,
            limit_deg: o.forward_tolerance_deg,
        },
    )))
}

/// The verdict when no start gave a plan: the closest forward-check miss, else the binding
/// constraint at the least violating end point.
fn no_plan_verdict(problem: &Problem<'_>, out: SearchOutcome<'_>) -> Result<Error> {
    Ok(match (out.rejected, out.best) {
        (Some((_, e)), _) => e,
        (None, Some(b)) => problem.infeasible(&b.x)?,
        // every search broke down (its subproblems failed: at μ = 1.5 the violations are
        // large enough that clarabel reports the elastic QP infeasible): the verdict is
        // the least violating start's, said to be one
        (None, None) => match out.cold.as_ref().and_then(|c| c.first()) {
            Some((_, g)) => match problem.infeasible(&g.to_vec())? {
                Error::Infeasible { binding, violation } => Error::Infeasible {
                    binding: format!(
                        "{binding}, at the least violating start (every search broke down)"
                    ),
                    violation,
                },
                e => e,
            },
            None => Error::SolverFailed {
                solver: "planner",
                status: "no initial guess could be evaluated".into(),
            },
        },
    })
}

/// A plan's dense samples and what they show.
struct Dense {
    samples: Vec<PlanSample>,
    lead_in: f64,
    max_utilization: f64,
    /// The largest |q̇ᵢ|/q̇ᵢ,max and |q̈ᵢ|/q̈ᵢ,max over the samples.
    max_joint_ratio: [f64; 2],
}

/// Dense resampling at the output rate, after a rest of `lead_in` that puts T₁ on sample
/// `k1` (one within 10⁻⁶ of an interval of the grid needs no rest).
fn resample(
    req: &PlanRequest,
    traj: &Trajectory<'_>,
    arm: &Planar3R,
    problem: &Problem<'_>,
) -> Result<Dense> {
    let o = req.options;
    let vars = traj.vars;
    let k1 = o.align_slide_start.then(|| {
        let x = vars.t1 * o.rate;
        if (x - x.round()).abs() < 1e-6 {
            x.round()
        } else {
            x.ceil()
        }
    });
    let lead_in = k1.map_or(0.0, |k1| (k1 / o.rate - vars.t1).max(0.0));
    let total = lead_in + traj.total();
    let n = (total * o.rate).ceil() as usize;
    let mut samples = Vec::with_capacity(n + 1);
    let mut q_ref: Option<Vector3<f64>> = None;
    let mut max_util = 0.0f64;
    let mut ratio = [0.0f64; 2];
    for k in 0..=n {
        let t = (k as f64 / o.rate).min(total);
        // the plan's time; sample k1 is the slide's start
        let t_plan = if k1 == Some(k as f64) {
            vars.t1
        } else {
            (t - lead_in).max(0.0)
        };
        let phase = traj.phase_at(t_plan);
        let mut pt = traj.point(phase, t_plan);
        if t < lead_in {
            // at rest at the start pose (the motion starts from rest, §VII-A condition 5)
            pt.qdd_o = Vector3::zeros();
            pt.hand.qdd = Vector3::zeros();
        }
        let js = arm.joint_state(&pt.hand, q_ref.as_ref())?;
        q_ref = Some(js.q);
        let utilization = match problem.sticking_gls(phase) {
            Some(gls) => Some(utilization(
                gls,
                &problem.sticking_wrench_body(&pt.q_o, &pt.qdd_o),
            )?),
            None => None,
        };
        if let Some(u) = utilization {
            max_util = max_util.max(u);
        }
        for i in 0..3 {
            ratio[0] = ratio[0].max(js.qd[i].abs() / req.arm.qd_max[i]);
            ratio[1] = ratio[1].max(js.qdd[i].abs() / req.arm.qdd_max[i]);
        }
        samples.push(PlanSample {
            t,
            phase,
            q_o: pt.q_o,
            q_f: pt.hand.q,
            r_b: pt.r_b,
            joints: js,
            utilization,
        });
        if t >= total {
            break;
        }
    }
    Ok(Dense {
        samples,
        lead_in,
        max_utilization: max_util,
        max_joint_ratio: ratio,
    })
}

/// The largest μ in `[lo, hi]` for which the regrasp plans, by bisection to `tol`; `None` if
/// even `lo` is infeasible. Returns the μ and the planner's verdict just above it.
pub fn max_feasible_mu(
    req: &PlanRequest,
    lo: f64,
    hi: f64,
    tol: f64,
) -> Result<(Option<f64>, Option<String>)> {
    check::positive("max-mu lower bound", lo)?;
    check::greater_than("max-mu upper bound", hi, "lower bound", lo)?;
    // each μ is planned warm from the plan at the highest feasible μ so far (a neighbour)
    let feasible = |mu: f64, warm: Option<&WarmStart>| -> std::result::Result<Plan, String> {
        let r = PlanRequest {
            params: PinchParams { mu, ..req.params },
            ..req.clone()
        };
        plan_from(&r, warm).map_err(|e| e.to_string())
    };
    let mut warm = match feasible(lo, None) {
        Ok(p) => p.warm_start(),
        Err(e) => return Ok((None, Some(e))),
    };
    if feasible(hi, Some(&warm)).is_ok() {
        return Ok((Some(hi), None));
    }
    let (mut a, mut b) = (lo, hi);
    let mut why = None;
    while b - a > tol {
        let mid = 0.5 * (a + b);
        match feasible(mid, Some(&warm)) {
            Ok(p) => {
                a = mid;
                warm = p.warm_start();
            }
            Err(e) => {
                b = mid;
                why = Some(e);
            }
        }
    }
    Ok((Some(a), why))
}
