//! # neuromotor-files
//!
//! Atomic file output, the one implementation every crate of neuromotor writes through: the
//! bytes go to a staging file in the target's directory, are flushed to disk, renamed over the
//! target, and the directory is flushed — so a reader (or a crash, a power loss, a `kill -9` at
//! any point) finds the old file or the new one, never a torn one.
//!
//! - [`write_atomic`]: one file.
//! - [`write_set`]: several files as one result — all staged first, then all renamed (a
//!   failure before the renames leaves the earlier set untouched).
//!
//! A target that exists but is no regular file — a device such as `/dev/null` or `/dev/stdout`,
//! a FIFO — is written straight into instead: renaming over it would put a regular file where
//! the device was (as root, `/dev/null` itself, after which every `2>/dev/null` of the machine
//! writes into a file and every read of it returns that text). A symbolic link is followed: the
//! file it names is replaced, the link stays.
//!
//! Staging files are named `.NAME.PID.neuromotor-tmp`. A process killed between staging and
//! rename leaves its staging file; every later write into the same folder removes those of
//! processes that no longer run (on Linux, where `/proc` tells), so nothing accumulates.
//!
//! A leaf crate (no dependency but `thiserror`), so that the network engine, which depends on
//! no other crate of the workspace, writes its files the same way as the others.
//!
//! ```
//! let dir = std::env::temp_dir().join(format!("neuromotor-files-doc-{}", std::process::id()));
//! let path = dir.join("a.txt");
//! neuromotor_files::write_atomic(&path, b"one").unwrap();
//! neuromotor_files::write_set(&[(path.clone(), b"two".to_vec())]).unwrap();
//! assert_eq!(std::fs::read(&path).unwrap(), b"two");
//! assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1); // no staging file left
//! std::fs::remove_dir_all(&dir).unwrap();
//! ```

#![deny(missing_docs)]

use std::io::Write;
use std::path::{Path, PathBuf};

/// The suffix of staging files.
pub const STAGING_SUFFIX: &str = ".neuromotor-tmp";

/// A write that failed: the step, the file, and the operating system's reason.
#[derive(Debug, thiserror::Error)]
#[error("{step} {}: {cause}", .path.display())]
pub struct WriteError {
    /// What was being done (`creating`, `writing`, `flushing`, `renaming into`).
    pub step: &'static str,
    /// The file or directory it was done to.
    pub path: PathBuf,
    /// The I/O error.
    #[source]
    pub cause: std::io::Error,
}

impl From<WriteError> for std::io::Error {
    /// The same kind of I/O error, its message naming the step and the file.
    fn from(e: WriteError) -> Self {
        std::io::Error::new(e.cause.kind(), e.to_string())
    }
}

fn failed<'a>(
    step: &'static str,
    path: &'a Path,
) -> impl FnOnce(std::io::Error) -> WriteError + 'a {
    move |cause| WriteError { step, path: path.to_path_buf(), cause }
}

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
        let Some(stem) = name.strip_suffix(STAGING_SUFFIX) else { continue };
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
fn stage(path: &Path, bytes: &[u8]) -> Result<Staged, WriteError> {
    let dir = dir_of(path);
    std::fs::create_dir_all(dir).map_err(failed("creating", dir))?;
    sweep(dir);
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let staged = Staged {
        tmp: dir.join(format!(".{name}.{}{STAGING_SUFFIX}", std::process::id())),
        done: false,
    };
    let mut f = std::fs::File::create(&staged.tmp).map_err(failed("creating", &staged.tmp))?;
    f.write_all(bytes).map_err(failed("writing", path))?;
    f.sync_all().map_err(failed("flushing", path))?;
    Ok(staged)
}

/// Renames a staged file over `path` and flushes the directory entry.
fn commit(mut staged: Staged, path: &Path) -> Result<(), WriteError> {
    std::fs::rename(&staged.tmp, path).map_err(failed("renaming into", path))?;
    staged.done = true;
    // The rename itself reaches the disk when the directory is flushed (POSIX; a directory
    // cannot be opened for this on Windows, where the rename is already durable).
    if cfg!(unix) {
        if let Ok(d) = std::fs::File::open(dir_of(path)) {
            d.sync_all().map_err(failed("flushing", dir_of(path)))?;
        }
    }
    Ok(())
}

/// Where a write to `path` goes.
enum Target {
    /// A regular file (or none yet): staged beside it and renamed over it.
    Replace(PathBuf),
    /// A device, FIFO or socket: written into directly, never replaced.
    Stream(PathBuf),
}

impl Target {
    fn of(path: &Path) -> Target {
        // `metadata` follows symbolic links, so `/dev/stdout` is the pipe or terminal it names.
        match std::fs::metadata(path) {
            Ok(m) if !m.is_file() && !m.is_dir() => Target::Stream(path.to_path_buf()),
            Ok(m) if m.is_file() && path.is_symlink() => {
                Target::Replace(std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()))
            }
            _ => Target::Replace(path.to_path_buf()),
        }
    }
}

/// `bytes` written into an existing device or FIFO (a `File` has no buffer to flush).
fn stream(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let mut f =
        std::fs::OpenOptions::new().write(true).open(path).map_err(failed("opening", path))?;
    f.write_all(bytes).map_err(failed("writing", path))
}

/// Writes `bytes` to `path` atomically (never a half-written file); the directory is created
/// when missing. A device or FIFO at `path` is written into, not replaced.
///
/// # Errors
/// The step that failed, with the file and the I/O error; the staging file is removed.
pub fn write_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), WriteError> {
    match Target::of(path.as_ref()) {
        Target::Replace(path) => commit(stage(&path, bytes)?, &path),
        Target::Stream(path) => stream(&path, bytes),
    }
}

/// Writes a set of files as one result: every file is written and flushed to a staging file
/// beside its target first, and only when all are written are they renamed into place (devices
/// and FIFOs among the targets are written then, in order).
///
/// # Errors
/// As [`write_atomic`]; a failure while staging leaves every target as it was.
pub fn write_set<B: AsRef<[u8]>>(files: &[(PathBuf, B)]) -> Result<(), WriteError> {
    let staged = files
        .iter()
        .map(|(path, bytes)| {
            Ok(match Target::of(path) {
                Target::Replace(path) => (Some(stage(&path, bytes.as_ref())?), path, bytes),
                Target::Stream(path) => (None, path, bytes),
            })
        })
        .collect::<Result<Vec<_>, WriteError>>()?;
    for (s, path, bytes) in staged {
        match s {
            Some(s) => commit(s, &path)?,
            None => stream(&path, bytes.as_ref())?,
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fresh_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("neuromotor-files-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn writes_replaces_and_leaves_nothing_behind() {
        let dir = fresh_dir("replace");
        let p = dir.join("a.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        // A folder where the file should be: an error naming it, and no staging file left.
        std::fs::create_dir(dir.join("sub")).unwrap();
        let e = write_atomic(dir.join("sub"), b"x").unwrap_err();
        assert!(e.to_string().contains("sub"), "{e}");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_set_that_fails_while_staging_changes_nothing() {
        let dir = fresh_dir("set");
        let (a, b) = (dir.join("a"), dir.join("b"));
        write_set(&[(a.clone(), "old a"), (b.clone(), "old b")]).unwrap();
        // The second target's folder is a file, so staging it fails after `a` was staged:
        // nothing may be renamed, and `a`'s staging file must be gone.
        let blocked = dir.join("a").join("x");
        assert!(write_set(&[(a.clone(), "new a"), (blocked, "x")]).is_err());
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "old b");
        let staging = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().ends_with(STAGING_SUFFIX))
            .count();
        assert_eq!(staging, 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_device_or_fifo_is_written_into_never_replaced() {
        use std::os::unix::fs::FileTypeExt;
        // The null device stays a device (as root, renaming over it would make it a file).
        if std::fs::metadata("/dev/null").is_ok_and(|m| m.file_type().is_char_device()) {
            write_atomic("/dev/null", b"gone").unwrap();
            write_set(&[(PathBuf::from("/dev/null"), b"gone")]).unwrap();
            let m = std::fs::symlink_metadata("/dev/null").unwrap();
            assert!(m.file_type().is_char_device(), "/dev/null is now {:?}", m.file_type());
        }
        // A FIFO: its reader gets the bytes, and it is still a FIFO afterwards. The reader
        // answers through a channel with a deadline: a FIFO renamed over would leave it blocked
        // for ever, and the test must fail then, not hang.
        let dir = fresh_dir("fifo");
        let fifo = dir.join("pipe");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let (tx, rx) = std::sync::mpsc::channel();
            let path = fifo.clone();
            std::thread::spawn(move || tx.send(std::fs::read(path).unwrap()));
            write_atomic(&fifo, b"through").unwrap();
            let read = rx.recv_timeout(std::time::Duration::from_secs(10));
            assert_eq!(read.expect("the FIFO's reader got nothing in 10 s"), b"through");
            assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
            assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_link_is_followed_and_kept() {
        let dir = fresh_dir("link");
        let (file, link) = (dir.join("model.json"), dir.join("current.json"));
        std::fs::write(&file, b"old").unwrap();
        std::os::unix::fs::symlink(&file, &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read(&file).unwrap(), b"new");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn staging_files_of_ended_processes_are_swept() {
        let dir = fresh_dir("sweep");
        // A PID above the kernel's maximum never runs.
        let stale = dir.join(format!(".a.json.4194399{STAGING_SUFFIX}"));
        std::fs::write(&stale, b"torn").unwrap();
        write_atomic(dir.join("a.json"), b"whole").unwrap();
        assert_eq!(stale.exists(), !Path::new("/proc/self").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
