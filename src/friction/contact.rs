//! The data of a grasp's friction model shared by its solvers: a contact, and a utilization
//! with the method that computed it. `grasp` builds the grasp limit surface on them and calls
//! `socp`, which solves the conic programs from the contacts alone.
use nalgebra::{Vector2, Vector3};

use super::ellipsoid::EllipsoidLs;

/// One finger contact of a grasp: where it is and what it can resist.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Contact centre relative to the object CM, world-aligned axes (`[x_rf, y_rf]` of eq. 11), m.
    pub r_f: Vector2<f64>,
    /// The contact's limit surface in 𝓕⁺ (world-aligned axes at the contact centre).
    pub ls: EllipsoidLs,
}

/// How a utilization was computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum UtilizationMethod {
    /// Newton's method on the dual `max_y wᵀy / h(y)`, certified by the rebuilt primal.
    DualNewton,
    /// The SOCP `min s : Σ Gᵢfᵢ = w, ‖Lᵢfᵢ‖ ≤ s`, solved by clarabel.
    Socp,
}

/// The friction utilization of a wrench: `s ≤ 1` means the grasp can hold it without slip.
#[derive(Debug, Clone, PartialEq)]
pub struct Utilization {
    /// The gauge `s(w)`: the smallest s with `w ∈ s·GLS`.
    pub s: f64,
    /// A set of contact wrenches (each in its 𝓕ᵢ⁺) with `Σ Gᵢ fᵢ = w` and `fᵢᵀAᵢfᵢ ≤ s²`.
    pub forces: Vec<Vector3<f64>>,
    /// `∂s/∂w` (frame 𝓑⁺): by the envelope theorem on `s(w) = max_y wᵀy / h(y)` it is
    /// `s·y*` with the dual optimum scaled to `wᵀy* = 1`, so `∇s·w = s` (s is a gauge).
    /// Zero at `w = 0`, where it is a subgradient.
    pub gradient: Vector3<f64>,
    /// Which solver produced it.
    pub method: UtilizationMethod,
}
