//! The joint-space reference an execution tracks: from a [`Plan`] or its CSV.
use nalgebra::Vector3;

use crate::arm::{ArmConfig, JOINT_NAMES};
use crate::error::{Error, Result, check};
use crate::planning::{Phase, Plan};

/// One reference sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefPoint {
    /// Time (s).
    pub t: f64,
    /// Phase.
    pub phase: Phase,
    /// Joint positions, velocities, accelerations.
    pub q: Vector3<f64>,
    /// `q̇`.
    pub qd: Vector3<f64>,
    /// `q̈`.
    pub qdd: Vector3<f64>,
    /// Planned hand pose.
    pub q_f: Vector3<f64>,
    /// Planned grasp `r_fᴮ`.
    pub r_b: Vector3<f64>,
}

/// A sampled joint trajectory with its planned grasp.
#[derive(Debug, Clone, PartialEq)]
pub struct JointReference {
    points: Vec<RefPoint>,
}

const COLUMNS: [&str; 20] = [
    "t", "phase", "x_f", "y_f", "theta_f", "q1", "q2", "q3", "qd1", "qd2", "qd3", "qdd1", "qdd2",
    "qdd3", "r_x", "r_y", "r_theta", "x_o", "y_o", "theta_o",
];

impl JointReference {
    /// From samples with increasing times (at least two).
    pub fn from_points(points: Vec<RefPoint>) -> Result<Self> {
        if points.len() < 2 || points.windows(2).any(|w| w[1].t <= w[0].t) {
            return Err(Error::InvalidInput {
                field: "reference".into(),
                value: format!("{} samples", points.len()),
                limit: "at least two, increasing in time".into(),
            });
        }
        Ok(Self { points })
    }

    /// Whether this is a motion of the arm: every sample within the joints' ranges and Table
    /// I's speeds and accelerations (to 10⁻⁶, relative for the rates: a plan's dense samples
    /// keep them to rounding), and consecutive samples as consistent as any motion with
    /// `|q̈| ≤ q̈_max` is: `|Δq − ½(q̇ₐ + q̇_b)Δt| ≤ q̈_max Δt²/4` (the trapezoid rule's error
    /// is `∫(t − t_mid) q̈ dt`) and `|Δq̇| ≤ q̈_max Δt`. A reference far outside a joint's
    /// range made MuJoCo's joint-limit forces blow up (it reset its state mid-run and
    /// `simulate` reported a 28 m miss with exit 0); positions that jump between samples were
    /// executed as a best effort and reported as a result.
    pub fn check_motion(&self, arm: &ArmConfig) -> Result<()> {
        const TOL: f64 = 1e-6;
        let bad =
            |p: &RefPoint, name: &str, what: &str, v: f64, limit: String| Error::InvalidInput {
                field: format!("reference {name} {what} at t = {:.4} s", p.t),
                value: check::show(v, None),
                limit,
            };
        for (k, p) in self.points.iter().enumerate() {
            for (i, name) in JOINT_NAMES.iter().enumerate() {
                let (lo, hi, a) = (arm.q_min[i], arm.q_max[i], arm.qdd_max[i]);
                if !(p.q[i] >= lo - TOL && p.q[i] <= hi + TOL) {
                    let limit = format!("within [{lo}, {hi}] rad (the joint's range)");
                    return Err(bad(p, name, "position", p.q[i], limit));
                }
                if p.qd[i].abs() > arm.qd_max[i] * (1.0 + TOL) {
                    let limit = format!("within ±{} rad/s (Table I)", arm.qd_max[i]);
                    return Err(bad(p, name, "speed", p.qd[i], limit));
                }
                if p.qdd[i].abs() > a * (1.0 + TOL) {
                    let limit = format!("within ±{a} rad/s² (Table I)");
                    return Err(bad(p, name, "acceleration", p.qdd[i], limit));
                }
                let Some(prev) = k.checked_sub(1).map(|j| &self.points[j]) else {
                    continue;
                };
                let dt = p.t - prev.t;
                let gap = p.q[i] - prev.q[i] - 0.5 * (prev.qd[i] + p.qd[i]) * dt;
                let bound = a * dt * dt / 4.0 * (1.0 + TOL) + 1e-9;
                if gap.abs() > bound {
                    let limit =
                        format!("the step its speeds give to within q̈_max Δt²/4 = {bound:.3e} rad");
                    return Err(bad(
                        p,
                        name,
                        "position step from the last sample",
                        gap,
                        limit,
                    ));
                }
                let dv = p.qd[i] - prev.qd[i];
                let bound = a * dt * (1.0 + TOL) + 1e-9;
                if dv.abs() > bound {
                    let limit = format!("within q̈_max Δt = {bound:.3e} rad/s (Table I)");
                    return Err(bad(p, name, "speed step from the last sample", dv, limit));
                }
            }
        }
        Ok(())
    }

    /// From a plan's samples.
    pub fn from_plan(plan: &Plan) -> Self {
        Self {
            points: plan
                .samples
                .iter()
                .map(|s| RefPoint {
                    t: s.t,
                    phase: s.phase,
                    q: s.joints.q,
                    qd: s.joints.qd,
                    qdd: s.joints.qdd,
                    q_f: s.q_f,
                    r_b: s.r_b,
                })
                .collect(),
        }
    }

    /// From the CSV that `slidegrasp plan --out` writes. Errors name the line and column.
    pub fn from_csv(text: &str) -> Result<Self> {
        let bad = |line: usize, what: String| Error::InvalidInput {
            field: format!("plan CSV line {line}"),
            value: what,
            limit: "a plan written by `slidegrasp plan --out`".into(),
        };
        let mut lines = text.lines().enumerate();
        let (_, header) = lines.next().ok_or_else(|| bad(1, "empty file".into()))?;
        let cols: Vec<&str> = header.split(',').map(str::trim).collect();
        let idx = |name: &str| cols.iter().position(|c| *c == name);
        let mut at = [0usize; 20];
        for (k, name) in COLUMNS.iter().enumerate() {
            at[k] = idx(name).ok_or_else(|| bad(1, format!("missing column {name:?}")))?;
        }
        let mut points = Vec::new();
        for (i, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let f: Vec<&str> = line.split(',').collect();
            let num = |k: usize| -> Result<f64> {
                let s = f
                    .get(at[k])
                    .ok_or_else(|| bad(i + 1, format!("no column {:?}", COLUMNS[k])))?;
                let v: f64 = s
                    .trim()
                    .parse()
                    .map_err(|_| bad(i + 1, format!("{}={s:?} is not a number", COLUMNS[k])))?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(bad(i + 1, format!("{}={s} is not finite", COLUMNS[k])))
                }
            };
            let v3 = |k: usize| -> Result<Vector3<f64>> {
                Ok(Vector3::new(num(k)?, num(k + 1)?, num(k + 2)?))
            };
            let phase = match f.get(at[1]).map(|s| s.trim()) {
                Some("stick1") => Phase::Stick1,
                Some("slide") => Phase::Slide,
                Some("stick2") => Phase::Stick2,
                other => {
                    return Err(bad(
                        i + 1,
                        format!("phase {other:?} is not stick1|slide|stick2"),
                    ));
                }
            };
            let t = num(0)?;
            if let Some(last) = points.last() {
                let last: &RefPoint = last;
                if t <= last.t {
                    return Err(bad(i + 1, format!("t = {t} does not increase")));
                }
            }
            points.push(RefPoint {
                t,
                phase,
                q_f: v3(2)?,
                q: v3(5)?,
                qd: v3(8)?,
                qdd: v3(11)?,
                r_b: v3(14)?,
            });
        }
        if points.len() < 2 {
            return Err(bad(points.len() + 1, "fewer than two samples".into()));
        }
        Ok(Self { points })
    }

    /// Duration (s).
    pub fn duration(&self) -> f64 {
        self.points.last().map(|p| p.t).unwrap_or(0.0)
    }

    /// Start and end of the slide (s).
    pub fn phase_boundaries(&self) -> (f64, f64) {
        let start = self
            .points
            .iter()
            .find(|p| p.phase == Phase::Slide)
            .map(|p| p.t)
            .unwrap_or(0.0);
        let end = self
            .points
            .iter()
            .find(|p| p.phase == Phase::Stick2)
            .map(|p| p.t)
            .unwrap_or(self.duration());
        (start, end)
    }

    /// The reference at `t`, linearly interpolated (clamped to the ends).
    pub fn at(&self, t: f64) -> RefPoint {
        let p = &self.points;
        let k = p.partition_point(|x| x.t <= t).clamp(1, p.len() - 1);
        let (a, b) = (&p[k - 1], &p[k]);
        let u = ((t - a.t) / (b.t - a.t)).clamp(0.0, 1.0);
        let lerp = |x: &Vector3<f64>, y: &Vector3<f64>| x + (y - x) * u;
        RefPoint {
            t,
            phase: if u < 1.0 { a.phase } else { b.phase },
            q: lerp(&a.q, &b.q),
            qd: lerp(&a.qd, &b.qd),
            qdd: lerp(&a.qdd, &b.qdd),
            q_f: lerp(&a.q_f, &b.q_f),
            r_b: lerp(&a.r_b, &b.r_b),
        }
    }
}
