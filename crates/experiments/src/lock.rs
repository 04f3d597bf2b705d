//! One writer per folder: a lock held for the whole run, a marker while the
//! folder is incomplete, and the removal of what an interrupted run left
//! half-written.
//!
//! `cargo xtask experiments`, `ablation` and `train` take the lock of their
//! output folder before any work, which also proves the folder writable
//! before hours of training or evaluation. The lock is an advisory file
//! lock (`std::fs::File::try_lock`, `flock` on Linux) on `<dir>/.lock`:
//! the kernel releases it when its process ends, however it ends, so a
//! crashed run never leaves a folder locked.

use std::fs::{self, File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

use thiserror::Error;

/// The lock file inside a locked folder; it holds the locking process's id.
pub const LOCK_FILE: &str = ".lock";

/// The marker of a run folder that is being written, or whose run was
/// interrupted; removed only when every file of the run is written.
pub const INCOMPLETE_FILE: &str = "INCOMPLETE";

/// Why a folder could not be locked or marked.
#[derive(Debug, Error)]
pub enum LockError {
    /// The folder or its lock file cannot be created or written.
    #[error("cannot write to {}: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Another process holds the folder.
    #[error(
        "{} is in use by another run (process {holder}, see {LOCK_FILE}); wait for it to end \
         or choose another output folder",
        dir.display()
    )]
    Busy {
        /// The folder.
        dir: PathBuf,
        /// The other process's id, as its lock file says.
        holder: String,
    },
}

/// A folder this process writes alone until the value is dropped.
#[derive(Debug)]
pub struct FolderLock {
    // Held for its lock; closing it releases the lock.
    _file: File,
    dir: PathBuf,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> LockError + '_ {
    move |source| LockError::Io {
        path: path.to_owned(),
        source,
    }
}

/// Creates `dir` if needed and locks it; fails at once, naming the other
/// process, if another run holds it. Leftovers of an interrupted writer
/// ([`remove_partial`]) are removed once the lock is held, if an earlier
/// run locked the folder before (its lock file is there).
pub fn lock_folder(dir: &Path) -> Result<FolderLock, LockError> {
    fs::create_dir_all(dir).map_err(io(dir))?;
    let path = dir.join(LOCK_FILE);
    // Only a folder an earlier run of ours used is cleaned: never a folder
    // of the user's that happens to hold a `*.tmp` file.
    let used_before = path.is_file();
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(io(&path))?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            let mut holder = String::new();
            let _ = file.read_to_string(&mut holder);
            let holder = holder.trim();
            return Err(LockError::Busy {
                dir: dir.to_owned(),
                holder: if holder.is_empty() {
                    "unknown".into()
                } else {
                    holder.to_owned()
                },
            });
        }
        Err(std::fs::TryLockError::Error(source)) => return Err(io(&path)(source)),
    }
    file.set_len(0)
        .and_then(|()| file.rewind())
        .and_then(|()| writeln!(file, "{}", std::process::id()))
        .map_err(io(&path))?;
    if used_before {
        remove_partial(dir).map_err(io(dir))?;
    }
    Ok(FolderLock {
        _file: file,
        dir: dir.to_owned(),
    })
}

impl FolderLock {
    /// The locked folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Marks the folder incomplete ([`mark_incomplete`]) until
    /// [`FolderLock::complete`].
    pub fn mark_incomplete(&self, what: &str) -> Result<(), LockError> {
        mark_incomplete(&self.dir, what).map_err(io(&self.dir))
    }

    /// Removes the incomplete marker: everything in the folder is written.
    pub fn complete(&self) -> Result<(), LockError> {
        mark_complete(&self.dir).map_err(io(&self.dir))
    }
}

/// Writes [`INCOMPLETE_FILE`] into `dir`, saying that `what` is being
/// written and how to repair the folder. Model folders below a folder so
/// marked are not served ([`crate::model_folders`]).
pub fn mark_incomplete(dir: &Path, what: &str) -> std::io::Result<()> {
    let text = format!(
        "This folder is incomplete: {what} was writing it, and is still running or was \
         interrupted. Run the same command again to complete it (finished trainings are \
         reused).\n"
    );
    crate::output::write_atomic(&dir.join(INCOMPLETE_FILE), text.as_bytes())
}

/// Removes `dir`'s [`INCOMPLETE_FILE`], if any.
pub fn mark_complete(dir: &Path) -> std::io::Result<()> {
    match fs::remove_file(dir.join(INCOMPLETE_FILE)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    }
}

/// Whether `name` is a file or folder being written: a file before its
/// rename (`*.tmp`, a PNG's `*.tmp.png`), a model folder before its rename
/// (`*.tmp`) or the model folder it replaces (`*.old`).
pub fn is_partial(name: &str) -> bool {
    name.ends_with(pursuit_learn::PARTIAL_SUFFIX)
        || name.ends_with(pursuit_plot::PARTIAL_PNG)
        || name.ends_with(".old")
}

/// Removes everything at or below `dir` that [`is_partial`] names: what a
/// killed writer left. Call it only while holding the folder's lock.
pub fn remove_partial(dir: &Path) -> std::io::Result<()> {
    for entry in fs::read_dir(dir)? {
        let entry = entry?;
        let path = entry.path();
        let is_dir = entry.file_type()?.is_dir();
        if is_partial(&entry.file_name().to_string_lossy()) {
            if is_dir {
                fs::remove_dir_all(&path)?;
            } else {
                fs::remove_file(&path)?;
            }
        } else if is_dir {
            remove_partial(&path)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("pursuit-lock-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn a_second_lock_is_refused_naming_the_holder_and_released_on_drop() {
        let dir = temp("busy");
        let lock = lock_folder(&dir).unwrap();
        let error = lock_folder(&dir).unwrap_err();
        assert!(matches!(&error, LockError::Busy { .. }), "{error}");
        let message = error.to_string();
        assert!(
            message.contains(&std::process::id().to_string()),
            "{message}"
        );
        drop(lock);
        lock_folder(&dir).unwrap();
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn leftovers_are_removed_and_the_marker_comes_and_goes() {
        let dir = temp("partial");
        fs::create_dir_all(dir.join("models/mappo/model.tmp")).unwrap();
        fs::create_dir_all(dir.join("models/mappo/model.old")).unwrap();
        fs::create_dir_all(dir.join("models/mappo/last")).unwrap();
        fs::write(dir.join("results.csv.tmp"), "half").unwrap();
        fs::write(dir.join("fig2_length.png.tmp.png"), "").unwrap();
        fs::write(dir.join("results.csv"), "whole").unwrap();
        fs::write(dir.join(LOCK_FILE), "").unwrap();
        let lock = lock_folder(&dir).unwrap();
        assert!(!dir.join("models/mappo/model.tmp").exists());
        assert!(!dir.join("models/mappo/model.old").exists());
        assert!(!dir.join("results.csv.tmp").exists());
        assert!(!dir.join("fig2_length.png.tmp.png").exists());
        assert!(dir.join("models/mappo/last").is_dir());
        assert!(dir.join("results.csv").is_file());
        lock.mark_incomplete("a test").unwrap();
        assert!(dir.join(INCOMPLETE_FILE).is_file());
        lock.complete().unwrap();
        assert!(!dir.join(INCOMPLETE_FILE).exists());
        drop(lock);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_unwritable_folder_is_reported_before_any_work() {
        // A path below a regular file cannot be created, whoever runs the test.
        let file = temp("file");
        fs::write(&file, "").unwrap();
        let error = lock_folder(&file.join("run")).unwrap_err();
        assert!(matches!(error, LockError::Io { .. }), "{error}");
        fs::remove_file(&file).unwrap();
    }
}
