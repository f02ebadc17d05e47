//! From 3x3 matrices to rotations: the polar (nearest) rotation, and why a matrix is not a
//! rotation times a uniform scale.
//!
//! This file provides:
//! - [`MatrixError`], the reason a matrix conversion refused its input (non-finite, not affine,
//!   singular, a reflection, a non-uniform scale or shear);
//! - for `Mat3` and `DMat3` from one macro body (crate-internal): the classification of a
//!   3x3 matrix as `s R` (a positive uniform scale `s` times a rotation `R`), and the
//!   rotation of its polar decomposition `M = R H` (`R` the nearest rotation to `M` in the
//!   Frobenius norm when `det M > 0`), by Higham's scaled Newton iteration
//!   `X ← ½ (γ X + (γ X)⁻ᵀ)`, `γ = (‖X⁻¹‖_F / ‖X‖_F)^½` (N. J. Higham, *Computing the polar
//!   decomposition, with applications*, SIAM J. Sci. Stat. Comput. 7 (1986)). For `M = s R`
//!   the first step gives `R` and the second confirms it.

use glam::{DMat3, Mat3};

/// Why a matrix is not a rigid motion (or a rigid motion with a uniform scale): the error of
/// the `try_` matrix conversions ([`DDualQuat::try_split_mat4`](crate::DDualQuat::try_split_mat4)
/// and friends).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum MatrixError {
    /// A component is NaN or infinite.
    NonFinite,
    /// A 4x4 matrix whose last row is not `(0, 0, 0, 1)` (a projective transform).
    NotAffine,
    /// The 3x3 part is singular (or nearly: its determinant is below the tolerance relative to
    /// the cube of its scale).
    Singular,
    /// The 3x3 part has a negative determinant: it mirrors, which no rotation does.
    Reflection,
    /// The 3x3 part is not a rotation times a uniform scale: a non-uniform scale or a shear.
    NotUniform,
}

impl core::fmt::Display for MatrixError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            MatrixError::NonFinite => "the matrix has a NaN or infinite component",
            MatrixError::NotAffine => "the matrix's last row is not (0, 0, 0, 1)",
            MatrixError::Singular => "the matrix's 3x3 part is singular",
            MatrixError::Reflection => "the matrix's 3x3 part is a reflection (determinant < 0)",
            MatrixError::NotUniform => "the matrix's 3x3 part has a non-uniform scale or a shear",
        })
    }
}

impl std::error::Error for MatrixError {}

macro_rules! impl_polar {
    ($classify:ident, $polar:ident, $mat3:ident, $t:ident) => {
        /// `Ok(s)` when `m` is `s R` with `s > 0` and `R` a rotation, each entry of
        /// `(m / s)ᵀ (m / s) − I` within `eps` (singular: `|det m| ≤ eps (‖m‖_F / √3)³`);
        /// otherwise why not.
        pub(crate) fn $classify(m: &$mat3, eps: $t) -> Result<$t, MatrixError> {
            if !m.is_finite() {
                return Err(MatrixError::NonFinite);
            }
            let f2 =
                m.x_axis.length_squared() + m.y_axis.length_squared() + m.z_axis.length_squared();
            // (‖m‖_F / √3)³: equal to |det m| exactly when all singular values are equal.
            let cube = (f2 / 3.0) * (f2 / 3.0).sqrt();
            let det = m.determinant();
            if cube.is_nan() || cube <= 0.0 || det.abs() <= eps * cube {
                return Err(MatrixError::Singular);
            }
            if det < 0.0 {
                return Err(MatrixError::Reflection);
            }
            let s = det.cbrt();
            let x = *m * (1.0 / s);
            let e = (x.transpose() * x - $mat3::IDENTITY).abs();
            let worst = e
                .x_axis
                .max_element()
                .max(e.y_axis.max_element())
                .max(e.z_axis.max_element());
            if worst > eps {
                return Err(MatrixError::NotUniform);
            }
            Ok(s)
        }

        /// The rotation `R` of the polar decomposition `m = R H` (the nearest rotation to `m`)
        /// for `det m > 0`; a matrix of NaN for a singular, mirroring or non-finite `m`.
        pub(crate) fn $polar(m: &$mat3) -> $mat3 {
            let nan = $mat3::from_cols_array(&[$t::NAN; 9]);
            let det = m.determinant();
            if det.is_nan() || det <= 0.0 || !m.is_finite() {
                return nan;
            }
            let mut x = *m;
            for _ in 0..32 {
                let xi = x.inverse();
                let fx = (x.x_axis.length_squared()
                    + x.y_axis.length_squared()
                    + x.z_axis.length_squared())
                .sqrt();
                let fi = (xi.x_axis.length_squared()
                    + xi.y_axis.length_squared()
                    + xi.z_axis.length_squared())
                .sqrt();
                let g = (fi / fx).sqrt();
                let next = (x * g + xi.transpose() * (1.0 / g)) * 0.5;
                let d = (next - x).abs();
                let change = d
                    .x_axis
                    .max_element()
                    .max(d.y_axis.max_element())
                    .max(d.z_axis.max_element());
                x = next;
                // Quadratic convergence: a step that changed less than √ε leaves an error
                // below ε (and NaN stops too).
                if change.is_nan() || change <= $t::EPSILON.sqrt() {
                    break;
                }
            }
            if x.is_finite() {
                x
            } else {
                nan
            }
        }
    };
}

impl_polar!(classify_f32, polar_rotation_f32, Mat3, f32);
impl_polar!(classify_f64, polar_rotation_f64, DMat3, f64);
