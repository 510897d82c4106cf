//! A study's output directory: `study.json` (the rows and the error budget), `study.csv`
//! (the rows), and the figures; merging shard outputs into the whole study's.
use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{Row, Study};
use crate::error::{Error, Result};

/// `DIR/study.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyOutput {
    /// The study's name.
    pub study: String,
    /// Identifies the study: shards of one study share it.
    pub fingerprint: String,
    /// Trials per level.
    pub trials: usize,
    /// Iterations per trial at most.
    pub max_iterations: usize,
    /// Cells in the whole study.
    pub cells: usize,
    /// `[K, N]`: this output is the K-th of N shards (`[1, 1]`: the whole study).
    pub shard: [usize; 2],
    /// Wall time of the run (s; a merge sums its shards').
    pub wall_s: f64,
    /// One per factor and level, in cell order.
    pub rows: Vec<Row>,
    /// Per factor: how much its levels move the ultimate error (whole studies only).
    pub budget: Vec<Budget>,
}

/// One factor's share of the error budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Budget {
    /// The factor.
    pub factor: String,
    /// Smallest and largest median ultimate error over its levels (mm).
    pub median_mm: [f64; 2],
    /// … (deg).
    pub median_deg: [f64; 2],
    /// The level with the largest median ultimate error (mm).
    pub worst_level: String,
    /// Smallest success rate over its levels.
    pub min_success: f64,
}

impl Budget {
    /// The spread of the median ultimate error over the factor's levels (mm).
    pub fn range_mm(&self) -> f64 {
        self.median_mm[1] - self.median_mm[0]
    }
}

/// The budget of `rows`, largest median-error range first.
pub fn budget(rows: &[Row]) -> Vec<Budget> {
    let mut by_factor: Vec<(String, Vec<&Row>)> = Vec::new();
    for r in rows {
        match by_factor.iter_mut().find(|(f, _)| *f == r.factor) {
            Some((_, v)) => v.push(r),
            None => by_factor.push((r.factor.clone(), vec![r])),
        }
    }
    let mut out: Vec<Budget> = by_factor
        .into_iter()
        .filter_map(|(factor, rs)| {
            let ult: Vec<(&Row, f64, f64)> = rs
                .iter()
                .filter_map(|r| r.ultimate().map(|(mm, deg)| (*r, mm.median, deg.median)))
                .collect();
            let minmax = |f: &dyn Fn(&(&Row, f64, f64)) -> f64| {
                ult.iter()
                    .map(f)
                    .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], x| {
                        [lo.min(x), hi.max(x)]
                    })
            };
            let worst = ult.iter().max_by(|a, b| a.1.total_cmp(&b.1))?;
            Some(Budget {
                median_mm: minmax(&|u| u.1),
                median_deg: minmax(&|u| u.2),
                worst_level: worst.0.level.to_string(),
                min_success: rs.iter().map(|r| r.success_rate).fold(1.0, f64::min),
                factor,
            })
        })
        .collect();
    out.sort_by(|a, b| b.range_mm().total_cmp(&a.range_mm()));
    out
}

impl StudyOutput {
    /// The output of `study`'s shard `(k, n)` that gave `rows` in `wall_s` seconds.
    pub fn new(study: &Study, shard: (usize, usize), rows: Vec<Row>, wall_s: f64) -> Self {
        let whole = shard == (1, 1);
        Self {
            study: study.name.clone(),
            fingerprint: study.fingerprint.clone(),
            trials: study.trials,
            max_iterations: study.base().max_iterations,
            cells: study.cell_count(),
            shard: [shard.0, shard.1],
            wall_s,
            budget: if whole { budget(&rows) } else { Vec::new() },
            rows,
        }
    }

    /// The rows as CSV: the ultimate and per-iteration error quartiles (mm, deg), the
    /// planning and simulation time medians.
    pub fn csv(&self) -> String {
        let mut head = vec!["cell,factor,level,trials,success_rate".to_string()];
        for k in 1..=self.max_iterations {
            for q in ["mm", "deg"] {
                head.push(format!("{q}_q1_{k},{q}_median_{k},{q}_q3_{k},{q}_max_{k}"));
            }
        }
        head.push("iterations_median,plan_ms_median,sim_ms_median,failed".into());
        let mut out = head.join(",") + "\n";
        let num = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v}"));
        for r in &self.rows {
            let mut f = vec![
                r.cell.to_string(),
                r.factor.clone(),
                r.level.to_string(),
                r.trials.to_string(),
                r.success_rate.to_string(),
            ];
            for k in 0..self.max_iterations {
                for e in [&r.error_mm, &r.error_deg] {
                    let s = e.get(k);
                    f.extend([s.map(|s| s.q1), s.map(|s| s.median)].map(num));
                    f.extend([s.map(|s| s.q3), s.map(|s| s.max)].map(num));
                }
            }
            f.push(num(r.iterations.map(|s| s.median)));
            f.push(num(r.plan_ms.map(|s| s.median)));
            f.push(num(r.sim_ms.map(|s| s.median)));
            // one line per row: no commas or quotes in the reason
            f.push(
                r.failed
                    .as_deref()
                    .unwrap_or("")
                    .replace([',', '"', '\n'], " "),
            );
            out.push_str(&(f.join(",") + "\n"));
        }
        out
    }

    /// Writes `study.json` and `study.csv` into `dir` (created).
    pub fn write(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).map_err(|e| io_err(dir, &e))?;
        let json = serde_json::to_string_pretty(self).map_err(|e| Error::SolverFailed {
            solver: "JSON",
            status: e.to_string(),
        })?;
        for (name, text) in [("study.json", json), ("study.csv", self.csv())] {
            let p = dir.join(name);
            std::fs::write(&p, text).map_err(|e| io_err(&p, &e))?;
        }
        Ok(())
    }
}

fn io_err(path: &Path, e: &std::io::Error) -> Error {
    Error::InvalidInput {
        field: path.display().to_string(),
        value: e.to_string(),
        limit: "a readable file or a writable directory".into(),
    }
}

/// Reads `study.json` from a study output directory (or the file itself).
pub fn read_output(path: &Path) -> Result<StudyOutput> {
    let file = if path.is_dir() {
        path.join("study.json")
    } else {
        path.to_path_buf()
    };
    let text = std::fs::read_to_string(&file).map_err(|e| io_err(&file, &e))?;
    serde_json::from_str(&text).map_err(|e| Error::InvalidInput {
        field: file.display().to_string(),
        value: e.to_string(),
        limit: "a study.json written by `slidegrasp study`".into(),
    })
}

/// Merges shard outputs (`(path, output)`) into the whole study's: one study (the same
/// fingerprint), no cell twice, every cell present.
pub fn merge(shards: &[(String, StudyOutput)]) -> Result<StudyOutput> {
    let Some((first_path, first)) = shards.first() else {
        return Err(Error::InvalidInput {
            field: "study-merge".into(),
            value: "no shard directories".into(),
            limit: "at least one".into(),
        });
    };
    let mut rows: BTreeMap<usize, (&str, &Row)> = BTreeMap::new();
    for (path, s) in shards {
        if s.fingerprint != first.fingerprint || s.study != first.study {
            return Err(Error::InvalidInput {
                field: format!("shard {path}"),
                value: format!("study {} ({})", s.study, s.fingerprint),
                limit: format!(
                    "the study of {first_path}: {} ({}) (shards of one study)",
                    first.study, first.fingerprint
                ),
            });
        }
        for r in &s.rows {
            if let Some((other, _)) = rows.insert(r.cell, (path, r)) {
                return Err(Error::InvalidInput {
                    field: format!("shard {path}"),
                    value: format!("cell {} ({}={})", r.cell, r.factor, r.level),
                    limit: format!("in one shard only (also in {other}): shards overlap"),
                });
            }
        }
    }
    let missing: Vec<String> = (0..first.cells)
        .filter(|c| !rows.contains_key(c))
        .map(|c| c.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(Error::InvalidInput {
            field: "study-merge".into(),
            value: format!("cells {} missing", missing.join(", ")),
            limit: format!(
                "all {} cells of study {} (every shard)",
                first.cells, first.study
            ),
        });
    }
    let rows: Vec<Row> = rows.into_values().map(|(_, r)| r.clone()).collect();
    Ok(StudyOutput {
        shard: [1, 1],
        wall_s: shards.iter().map(|(_, s)| s.wall_s).sum(),
        budget: budget(&rows),
        rows,
        ..first.clone()
    })
}
