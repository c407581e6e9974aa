//! Atomic file output: write to a staging file in the target directory, flush it to disk,
//! rename it over the target, then flush the directory — so that a reader (or a crash, a
//! power loss or a `kill -9` at any point) finds the old file or the new one, never a torn one.
//!
//! Staging files are named `.NAME.PID.neuromotor-tmp`. A process killed between staging and
//! rename leaves its staging file; every later write into the same folder removes those of
//! processes that no longer run, so nothing accumulates.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context as _;

const SUFFIX: &str = ".neuromotor-tmp";

/// Removes the staging files in `dir` of processes that have ended (Linux: no `/proc/PID`;
/// elsewhere nothing is removed).
fn sweep(dir: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(stem) = name.strip_suffix(SUFFIX) else { continue };
        let Some(pid) = stem.rsplit('.').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// A staged file: removed on drop unless renamed into place.
struct Staged {
    tmp: PathBuf,
    done: bool,
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

fn dir_of(path: &Path) -> &Path {
    path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

/// `bytes` written and flushed to a staging file beside `path` (its directory created).
fn stage(path: &Path, bytes: &[u8]) -> anyhow::Result<Staged> {
    let dir = dir_of(path);
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    sweep(dir);
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let staged =
        Staged { tmp: dir.join(format!(".{name}.{}{SUFFIX}", std::process::id())), done: false };
    let mut f = std::fs::File::create(&staged.tmp)
        .with_context(|| format!("creating a staging file in {}", dir.display()))?;
    f.write_all(bytes).with_context(|| format!("writing {}", path.display()))?;
    f.sync_all().with_context(|| format!("flushing {} to disk", path.display()))?;
    Ok(staged)
}

/// Renames a staged file over `path` and flushes the directory entry.
fn commit(mut staged: Staged, path: &Path) -> anyhow::Result<()> {
    std::fs::rename(&staged.tmp, path)
        .with_context(|| format!("renaming into {}", path.display()))?;
    staged.done = true;
    // The rename itself reaches the disk when the directory is flushed (POSIX; a directory
    // cannot be opened for this on Windows, where the rename is already durable).
    if cfg!(unix) {
        if let Ok(d) = std::fs::File::open(dir_of(path)) {
            d.sync_all().with_context(|| format!("flushing {}", dir_of(path).display()))?;
        }
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically (never a half-written file).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    commit(stage(path, bytes)?, path)
}

/// Writes a set of files as one result: every file is written and flushed to a staging file
/// beside its target first, and only when all are written are they renamed into place (a
/// failure before the renames leaves the earlier set untouched).
pub(crate) fn write_set(files: &[(PathBuf, String)]) -> anyhow::Result<()> {
    let staged = files
        .iter()
        .map(|(path, text)| Ok((stage(path, text.as_bytes())?, path)))
        .collect::<anyhow::Result<Vec<_>>>()?;
    for (s, path) in staged {
        commit(s, path)?;
    }
    Ok(())
}
