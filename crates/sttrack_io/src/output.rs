//! All-or-nothing output: directories and single files.
//!
//! A command stages its files in a hidden sibling directory and moves them into the output
//! directory only when everything has been written ([`StagedDir::commit`]): bad input leaves no
//! partial output files behind. Dropping a [`StagedDir`] without committing removes the stage.
//! A single file is written through a hidden temporary sibling and a rename
//! ([`write_file_atomic`]): readers see the old file or the new one, never a partial one.

use std::fs;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// An I/O failure on a named path.
#[derive(Debug, Error)]
#[error("{path}: {source}")]
pub struct OutputError {
    /// The file or directory.
    pub path: PathBuf,
    /// The cause.
    #[source]
    pub source: std::io::Error,
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError {
        path: path.to_path_buf(),
        source,
    }
}

/// Writes `bytes` to `path` through a hidden temporary sibling (`.NAME.tmp-PID`, same
/// directory, so the rename stays on one file system) and a rename: never a partial file. The
/// parent directory must exist. On failure the temporary file is removed and the error names
/// the path that failed.
pub fn write_file_atomic(path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), OutputError> {
    let name = path
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let written = fs::write(&tmp, bytes)
        .map_err(io_err(&tmp))
        .and_then(|()| fs::rename(&tmp, path).map_err(io_err(path)));
    if written.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    written
}

/// A staging directory for the files of one output directory.
#[derive(Debug)]
pub struct StagedDir {
    target: PathBuf,
    stage: PathBuf,
    committed: bool,
}

impl StagedDir {
    /// Creates a fresh stage for the output directory `target` (which need not exist yet).
    pub fn new(target: impl Into<PathBuf>) -> Result<Self, OutputError> {
        let target = target.into();
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        fs::create_dir_all(&parent).map_err(io_err(&parent))?;
        let name = target
            .file_name()
            .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
        let stage = parent.join(format!(".{name}.staging-{}", std::process::id()));
        if stage.exists() {
            fs::remove_dir_all(&stage).map_err(io_err(&stage))?;
        }
        fs::create_dir_all(&stage).map_err(io_err(&stage))?;
        Ok(Self {
            target,
            stage,
            committed: false,
        })
    }

    /// Path inside the stage for a file named `name` (relative, may contain sub-directories,
    /// which are created).
    pub fn path(&self, name: &str) -> Result<PathBuf, OutputError> {
        let p = self.stage.join(name);
        if let Some(parent) = p.parent() {
            fs::create_dir_all(parent).map_err(io_err(parent))?;
        }
        Ok(p)
    }

    /// Writes `bytes` to the staged file `name`.
    pub fn write(&self, name: &str, bytes: impl AsRef<[u8]>) -> Result<(), OutputError> {
        let p = self.path(name)?;
        fs::write(&p, bytes).map_err(io_err(&p))
    }

    /// The final output directory.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Moves every staged file into the output directory (created if needed; files of the same
    /// name are replaced, other files there are kept) and removes the stage.
    pub fn commit(mut self) -> Result<PathBuf, OutputError> {
        fs::create_dir_all(&self.target).map_err(io_err(&self.target))?;
        move_tree(&self.stage, &self.target)?;
        fs::remove_dir_all(&self.stage).map_err(io_err(&self.stage))?;
        self.committed = true;
        Ok(self.target.clone())
    }
}

fn move_tree(from: &Path, to: &Path) -> Result<(), OutputError> {
    for entry in fs::read_dir(from).map_err(io_err(from))? {
        let entry = entry.map_err(io_err(from))?;
        let src = entry.path();
        let dst = to.join(entry.file_name());
        if src.is_dir() {
            fs::create_dir_all(&dst).map_err(io_err(&dst))?;
            move_tree(&src, &dst)?;
        } else {
            fs::rename(&src, &dst).map_err(io_err(&dst))?;
        }
    }
    Ok(())
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.stage);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commit_moves_and_drop_discards() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("run");
        {
            let st = StagedDir::new(&out).unwrap();
            st.write("a.txt", "x").unwrap();
        }
        assert!(!out.exists(), "dropped stage must leave nothing");
        assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 0);
        let st = StagedDir::new(&out).unwrap();
        st.write("a.txt", "x").unwrap();
        st.write("fig/b.svg", "y").unwrap();
        st.commit().unwrap();
        assert_eq!(fs::read_to_string(out.join("a.txt")).unwrap(), "x");
        assert_eq!(fs::read_to_string(out.join("fig/b.svg")).unwrap(), "y");
        assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 1);
    }

    #[test]
    fn single_file_replaced_whole_and_failure_leaves_nothing() {
        let tmp = tempfile::tempdir().unwrap();
        let f = tmp.path().join("a.csv");
        write_file_atomic(&f, "old").unwrap();
        write_file_atomic(&f, "new").unwrap();
        assert_eq!(fs::read_to_string(&f).unwrap(), "new");
        assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 1);
        // a directory in the way: the rename fails, the error names it, no temporary is left
        let d = tmp.path().join("dir");
        fs::create_dir(&d).unwrap();
        fs::write(d.join("x"), "x").unwrap();
        let e = write_file_atomic(&d, "y").unwrap_err();
        assert_eq!(e.path, d);
        assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 2);
    }
}
