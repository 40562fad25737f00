//! Every repository path the README, CONTRIBUTING.md and the manual in `docs/` name exists.
//!
//! The documents name files and directories in backticks (`engine/src/physics/`) and link each
//! other and their headings (`[control](daemon.md#control)`). Files move and headings change;
//! this test fails, listing every stale name with its document and line, when a document still
//! names the old place.

use std::fs;
use std::path::{Path, PathBuf};

/// Top-level directories whose paths the documents name; a token starting with one of these
/// (followed by `/`) is taken as a repository path.
const TOP_LEVEL_DIRECTORIES: &[&str] = &[
    "shared",
    "engine",
    "daemon",
    "tui",
    "tests",
    "clients",
    "recordings",
    "docs",
    ".ci",
    ".cargo",
];

/// Top-level files named without a directory (`Cargo.toml` alone means the workspace's).
const TOP_LEVEL_FILES: &[&str] = &[
    "Cargo.toml",
    "Cargo.lock",
    ".gitignore",
    "LICENSE-MIT",
    "LICENSE-APACHE",
];

/// Characters of placeholders and patterns (`DIR/<run>/…`, `study-ar{1,2}`, `docs/*.md`):
/// a token containing one is not a concrete path.
const PATTERN_CHARACTERS: &[char] = &['*', '?', '{', '}', '<', '>', '…', '$', '|', '[', ']'];

/// A name one document gives, where it gives it.
#[derive(Debug)]
struct Mention {
    document: PathBuf,
    line: usize,
    path: String,
    /// The heading a link points to in the file `path` (`daemon.md#control`).
    anchor: Option<String>,
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the tests crate lies in the workspace")
        .to_path_buf()
}

/// README.md, CONTRIBUTING.md and every `.md` under `docs/`, relative to the root.
fn documents(root: &Path) -> Vec<PathBuf> {
    let mut found = vec![PathBuf::from("README.md"), PathBuf::from("CONTRIBUTING.md")];
    let mut pending = vec![PathBuf::from("docs")];
    while let Some(directory) = pending.pop() {
        let entries = fs::read_dir(root.join(&directory))
            .unwrap_or_else(|e| panic!("read {}: {e}", directory.display()));
        for entry in entries {
            let entry = entry.expect("directory entry");
            let relative = directory.join(entry.file_name());
            if entry.file_type().expect("file type").is_dir() {
                pending.push(relative);
            } else if relative.extension().is_some_and(|e| e == "md") {
                found.push(relative);
            }
        }
    }
    found.sort();
    found
}

/// The word as a repository path, if it looks like one: trailing punctuation and a
/// `:line` suffix removed.
fn as_repository_path(word: &str) -> Option<String> {
    let word = word.trim_start_matches(['(', '"', '\'']);
    let word = word.trim_end_matches(['.', ',', ';', ':', ')', '"', '\'']);
    let word = match word.rsplit_once(':') {
        Some((path, line)) if line.chars().all(|c| c.is_ascii_digit()) => path,
        _ => word,
    };
    if word.is_empty() || word.contains(PATTERN_CHARACTERS) || word.contains("://") {
        return None;
    }
    let under_top_level = TOP_LEVEL_DIRECTORIES.iter().any(|top| {
        word.strip_prefix(top)
            .is_some_and(|rest| rest.starts_with('/'))
    });
    let top_level_file = TOP_LEVEL_FILES.contains(&word)
        || (!word.contains('/')
            && word.ends_with(".md")
            && word
                .chars()
                .take_while(|c| *c != '.')
                .all(|c| c.is_ascii_uppercase()));
    (under_top_level || top_level_file).then(|| word.to_string())
}

/// The words of the inline code spans of one line (text between single backticks).
fn code_span_words(line: &str) -> Vec<&str> {
    line.split('`')
        .skip(1)
        .step_by(2)
        .flat_map(str::split_whitespace)
        .collect()
}

/// Relative link targets of one line (`](target)` or `](target#anchor)`), as the path and the
/// anchor (the path empty for a link within the document).
fn link_targets(line: &str) -> Vec<(&str, Option<&str>)> {
    line.match_indices("](")
        .filter_map(|(at, _)| {
            let rest = &line[at + 2..];
            let target = &rest[..rest.find(')')?];
            let external = target.contains("://") || target.starts_with("mailto:");
            let (path, anchor) = match target.split_once('#') {
                Some((path, anchor)) => (path, Some(anchor)),
                None => (target, None),
            };
            (!target.is_empty() && !external).then_some((path, anchor))
        })
        .collect()
}

/// The anchor GitHub gives a heading: lower case, punctuation dropped, spaces as hyphens.
fn heading_anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || matches!(c, ' ' | '-' | '_'))
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a document's headings (lines starting with `#` outside fenced blocks).
fn anchors(text: &str) -> Vec<String> {
    let mut in_fence = false;
    let mut found = Vec::new();
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_fence = !in_fence;
        } else if !in_fence && line.starts_with('#') {
            found.push(heading_anchor(line.trim_start_matches('#')));
        }
    }
    found
}

/// Every path one document names: backticked tokens that look like repository paths (also the
/// words of fenced blocks that start with a top-level directory, such as a command's
/// `recordings/demo.mcap`), as paths from the root, and its relative links, as paths from the
/// document's directory with the heading they point to.
fn mentions(root: &Path, document: &Path) -> Vec<Mention> {
    let text = fs::read_to_string(root.join(document))
        .unwrap_or_else(|e| panic!("read {}: {e}", document.display()));
    let directory = document.parent().unwrap_or(Path::new(""));
    let mut found = Vec::new();
    let mut in_fence = false;
    for (index, line) in text.lines().enumerate() {
        let mut add = |path: String, anchor: Option<&str>| {
            found.push(Mention {
                document: document.to_path_buf(),
                line: index + 1,
                path,
                anchor: anchor.map(String::from),
            })
        };
        if line.trim_start().starts_with("```") {
            in_fence = !in_fence;
            continue;
        }
        if in_fence {
            for path in line.split_whitespace().filter_map(as_repository_path) {
                if path.contains('/') {
                    add(path, None);
                }
            }
            continue;
        }
        for path in code_span_words(line)
            .into_iter()
            .filter_map(as_repository_path)
        {
            add(path, None);
        }
        for (target, anchor) in link_targets(line) {
            let file = if target.is_empty() {
                document.to_path_buf()
            } else {
                directory.join(target)
            };
            add(file.to_string_lossy().into_owned(), anchor);
        }
    }
    found
}

/// Whether the path exists and, for a link to a heading of a Markdown file, the heading too.
fn names_what_exists(root: &Path, mention: &Mention) -> bool {
    let path = root.join(&mention.path);
    match &mention.anchor {
        None => path.exists(),
        Some(anchor) => fs::read_to_string(&path).is_ok_and(|text| anchors(&text).contains(anchor)),
    }
}

#[test]
fn every_path_the_documents_name_exists() {
    let root = workspace_root();
    let documents = documents(&root);
    assert!(
        documents.len() > 3,
        "found only {documents:?}: the manual is expected under docs/"
    );
    let all: Vec<Mention> = documents
        .iter()
        .flat_map(|document| mentions(&root, document))
        .collect();
    assert!(
        all.len() > 50,
        "only {} paths found in {} documents: the scanner no longer recognises them",
        all.len(),
        documents.len()
    );
    let missing: Vec<String> = all
        .iter()
        .filter(|mention| !names_what_exists(&root, mention))
        .map(|m| match &m.anchor {
            Some(anchor) => format!("{}:{}: {}#{anchor}", m.document.display(), m.line, m.path),
            None => format!("{}:{}: {}", m.document.display(), m.line, m.path),
        })
        .collect();
    assert!(
        missing.is_empty(),
        "{} of {} paths the documents name do not exist:\n{}",
        missing.len(),
        all.len(),
        missing.join("\n")
    );
}

#[test]
fn the_scanner_recognises_paths_and_skips_placeholders() {
    let paths: Vec<Option<String>> = [
        "engine/src/physics/",
        "(tests/tests/doc_paths.rs).",
        "daemon/src/launch.rs:12",
        "README.md",
        "Cargo.toml",
        "docs/*.md",
        "DIR/RUN/scene.toml",
        "SCENE.toml",
        "findings.md",
        "shared-memory",
        "https://example.org/docs/x",
    ]
    .into_iter()
    .map(as_repository_path)
    .collect();
    let expected = [
        Some("engine/src/physics/"),
        Some("tests/tests/doc_paths.rs"),
        Some("daemon/src/launch.rs"),
        Some("README.md"),
        Some("Cargo.toml"),
        None,
        None,
        None,
        None,
        None,
        None,
    ];
    let expected: Vec<Option<String>> = expected.iter().map(|e| e.map(String::from)).collect();
    assert_eq!(paths, expected);
    assert_eq!(
        code_span_words("see `a b` and `c`, not d"),
        vec!["a", "b", "c"]
    );
    assert_eq!(
        link_targets("[x](daemon.md#names), [y](https://e.org), [z](../README.md), [w](#keys)"),
        vec![
            ("daemon.md", Some("names")),
            ("../README.md", None),
            ("", Some("keys"))
        ]
    );
    assert_eq!(
        heading_anchor(" Field averages (`--fields-out FIELDS.json`)"),
        "field-averages---fields-out-fieldsjson"
    );
    assert_eq!(heading_anchor(" ParaView / VTK"), "paraview--vtk");
}
