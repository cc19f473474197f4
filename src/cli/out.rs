//! Output folders that appear whole or not at all: every command writes into a temporary
//! folder beside the target and renames it into place when everything was written; on any
//! failure the temporary folder is removed, so nothing half-written is left behind.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use jounce::Error;
use jounce::io::clip;

/// The temporary folders of this process not yet committed or removed: a terminating signal
/// removes them before the process ends.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending() -> MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner())
}

/// Longest file name most file systems take \[bytes\].
const NAME_MAX: usize = 255;

/// The name of a hidden folder beside the target `name`, tagged `tag` (`partial`, `old`) and
/// this process's id: `.NAME.TAG-PID`, within [`NAME_MAX`] bytes. A name too long for that
/// keeps its head and a CRC-32 of the whole (so two long targets still differ).
fn beside(name: &str, tag: &str) -> String {
    let suffix = format!(".{tag}-{}", std::process::id());
    if 1 + name.len() + suffix.len() <= NAME_MAX {
        return format!(".{name}{suffix}");
    }
    let hash = format!("~{:08x}", crc32fast::hash(name.as_bytes()));
    let mut keep = NAME_MAX - 1 - suffix.len() - hash.len();
    while !name.is_char_boundary(keep) {
        keep -= 1;
    }
    format!(".{}{hash}{suffix}", &name[..keep])
}

/// Exit status after SIGINT, SIGTERM or SIGHUP (128 + SIGINT, as shells report an interrupt).
pub const EXIT_SIGNAL: i32 = 130;

/// On SIGINT, SIGTERM or SIGHUP remove every uncommitted temporary folder, say so, and exit
/// with [`EXIT_SIGNAL`]. The handler holds the registry's lock until the process ends, and a
/// commit holds it while it renames, so a signal lands either before a commit (nothing left)
/// or after it (the output complete).
pub fn remove_partial_output_on_signals() {
    let _ = ctrlc::set_handler(|| {
        let folders = pending();
        for f in folders.iter() {
            let _ = std::fs::remove_dir_all(f);
        }
        eprintln!("interrupted: nothing written");
        std::process::exit(EXIT_SIGNAL);
    });
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A temporary output folder, renamed onto its target by [`commit`](Self::commit) and removed
/// if dropped uncommitted.
#[derive(Debug)]
pub struct OutDir {
    target: PathBuf,
    tmp: PathBuf,
    done: bool,
    /// Replace a target that holds files (`--force`).
    force: bool,
}

impl OutDir {
    /// Check the target and create the temporary folder beside it. An existing target that is
    /// not an empty folder is refused unless `force` (then it is replaced on commit).
    pub fn create(target: &Path, force: bool) -> Result<OutDir, Error> {
        if target.as_os_str().is_empty() {
            return Err(Error::InvalidOption {
                name: "--out",
                value: "\"\"".into(),
                why: "name an output folder",
            });
        }
        match std::fs::symlink_metadata(target) {
            Ok(m) if !m.is_dir() => {
                return Err(Error::InvalidOption {
                    name: "--out",
                    value: clip(&target.display().to_string()),
                    why: "exists and is not a folder",
                });
            }
            Ok(_) => {
                let non_empty = std::fs::read_dir(target)
                    .map_err(io(target))?
                    .next()
                    .is_some();
                if non_empty && !force {
                    return Err(Error::InvalidOption {
                        name: "--out",
                        value: clip(&target.display().to_string()),
                        why: "the folder exists and is not empty; pass --force to replace it",
                    });
                }
            }
            Err(_) => {}
        }
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(io(&parent))?;
        let tmp = parent.join(beside(&name, "partial"));
        let mut folders = pending();
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(io(&tmp))?;
        }
        std::fs::create_dir(&tmp).map_err(io(&tmp))?;
        folders.push(tmp.clone());
        drop(folders);
        Ok(OutDir {
            target: target.to_path_buf(),
            tmp,
            done: false,
            force,
        })
    }

    /// Where to write.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// The final location of a file written as `self.path().join(name)`.
    pub fn final_path(&self, name: &str) -> PathBuf {
        self.target.join(name)
    }

    /// Move the folder into place. Without `force` only onto nothing or an empty folder: the
    /// rename itself refuses a folder that holds files, so a run that finishes second onto
    /// the same target fails instead of replacing the first one's output. With `force` the
    /// old target is moved aside (to a name of this process's own), the new one renamed into
    /// place and the old one removed; if that removal fails the new output stands and a
    /// warning names what is left.
    pub fn commit(mut self) -> Result<PathBuf, Error> {
        let mut folders = pending();
        let r = self.rename_into_place();
        if self.done {
            folders.retain(|f| *f != self.tmp);
        }
        drop(folders);
        r
    }

    fn rename_into_place(&mut self) -> Result<PathBuf, Error> {
        let holds_files = std::fs::read_dir(&self.target).is_ok_and(|mut d| d.next().is_some());
        if holds_files && !self.force {
            return Err(Error::InvalidOption {
                name: "--out",
                value: clip(&self.target.display().to_string()),
                why: "the folder was filled by another run while this one was writing; nothing replaced (pass --force to replace it)",
            });
        }
        if holds_files {
            let name = self
                .target
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| "out".into());
            let old = self.tmp.with_file_name(beside(&name, "old"));
            std::fs::rename(&self.target, &old).map_err(io(&self.target))?;
            if let Err(source) = std::fs::rename(&self.tmp, &self.target) {
                // Put the old folder back.
                let _ = std::fs::rename(&old, &self.target);
                return Err(Error::Io {
                    path: self.target.clone(),
                    source,
                });
            }
            self.done = true;
            if let Err(e) = std::fs::remove_dir_all(&old) {
                eprintln!(
                    "warning: the new output is in {}, but the old one could not be removed from {}: {e}",
                    self.target.display(),
                    old.display()
                );
            }
        } else {
            std::fs::rename(&self.tmp, &self.target).map_err(|source| {
                if self.target.exists() {
                    Error::InvalidOption {
                        name: "--out",
                        value: clip(&self.target.display().to_string()),
                        why: "the folder was filled by another run while this one was writing; nothing replaced (pass --force to replace it)",
                    }
                } else {
                    Error::Io {
                        path: self.target.clone(),
                        source,
                    }
                }
            })?;
            self.done = true;
        }
        Ok(self.target.clone())
    }
}

impl Drop for OutDir {
    fn drop(&mut self) {
        if !self.done {
            let mut folders = pending();
            let _ = std::fs::remove_dir_all(&self.tmp);
            folders.retain(|f| *f != self.tmp);
        }
    }
}
