//! §VIII + App. B: the pinch pressure model balances the plate, holds exactly up to γ_max,
//! and the sheared ellipsoid A(γ) tracks the numerically integrated limit surface.
use nalgebra::{Vector2, Vector3};
use slidegrasp::Error;
use slidegrasp::pinch::{
    Cor, Finger, PinchParams, kappa, limit_surface, limit_surface_local, numeric_limit_surface,
};

fn table2() -> PinchParams {
    PinchParams::default()
}

/// Midpoint-rule points on the pad disk (polar grid) with area weights.
fn disk(a: f64, n: usize) -> Vec<(Vector2<f64>, f64)> {
    let mut out = Vec::new();
    let (dr, dt) = (a / n as f64, std::f64::consts::TAU / (2 * n) as f64);
    for i in 0..n {
        for j in 0..2 * n {
            let (r, t) = ((i as f64 + 0.5) * dr, (j as f64 + 0.5) * dt);
            out.push((Vector2::new(r * t.cos(), r * t.sin()), r * dr * dt));
        }
    }
    out
}

#[test]
fn table_ii_forces() {
    let p = table2();
    assert!((p.f_g() - (-0.4802)).abs() < 1e-12, "f_g = -m g cos α");
    assert!((p.f_n1() - (-2.058_823_529)).abs() < 1e-8, "eq. 27");
    assert!((p.f_n2() - 2.539_023_529).abs() < 1e-8, "eq. 37");
    assert!((p.f_n1() + p.f_n2() + p.f_g()).abs() < 1e-15, "eq. 33");
}

#[test]
fn gamma_max_is_1_279_a_with_the_papers_rounded_weight() {
    // App. B substitutes f_g = −0.5 N (the only place the paper rounds m g).
    let p = PinchParams {
        m: 0.5 / 9.8,
        ..table2()
    };
    assert!((p.f_g() + 0.5).abs() < 1e-15);
    let ratio = p.gamma_max() / p.a;
    assert!((ratio - 1.279).abs() < 5e-4, "γ_max = {ratio} a");
    // With Table II's f_g = −0.480 N the bound is larger.
    assert!((table2().gamma_max() / table2().a - 1.3218).abs() < 1e-3);
}

#[test]
fn pressures_balance_force_and_moment() {
    let p = table2();
    for gamma in [0.0, 0.01, 0.02, p.gamma_max()] {
        let pts = disk(p.a, 200);
        let f1: f64 = pts.iter().map(|(r, w)| p.p1(r) * w).sum();
        let f2: f64 = pts.iter().map(|(r, w)| p.p2(gamma, r) * w).sum();
        // moment about the CM: r_o = [x_r, y_r + γ] (eq. 31-32)
        let m1: f64 = pts.iter().map(|(r, w)| (r.y + gamma) * p.p1(r) * w).sum();
        let m2: f64 = pts
            .iter()
            .map(|(r, w)| (r.y + gamma) * p.p2(gamma, r) * w)
            .sum();
        assert!(
            (f1 - p.f_n1()).abs() < 1e-4 * p.f_n1().abs(),
            "eq. 27: {f1}"
        );
        assert!((f2 - p.f_n2()).abs() < 1e-4 * p.f_n2(), "eq. 30: {f2}");
        assert!((f1 + f2 + p.f_g()).abs() < 1e-3, "eq. 33");
        assert!(
            (m1 + m2).abs() < 1e-4 * p.f_n2() * p.a,
            "eq. 34 at γ = {gamma}: {}",
            m1 + m2
        );
    }
}

#[test]
fn bottom_pressure_is_nonnegative_exactly_up_to_gamma_max() {
    let p = table2();
    let gmax = p.gamma_max();
    for k in 0..=40 {
        let gamma = 1.5 * gmax * k as f64 / 40.0;
        // the minimum of a linear pressure on the disk is at the rim; sample it densely
        let min_p = (0..3600)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / 3600.0;
                p.p2(gamma, &(Vector2::new(t.cos(), t.sin()) * p.a))
            })
            .fold(f64::INFINITY, f64::min);
        assert_eq!(
            min_p >= -1e-9,
            gamma <= gmax,
            "γ = {gamma}, min p₂ = {min_p}"
        );
        assert_eq!(p.check_gamma(gamma).is_ok(), gamma <= gmax);
    }
    // eq. 21: at γ_max the spring load is exactly the bound; a lighter spring fails.
    assert!((p.spring_bound(gmax) - p.s).abs() < 1e-12);
    let lighter = PinchParams { s: 0.9 * p.s, ..p };
    assert!(lighter.gamma_max() < gmax);
    match p.check_gamma(1.01 * gmax) {
        Err(Error::GammaBeyondMax { gamma_max, .. }) => assert_eq!(gamma_max, gmax),
        other => panic!("{other:?}"),
    }
}

#[test]
fn numeric_moment_of_a_pure_translation_is_eq_47() {
    let p = table2();
    for gamma in [0.005, 0.015, 0.03] {
        // sliding velocity of the object relative to the pad along −x′: friction along +x′
        let pts = numeric_limit_surface(
            &p,
            Finger::Two,
            gamma,
            &[Cor::AtInfinity {
                beta: std::f64::consts::PI,
            }],
        )
        .unwrap();
        let f = pts[0];
        assert!(
            (f.x - p.mu * p.f_n2()).abs() < 1e-6,
            "f_x* = μ f_N2: {}",
            f.x
        );
        assert!(f.y.abs() < 1e-9);
        let mz_star = -p.mu * p.f_g() * gamma;
        assert!(
            (f.z - mz_star).abs() < 1e-3 * mz_star.abs(),
            "m_z* {} vs {mz_star}",
            f.z
        );
        assert!(
            (kappa(&p, Finger::Two, gamma) - mz_star / f.x).abs() < 1e-3 * mz_star.abs() / f.x,
            "eq. 48"
        );
    }
}

#[test]
fn pure_rotation_about_the_pad_centre_gives_two_thirds_a_mu_fn() {
    let p = table2();
    for finger in [Finger::One, Finger::Two] {
        let pts =
            numeric_limit_surface(&p, finger, 0.02, &[Cor::Finite { l_c: 0.0, psi: 0.0 }]).unwrap();
        let exact = 2.0 / 3.0 * p.a * p.mu * p.normal_force(finger);
        assert!(
            (pts[0].z.abs() - exact).abs() < 2e-3 * exact,
            "{finger:?}: {} vs {exact}",
            pts[0].z
        );
    }
}

#[test]
fn sheared_ellipsoid_tracks_the_numeric_limit_surface() {
    let p = table2();
    let cors = slidegrasp::pinch::cor_sweep(p.a);
    let mut worst_by_gamma = Vec::new();
    for k in 0..=10 {
        let gamma = p.gamma_max() * k as f64 / 10.0;
        let ls = limit_surface_local(&p, Finger::Two, gamma).unwrap();
        let pts = numeric_limit_surface(&p, Finger::Two, gamma, &cors).unwrap();
        let errs: Vec<f64> = pts.iter().map(|f| ls.radius(f) - 1.0).collect();
        let worst = errs.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        // Translations (COR at infinity) are exact by construction of s₁ and κ (eq. 44-48).
        for (cor, e) in cors.iter().zip(errs.chunks(2)) {
            if let Cor::AtInfinity { .. } = cor {
                assert!(e[0].abs() < 1e-3 && e[1].abs() < 1e-3, "γ = {gamma}: {e:?}");
            }
        }
        worst_by_gamma.push((gamma, worst));
    }
    // γ = 0: the worst point is the pure rotation, (2/3)/c − 1 = 5.8 % with c = 0.63.
    let (_, w0) = worst_by_gamma[0];
    assert!((w0 - (2.0 / 3.0 / 0.63 - 1.0)).abs() < 2e-3, "{w0}");
    // Measured: within 7 % for γ ≤ 0.7 γ_max (≈ 0.93 a); the error grows with γ to 8.6 % at
    // γ_max (1.32 a with f_g = −0.480 N); the paper's Fig. 22-23 show no figure to compare.
    for &(gamma, worst) in &worst_by_gamma {
        if gamma <= 0.7 * p.gamma_max() {
            assert!(worst < 0.07, "γ = {gamma}: {worst}");
        }
        assert!(worst < 0.09, "γ = {gamma}: {worst}");
    }
    let grows = worst_by_gamma.windows(2).skip(3).all(|w| w[1].1 >= w[0].1);
    assert!(grows, "{worst_by_gamma:?}");
}

#[test]
fn rotation_into_world_axes_follows_eq_51_52() {
    let p = table2();
    for phi in [0.0f64, 0.7, 2.0, -2.5] {
        let gamma = 0.025;
        let r_f = Vector2::new(phi.cos(), phi.sin()) * gamma;
        let world = limit_surface(&p, Finger::Two, &r_f).unwrap();
        let local = limit_surface_local(&p, Finger::Two, gamma).unwrap();
        // y′ points from the CM to the pad centre, x′ = y′ rotated by −90°.
        let y_p = Vector2::new(phi.cos(), phi.sin());
        let x_p = Vector2::new(phi.sin(), -phi.cos());
        for f in [
            Vector3::new(0.3, 0.1, 0.002),
            Vector3::new(-0.1, 0.35, -0.004),
        ] {
            let f_local = Vector3::new(f.xy().dot(&x_p), f.xy().dot(&y_p), f.z);
            assert!((world.radius(&f) - local.radius(&f_local)).abs() < 1e-12);
        }
    }
}

#[test]
fn bad_parameters_name_the_field() {
    let cases = [
        (
            PinchParams {
                m: -1.0,
                ..table2()
            },
            "m",
        ),
        (
            PinchParams {
                a: -0.01,
                ..table2()
            },
            "a",
        ),
        (
            PinchParams {
                mu: f64::NAN,
                ..table2()
            },
            "mu",
        ),
        (PinchParams { s: 1.0, ..table2() }, "s"),
        (
            PinchParams {
                alpha: 2.0,
                ..table2()
            },
            "alpha",
        ),
    ];
    for (p, field) in cases {
        match p.validate() {
            Err(Error::InvalidInput { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
}
