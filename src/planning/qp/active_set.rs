//! A dense dual active-set QP solver (Goldfarb–Idnani) for the SQP's subproblems
//! `min ½ xᵀPx + qᵀx` s.t. `Ax ≤ b`, P symmetric positive semidefinite.
//!
//! # The method
//! Each row is scaled to unit norm and written as `nⱼᵀx ≥ βⱼ` with `nⱼ = −aⱼ/‖aⱼ‖`,
//! `βⱼ = −bⱼ/‖aⱼ‖` (the same QP; a multiplier `uⱼ` of the scaled row is `‖aⱼ‖ zⱼ`). The
//! Lagrangian is `½ xᵀGx + qᵀx − Σ uⱼ (nⱼᵀx − βⱼ)`, stationary where `Gx + q = N_A u`.
//!
//! The method of Goldfarb and Idnani (Math. Programming 27, 1983) is dual: it keeps a
//! working set `A` of linearly independent rows and the point `x` that minimizes the
//! objective subject to `nᵢᵀx = βᵢ` (`i ∈ A`) with multipliers `u ≥ 0`: `x` is optimal for the
//! rows of `A` alone, and the other rows may be violated. It starts from the unconstrained
//! minimum `x = −G⁻¹q`, `A = ∅`. Each step takes the most violated row `p`
//! (`sₚ = nₚᵀx − βₚ < 0`) and moves along
//!
//! * the primal direction `z = J₂J₂ᵀnₚ` (the part of `G⁻¹nₚ` that keeps the rows of `A`),
//! * the dual direction `r = R⁻¹J₁ᵀnₚ` (how the multipliers of `A` must change),
//!
//! so that `x + tz`, `u − tr` and `uₚ = t` stay optimal for `A ∪ {p}` with `nₚᵀx` rising
//! at the rate `nₚᵀz`. The full step `t₂ = −sₚ / nₚᵀz` makes `p` active and `p` joins `A`;
//! if a multiplier of `A` reaches zero first, at `t₁ = min_{rᵢ > 0} uᵢ/rᵢ`, that row leaves
//! `A` and the step to `p` goes on from there. `z = 0` (`nₚ` in the span of `A`'s normals)
//! allows only the dual step, and with no `rᵢ > 0` either the QP is infeasible. Every step
//! raises the dual objective, so no working set recurs and the method ends, in exact
//! arithmetic, when no row is violated: then `x` is feasible and the pair is optimal.
//!
//! # The factorization
//! With the Cholesky factor `G = LLᵀ`, the method keeps `J = L⁻ᵀQ` and the upper-triangular
//! `R` of the QR factorization `L⁻¹N_A = Q₁R` (`Q = [Q₁ Q₂]` orthogonal, `J = [J₁ J₂]`
//! conformally). Then `G⁻¹ = JJᵀ`, `d = Jᵀnₚ` gives `z = J₂d₂` and `r = R⁻¹d₁`, and
//! `nₚᵀz = ‖d₂‖²`. A row joins `A` by Givens rotations that zero `d₂` below its first entry
//! (applied to the columns of `J`), its `d₁` and that entry becoming `R`'s new column; a row
//! leaves by deleting its column of `R` and rotating the Hessenberg remainder back to
//! triangular form (the same rotations on `J`'s columns). Each is `O(n²)`; the rows are kept
//! sparse (the SQP's bound and slack rows have one nonzero each), so the test for violated
//! rows costs their nonzeros, not `mn`.
//!
//! # Scaling, and a semidefinite, badly conditioned P
//! The method needs `G` positive definite, and the SQP's elastic slacks have no curvature;
//! its BFGS model's eigenvalues also spread over 10¹⁴ and more, some at rounding level. So
//! the QP is first scaled, `x = Dy` with `D = diag(Pᵢᵢ^(−1/2))` (1 where `Pᵢᵢ = 0`; the
//! same rows and multipliers), and the dual method runs on `G = DPD + εI`, `ε = 10⁻⁹` (the
//! scaled diagonal is 1). Its answer is optimal for `G`, not for `P`: where `P`'s curvature
//! is below `ε` the two optima differ. Proximal rounds close the gap with the same factors:
//! round k minimizes `½xᵀPx + qᵀx + ½ε‖x − x_(k−1)‖²` (gradient `q − εx_(k−1)` with `G`;
//! `x₀ = 0` is the first solve), from the previous round's working set (its equality
//! minimum, rows of negative multipliers dropped, then the dual method). After each, one
//! iterative-refinement step for the KKT system of `P` itself on the working set
//! (`Gδx − N_Aδu = −r_x`, `N_Aᵀδx = −r_β` for the residuals `r` of `Px + q = N_A u`,
//! `N_Aᵀx = β_A`) puts `x` back on the working set's rows, and the rounds end when the
//! stationarity residual is below `10⁻¹¹` of the size of its terms (`|P||x| + |q| +
//! |N_A||u|`, entrywise in x's own units) with the pair still feasible and dual feasible.
//! Usually one or two rounds do. Should eight not (curvature near `ε` converges slowly),
//! primal active-set steps with `DPD` itself finish the solve: on the working set's null
//! space `Z` (from a QR of its normals), the Newton step `−Z(ZᵀPZ)⁺Zᵀg` (by the
//! eigenvectors of `ZᵀPZ`; along one without curvature (`λ ≤ 10⁻¹⁴ λ_max`) on which the
//! gradient descends, a ray) is cut at the first row it would cross, which joins the
//! working set (a row in the working set's span, `‖Zᵀnⱼ‖ ≤ 10⁻⁹`, is passed over); at a
//! stationary point `x` is put back on the working set's rows and the multipliers solve
//! `N_A u = g`, and the most negative row (below `−10⁻¹³ ‖u‖∞`) leaves. Should these
//! steps fail too (their own step limit), the last round's answer is kept.
//!
//! # Termination
//! A row counts as violated when `sⱼ < −τ max(|βⱼ|, Σᵢ |nⱼᵢ xᵢ|)`, `τ = 10⁻¹¹`: relative to
//! the size of the row's own terms (an absolute test at rounding level made a
//! Goldfarb–Idnani code add and drop the same parallel rows for ever). Rounding can still,
//! in principle, make the method revisit a working set, so the number of steps is limited
//! (`5 (n + m) + 100`); past it the solve is an error, which the SQP handles like any
//! other failed subproblem.
//!
//! # The starting working set
//! The method starts from the unconstrained minimum of `G` with the one-variable rows that
//! stop a variable without curvature from running down its linear cost (the elastic
//! slacks' `t ≥ 0`; without them the minimum would put each at `−ρ/ε`) already in the
//! working set. It factorizes them in turn and computes the equality-constrained minimum;
//! rows with negative multipliers are dropped, most negative first, until the pair is dual
//! feasible. The SQP adds the previous subproblem's active rows (those of positive
//! multipliers, matched by what they constrain: its rows are renumbered as its active
//! constraints change) to that set, each that is independent of the rows already in
//! ([`solve_from`]); the same drop of negative multipliers makes the pair dual feasible, and
//! should the warm solve fail, the subproblem is solved again from the cold set. On §IX-A
//! the subproblems' instructions fall from 32.8 M to 21.2 M (docs/speed.md).
// the loops walk several parallel arrays (rows, flags, factor columns) by one index
#![allow(clippy::needless_range_loop)]

use super::DenseQp;
use crate::error::{Error, Result};

/// The solver's name in errors.
const SOLVER: &str = "active-set QP (SQP subproblem)";
/// `τ` of the violation test (module docs).
const VIOLATION_TOL: f64 = 1e-11;
/// `ε` of `G = DPD + εI`.
const REGULARIZATION: f64 = 1e-9;
/// A row is taken as dependent on the working set's when `‖d₂‖² ≤ this · ‖d‖²`.
const DEPENDENT: f64 = 1e-20;
/// The same for a row of the starting working set, which must leave `R` well conditioned.
const START_DEPENDENT: f64 = 1e-10;

/// At most this many proximal rounds (module docs).
const PROXIMAL_ROUNDS: usize = 8;
/// They end when the stationarity residual is below this times the size of its terms.
const PROXIMAL_TOL: f64 = 1e-11;

/// The solution of a [`DenseQp`].
pub(crate) struct Solution {
    /// `x`.
    pub x: Vec<f64>,
    /// The rows' multipliers `z ≥ 0` (`Px + q + Aᵀz = 0`).
    pub z: Vec<f64>,
    /// Steps of the dual method (each adds or drops a row; the tests read it).
    #[cfg_attr(not(test), allow(dead_code))]
    pub iterations: usize,
}

/// The rows `nⱼᵀx ≥ βⱼ` scaled to unit norm, stored sparse by row.
struct Rows {
    start: Vec<usize>,
    /// (column, value) of each nonzero, row after row.
    ent: Vec<(usize, f64)>,
    beta: Vec<f64>,
    /// `‖aⱼ‖` (0 for a zero row, which is never taken).
    norm: Vec<f64>,
}

impl Rows {
    /// The rows of `qp.a · diag(scale)`.
    fn new(qp: &DenseQp, scale: &[f64]) -> Rows {
        let (m, n) = qp.a.shape();
        let a = qp.a.as_slice();
        let mut rows = Rows {
            start: Vec::with_capacity(m + 1),
            ent: Vec::new(),
            beta: Vec::with_capacity(m),
            norm: Vec::with_capacity(m),
        };
        rows.start.push(0);
        for j in 0..m {
            let first = rows.ent.len();
            let mut sq = 0.0;
            for c in 0..n {
                let v = a[j + c * m] * scale[c];
                if v != 0.0 {
                    rows.ent.push((c, v));
                    sq += v * v;
                }
            }
            let norm = sq.sqrt();
            let scale = if norm > 0.0 { -1.0 / norm } else { 0.0 };
            for (_, v) in &mut rows.ent[first..] {
                *v *= scale;
            }
            rows.beta.push(qp.b[j] * scale);
            rows.norm.push(norm);
            rows.start.push(rows.ent.len());
        }
        rows
    }

    fn row(&self, j: usize) -> &[(usize, f64)] {
        &self.ent[self.start[j]..self.start[j + 1]]
    }

    /// `nⱼᵀx`.
    fn dot(&self, j: usize, x: &[f64]) -> f64 {
        self.row(j).iter().map(|&(c, v)| v * x[c]).sum()
    }

    /// `sⱼ = nⱼᵀx − βⱼ`.
    fn slack(&self, j: usize, x: &[f64]) -> f64 {
        self.dot(j, x) - self.beta[j]
    }

    /// `sⱼ` and the tolerance below which it counts as violated: `τ` times the size of
    /// its terms, `max(|βⱼ|, Σ |nⱼᵢ xᵢ|)`.
    fn slack_tol(&self, j: usize, x: &[f64]) -> (f64, f64) {
        let (mut dot, mut size) = (0.0, self.beta[j].abs());
        for &(c, v) in self.row(j) {
            let t = v * x[c];
            dot += t;
            size += t.abs();
        }
        (dot - self.beta[j], VIOLATION_TOL * size)
    }
}

/// The working set and its factors `J` (n × n) and `R` (upper triangular, its first `qa`
/// columns), both column-major.
struct Factors {
    n: usize,
    j: Vec<f64>,
    r: Vec<f64>,
    active: Vec<usize>,
}

impl Factors {
    /// `J = L⁻ᵀ` for `G = LLᵀ`, or `None` if `G` is not positive definite.
    fn new(g: &[f64], n: usize) -> Option<Factors> {
        // L in place, column by column (left-looking)
        let mut l = g.to_vec();
        for c in 0..n {
            for k in 0..c {
                let f = l[c + k * n];
                if f != 0.0 {
                    let (head, tail) = l.split_at_mut(c * n);
                    let src = &head[k * n + c..k * n + n];
                    for (t, s) in tail[c..n].iter_mut().zip(src) {
                        *t -= f * s;
                    }
                }
            }
            let d = l[c + c * n];
            if d.is_nan() || d <= 0.0 {
                return None;
            }
            let d = d.sqrt();
            l[c + c * n] = d;
            for v in &mut l[c * n + c + 1..c * n + n] {
                *v /= d;
            }
        }
        // J = L⁻ᵀ, upper triangular: column k solves Lᵀy = eₖ
        let mut j = vec![0.0; n * n];
        for k in 0..n {
            let y = &mut j[k * n..k * n + n];
            y[k] = 1.0 / l[k + k * n];
            for i in (0..k).rev() {
                let col = &l[i * n..i * n + n];
                let s: f64 = (i + 1..=k).map(|t| col[t] * y[t]).sum();
                y[i] = -s / col[i];
            }
        }
        Some(Factors {
            n,
            j,
            r: vec![0.0; n * n],
            active: Vec::with_capacity(n),
        })
    }

    fn qa(&self) -> usize {
        self.active.len()
    }

    /// `d = Jᵀnₚ`.
    fn project(&self, rows: &Rows, p: usize, d: &mut [f64]) {
        let n = self.n;
        for (k, dk) in d.iter_mut().enumerate() {
            let col = &self.j[k * n..k * n + n];
            *dk = rows.row(p).iter().map(|&(c, v)| v * col[c]).sum();
        }
    }

    /// Rotates columns `a` and `b` of `J`: `(Jₐ, J_b) ← (cJₐ + sJ_b, −sJₐ + cJ_b)`.
    fn rotate_j(&mut self, a: usize, b: usize, c: f64, s: f64) {
        let n = self.n;
        let (lo, hi) = self.j.split_at_mut(b * n);
        for (x, y) in lo[a * n..a * n + n].iter_mut().zip(&mut hi[..n]) {
            let (u, v) = (*x, *y);
            *x = c * u + s * v;
            *y = c * v - s * u;
        }
    }

    /// Adds row `p` with `d = Jᵀnₚ` (which it overwrites).
    fn add(&mut self, p: usize, d: &mut [f64]) {
        let (n, qa) = (self.n, self.qa());
        for k in (qa + 1..n).rev() {
            let (a, b) = (d[k - 1], d[k]);
            if b == 0.0 {
                continue;
            }
            let h = (a * a + b * b).sqrt();
            let (c, s) = (a / h, b / h);
            d[k - 1] = h;
            d[k] = 0.0;
            self.rotate_j(k - 1, k, c, s);
        }
        self.r[qa * n..qa * n + qa + 1].copy_from_slice(&d[..=qa]);
        self.active.push(p);
    }

    /// Drops the working set's `l`-th row.
    fn drop(&mut self, l: usize) {
        let n = self.n;
        self.active.remove(l);
        let qa = self.qa();
        for c in l..qa {
            self.r.copy_within((c + 1) * n..(c + 1) * n + c + 2, c * n);
        }
        for k in l..qa {
            let (a, b) = (self.r[k + k * n], self.r[k + 1 + k * n]);
            if b == 0.0 {
                continue;
            }
            let h = (a * a + b * b).sqrt();
            let (c, s) = (a / h, b / h);
            self.r[k + k * n] = h;
            self.r[k + 1 + k * n] = 0.0;
            for col in k + 1..qa {
                let (u, v) = (self.r[k + col * n], self.r[k + 1 + col * n]);
                self.r[k + col * n] = c * u + s * v;
                self.r[k + 1 + col * n] = c * v - s * u;
            }
            self.rotate_j(k, k + 1, c, s);
        }
    }

    /// `y ← R⁻¹y` (the first `qa` entries).
    fn solve_r(&self, y: &mut [f64]) {
        let n = self.n;
        for c in (0..self.qa()).rev() {
            let col = &self.r[c * n..c * n + c + 1];
            y[c] /= col[c];
            let yc = y[c];
            for (yi, rc) in y[..c].iter_mut().zip(col) {
                *yi -= rc * yc;
            }
        }
    }

    /// `y ← R⁻ᵀy` (the first `qa` entries).
    fn solve_rt(&self, y: &mut [f64]) {
        let n = self.n;
        for c in 0..self.qa() {
            let col = &self.r[c * n..c * n + c + 1];
            let s: f64 = col[..c].iter().zip(&y[..c]).map(|(r, y)| r * y).sum();
            y[c] = (y[c] - s) / col[c];
        }
    }

    /// The equality-constrained minimum for the working set with gradient `g` and right
    /// sides `β`: `w = R⁻ᵀβ_A`, `x = J₁w − J₂J₂ᵀg`, `u = R⁻¹(w + J₁ᵀg)`.
    fn equality(&self, g: &[f64], beta: &[f64], x: &mut [f64], u: &mut Vec<f64>) {
        let (n, qa) = (self.n, self.qa());
        let mut w = beta.to_vec();
        self.solve_rt(&mut w);
        x.fill(0.0);
        u.clear();
        for k in 0..n {
            let col = &self.j[k * n..k * n + n];
            let jg: f64 = col.iter().zip(g).map(|(a, b)| a * b).sum();
            let f = if k < qa {
                u.push(w[k] + jg);
                w[k]
            } else {
                -jg
            };
            if f != 0.0 {
                for (xi, ji) in x.iter_mut().zip(col) {
                    *xi += f * ji;
                }
            }
        }
        self.solve_r(u);
    }
}

fn amax(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Solves `qp`.
pub(crate) fn solve(qp: &DenseQp) -> Result<Solution> {
    solve_from(qp, &[])
}

/// [`solve`] with the rows `warm` (a previous subproblem's active rows) added to the starting
/// working set where they are independent of it.
pub(crate) fn solve_from(qp: &DenseQp, warm: &[usize]) -> Result<Solution> {
    solve_limited(qp, 5 * (qp.q.len() + qp.b.len()) + 100, warm)
}

/// [`solve_from`] with at most `limit` steps.
pub(crate) fn solve_limited(qp: &DenseQp, limit: usize, warm: &[usize]) -> Result<Solution> {
    let fail = |status: String| Error::SolverFailed {
        solver: SOLVER,
        status,
    };
    let n = qp.q.len();
    let m = qp.b.len();
    // x = D y with D = diag(Pᵢᵢ^(−1/2)) (1 where Pᵢᵢ = 0): the QP in y has a unit diagonal
    let scale: Vec<f64> = (0..n)
        .map(|i| {
            let pii = qp.p[(i, i)];
            if pii > 0.0 { 1.0 / pii.sqrt() } else { 1.0 }
        })
        .collect();
    let rows = Rows::new(qp, &scale);
    if let Some(j) = (0..m).find(|&j| rows.norm[j] == 0.0 && qp.b[j] < 0.0) {
        return Err(fail(format!("row {j} is 0 ≤ {} (infeasible)", qp.b[j])));
    }
    let q_s: Vec<f64> = (0..n).map(|i| qp.q[i] * scale[i]).collect();
    let g_qp = q_s.as_slice();
    let mut p_s = qp.p.as_slice().to_vec();
    for c in 0..n {
        for i in 0..n {
            p_s[i + c * n] *= scale[i] * scale[c];
        }
    }
    let eps = REGULARIZATION;
    let mut g = p_s.clone();
    for i in 0..n {
        g[i + i * n] += eps;
    }
    let mut f =
        Factors::new(&g, n).ok_or_else(|| fail("P + εI is not positive definite".into()))?;

    let mut x = vec![0.0; n];
    let mut u: Vec<f64> = Vec::with_capacity(n);
    let mut d = vec![0.0; n];
    let mut z = vec![0.0; n];
    let mut r = vec![0.0; n];
    let mut in_set = vec![false; m];
    let beta_of = |f: &Factors| -> Vec<f64> { f.active.iter().map(|&j| rows.beta[j]).collect() };

    start_working_set(&mut f, &rows, g_qp, &p_s, &mut in_set, &mut d);
    add_independent(&mut f, &rows, warm, &mut in_set, &mut d);
    // proximal rounds: round k minimizes ½xᵀPx + qᵀx + ½ε‖x − x_(k−1)‖² (x₀ = 0; the same
    // factors of G, gradient q − εx_(k−1)) from the previous round's working set, until the
    // residual ε(x_k − x_(k−1)) of P's stationarity is at rounding level
    let mut iterations = 0;
    let mut gk = g_qp.to_vec();
    let mut proximal = false;
    for _ in 0..PROXIMAL_ROUNDS {
        loop {
            f.equality(&gk, &beta_of(&f), &mut x, &mut u);
            let worst = (0..u.len()).min_by(|&a, &b| u[a].total_cmp(&u[b]));
            match worst {
                Some(l) if u[l] < 0.0 => {
                    in_set[f.active[l]] = false;
                    f.drop(l);
                }
                _ => break,
            }
        }

        while let Some(p) = most_violated(&rows, &in_set, &x) {
            let mut sp = rows.slack(p, &x);
            let mut up = 0.0;
            loop {
                iterations += 1;
                if iterations > limit {
                    return Err(fail(format!("no optimum after {limit} steps (cycling)")));
                }
                let qa = f.qa();
                f.project(&rows, p, &mut d);
                let d1n: f64 = d[..qa].iter().map(|v| v * v).sum();
                let d2n: f64 = d[qa..].iter().map(|v| v * v).sum();
                // z = J₂d₂
                z.fill(0.0);
                for k in qa..n {
                    if d[k] != 0.0 {
                        for (zi, ji) in z.iter_mut().zip(&f.j[k * n..k * n + n]) {
                            *zi += d[k] * ji;
                        }
                    }
                }
                r[..qa].copy_from_slice(&d[..qa]);
                f.solve_r(&mut r);
                let (mut t1, mut l) = (f64::INFINITY, usize::MAX);
                for k in 0..qa {
                    if r[k] > 0.0 {
                        let t = u[k] / r[k];
                        if t < t1 {
                            t1 = t;
                            l = k;
                        }
                    }
                }
                let full = d2n > DEPENDENT * (d1n + d2n);
                let t2 = if full { -sp / d2n } else { f64::INFINITY };
                let t = t1.min(t2);
                if t == f64::INFINITY {
                    return Err(fail(format!("row {p} cannot be satisfied (infeasible)")));
                }
                for k in 0..qa {
                    u[k] -= t * r[k];
                }
                up += t;
                if full {
                    for (xi, zi) in x.iter_mut().zip(&z) {
                        *xi += t * zi;
                    }
                }
                if full && t2 <= t1 {
                    f.add(p, &mut d);
                    u.push(up);
                    in_set[p] = true;
                    break;
                }
                in_set[f.active[l]] = false;
                u.remove(l);
                f.drop(l);
                sp = rows.slack(p, &x);
            }
        }
        if settled(&f, &p_s, g_qp, &rows, &scale, &mut x, &mut u) {
            proximal = true;
            break;
        }
        for i in 0..n {
            gk[i] = g_qp[i] - eps * x[i];
        }
    }

    // should the rounds not settle: primal steps with P itself from there (module docs)
    let mut active = f.active.clone();
    if !proximal {
        let x_dual = x.clone();
        match refine(&p_s, g_qp, &rows, &mut x, &mut active, limit) {
            Ok(ur) => u = ur,
            Err(_) => {
                active = f.active.clone();
                x = x_dual;
            }
        }
    }
    Ok(unscaled(x, &u, &active, &rows, &scale, iterations))
}

/// The starting working set: the simple bounds that stop a variable without curvature from
/// running down its linear cost (the SQP's elastic slacks at t = 0), those independent of
/// the rows already in.
fn start_working_set(
    f: &mut Factors,
    rows: &Rows,
    g_qp: &[f64],
    p_s: &[f64],
    in_set: &mut [bool],
    d: &mut [f64],
) {
    let n = g_qp.len();
    let pushed: Vec<usize> = (0..in_set.len())
        .filter(|&j| {
            let r = rows.row(j);
            r.len() == 1 && {
                let (c, v) = r[0];
                // nᵀx ≥ β with n = v e_c bounds x_c below when v > 0
                g_qp[c] != 0.0
                    && (v > 0.0) == (g_qp[c] > 0.0)
                    && p_s[c * n..c * n + n].iter().all(|&v| v == 0.0)
            }
        })
        .collect();
    add_independent(f, rows, &pushed, in_set, d);
}

/// Adds the rows `rows_in` to the working set in turn, each that is independent of those
/// already in.
fn add_independent(
    f: &mut Factors,
    rows: &Rows,
    rows_in: &[usize],
    in_set: &mut [bool],
    d: &mut [f64],
) {
    let n = d.len();
    for &p in rows_in {
        if p >= in_set.len() || in_set[p] || rows.norm[p] == 0.0 || f.qa() == n {
            continue;
        }
        f.project(rows, p, d);
        let dn: f64 = d.iter().map(|v| v * v).sum();
        let d2n: f64 = d[f.qa()..].iter().map(|v| v * v).sum();
        if d2n > START_DEPENDENT * dn {
            f.add(p, d);
            in_set[p] = true;
        }
    }
}

/// The most violated row outside the working set, relative to its scale.
fn most_violated(rows: &Rows, in_set: &[bool], x: &[f64]) -> Option<usize> {
    let mut worst = None;
    let mut worst_s = 0.0;
    for (j, &inside) in in_set.iter().enumerate() {
        if inside || rows.norm[j] == 0.0 {
            continue;
        }
        let (s, tol) = rows.slack_tol(j, x);
        if s < -tol && s / tol < worst_s {
            worst_s = s / tol;
            worst = Some(j);
        }
    }
    worst
}

/// The answer in the QP's own variables and rows: `x = D y`, the multipliers of the unit rows
/// scaled back by the rows' norms.
fn unscaled(
    mut x: Vec<f64>,
    u: &[f64],
    active: &[usize],
    rows: &Rows,
    scale: &[f64],
    iterations: usize,
) -> Solution {
    for (xi, di) in x.iter_mut().zip(scale) {
        *xi *= di;
    }
    let mut z = vec![0.0; rows.norm.len()];
    for (k, &j) in active.iter().enumerate() {
        z[j] = u[k].max(0.0) / rows.norm[j];
    }
    Solution { x, z, iterations }
}

/// Primal active-set steps on `min ½ yᵀPy + qᵀy` s.t. the rows, from the feasible `x` with
/// the working set `active` (independent rows active at `x`), to the optimum: the multipliers
/// of the final `active`.
fn refine(
    p: &[f64],
    q: &[f64],
    rows: &Rows,
    x: &mut [f64],
    active: &mut Vec<usize>,
    limit: usize,
) -> std::result::Result<Vec<f64>, ()> {
    use nalgebra::{DMatrix, DVector, SymmetricEigen};
    let n = q.len();
    let m = rows.beta.len();
    let pm = DMatrix::from_column_slice(n, n, p);
    let mut in_set = vec![false; m];
    for &j in active.iter() {
        in_set[j] = true;
    }
    // stationary on the working set: after an unblocked Newton step, or at a zero reduced
    // gradient (at a point where `P` is nearly singular the step recomputed there is
    // rounding over a tiny curvature)
    let mut stationary = false;
    for _ in 0..limit {
        let xv = DVector::from_column_slice(x);
        let px = &pm * &xv;
        let gscale = px.amax().max(amax(q)).max(1e-300);
        let g = px + DVector::from_column_slice(q);
        let qa = active.len();
        let mut nm = DMatrix::zeros(n, qa);
        for (k, &j) in active.iter().enumerate() {
            for &(c, v) in rows.row(j) {
                nm[(c, k)] = v;
            }
        }
        // Qᵀ of N = Q [R; 0]: its last n − qa rows span N's null space
        let qr = nm.qr();
        let mut step = DVector::zeros(n);
        let mut newton = true;
        let mut zt = DMatrix::zeros(0, n);
        if !stationary && qa < n {
            let mut qt = DMatrix::identity(n, n);
            qr.q_tr_mul(&mut qt);
            zt = qt.rows(qa, n - qa).into_owned();
            let rg = &zt * &g;
            if rg.amax() <= 1e-14 * gscale {
                stationary = true;
            } else {
                let h = &zt * &pm * zt.transpose();
                let eig = SymmetricEigen::new(h);
                let lmax = eig.eigenvalues.amax().max(1e-300);
                let gmax = rg.amax();
                let mut py = DVector::zeros(n - qa);
                let mut descent = DVector::zeros(n - qa);
                for (k, &l) in eig.eigenvalues.iter().enumerate() {
                    let v = eig.eigenvectors.column(k);
                    let c = v.dot(&rg);
                    if l > 1e-14 * lmax {
                        py -= v * (c / l);
                    } else if c.abs() > 1e-14 * gmax {
                        descent -= v * c;
                    }
                }
                if descent.amax() > 0.0 {
                    // no curvature along a descent direction: to the first row it meets
                    newton = false;
                    step = zt.transpose() * descent;
                } else {
                    step = zt.transpose() * py;
                }
            }
        } else if qa == n {
            stationary = true;
        }
        if stationary {
            if qa == 0 {
                return Ok(Vec::new());
            }
            // onto the working set's rows (long steps along a nearly flat direction leave
            // rounding in them): the least correction Q₁R⁻ᵀ(β_A − N_Aᵀx)
            let mut w = DVector::from_iterator(qa, active.iter().map(|&j| -rows.slack(j, x)));
            if !qr.r().tr_solve_upper_triangular_mut(&mut w) {
                return Err(());
            }
            let delta = qr.q() * w;
            for (xi, di) in x.iter_mut().zip(delta.iter()) {
                *xi += di;
            }
            // N u = g
            let mut u = &pm * DVector::from_column_slice(x) + DVector::from_column_slice(q);
            qr.q_tr_mul(&mut u);
            let mut uu = u.rows(0, qa).into_owned();
            if !qr.r().solve_upper_triangular_mut(&mut uu) {
                return Err(());
            }
            let umax = uu.amax().max(1.0);
            let (k, &umin) = uu
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .unwrap();
            if umin >= -1e-13 * umax {
                return Ok(uu.iter().copied().collect());
            }
            in_set[active[k]] = false;
            active.remove(k);
            stationary = false;
            continue;
        }
        // the ratio test: rows nⱼᵀ(x + αp) ≥ βⱼ
        let mut alpha = if newton { 1.0 } else { f64::INFINITY };
        let mut block = None;
        for j in 0..m {
            if in_set[j] || rows.norm[j] == 0.0 {
                continue;
            }
            let np = rows.dot(j, step.as_slice());
            if np < 0.0 {
                let s = rows.slack(j, x).max(0.0);
                let a = s / -np;
                // a (unit) row in the working set's span meets the step at rounding level
                // only: its part in the null space, `Zᵀnⱼ`
                if a < alpha && dependent(&zt, rows, j) {
                    continue;
                }
                if a < alpha {
                    alpha = a;
                    block = Some(j);
                }
            }
        }
        if alpha == f64::INFINITY {
            return Err(());
        }
        for (xi, si) in x.iter_mut().zip(step.iter()) {
            *xi += alpha * si;
        }
        if let Some(j) = block {
            in_set[j] = true;
            active.push(j);
        } else {
            stationary = newton;
        }
    }
    Err(())
}

/// Whether the unit row `j` lies in the span of the working set's rows, whose null space
/// `zt` (`Zᵀ`) spans: `‖Zᵀnⱼ‖ ≤ 10⁻⁹`.
fn dependent(zt: &nalgebra::DMatrix<f64>, rows: &Rows, j: usize) -> bool {
    let mut sq = 0.0;
    for i in 0..zt.nrows() {
        let v: f64 = rows.row(j).iter().map(|&(c, v)| zt[(i, c)] * v).sum();
        sq += v * v;
    }
    sq <= 1e-18
}

/// Whether `x`, `u` (working set `f.active`) are a KKT point of the scaled QP with `P`
/// itself to rounding level, after one correction by `G`'s factors: the iterative
/// refinement step for `Px + q = N_A u`, `N_Aᵀx = β_A` (module docs), which also puts `x`
/// back on the working set's rows. Stationarity is measured in `x`'s own units (a scaled
/// gradient's entry i is `Dᵢ` times the original), against the size of its terms.
fn settled(
    f: &Factors,
    p: &[f64],
    q: &[f64],
    rows: &Rows,
    scale: &[f64],
    x: &mut [f64],
    u: &mut [f64],
) -> bool {
    let n = q.len();
    let qa = f.qa();
    // r_x = Px + q − N_A u, and the size of its terms; −r_β = β_A − N_Aᵀx
    let residual = |x: &[f64], u: &[f64], rx: &mut [f64], size: &mut [f64]| {
        rx.copy_from_slice(q);
        for (s, qi) in size.iter_mut().zip(q) {
            *s = qi.abs();
        }
        for (c, &xc) in x.iter().enumerate() {
            if xc != 0.0 {
                let col = &p[c * n..c * n + n];
                for ((ri, si), pi) in rx.iter_mut().zip(size.iter_mut()).zip(col) {
                    *ri += pi * xc;
                    *si += (pi * xc).abs();
                }
            }
        }
        for (k, &j) in f.active.iter().enumerate() {
            for &(c, v) in rows.row(j) {
                rx[c] -= u[k] * v;
                size[c] += (u[k] * v).abs();
            }
        }
    };
    let mut rx = vec![0.0; n];
    let mut size = vec![0.0; n];
    residual(x, u, &mut rx, &mut size);
    let rb: Vec<f64> = f.active.iter().map(|&j| -rows.slack(j, x)).collect();
    let (mut dx, mut du) = (vec![0.0; n], Vec::with_capacity(qa));
    f.equality(&rx, &rb, &mut dx, &mut du);
    let xr: Vec<f64> = x.iter().zip(&dx).map(|(a, b)| a + b).collect();
    let ur: Vec<f64> = u.iter().zip(&du).map(|(a, b)| a + b).collect();
    residual(&xr, &ur, &mut rx, &mut size);
    let (mut worst, mut big) = (0.0f64, 1.0f64);
    for i in 0..n {
        worst = worst.max(rx[i].abs() / scale[i]);
        big = big.max(size[i] / scale[i]);
    }
    let umax = amax(&ur).max(1.0);
    let ok = worst <= PROXIMAL_TOL * big
        && ur.iter().all(|&v| v >= -1e-13 * umax)
        && (0..rows.beta.len()).all(|j| {
            f.active.contains(&j) || rows.norm[j] == 0.0 || {
                let (s, tol) = rows.slack_tol(j, &xr);
                s >= -tol
            }
        });
    if ok {
        x.copy_from_slice(&xr);
        u.copy_from_slice(&ur);
    }
    ok
}
