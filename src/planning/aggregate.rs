//! The Kreisselmeier–Steinhauser aggregation of a phase's constraint samples into a few
//! smooth constraints, one per kind of limit and time segment.
use crate::dual::Real;

/// One phase's constraint samples grouped by kind (the order of pushes per sample), each group
/// aggregated into one smooth constraint by the Kreisselmeier–Steinhauser function
/// `KS(v) = max v + ln Σ exp(ρ(vₖ − max v)) / ρ ≥ max v` (conservative by at most ln N / ρ),
/// accumulated in one pass (running max and rescaled sum, no sample storage).
#[derive(Clone)]
pub(super) struct Collector<T = f64> {
    rho: f64,
    /// `segments × SLOTS` groups, segment-major.
    groups: Vec<Group<T>>,
    /// Each group's worst sample described (only when asked for: they cost an allocation).
    labels: Option<Vec<String>>,
    base: usize,
    slot: usize,
}

#[derive(Clone, Copy)]
struct Group<T> {
    worst: T,
    /// `Σ exp(ρ(vₖ − worst))`.
    sum: T,
}

const SLOTS: usize = 24;

impl<T: Real> Collector<T> {
    /// `segments` segments of every kind, aggregated with sharpness `rho`; `labels`: describe
    /// each group's worst sample.
    pub(super) fn new(rho: f64, segments: usize, labels: bool) -> Self {
        Self {
            rho,
            groups: vec![
                Group {
                    worst: T::from(f64::NEG_INFINITY),
                    sum: T::zero(),
                };
                segments * SLOTS
            ],
            labels: labels.then(|| vec![String::new(); segments * SLOTS]),
            base: 0,
            slot: 0,
        }
    }

    /// Starts the next sample, which belongs to `segment`.
    pub(super) fn begin(&mut self, segment: usize) {
        self.base = segment * SLOTS;
        self.slot = 0;
    }

    /// The sample's next value (kinds in a fixed order), with its description if asked for.
    pub(super) fn push(&mut self, v: T, label: impl FnOnce() -> String) {
        let k = self.base + self.slot;
        let g = &mut self.groups[k];
        self.slot += 1;
        if v.re() > g.worst.re() {
            g.sum = if g.sum.re() > 0.0 {
                g.sum * ((g.worst - v) * self.rho).exp() + 1.0
            } else {
                T::one()
            };
            g.worst = v;
            if let Some(labels) = &mut self.labels {
                labels[k] = label();
            }
        } else if self.rho * (v.re() - g.worst.re()) > -40.0 {
            // below that a term adds less than e⁻⁴⁰ to a sum ≥ 1
            g.sum += ((v - g.worst) * self.rho).exp();
        }
    }

    /// The same groups in another scalar, `f` applied to each value (e.g. carried into other
    /// dual directions).
    pub(super) fn map<U: Real>(self, f: impl Fn(&T) -> U) -> Collector<U> {
        Collector {
            rho: self.rho,
            groups: self
                .groups
                .iter()
                .map(|g| Group {
                    worst: f(&g.worst),
                    sum: f(&g.sum),
                })
                .collect(),
            labels: self.labels,
            base: self.base,
            slot: self.slot,
        }
    }

    /// Appends each group's `KS + shift` (groups that got samples, in order) to `values`, and
    /// its worst sample's description to `labels` if they were kept.
    pub(super) fn aggregates(&self, shift: f64, values: &mut Vec<T>, labels: &mut Vec<String>) {
        for (k, g) in self
            .groups
            .iter()
            .enumerate()
            .filter(|(_, g)| g.sum.re() > 0.0)
        {
            values.push(g.worst + g.sum.ln() / self.rho + shift);
            if let Some(l) = &self.labels {
                labels.push(l[k].clone());
            }
        }
    }
}

/// The aggregation segment of sample `k` of `len`: with three or more segments the first and
/// the last sample are segments of their own (where the extremes of a cubic phase's
/// accelerations sit) and the interior is split evenly among the rest.
pub(super) fn segment(k: usize, len: usize, segments: usize) -> usize {
    match segments {
        0 | 1 => 0,
        2 => (2 * k / len).min(1),
        _ if k == 0 => 0,
        s if k + 1 >= len => s - 1,
        s => 1 + ((k - 1) * (s - 2) / (len - 2).max(1)).min(s - 3),
    }
}

#[cfg(test)]
mod tests {
    //! The aggregation segments partition a phase's samples in time order, with its ends alone.
    use super::*;

    #[test]
    fn segments_partition_the_samples_in_order_with_the_ends_alone() {
        for len in [3, 11, 41, 52] {
            for segments in 1..=6 {
                let s: Vec<usize> = (0..len).map(|k| segment(k, len, segments)).collect();
                assert!(
                    s.windows(2).all(|w| w[0] <= w[1]),
                    "{len} {segments}: {s:?}"
                );
                assert_eq!(s[0], 0);
                assert_eq!(s[len - 1], segments - 1, "{len} {segments}: {s:?}");
                if segments >= 3 {
                    assert!(
                        s[1] >= 1 && s[len - 2] <= segments - 2,
                        "{len} {segments}: {s:?}"
                    );
                }
                if len - 2 >= segments {
                    // every segment gets a sample
                    assert!(
                        (0..segments).all(|g| s.contains(&g)),
                        "{len} {segments}: {s:?}"
                    );
                }
            }
        }
    }
}
