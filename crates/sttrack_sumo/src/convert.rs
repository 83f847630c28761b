//! Running `netconvert` on the scenario's OpenDRIVE file (cached by content hash), and saying
//! why it failed: netconvert's own error lines, and the OpenDRIVE constructs of the file that
//! netconvert does not take, with how to work around them.

use crate::locate::SumoTools;
use crate::network::NetworkError;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// FNV-1a, 64 bit: the cache key of a conversion.
fn fnv1a(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for &b in *p {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
        h ^= 0xff;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

pub(crate) fn io_err(path: &Path) -> impl Fn(std::io::Error) -> NetworkError + '_ {
    move |e| NetworkError::Io {
        path: path.into(),
        message: e.to_string(),
    }
}

/// Runs netconvert on `xodr` plus optional plain-XML `extra` files (name, text) and options
/// `args`, cached in `cache` under the hash of all inputs; returns the network file.
pub(crate) fn convert(
    tools: &SumoTools,
    xodr: &Path,
    extra: &[(&str, String)],
    args: &[String],
    cache: &Path,
) -> Result<PathBuf, NetworkError> {
    let bytes = std::fs::read(xodr).map_err(io_err(xodr))?;
    let mut parts: Vec<&[u8]> = vec![b"sttrack-net/1", &bytes];
    for (n, t) in extra {
        parts.push(n.as_bytes());
        parts.push(t.as_bytes());
    }
    // options only when there are any: the cache key of a conversion without them is unchanged
    for a in args {
        parts.push(a.as_bytes());
    }
    let key = format!("{:016x}", fnv1a(&parts));
    let out = cache.join(format!("{key}.net.xml"));
    if out.is_file() {
        return Ok(out);
    }
    std::fs::create_dir_all(cache).map_err(io_err(cache))?;
    let work = cache.join(format!("{key}.tmp{}", std::process::id()));
    std::fs::create_dir_all(&work).map_err(io_err(&work))?;
    let mut cmd = std::process::Command::new(&tools.netconvert);
    cmd.env("SUMO_HOME", &tools.home)
        .arg("--opendrive-files")
        .arg(xodr);
    for (name, text) in extra {
        let f = work.join(name);
        std::fs::write(&f, text).map_err(io_err(&f))?;
        let opt = match *name {
            n if n.ends_with(".nod.xml") => "--node-files",
            n if n.ends_with(".edg.xml") => "--edge-files",
            _ => "--connection-files",
        };
        cmd.arg(opt).arg(&f);
    }
    let tmp = work.join("net.xml");
    let res = cmd
        .args(args)
        .arg("-o")
        .arg(&tmp)
        .output()
        .map_err(io_err(&tools.netconvert))?;
    if !res.status.success() {
        let _ = std::fs::remove_dir_all(&work);
        return Err(NetworkError::Netconvert {
            input: xodr.into(),
            message: netconvert_message(&String::from_utf8_lossy(&res.stderr)),
            hint: std::str::from_utf8(&bytes)
                .map(opendrive_hint)
                .unwrap_or_default(),
        });
    }
    std::fs::rename(&tmp, &out).map_err(io_err(&out))?;
    let _ = std::fs::remove_dir_all(&work);
    Ok(out)
}

/// netconvert's error lines (`Error: …`) in the order first written, a repeated line once
/// with its count (`(×3)`), then its last line (`Quitting (on error).`), joined by `; `: the
/// reasons on one line.
pub fn netconvert_message(stderr: &str) -> String {
    let mut errors: Vec<(&str, usize)> = Vec::new();
    for l in stderr.lines().map(str::trim) {
        if !l.starts_with("Error:") {
            continue;
        }
        match errors.iter_mut().find(|e| e.0 == l) {
            Some(e) => e.1 += 1,
            None => errors.push((l, 1)),
        }
    }
    let mut parts: Vec<String> = errors
        .into_iter()
        .map(|(l, n)| {
            if n > 1 {
                format!("{l} (×{n})")
            } else {
                l.into()
            }
        })
        .collect();
    let last = stderr
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .unwrap_or("no output");
    if !parts.iter().any(|p| p.starts_with(last)) {
        parts.push(last.into());
    }
    parts.join("; ")
}

/// The constructs of an OpenDRIVE file that netconvert (SUMO 1.28) does not take, and how to
/// work around each: centre lanes (`<lane id="0">`) without `type` (netconvert requires the
/// attribute and names the road in its error), and direct junctions (`type="direct"`,
/// OpenDRIVE 1.7: connections name a `linkedRoad` and no connecting road; netconvert requires
/// `connectingRoad` and names the junction). Empty when the file has neither (or is not XML:
/// netconvert's own lines say it then).
pub fn opendrive_hint(xodr_text: &str) -> String {
    let Ok(doc) = roxmltree::Document::parse(xodr_text) else {
        return String::new();
    };
    let mut untyped: Vec<&str> = Vec::new();
    for road in doc.descendants().filter(|n| n.has_tag_name("road")) {
        let bare = road.descendants().any(|l| {
            l.has_tag_name("lane")
                && l.parent().is_some_and(|p| p.has_tag_name("center"))
                && l.attribute("type").is_none()
        });
        if bare {
            untyped.push(road.attribute("id").unwrap_or("?"));
        }
    }
    let direct: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("junction") && n.attribute("type") == Some("direct"))
        .map(|n| n.attribute("id").unwrap_or("?"))
        .collect();
    let mut out = String::new();
    if !untyped.is_empty() {
        let _ = write!(
            out,
            "centre lanes (lane 0) without a `type` on road{} {} (netconvert requires one; add type=\"none\" to them, which changes nothing else)",
            if untyped.len() > 1 { "s" } else { "" },
            untyped.join(", ")
        );
    }
    if !direct.is_empty() {
        if !out.is_empty() {
            out.push_str("; ");
        }
        let _ = write!(
            out,
            "direct junction{} {} (type=\"direct\", OpenDRIVE 1.7: lanes linked to a `linkedRoad` without connecting roads), which netconvert does not import (it requires a `connectingRoad`); replace {} by a common junction with connecting roads, or co-simulate on a road without direct junctions (merge plan and merge simulate read them)",
            if direct.len() > 1 { "s" } else { "" },
            direct.join(", "),
            if direct.len() > 1 { "each" } else { "it" }
        );
    }
    if out.is_empty() {
        out
    } else {
        format!(" — the file uses OpenDRIVE that netconvert does not take: {out}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_lines_are_kept_once_with_their_count_and_the_last_line() {
        let err = "Error: a '1'.\nError: a '1'.\nWarning: w\nError: b.\nQuitting (on error).\n";
        assert_eq!(
            netconvert_message(err),
            "Error: a '1'. (×2); Error: b.; Quitting (on error)."
        );
        assert_eq!(netconvert_message(""), "no output");
    }

    #[test]
    fn untyped_centre_lanes_and_direct_junctions_are_named() {
        let x = r#"<OpenDRIVE><road id="7"><lanes><laneSection><center><lane id="0"/></center>
            </laneSection></lanes></road><road id="8"><lanes><laneSection><center>
            <lane id="0" type="none"/></center></laneSection></lanes></road>
            <junction id="3" type="direct"/><junction id="4"/></OpenDRIVE>"#;
        let h = opendrive_hint(x);
        assert!(h.contains("without a `type` on road 7 ("), "{h}");
        assert!(h.contains("direct junction 3 (type="), "{h}");
        assert!(!h.contains("road 8") && !h.contains('4'), "{h}");
        assert_eq!(opendrive_hint("<OpenDRIVE/>"), "");
    }
}
