//! Output folders that appear whole or not at all: every command writes into a temporary
//! folder beside the target and renames it into place when everything was written; on any
//! failure the temporary folder is removed, so nothing half-written is left behind.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use jounce::Error;
use jounce::error::clip;

/// The temporary folders of this process not yet committed or removed: a terminating signal
/// removes them before the process ends.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending() -> MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner())
}

/// Every temporary folder of this process with its target, kept after the folder is gone so
/// that an error met inside it can name the file the user asked for.
static NAMES: Mutex<Vec<(PathBuf, PathBuf)>> = Mutex::new(Vec::new());

/// `e` with a path inside a temporary folder (`.out.partial-PID/history.csv`) told as the path
/// the user asked for (`out/history.csv`): nothing is left at either, but the user knows the
/// second.
pub fn as_target(e: Error) -> Error {
    match e {
        Error::Io { path, source } => {
            let names = NAMES.lock().unwrap_or_else(|e| e.into_inner());
            let path = names
                .iter()
                .find_map(|(tmp, target)| path.strip_prefix(tmp).ok().map(|r| target.join(r)))
                .unwrap_or(path);
            Error::Io { path, source }
        }
        e => e,
    }
}

/// Longest file name most file systems take [bytes].
const NAME_MAX: usize = 255;

/// The name of a hidden folder beside the target `name`, tagged `tag` (`partial`, `old`) and
/// this process's id: `.NAME.TAG-PID`, within [`NAME_MAX`] bytes. A name too long for that
/// keeps its head and a CRC-32 of the whole (so two long targets still differ).
fn beside(name: &str, tag: &str) -> String {
    beside_of(name, tag, std::process::id())
}

/// [`beside`] for the process `pid`.
fn beside_of(name: &str, tag: &str, pid: u32) -> String {
    let suffix = format!(".{tag}-{pid}");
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
///
/// SIGXFSZ (a file past the size limit `ulimit -f` sets) would end the process on the spot,
/// leaving the temporary folder; it is ignored instead, so the write fails with an error and
/// the folder is removed as after any failed write.
pub fn remove_partial_output_on_signals() {
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to "ignore" at start-up, before any thread is
    // spawned; no handler code runs.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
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
    /// Where `--force` moves the old target aside while the new one is put in place.
    old: PathBuf,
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
        sweep_dead_partials(&parent, &name);
        let tmp = parent.join(beside(&name, "partial"));
        let mut folders = pending();
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(io(&tmp))?;
        }
        std::fs::create_dir(&tmp).map_err(io(&tmp))?;
        folders.push(tmp.clone());
        drop(folders);
        NAMES
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push((tmp.clone(), target.to_path_buf()));
        Ok(OutDir {
            target: target.to_path_buf(),
            old: parent.join(beside(&name, "old")),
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
    /// warning names what is left. Forced runs that commit at the same moment each retry
    /// until their own output is in place (the last one stays), leaving no backup behind.
    pub fn commit(mut self) -> Result<PathBuf, Error> {
        let mut folders = pending();
        let r = self.rename_into_place();
        if self.done {
            folders.retain(|f| *f != self.tmp);
        }
        drop(folders);
        r
    }

    fn filled_by_another(&self) -> Error {
        Error::InvalidOption {
            name: "--out",
            value: clip(&self.target.display().to_string()),
            why: "the folder was filled by another run while this one was writing; nothing replaced (pass --force to replace it)",
        }
    }

    fn rename_into_place(&mut self) -> Result<PathBuf, Error> {
        /// Forced commits racing each other: each attempt either lands or finds the target
        /// changed by another run; a bound ends a pathological loop with an error.
        const ATTEMPTS: usize = 1000;
        let old = self.old.clone();
        for _ in 0..ATTEMPTS {
            // Onto nothing or an empty folder: the rename itself decides, atomically.
            match std::fs::rename(&self.tmp, &self.target) {
                Ok(()) => {
                    self.done = true;
                    return Ok(self.target.clone());
                }
                Err(source) if !is_occupied(&source) => {
                    return Err(Error::Io {
                        path: self.target.clone(),
                        source,
                    });
                }
                Err(_) if !self.force => return Err(self.filled_by_another()),
                Err(_) => {}
            }
            // Forced: move what is there aside, then put ours in its place.
            match std::fs::rename(&self.target, &old) {
                Ok(()) => {}
                // Another forced run moved it first: try again.
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                Err(source) => {
                    return Err(Error::Io {
                        path: self.target.clone(),
                        source,
                    });
                }
            }
            match std::fs::rename(&self.tmp, &self.target) {
                Ok(()) => {
                    self.done = true;
                    if let Err(e) = std::fs::remove_dir_all(&old) {
                        eprintln!(
                            "warning: the new output is in {}, but the old one could not be removed from {}: {e}",
                            clip(&self.target.display().to_string()),
                            clip(&old.display().to_string())
                        );
                    }
                    return Ok(self.target.clone());
                }
                // Another forced run placed its complete output in the gap: what was moved
                // aside is older than both and may go. Replace that run's output in turn.
                Err(e) if is_occupied(&e) => {
                    let _ = std::fs::remove_dir_all(&old);
                    continue;
                }
                // Any other failure: put the old output back (nothing is replaced).
                Err(source) => {
                    if std::fs::rename(&old, &self.target).is_err() {
                        eprintln!(
                            "warning: the old output could not be put back; it is kept in {}",
                            clip(&old.display().to_string())
                        );
                    }
                    return Err(Error::Io {
                        path: self.target.clone(),
                        source,
                    });
                }
            }
        }
        Err(Error::InvalidOption {
            name: "--out",
            value: clip(&self.target.display().to_string()),
            why: "other runs kept replacing the folder; this run's output was not put in place",
        })
    }
}

/// Whether a rename failed because its target is a folder that holds files.
fn is_occupied(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::DirectoryNotEmpty | std::io::ErrorKind::AlreadyExists
    )
}

/// Remove the temporary folders for target `name` in `parent` left by processes that no longer
/// run (killed by SIGKILL, a crash, a power cut). A folder of a live process (a concurrent run
/// onto the same target) is left alone; so is a `.old` backup, which may be the only copy of a
/// replaced output.
fn sweep_dead_partials(parent: &Path, name: &str) {
    let Ok(dir) = std::fs::read_dir(parent) else {
        return;
    };
    for entry in dir.flatten() {
        let file = entry.file_name();
        let Some(file) = file.to_str() else { continue };
        let Some((_, pid)) = file.rsplit_once(".partial-") else {
            continue;
        };
        let Ok(pid) = pid.parse::<u32>() else {
            continue;
        };
        if pid == std::process::id() || beside_of(name, "partial", pid) != file || alive(pid) {
            continue;
        }
        if entry.file_type().is_ok_and(|t| t.is_dir()) {
            let _ = std::fs::remove_dir_all(entry.path());
        }
    }
}

/// Whether process `pid` exists (on other systems than Unix: assumed so, nothing is removed).
fn alive(pid: u32) -> bool {
    #[cfg(unix)]
    {
        let Ok(p) = libc::pid_t::try_from(pid) else {
            return true;
        };
        // SAFETY: signal 0 sends nothing; it only asks whether the process exists.
        let r = unsafe { libc::kill(p, 0) };
        r == 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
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
