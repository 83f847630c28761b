//! The SUMO process: started with a TraCI port on 127.0.0.1, ended when dropped.

use crate::locate::SumoTools;
use crate::traci::{Client, TraciError};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

/// A running SUMO with its TraCI connection.
pub struct SumoProcess {
    child: Child,
    /// The TraCI client.
    pub client: Client,
    log: PathBuf,
}

/// SUMO could not be started or connected to.
#[derive(Debug, thiserror::Error)]
pub enum ProcessError {
    /// Spawning failed.
    #[error("starting {program}: {source}")]
    Spawn {
        /// Program.
        program: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// No free loopback port.
    #[error("no free TCP port on 127.0.0.1: {0}")]
    Port(std::io::Error),
    /// SUMO exited before accepting the connection.
    #[error("SUMO exited before TraCI connected ({status}): {log}")]
    Exited {
        /// Exit status.
        status: String,
        /// Last line of its log.
        log: String,
    },
    /// The connection failed.
    #[error(transparent)]
    Traci(#[from] TraciError),
}

fn free_port() -> Result<u16, ProcessError> {
    let l = std::net::TcpListener::bind(("127.0.0.1", 0)).map_err(ProcessError::Port)?;
    Ok(l.local_addr().map_err(ProcessError::Port)?.port())
}

/// The last non-empty line of a log file (for one-line errors).
pub fn last_line(path: &Path) -> String {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| {
            t.lines()
                .rev()
                .find(|l| !l.trim().is_empty())
                .map(str::to_owned)
        })
        .unwrap_or_else(|| "no output".into())
}

impl SumoProcess {
    /// Starts `sumo` with `args` and `--remote-port` on 127.0.0.1; its stdout and stderr go to
    /// `log`.
    pub fn start(tools: &SumoTools, args: &[String], log: &Path) -> Result<Self, ProcessError> {
        let port = free_port()?;
        let out = std::fs::File::create(log).map_err(|source| ProcessError::Spawn {
            program: log.into(),
            source,
        })?;
        let err = out.try_clone().map_err(|source| ProcessError::Spawn {
            program: log.into(),
            source,
        })?;
        let mut child = Command::new(&tools.sumo)
            .args(args)
            .arg("--remote-port")
            .arg(port.to_string())
            .env("SUMO_HOME", &tools.home)
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err)
            .spawn()
            .map_err(|source| ProcessError::Spawn {
                program: tools.sumo.clone(),
                source,
            })?;
        let addr = std::net::SocketAddr::from((std::net::Ipv4Addr::LOCALHOST, port));
        let mut exited = None;
        let client =
            Client::connect_addr(addr, Duration::from_secs(60), || match child.try_wait() {
                Ok(Some(st)) => {
                    exited = Some(st.to_string());
                    false
                }
                _ => true,
            });
        let client = match client {
            Ok(c) => c,
            Err(e) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(match exited {
                    Some(status) => ProcessError::Exited {
                        status,
                        log: last_line(log),
                    },
                    None => e.into(),
                });
            }
        };
        Ok(Self {
            child,
            client,
            log: log.into(),
        })
    }

    /// The process id (tests kill it to check the error of a SUMO dying mid-run).
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Whether the process has ended, and how.
    pub fn exit_status(&mut self) -> Option<String> {
        self.child.try_wait().ok().flatten().map(|s| s.to_string())
    }

    /// The log file.
    pub fn log(&self) -> &Path {
        &self.log
    }

    /// Sends `close` and waits for SUMO to end (it writes its output files then).
    pub fn finish(mut self) -> Result<(), TraciError> {
        self.client.close();
        let r = self.client.send().map(|_| ());
        let _ = self.child.wait();
        r
    }
}

impl Drop for SumoProcess {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}
