//! The crate's error type for the batch engine.

use crate::kernel::Backend;

/// What a batch call or a batch constructor refused, and why.
///
/// Every batch entry point checks its inputs up front and returns one of these before it
/// touches any output, so a failed call leaves the outputs as they were.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// Two batches that must have the same length do not.
    LengthMismatch {
        /// The length the call needed (the length of the first input).
        expected: usize,
        /// The length it got.
        found: usize,
    },
    /// The backend was asked for by name or value but this CPU cannot run it.
    BackendUnavailable(Backend),
    /// `DUALQUAT_BACKEND` or [`Backend::from_str`](core::str::FromStr) got a name that is not
    /// `reference`, `portable`, `avx2` or `avx512`.
    UnknownBackend(String),
    /// An interleaved buffer whose stride is below 3 or whose length is not a multiple of it.
    BadStride {
        /// The stride asked for, in `f32`s.
        stride: usize,
        /// The length of the buffer, in `f32`s.
        len: usize,
    },
    /// A strided view (`offset`, `stride`, `count`) that runs past the end of its buffer:
    /// its last element needs `needed` floats, the buffer has `len`.
    OutOfBounds {
        /// Floats the view needs: `offset + (count - 1) * stride + 3`.
        needed: usize,
        /// Floats the buffer has.
        len: usize,
    },
    // ---- skinning: errors of `crate::skinning` ----
    /// A skin refers to a joint the palette does not have: the skin's largest joint index is
    /// `joint`, the palette has `palette_len` joints.
    JointOutOfRange {
        /// The offending joint index.
        joint: usize,
        /// Joints in the palette (or the palette length the skin was built for).
        palette_len: usize,
    },
    /// A vertex's weights are unusable: `reason` says which rule they break (not finite,
    /// negative, all zero).
    BadWeights {
        /// The vertex.
        vertex: usize,
        /// What is wrong with its weights.
        reason: &'static str,
    },
    /// A joint matrix that dual-quaternion skinning cannot represent (a reflection, a
    /// non-uniform scale or shear, a singular or non-finite matrix).
    UnsupportedJoint {
        /// The joint's index in the palette.
        joint: usize,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// Skin data that cannot be used (inconsistent lengths, influence count out of 1..=4, an
    /// interleaved layout that does not fit its buffer, ...).
    InvalidSkin(String),
    /// A glTF file that cannot be loaded (malformed, truncated, or using a feature the
    /// loader refuses, such as sparse accessors or morph targets).
    Gltf(String),
    /// Item `item` of a batch call failed with `error` (a batch call's error that only
    /// running the item finds, such as [`Error::UnsupportedJoint`] of its palette).
    InItem {
        /// The item's index in the batch.
        item: usize,
        /// What went wrong with it.
        error: Box<Error>,
    },
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Error::LengthMismatch { expected, found } => {
                write!(
                    f,
                    "length mismatch: expected {expected} elements, found {found}"
                )
            }
            Error::BackendUnavailable(b) => {
                write!(f, "backend `{b}` is not available on this CPU (available: ")?;
                let mut first = true;
                for a in Backend::ALL.iter().filter(|a| a.is_available()) {
                    if !first {
                        write!(f, ", ")?;
                    }
                    first = false;
                    write!(f, "{a}")?;
                }
                write!(f, ")")
            }
            Error::UnknownBackend(name) => write!(
                f,
                "unknown backend `{name}` (expected reference, portable, avx2 or avx512)"
            ),
            Error::BadStride { stride, len } => write!(
                f,
                "bad interleaved layout: stride {stride} (must be >= 3) with {len} floats \
                 (must be a multiple of the stride)"
            ),
            Error::OutOfBounds { needed, len } => write!(
                f,
                "strided view runs past its buffer: it needs {needed} floats, the buffer has {len}"
            ),
            Error::JointOutOfRange { joint, palette_len } => write!(
                f,
                "joint index {joint} is outside the palette of {palette_len} joints"
            ),
            Error::BadWeights { vertex, reason } => {
                write!(f, "vertex {vertex}: bad skinning weights ({reason})")
            }
            Error::UnsupportedJoint { joint, reason } => write!(
                f,
                "joint {joint} cannot be used for dual-quaternion skinning: {reason}"
            ),
            Error::InvalidSkin(m) => write!(f, "invalid skin: {m}"),
            Error::Gltf(m) => write!(f, "glTF: {m}"),
            Error::InItem { item, error } => write!(f, "batch item {item}: {error}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::InItem { error, .. } => Some(error.as_ref()),
            _ => None,
        }
    }
}

/// `Ok(())` when `found == expected`.
#[inline]
pub(crate) fn check_len(expected: usize, found: usize) -> Result<(), Error> {
    if expected == found {
        Ok(())
    } else {
        Err(Error::LengthMismatch { expected, found })
    }
}

/// The floats of `buf` that a strided view of `count` elements (x of element `i` at
/// `offset + i * stride`, three floats an element) covers, checked: a stride below 3 is
/// [`Error::BadStride`], a view past the end [`Error::OutOfBounds`].
pub(crate) fn strided_window(
    len: usize,
    offset: usize,
    stride: usize,
    count: usize,
) -> Result<core::ops::Range<usize>, Error> {
    if count == 0 {
        return Ok(0..0);
    }
    if stride < 3 {
        return Err(Error::BadStride { stride, len });
    }
    let needed = (count - 1)
        .checked_mul(stride)
        .and_then(|v| v.checked_add(offset))
        .and_then(|v| v.checked_add(3))
        .ok_or(Error::OutOfBounds {
            needed: usize::MAX,
            len,
        })?;
    if needed > len {
        return Err(Error::OutOfBounds { needed, len });
    }
    Ok(offset..needed)
}
