//! Finding the SUMO binaries: `--sumo PATH`, `$SUMO_HOME/bin`, `PATH` (and extra directories
//! such as the workspace `.venv/bin` in tests).

use std::path::{Path, PathBuf};

/// The install step named by every "SUMO not found" error.
pub const INSTALL_HINT: &str = "scripts/test (or: python3 -m venv .venv && .venv/bin/pip install -r scripts/requirements-test.txt; SUMO 1.28 from eclipse-sumo)";

/// The SUMO programs a co-simulation runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SumoTools {
    /// The `sumo` executable (the real binary, not the Python wrapper of a pip install).
    pub sumo: PathBuf,
    /// The `netconvert` executable next to it.
    pub netconvert: PathBuf,
    /// `SUMO_HOME` (the directory holding `bin/`), passed to the processes.
    pub home: PathBuf,
}

/// SUMO could not be found.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "SUMO not found ({looked}); install it: {INSTALL_HINT}, then pass --sumo .venv/bin/sumo or set SUMO_HOME"
)]
pub struct NotFound {
    /// Where it was looked for.
    pub looked: String,
}

/// Finds SUMO: `explicit` (a `sumo` executable or a directory holding it) first, then
/// `$SUMO_HOME/bin`, then each of `extra_dirs`, then `PATH`.
pub fn locate(explicit: Option<&Path>, extra_dirs: &[PathBuf]) -> Result<SumoTools, NotFound> {
    let mut looked = Vec::new();
    let mut candidates: Vec<PathBuf> = Vec::new();
    if let Some(p) = explicit {
        looked.push(format!("--sumo {}", p.display()));
        if p.is_dir() {
            candidates.push(p.join("sumo"));
        } else {
            candidates.push(p.to_path_buf());
        }
        // an explicit path that is wrong is not silently replaced by another install
        return candidates
            .into_iter()
            .find_map(|c| tools(&c))
            .ok_or(NotFound {
                looked: looked.join(", "),
            });
    }
    match std::env::var_os("SUMO_HOME") {
        Some(h) => {
            let h = PathBuf::from(h);
            looked.push(format!("$SUMO_HOME/bin = {}", h.join("bin").display()));
            candidates.push(h.join("bin").join("sumo"));
        }
        None => looked.push("$SUMO_HOME unset".into()),
    }
    for d in extra_dirs {
        looked.push(d.display().to_string());
        candidates.push(d.join("sumo"));
    }
    looked.push("PATH".into());
    if let Some(path) = std::env::var_os("PATH") {
        candidates.extend(std::env::split_paths(&path).map(|d| d.join("sumo")));
    }
    candidates
        .into_iter()
        .find_map(|c| tools(&c))
        .ok_or(NotFound {
            looked: looked.join(", "),
        })
}

/// The tools for a `sumo` candidate: the real binary (a pip wrapper script resolves to the
/// binary in its `site-packages/sumo/bin`) with `netconvert` beside it.
fn tools(candidate: &Path) -> Option<SumoTools> {
    if !candidate.is_file() {
        return None;
    }
    let real = if is_script(candidate) {
        wrapped_binary(candidate)?
    } else {
        candidate.to_path_buf()
    };
    let bin = real.parent()?;
    let netconvert = bin.join("netconvert");
    if !netconvert.is_file() {
        return None;
    }
    Some(SumoTools {
        home: bin.parent().unwrap_or(bin).to_path_buf(),
        sumo: real.clone(),
        netconvert,
    })
}

fn is_script(p: &Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 2];
    std::fs::File::open(p)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok()
        && &head == b"#!"
}

/// `<venv>/bin/sumo` → `<venv>/lib/python3.*/site-packages/sumo/bin/sumo`.
fn wrapped_binary(script: &Path) -> Option<PathBuf> {
    let venv = script.parent()?.parent()?;
    let mut libs: Vec<PathBuf> = std::fs::read_dir(venv.join("lib"))
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    libs.sort();
    libs.into_iter()
        .map(|l| {
            l.join("site-packages")
                .join("sumo")
                .join("bin")
                .join("sumo")
        })
        .find(|p| p.is_file() && !is_script(p))
}

/// The workspace `.venv/bin` as seen from a crate's manifest directory (for tests).
pub fn workspace_venv_bin(manifest_dir: &Path) -> PathBuf {
    manifest_dir
        .ancestors()
        .nth(2)
        .unwrap_or(manifest_dir)
        .join(".venv")
        .join("bin")
}
