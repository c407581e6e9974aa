//! Atomic file output: write to a temporary file in the target directory, then rename.

use std::io::Write;
use std::path::Path;

use anyhow::Context as _;

/// `bytes` written and flushed to a temporary file beside `path` (its directory created).
fn stage(path: &Path, bytes: &[u8]) -> anyhow::Result<tempfile::NamedTempFile> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut tmp = tempfile::NamedTempFile::new_in(dir)
        .with_context(|| format!("creating a temporary file in {}", dir.display()))?;
    tmp.write_all(bytes).with_context(|| format!("writing {}", path.display()))?;
    tmp.as_file().sync_all().with_context(|| format!("flushing {} to disk", path.display()))?;
    Ok(tmp)
}

/// Writes `bytes` to `path` atomically (never a half-written file).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    stage(path, bytes)?
        .persist(path)
        .with_context(|| format!("renaming into {}", path.display()))?;
    Ok(())
}

/// Writes a set of files as one result: every file is written and flushed to a temporary
/// beside its target first, and only when all are written are they renamed into place (a
/// failure before the renames leaves the earlier set untouched).
pub(crate) fn write_set(files: &[(std::path::PathBuf, String)]) -> anyhow::Result<()> {
    let staged = files
        .iter()
        .map(|(path, text)| Ok((stage(path, text.as_bytes())?, path)))
        .collect::<anyhow::Result<Vec<_>>>()?;
    for (tmp, path) in staged {
        tmp.persist(path).with_context(|| format!("renaming into {}", path.display()))?;
    }
    Ok(())
}
