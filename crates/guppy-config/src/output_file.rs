//! Files the tools write (`guppy tune --out`, `guppy identify --out`), checked before any long
//! work and written atomically.
//!
//! [`OutputFile::check`] runs first: the target is not a directory, it is none of the command's
//! inputs (the same device and inode, so a hard link or a symlink to the params file or the
//! recording is caught as well as the same name), and its directory takes a new file (a probe
//! file is created there and removed); [`OutputFile::reserve`] checks, as well, that the
//! directory has room for the file's expected size. [`OutputFile::write`] then writes a temporary file in
//! the same directory, syncs it, renames it over the target and syncs the directory: the target
//! is either its old self or the whole new file, never a truncated one (a full disk fails the
//! write or the sync, and the temporary file is removed).

use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Why an output file cannot be, or was not, written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputFileError {
    /// The output is one of the command's inputs.
    #[error("{} is the same file as the input {}: write the output elsewhere", output.display(), input.display())]
    SameAsInput {
        /// The output path as given.
        output: PathBuf,
        /// The input it names.
        input: PathBuf,
    },
    /// The output path names a directory.
    #[error("{} is a directory, not a file", path.display())]
    IsDirectory {
        /// The output path as given.
        path: PathBuf,
    },
    /// The output's directory does not take a new file (missing, read-only, ...).
    #[error("cannot write in {}", dir.display())]
    NotWritable {
        /// The directory.
        dir: PathBuf,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
    /// The directory has no room for the file: [`OutputFile::reserve`] could not write and
    /// sync a probe of its expected size.
    #[error("no room for {bytes} bytes in {} (checked before the work)", dir.display())]
    NoRoom {
        /// The directory.
        dir: PathBuf,
        /// The bytes asked for.
        bytes: usize,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
    /// Writing, syncing or renaming failed (a full disk, an I/O error); the target is unchanged.
    #[error("cannot write {} (the file is unchanged)", path.display())]
    Write {
        /// The output path.
        path: PathBuf,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
}

impl OutputFileError {
    /// Whether the command's arguments are at fault (exit status 2), rather than the system.
    pub fn is_input(&self) -> bool {
        !matches!(
            self,
            OutputFileError::Write { .. } | OutputFileError::NoRoom { .. }
        )
    }
}

/// An output path that passed [`OutputFile::check`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutputFile {
    path: PathBuf,
    dir: PathBuf,
}

/// Distinguishes the temporary files of one process's writes.
static SEQUENCE: AtomicU64 = AtomicU64::new(0);

impl OutputFile {
    /// Checks that `path` can be written and is none of `inputs` (see the module docs).
    pub fn check(path: &Path, inputs: &[&Path]) -> Result<OutputFile, OutputFileError> {
        if path.is_dir() {
            return Err(OutputFileError::IsDirectory {
                path: path.to_owned(),
            });
        }
        for input in inputs {
            if same_file(path, input) {
                return Err(OutputFileError::SameAsInput {
                    output: path.to_owned(),
                    input: input.to_path_buf(),
                });
            }
        }
        let dir = match path.parent() {
            Some(parent) if !parent.as_os_str().is_empty() => parent.to_owned(),
            _ => PathBuf::from("."),
        };
        let output = OutputFile {
            path: path.to_owned(),
            dir,
        };
        let probe = output.temporary_path();
        create_new(&probe).map_err(|source| OutputFileError::NotWritable {
            dir: output.dir.clone(),
            source,
        })?;
        // The probe is empty and ours; a failure to remove it leaves an empty dot-file.
        let _ = fs::remove_file(&probe);
        Ok(output)
    }

    /// Checks that the directory has room for `bytes` more: a probe of that size is written,
    /// synced (so a full disk refuses it now, not after the work) and removed.
    pub fn reserve(&self, bytes: usize) -> Result<(), OutputFileError> {
        let probe = self.temporary_path();
        let result = write_zeros(&probe, bytes);
        let _ = fs::remove_file(&probe);
        result.map_err(|source| OutputFileError::NoRoom {
            dir: self.dir.clone(),
            bytes,
            source,
        })
    }

    /// The path to be written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes `bytes` as the whole new content of the file, atomically.
    pub fn write(&self, bytes: &[u8]) -> Result<(), OutputFileError> {
        let temporary = self.temporary_path();
        let result = self.write_via(&temporary, bytes);
        if result.is_err() {
            let _ = fs::remove_file(&temporary);
        }
        result.map_err(|source| OutputFileError::Write {
            path: self.path.clone(),
            source,
        })
    }

    fn write_via(&self, temporary: &Path, bytes: &[u8]) -> std::io::Result<()> {
        let mut file = create_new(temporary)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        drop(file);
        fs::rename(temporary, &self.path)?;
        // The rename is durable once the directory is synced; not every file system lets a
        // directory be opened for that, and the data is already safe, so a refusal is not an
        // error.
        if let Ok(dir) = File::open(&self.dir) {
            let _ = dir.sync_all();
        }
        Ok(())
    }

    fn temporary_path(&self) -> PathBuf {
        let name = self
            .path
            .file_name()
            .map_or_else(|| "output".into(), |n| n.to_string_lossy().into_owned());
        let sequence = SEQUENCE.fetch_add(1, Ordering::Relaxed);
        self.dir
            .join(format!(".{name}.{}.{sequence}.tmp", std::process::id()))
    }
}

/// Writes `bytes` zero bytes to the new file `path` and syncs it.
fn write_zeros(path: &Path, bytes: usize) -> std::io::Result<()> {
    let mut file = create_new(path)?;
    let block = [0u8; 4096];
    let mut left = bytes;
    while left > 0 {
        let n = left.min(block.len());
        file.write_all(&block[..n])?;
        left -= n;
    }
    file.sync_all()
}

fn create_new(path: &Path) -> std::io::Result<File> {
    OpenOptions::new().write(true).create_new(true).open(path)
}

/// Whether `a` and `b` are one file: the same device and inode (hard links and symlinks
/// included). A path that does not exist is no other file.
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (fs::metadata(a), fs::metadata(b)) {
        (Ok(a), Ok(b)) => same_inode(&a, &b),
        _ => false,
    }
}

#[cfg(unix)]
fn same_inode(a: &fs::Metadata, b: &fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    a.dev() == b.dev() && a.ino() == b.ino()
}

#[cfg(not(unix))]
fn same_inode(_: &fs::Metadata, _: &fs::Metadata) -> bool {
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("guppy-output-file-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).expect("scratch dir");
        dir
    }

    #[test]
    fn writes_the_whole_file_and_leaves_no_temporary() {
        let dir = scratch("write");
        let path = dir.join("out.yaml");
        fs::write(&path, "old").expect("old");
        let out = OutputFile::check(&path, &[]).expect("writable");
        out.write(b"new content").expect("written");
        assert_eq!(fs::read_to_string(&path).expect("read"), "new content");
        let names: Vec<_> = fs::read_dir(&dir).expect("dir").collect();
        assert_eq!(names.len(), 1, "only the output is left");
    }

    #[test]
    fn a_reservation_with_room_leaves_nothing_behind() {
        let dir = scratch("reserve");
        let out = OutputFile::check(&dir.join("out.yaml"), &[]).expect("writable");
        out.reserve(100_000).expect("room for 100 kB");
        assert_eq!(fs::read_dir(&dir).expect("dir").count(), 0);
    }

    #[test]
    fn refuses_an_input_by_name_hard_link_or_symlink() {
        let dir = scratch("inputs");
        let input = dir.join("params.yaml");
        fs::write(&input, "x: 1").expect("input");
        let hard = dir.join("hard.yaml");
        fs::hard_link(&input, &hard).expect("hard link");
        let soft = dir.join("soft.yaml");
        #[cfg(unix)]
        std::os::unix::fs::symlink(&input, &soft).expect("symlink");
        for output in [&input, &hard, &soft] {
            let error = OutputFile::check(output, &[&input]).expect_err("an input");
            assert!(
                matches!(error, OutputFileError::SameAsInput { .. }),
                "{error}"
            );
            assert!(error.is_input());
        }
        assert!(OutputFile::check(&dir.join("new.yaml"), &[&input]).is_ok());
        assert_eq!(fs::read_to_string(&input).expect("read"), "x: 1");
    }

    #[test]
    fn refuses_a_missing_directory_and_a_directory() {
        let dir = scratch("dirs");
        let error = OutputFile::check(&dir.join("missing/out.yaml"), &[]).expect_err("missing");
        assert!(
            matches!(error, OutputFileError::NotWritable { .. }),
            "{error}"
        );
        assert!(error.to_string().contains("missing"), "{error}");
        let error = OutputFile::check(&dir, &[]).expect_err("a directory");
        assert!(
            matches!(error, OutputFileError::IsDirectory { .. }),
            "{error}"
        );
    }

    #[test]
    fn a_write_that_fails_is_the_systems_fault() {
        let dir = scratch("fail");
        let path = dir.join("out.yaml");
        fs::write(&path, "old").expect("old");
        let out = OutputFile::check(&path, &[]).expect("writable");
        // The directory goes away between the check and the write.
        fs::remove_dir_all(&dir).expect("removed");
        let error = out.write(b"new").expect_err("cannot write");
        assert!(!error.is_input(), "{error}");
    }
}
