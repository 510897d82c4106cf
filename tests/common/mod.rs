//! Shared helpers for the integration tests.
#![allow(dead_code)]
use nalgebra::{Vector2, Vector3};
use slidegrasp::friction::{Contact, EllipsoidLs, GraspLimitSurface};

/// A small deterministic generator (xorshift64*), so every test run sees the same cases.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let u = (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    pub fn vec3(&mut self, scale: [f64; 3]) -> Vector3<f64> {
        Vector3::new(
            self.uniform(-1.0, 1.0) * scale[0],
            self.uniform(-1.0, 1.0) * scale[1],
            self.uniform(-1.0, 1.0) * scale[2],
        )
    }
}

/// An isotropic soft-finger LS: `s₁ = s₂ = μ f_N`, `s₃ = c a μ f_N`.
pub fn soft_finger(mu_fn: f64, a: f64) -> EllipsoidLs {
    EllipsoidLs::from_semi_axes(mu_fn, mu_fn, 0.63 * a * mu_fn).unwrap()
}

/// The four-finger grasp of Fig. 8: three fingers on one side in a row, one opposite.
pub fn four_finger_grasp() -> GraspLimitSurface {
    let a = 0.01;
    let contacts = vec![
        Contact {
            r_f: Vector2::new(-0.03, 0.02),
            ls: soft_finger(0.3, a),
        },
        Contact {
            r_f: Vector2::new(0.0, 0.02),
            ls: soft_finger(0.3, a),
        },
        Contact {
            r_f: Vector2::new(0.03, 0.02),
            ls: soft_finger(0.3, a),
        },
        Contact {
            r_f: Vector2::new(0.0, -0.025),
            ls: soft_finger(0.9, 1.5 * a),
        },
    ];
    GraspLimitSurface::new(contacts).unwrap()
}

/// Runs the `slidegrasp` binary with `args`: exit code, stdout, stderr.
pub fn run_cli(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_slidegrasp"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
