//! Atomic file output, through `neuromotor-files` (staging, flush, rename, directory flush;
//! stale staging files swept): the CLI's `anyhow` face of it.

use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` atomically (never a half-written file).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    Ok(neuromotor_files::write_atomic(path, bytes)?)
}

/// Writes a set of files as one result: every file is written and flushed to a staging file
/// beside its target first, and only when all are written are they renamed into place (a
/// failure before the renames leaves the earlier set untouched).
pub(crate) fn write_set(files: &[(PathBuf, String)]) -> anyhow::Result<()> {
    Ok(neuromotor_files::write_set(files)?)
}
