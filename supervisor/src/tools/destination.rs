//! Where a tool may write a file the user named: never over a device, a FIFO, a socket or a
//! directory, never through a symlink whose target lies outside the link's own folder, never
//! over one of the files it reads; an existing regular file is replaced (the commands that take
//! a destination say so in `--help`).
//!
//! The file is written beside its destination under a unique hidden name (created exclusively,
//! so a stale or planted `.partial` is never followed) and renamed over it only when complete,
//! after the destination is checked again: a failed or refused write leaves what was there.
//!
//! # Examples
//! ```
//! use std::io::Write;
//! use supervisor::tools::destination::Destination;
//! let dir = tempfile::tempdir().unwrap();
//! let input = dir.path().join("trace.csv");
//! std::fs::write(&input, "t\n").unwrap();
//! // The tool's own input is refused, before anything is written.
//! assert!(Destination::check(&input, &[&input]).is_err());
//! // A new file is written whole or not at all.
//! let out = Destination::check(&dir.path().join("run.mcap"), &[&input]).unwrap();
//! let mut partial = out.partial().unwrap();
//! partial.write_all(b"bytes").unwrap();
//! out.commit(partial.into_temp_path()).unwrap();
//! assert_eq!(std::fs::read(dir.path().join("run.mcap")).unwrap(), b"bytes");
//! ```

use std::fs::Metadata;
use std::os::unix::fs::{FileTypeExt, MetadataExt};
use std::path::{Path, PathBuf};

/// Why a destination is refused, or its file could not be put in place.
#[derive(Debug, thiserror::Error)]
pub enum DestinationError {
    /// The path names something that is not a regular file.
    #[error("{path}: refusing to write over {what}")]
    NotAFile {
        /// The destination as given.
        path: String,
        /// What it is: "a directory", "a FIFO", "a character device", ...
        what: &'static str,
    },
    /// The path is a symlink whose target lies outside the link's folder.
    #[error(
        "{path}: refusing to write through a symlink to {target}, outside the link's folder \
         (name the target itself)"
    )]
    SymlinkOutside {
        /// The destination as given.
        path: String,
        /// Where the link points.
        target: String,
    },
    /// The path is (or links to, or is a hard link of) one of the files being read.
    #[error("{path}: refusing to write over {input}, which this command reads")]
    Input {
        /// The destination as given.
        path: String,
        /// The input it is.
        input: String,
    },
    /// The file system refused.
    #[error("{path}: cannot {action}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What failed.
        action: &'static str,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
}

/// A checked destination: the regular file (existing or not) that a finished file replaces.
#[derive(Debug, Clone)]
pub struct Destination {
    /// The path as the user gave it, for messages.
    given: PathBuf,
    /// The file to replace: `given`, or the target of a symlink in the same folder.
    target: PathBuf,
    /// The identities (device, inode) of the inputs that exist.
    inputs: Vec<(u64, u64, PathBuf)>,
}

/// What a file type is, for a refusal; `None` for a regular file.
fn kind(meta: &Metadata) -> Option<&'static str> {
    let t = meta.file_type();
    if t.is_file() {
        None
    } else if t.is_dir() {
        Some("a directory")
    } else if t.is_fifo() {
        Some("a FIFO")
    } else if t.is_char_device() {
        Some("a character device")
    } else if t.is_block_device() {
        Some("a block device")
    } else if t.is_socket() {
        Some("a socket")
    } else if t.is_symlink() {
        Some("a symlink")
    } else {
        Some("something that is not a regular file")
    }
}

impl Destination {
    /// Checks that `path` may receive a file made from `inputs` (see the module docs).
    pub fn check(path: &Path, inputs: &[&Path]) -> Result<Self, DestinationError> {
        let inputs = inputs
            .iter()
            .filter_map(|p| {
                std::fs::metadata(p)
                    .ok()
                    .map(|m| (m.dev(), m.ino(), p.to_path_buf()))
            })
            .collect();
        let mut d = Destination {
            given: path.to_path_buf(),
            target: path.to_path_buf(),
            inputs,
        };
        d.target = d.resolve()?;
        Ok(d)
    }

    /// The file that a commit replaces.
    pub fn target(&self) -> &Path {
        &self.target
    }

    fn shown(&self) -> String {
        self.given.display().to_string()
    }

    /// The regular file the destination stands for, checked; errors name the path as given.
    fn resolve(&self) -> Result<PathBuf, DestinationError> {
        let path = &self.given;
        let meta = match std::fs::symlink_metadata(path) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(path.clone()),
            Err(source) => {
                return Err(DestinationError::Io {
                    path: self.shown(),
                    action: "look at it",
                    source,
                });
            }
        };
        let target = if meta.file_type().is_symlink() {
            let folder =
                std::fs::canonicalize(parent(path)).map_err(|source| DestinationError::Io {
                    path: self.shown(),
                    action: "find its folder",
                    source,
                })?;
            let link = std::fs::read_link(path).map_err(|source| DestinationError::Io {
                path: self.shown(),
                action: "read the link",
                source,
            })?;
            let target = parent(path).join(&link);
            // The target's folder, resolved (the target itself may not exist yet).
            let target_folder = std::fs::canonicalize(parent(&target)).ok();
            let name_is_plain = target.file_name().is_some()
                && std::fs::symlink_metadata(&target)
                    .map(|m| !m.file_type().is_symlink())
                    .unwrap_or(true);
            if target_folder.as_deref() != Some(folder.as_path()) || !name_is_plain {
                return Err(DestinationError::SymlinkOutside {
                    path: self.shown(),
                    target: link.display().to_string(),
                });
            }
            folder.join(target.file_name().expect("checked above"))
        } else {
            path.clone()
        };
        match std::fs::symlink_metadata(&target) {
            Ok(m) => {
                if let Some(what) = kind(&m) {
                    return Err(DestinationError::NotAFile {
                        path: self.shown(),
                        what,
                    });
                }
                if let Some((_, _, input)) = self
                    .inputs
                    .iter()
                    .find(|(dev, ino, _)| (*dev, *ino) == (m.dev(), m.ino()))
                {
                    return Err(DestinationError::Input {
                        path: self.shown(),
                        input: input.display().to_string(),
                    });
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(source) => {
                return Err(DestinationError::Io {
                    path: self.shown(),
                    action: "look at it",
                    source,
                });
            }
        }
        Ok(target)
    }

    /// A new, exclusively created file beside the target, removed unless committed.
    pub fn partial(&self) -> Result<tempfile::NamedTempFile, DestinationError> {
        let name = self
            .target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        tempfile::Builder::new()
            .prefix(&format!(".{name}."))
            .suffix(".partial")
            .tempfile_in(parent(&self.target))
            .map_err(|source| DestinationError::Io {
                path: self.shown(),
                action: "create a file beside it",
                source,
            })
    }

    /// Checks the destination again (it may have changed while the file was written) and
    /// renames the finished file over it.
    pub fn commit(&self, partial: tempfile::TempPath) -> Result<(), DestinationError> {
        let target = self.resolve()?;
        partial.persist(&target).map_err(|e| DestinationError::Io {
            path: self.shown(),
            action: "move the finished file into place",
            source: e.error,
        })
    }
}

/// The folder a path's file is in (`.` for a bare name).
fn parent(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // The device nodes are only looked at (their metadata), never written.
    #[test]
    fn devices_are_refused_without_touching_them() {
        for dev in ["/dev/null", "/dev/full"] {
            if Path::new(dev).exists() {
                let e = Destination::check(Path::new(dev), &[]).unwrap_err();
                assert!(
                    matches!(
                        e,
                        DestinationError::NotAFile {
                            what: "a character device",
                            ..
                        }
                    ),
                    "{dev}: {e}"
                );
            }
        }
        let e = Destination::check(Path::new("/tmp"), &[]).unwrap_err();
        assert!(
            matches!(
                e,
                DestinationError::NotAFile {
                    what: "a directory",
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn a_symlink_in_the_folder_is_followed_and_one_outside_refused() {
        let dir = tempfile::tempdir().unwrap();
        let other = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("real.mcap"), b"old").unwrap();
        std::os::unix::fs::symlink("real.mcap", dir.path().join("link.mcap")).unwrap();
        let d = Destination::check(&dir.path().join("link.mcap"), &[]).unwrap();
        assert_eq!(
            d.target(),
            std::fs::canonicalize(dir.path()).unwrap().join("real.mcap")
        );
        let mut p = d.partial().unwrap();
        std::io::Write::write_all(&mut p, b"new").unwrap();
        d.commit(p.into_temp_path()).unwrap();
        assert_eq!(std::fs::read(dir.path().join("real.mcap")).unwrap(), b"new");
        assert!(
            std::fs::symlink_metadata(dir.path().join("link.mcap"))
                .unwrap()
                .file_type()
                .is_symlink()
        );

        let outside = other.path().join("victim");
        std::fs::write(&outside, b"keep").unwrap();
        std::os::unix::fs::symlink(&outside, dir.path().join("out.mcap")).unwrap();
        let e = Destination::check(&dir.path().join("out.mcap"), &[]).unwrap_err();
        assert!(matches!(e, DestinationError::SymlinkOutside { .. }), "{e}");
        assert_eq!(std::fs::read(&outside).unwrap(), b"keep");
    }

    #[test]
    fn an_input_is_refused_by_any_name() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("trace.csv");
        std::fs::write(&input, b"t\n").unwrap();
        std::fs::hard_link(&input, dir.path().join("hard.mcap")).unwrap();
        std::os::unix::fs::symlink("trace.csv", dir.path().join("soft.mcap")).unwrap();
        for name in ["trace.csv", "hard.mcap", "soft.mcap"] {
            let e = Destination::check(&dir.path().join(name), &[&input]).unwrap_err();
            assert!(matches!(e, DestinationError::Input { .. }), "{name}: {e}");
        }
        assert_eq!(std::fs::read(&input).unwrap(), b"t\n");
    }

    #[test]
    fn a_destination_that_became_a_directory_is_refused_at_commit() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.mcap");
        let d = Destination::check(&path, &[]).unwrap();
        let p = d.partial().unwrap();
        std::fs::create_dir(&path).unwrap();
        let e = d.commit(p.into_temp_path()).unwrap_err();
        assert!(
            matches!(
                e,
                DestinationError::NotAFile {
                    what: "a directory",
                    ..
                }
            ),
            "{e}"
        );
        // The partial file was removed with its handle.
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(left.len(), 1);
    }
}
