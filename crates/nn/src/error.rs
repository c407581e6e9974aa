//! The one error type of `neuromotor-nn`.

/// What can go wrong building, loading or training a network.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NnError {
    /// The network spec is inconsistent; `field` says where (e.g. `nodes[2].inputs[0]`).
    #[error("network spec: {field}: {message}")]
    Spec {
        /// Path of the offending field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A spec or model file could not be parsed.
    #[error("{file}: {message}")]
    Parse {
        /// File name (or `<string>`).
        file: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// The file was written by a newer version of the format.
    #[error("{file}: format version {found} is newer than the supported {supported}")]
    Version {
        /// File name.
        file: String,
        /// Version in the file.
        found: u32,
        /// Newest version this build reads.
        supported: u32,
    },
    /// A buffer has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    Dimension {
        /// Which argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A training sample holds a non-finite value.
    #[error("{what} sample {sample}, column {column}: value {value} is not finite")]
    NonFiniteData {
        /// `input` or `target`.
        what: &'static str,
        /// Row.
        sample: usize,
        /// Column.
        column: usize,
        /// The value.
        value: f64,
    },
    /// Training diverged; the network keeps the last finite weights.
    #[error("training diverged at iteration {iteration} (error {error}); the last finite weights were kept")]
    Diverged {
        /// Iteration at which it happened.
        iteration: usize,
        /// The offending error value.
        error: f64,
    },
    /// A setting is out of range.
    #[error("invalid setting '{field}': {message}")]
    Config {
        /// The setting.
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// File I/O.
    #[error("{path}: {cause}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The error.
        cause: std::io::Error,
    },
}

/// `Result` with [`NnError`].
pub type Result<T, E = NnError> = std::result::Result<T, E>;

/// `Err(Dimension)` unless `got == expected`.
pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<()> {
    if got == expected {
        Ok(())
    } else {
        Err(NnError::Dimension { what, expected, got })
    }
}
