//! μ varying over the plate: the paper's constant-μ assumption weakened.
//!
//! MuJoCo takes one friction per contact pair from the geoms' `friction` attributes, so the
//! testbed models a map by rescaling the pads' geom friction before every step to
//! `μ(r) / μ_true` at the pad centre's position `r` on the plate ([`super::Testbed::step`]).
//! The pattern is smooth: the mean of three plane waves with seeded directions, wavelengths and
//! phases, so that μ(r) lies within `μ_true (1 ± amplitude)` and averages μ_true over the plate.
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::error::{Result, check};

/// The largest amplitude: μ stays positive everywhere.
pub const MAX_AMPLITUDE: f64 = 0.9;

/// Wavelengths of the waves (m): from about a pad diameter to the plate's width.
const WAVELENGTH: (f64, f64) = (0.02, 0.08);

/// A seeded smooth friction map, `μ(r) = μ_true · factor(r)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrictionMap {
    /// Relative amplitude: `factor ∈ [1 − a, 1 + a]`.
    pub amplitude: f64,
    /// Seed of the pattern.
    pub seed: u64,
}

impl FrictionMap {
    /// Checks the amplitude.
    pub fn validate(&self) -> Result<&Self> {
        check::within("friction_map amplitude", self.amplitude, 0.0, MAX_AMPLITUDE)?;
        Ok(self)
    }

    /// The pattern, to evaluate at many positions.
    pub fn pattern(&self) -> FrictionPattern {
        let mut rng = rand::rngs::StdRng::seed_from_u64(self.seed ^ 0x5eed_f1c7_10a0_0000);
        FrictionPattern {
            amplitude: self.amplitude,
            waves: std::array::from_fn(|_| {
                let dir = rng.random_range(0.0..std::f64::consts::TAU);
                let k = std::f64::consts::TAU / rng.random_range(WAVELENGTH.0..WAVELENGTH.1);
                let phase = rng.random_range(0.0..std::f64::consts::TAU);
                ([k * dir.cos(), k * dir.sin()], phase)
            }),
        }
    }
}

/// A [`FrictionMap`]'s waves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionPattern {
    amplitude: f64,
    /// Wave vector (rad/m) and phase of each wave.
    waves: [([f64; 2], f64); 3],
}

impl FrictionPattern {
    /// `μ(r) / μ_true` at the plate position `(x, y)` (m, plate frame).
    pub fn factor(&self, x: f64, y: f64) -> f64 {
        let sum: f64 = self
            .waves
            .iter()
            .map(|(k, phase)| (k[0] * x + k[1] * y + phase).cos())
            .sum();
        1.0 + self.amplitude * sum / self.waves.len() as f64
    }
}

/// A friction map on a model's pads: the pattern and each pad geom's friction at μ_true.
#[derive(Debug, Clone)]
pub(super) struct PadFriction {
    /// The map's pattern.
    pub pattern: FrictionPattern,
    /// `(geom id, friction at μ_true)` of every pad geom.
    pub base: Vec<(usize, [f64; 3])>,
}
