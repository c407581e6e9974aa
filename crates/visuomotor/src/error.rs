//! The error type of `neuromotor-visuomotor`.

/// What can go wrong.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VisuomotorError {
    /// A setting is out of range; `field` names it.
    #[error("invalid setting '{field}': {message}")]
    Config {
        /// The setting.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A model file could not be read.
    #[error("{file}: {message}")]
    Parse {
        /// File.
        file: String,
        /// What is wrong, naming the field.
        message: String,
    },
    /// The file's format version is newer than this build reads.
    #[error("{file}: format version {found} is newer than the supported {supported}")]
    Version {
        /// File.
        file: String,
        /// Found.
        found: u32,
        /// Supported.
        supported: u32,
    },
    /// File I/O.
    #[error("{path}: {cause}")]
    Io {
        /// Path.
        path: std::path::PathBuf,
        /// Error.
        cause: std::io::Error,
    },
    /// From the maps.
    #[error(transparent)]
    Som(#[from] neuromotor_som::SomError),
}

/// Result of this crate.
pub type Result<T> = std::result::Result<T, VisuomotorError>;

pub(crate) fn config(field: impl Into<String>, message: impl Into<String>) -> VisuomotorError {
    VisuomotorError::Config { field: field.into(), message: message.into() }
}
