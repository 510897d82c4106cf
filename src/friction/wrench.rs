//! The wrench map G(r_f) of eq. 11.
use nalgebra::{Matrix3, Vector2, Vector3};

/// `G(r_f)` (eq. 11): maps a wrench `[f_x, f_y, m_z]` about the contact centre (frame 𝓕⁺) to the
/// wrench about the object CM (frame 𝓑⁺). `r_f = [x_rf, y_rf]` is the contact position relative
/// to the CM, in world-aligned axes. `Gᵀ` maps the object twist at its CM to the velocity of the
/// object's material point under the contact.
pub fn wrench_map(r_f: &Vector2<f64>) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, -r_f.y, r_f.x, 1.0)
}

/// `G(r_f) f` without forming the matrix.
pub fn transform_wrench_to_body(r_f: &Vector2<f64>, f: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(f.x, f.y, f.z - r_f.y * f.x + r_f.x * f.y)
}
