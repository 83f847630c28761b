//! All-or-nothing output directories.
//!
//! A command stages its files in a hidden sibling directory and moves them into the output
//! directory only when everything has been written ([`StagedDir::commit`]): bad input leaves no
//! partial output files behind. Dropping a [`StagedDir`] without committing removes the stage.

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
}
