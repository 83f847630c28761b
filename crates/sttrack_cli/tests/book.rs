//! The book (`docs/`, mdBook) builds without warnings, every relative link and anchor in it and
//! in the README resolves, and its generated pages are current.

use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const MDBOOK_INSTALL: &str =
    "install it with `cargo install mdbook --version 0.5.4 --locked` (scripts/test does)";

/// Builds the book into a temporary directory; fails on any warning or error mdbook prints.
fn build_book() -> tempfile::TempDir {
    let out = tempfile::tempdir().unwrap();
    let run = Command::new("mdbook")
        .arg("build")
        .arg(root().join("docs"))
        .arg("--dest-dir")
        .arg(out.path())
        .output()
        .unwrap_or_else(|e| panic!("mdbook not found ({e}): {MDBOOK_INSTALL}"));
    let log =
        String::from_utf8_lossy(&run.stderr).to_string() + &String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "mdbook build failed:\n{log}");
    let noisy: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("WARN") || l.contains("ERROR"))
        .collect();
    assert!(
        noisy.is_empty(),
        "mdbook build warned:\n{}",
        noisy.join("\n")
    );
    out
}

/// Every value of `attr="..."` in `html`.
fn attr_values<'a>(html: &'a str, attr: &str) -> Vec<&'a str> {
    let key = format!("{attr}=\"");
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(i) = rest.find(&key) {
        let after = &rest[i + key.len()..];
        let end = after.find('"').unwrap_or(after.len());
        out.push(&after[..end]);
        rest = &after[end..];
    }
    out
}

fn html_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            html_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "html") {
            out.push(p);
        }
    }
}

fn is_external(link: &str) -> bool {
    link.starts_with("http://")
        || link.starts_with("https://")
        || link.starts_with("mailto:")
        || link.starts_with("data:")
        || link.starts_with("javascript:")
}

#[test]
fn book_builds_and_every_link_resolves() {
    let out = build_book();
    let mut files = Vec::new();
    html_files(out.path(), &mut files);
    assert!(files.len() > 20, "only {} pages built", files.len());
    let mut ids: HashMap<PathBuf, BTreeSet<String>> = HashMap::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let set = attr_values(&text, "id")
            .into_iter()
            .map(String::from)
            .collect();
        ids.insert(f.canonicalize().unwrap(), set);
    }
    let mut broken = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let links = attr_values(&text, "href")
            .into_iter()
            .chain(attr_values(&text, "src"));
        for link in links {
            if link.is_empty() || is_external(link) || link.contains("{{") {
                continue;
            }
            let (path, frag) = link.split_once('#').unwrap_or((link, ""));
            let target = if path.is_empty() {
                f.clone()
            } else {
                f.parent()
                    .unwrap()
                    .join(path.split('?').next().unwrap_or(path))
            };
            let Ok(target) = target.canonicalize() else {
                broken.push(format!("{}: {link} (no such file)", f.display()));
                continue;
            };
            if !frag.is_empty()
                && target.extension().is_some_and(|x| x == "html")
                && !ids.get(&target).is_some_and(|s| s.contains(frag))
            {
                broken.push(format!("{}: {link} (no #{frag})", f.display()));
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

/// The README's relative links name files of the repository.
#[test]
fn readme_links_resolve() {
    let text = std::fs::read_to_string(root().join("README.md")).unwrap();
    let mut broken = Vec::new();
    let mut rest = text.as_str();
    while let Some(i) = rest.find("](") {
        let after = &rest[i + 2..];
        let end = after.find(')').unwrap_or(after.len());
        let link = &after[..end];
        rest = &after[end..];
        if is_external(link) || link.starts_with('#') {
            continue;
        }
        let path = link.split('#').next().unwrap_or(link);
        if !root().join(path).exists() {
            broken.push(link.to_string());
        }
    }
    assert!(
        broken.is_empty(),
        "README links to missing files: {broken:?}"
    );
    assert!(
        text.lines().count() <= 150,
        "README has {} lines; the front door stays within 150 (move detail into the book)",
        text.lines().count()
    );
}

/// `docs/src/commands.md` is `sttrack cli-reference`.
#[test]
fn command_reference_is_current() {
    let out = assert_cmd::Command::cargo_bin("sttrack")
        .unwrap()
        .arg("cli-reference")
        .output()
        .unwrap();
    assert!(out.status.success());
    let expected = String::from_utf8(out.stdout).unwrap();
    let path = root().join("docs/src/commands.md");
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == expected,
        "docs/src/commands.md is out of date: run `cargo run --release -- cli-reference > docs/src/commands.md`"
    );
    // every subcommand has its section
    for cmd in [
        "evaluate",
        "alignment stakeout",
        "simulate",
        "merge cosim",
        "sweep summarize",
        "settings",
    ] {
        assert!(
            expected.contains(&format!("## `sttrack {cmd}`")),
            "{cmd} missing"
        );
    }
}
