//! [`CloudError`]: what a point-cloud transform refused, naming the file.

use super::Format;
use std::path::{Path, PathBuf};

/// Why [`transform_file`](super::transform_file) failed. Every variant names the file it is
/// about; when one is returned, nothing was left in the output's folder (no output, no
/// temporary file) and an existing output file is as it was.
#[derive(Debug)]
#[non_exhaustive]
pub enum CloudError {
    /// The file's extension is not `.las`, `.laz`, `.ply` or `.pcd` (any case).
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// The output's format cannot be written from the input's (only LAS <-> LAZ converts).
    Conversion {
        /// The input file.
        input: PathBuf,
        /// Its format.
        from: Format,
        /// The output file.
        output: PathBuf,
        /// Its format.
        to: Format,
    },
    /// Input and output are the same file (compared as canonical paths, and by device and
    /// inode on Unix).
    SameFile {
        /// The file.
        path: PathBuf,
    },
    /// The motion is not a finite unit dual quaternion.
    NotRigid {
        /// What is wrong with it.
        what: String,
    },
    /// The file could not be opened, read, written or renamed.
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file ends before the data its header promises.
    Truncated {
        /// The file.
        path: PathBuf,
        /// What was promised and where the data ends.
        what: String,
    },
    /// The file is not a valid file of its format.
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong, and where.
        what: String,
    },
    /// A valid file that this crate does not handle (binary_compressed PCD, say).
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What is not supported.
        what: String,
    },
    /// A transformed coordinate cannot be stored in the output (beyond the LAS integer range
    /// at the file's scale, even with a new offset).
    Overflow {
        /// The output file.
        path: PathBuf,
        /// Which point and coordinate.
        what: String,
    },
    /// The engine refused a call (a bug in this module if it ever happens: lengths are ours).
    Engine(crate::Error),
}

impl CloudError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        CloudError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    pub(crate) fn malformed(path: &Path, what: impl Into<String>) -> Self {
        CloudError::Malformed {
            path: path.to_path_buf(),
            what: what.into(),
        }
    }

    pub(crate) fn truncated(path: &Path, what: impl Into<String>) -> Self {
        CloudError::Truncated {
            path: path.to_path_buf(),
            what: what.into(),
        }
    }

    pub(crate) fn unsupported(path: &Path, what: impl Into<String>) -> Self {
        CloudError::Unsupported {
            path: path.to_path_buf(),
            what: what.into(),
        }
    }

    /// The file this error is about (the input for a conversion refused).
    #[must_use]
    pub fn path(&self) -> Option<&Path> {
        match self {
            CloudError::UnknownFormat { path }
            | CloudError::SameFile { path }
            | CloudError::Io { path, .. }
            | CloudError::Truncated { path, .. }
            | CloudError::Malformed { path, .. }
            | CloudError::Unsupported { path, .. }
            | CloudError::Overflow { path, .. } => Some(path),
            CloudError::Conversion { input, .. } => Some(input),
            CloudError::NotRigid { .. } | CloudError::Engine(_) => None,
        }
    }
}

impl core::fmt::Display for CloudError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            CloudError::UnknownFormat { path } => write!(
                f,
                "{}: unknown point-cloud format (expected the extension .las, .laz, .ply or .pcd)",
                path.display()
            ),
            CloudError::Conversion {
                input,
                from,
                output,
                to,
            } => write!(
                f,
                "{} ({from}) cannot be written as {} ({to}): only LAS <-> LAZ converts; \
                 give the output the input's extension",
                input.display(),
                output.display()
            ),
            CloudError::SameFile { path } => write!(
                f,
                "{}: input and output are the same file (write to another file)",
                path.display()
            ),
            CloudError::NotRigid { what } => write!(f, "the motion is not rigid: {what}"),
            CloudError::Io { path, source } => write!(f, "{}: {source}", path.display()),
            CloudError::Truncated { path, what } => {
                write!(f, "{}: truncated file: {what}", path.display())
            }
            CloudError::Malformed { path, what } => {
                write!(f, "{}: malformed file: {what}", path.display())
            }
            CloudError::Unsupported { path, what } => {
                write!(f, "{}: not supported: {what}", path.display())
            }
            CloudError::Overflow { path, what } => {
                write!(f, "{}: coordinate out of range: {what}", path.display())
            }
            CloudError::Engine(e) => write!(f, "engine: {e}"),
        }
    }
}

impl std::error::Error for CloudError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            CloudError::Io { source, .. } => Some(source),
            CloudError::Engine(e) => Some(e),
            _ => None,
        }
    }
}

impl From<crate::Error> for CloudError {
    fn from(e: crate::Error) -> Self {
        CloudError::Engine(e)
    }
}
