//! The repository stands alone: no tracked file refers to a path outside it,
//! every cited document exists in it, every `docs/model.md §N.M` citation names
//! a heading of `docs/model.md`, every repository path the README writes in
//! backticks exists, and `docs/interface.md` documents every output table and
//! column the code declares (`sweep::table::REGISTRY`) and every spec key with a
//! default. The reference is the repository itself: the file list from
//! `git ls-files` (or a walk of the tree when there is no `.git`).
//!
//! The forbidden strings are assembled from pieces so that this file does not
//! contain them literally.
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Repository-relative paths of the tracked files (`git ls-files`), or of every
/// file under the root except build and environment folders when git is absent.
fn tracked_files() -> Vec<String> {
    let root = root();
    if root.join(".git").exists() {
        let out = Command::new("git")
            .args(["ls-files", "-z"])
            .current_dir(&root)
            .output();
        if let Ok(out) = out
            && out.status.success()
        {
            return String::from_utf8_lossy(&out.stdout)
                .split('\0')
                .filter(|s| !s.is_empty())
                .map(str::to_string)
                .collect();
        }
    }
    let mut files = Vec::new();
    walk(&root, &root, &mut files);
    files
}

fn walk(root: &Path, dir: &Path, files: &mut Vec<String>) {
    const SKIP: [&str; 4] = ["target", "out", ".venv", ".git"];
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().to_string();
        if path.is_dir() {
            if dir == root && SKIP.contains(&name.as_str()) {
                continue;
            }
            walk(root, &path, files);
        } else if let Ok(rel) = path.strip_prefix(root) {
            files.push(rel.to_string_lossy().replace('\\', "/"));
        }
    }
}

/// The text files among `files` with their contents (binary files — images,
/// Parquet — are skipped: not UTF-8 or containing NUL).
fn text_files(files: &[String]) -> Vec<(String, String)> {
    files
        .iter()
        .filter_map(|f| {
            let bytes = std::fs::read(root().join(f)).ok()?;
            if bytes.contains(&0) {
                return None;
            }
            String::from_utf8(bytes).ok().map(|t| (f.clone(), t))
        })
        .collect()
}

/// The text files whose citations are checked: every tracked text file but
/// this one, whose scanner tests hold made-up citations.
fn citing_files() -> Vec<(String, String)> {
    text_files(&tracked_files())
        .into_iter()
        .filter(|(f, _)| f != "tests/repository.rs")
        .collect()
}

fn line_of(text: &str, byte: usize) -> usize {
    text[..byte].matches('\n').count() + 1
}

#[test]
fn no_tracked_file_refers_to_a_path_outside_the_repository() {
    let forbidden: Vec<String> = vec![
        ["..", "/shared"].concat(),
        ["shared", "/reference"].concat(),
        ["DES", "IGN.md"].concat(),
        ["INTER", "FACE.md"].concat(),
        ["/wo", "rk/"].concat(),
        ["/ho", "me/"].concat(),
        ["/ro", "ot/"].concat(),
    ];
    let files = tracked_files();
    assert!(!files.is_empty(), "no files found under {:?}", root());
    let mut hits = Vec::new();
    for (file, text) in text_files(&files) {
        for f in &forbidden {
            for (at, _) in text.match_indices(f.as_str()) {
                hits.push(format!("{file}:{}: `{f}`", line_of(&text, at)));
            }
        }
    }
    assert!(
        hits.is_empty(),
        "tracked files refer to paths outside the repository:\n{}",
        hits.join("\n")
    );
}

/// Every `docs/….md` written in a tracked file (the regex
/// `docs/[A-Za-z0-9_./-]+\.md`, longest match).
fn cited_docs(text: &str) -> Vec<(usize, String)> {
    let allowed = |c: char| c.is_ascii_alphanumeric() || "_./-".contains(c);
    let mut out = Vec::new();
    for (at, _) in text.match_indices("docs/") {
        let run: String = text[at..].chars().take_while(|&c| allowed(c)).collect();
        if let Some(end) = run.rfind(".md")
            && end > "docs/".len()
        {
            out.push((at, run[..end + 3].to_string()));
        }
    }
    out
}

#[test]
fn every_cited_document_exists() {
    let root = root();
    let mut missing = Vec::new();
    for (file, text) in citing_files() {
        for (at, doc) in cited_docs(&text) {
            if !root.join(&doc).is_file() {
                missing.push(format!("{file}:{}: {doc}", line_of(&text, at)));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "cited documents that do not exist:\n{}",
        missing.join("\n")
    );
}

/// Section numbers of the Markdown headings of `text` (`## 3.1 Blade
/// structure` → `3.1`).
fn heading_numbers(text: &str) -> BTreeSet<String> {
    text.lines()
        .filter(|l| l.starts_with('#'))
        .filter_map(|l| {
            let title = l.trim_start_matches('#').trim_start();
            let number: String = title
                .chars()
                .take_while(|c| c.is_ascii_digit() || *c == '.')
                .collect();
            let number = number.trim_end_matches('.');
            (!number.is_empty()).then(|| number.to_string())
        })
        .collect()
}

/// The section numbers cited right after `doc` in `text`: `§3.1`, and lists
/// such as `§3.1, §3.3` or `§5 and §6.2` (the document name may be in
/// backticks).
fn cited_sections(text: &str, doc: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (at, m) in text.match_indices(doc) {
        let mut rest = &text[at + m.len()..];
        loop {
            // separators, and the comment markers of a continued line
            let trimmed = rest.trim_start_matches([' ', ',', '/', '`', '\n', '!', '#']);
            let trimmed = trimmed.strip_prefix("and ").unwrap_or(trimmed);
            let Some(after) = trimmed.strip_prefix('§') else {
                break;
            };
            let number: String = after
                .chars()
                .take_while(|c| c.is_ascii_digit() || *c == '.')
                .collect();
            let number = number.trim_end_matches('.').to_string();
            if number.is_empty() {
                break;
            }
            rest = &after[number.len()..];
            out.push((at, number));
        }
    }
    out
}

#[test]
fn every_cited_section_is_a_heading() {
    let root = root();
    assert!(
        root.join("docs/model.md").is_file(),
        "docs/model.md exists (the model and method)"
    );
    let texts = citing_files();
    let docs: BTreeSet<String> = texts
        .iter()
        .flat_map(|(_, t)| cited_docs(t).into_iter().map(|d| d.1))
        .filter(|d| root.join(d).is_file())
        .collect();
    let mut missing = Vec::new();
    for doc in &docs {
        let headings = heading_numbers(&std::fs::read_to_string(root.join(doc)).unwrap());
        for (file, text) in &texts {
            for (at, section) in cited_sections(text, doc) {
                if !headings.contains(&section) {
                    missing.push(format!(
                        "{file}:{}: {doc} §{section} (headings: {headings:?})",
                        line_of(text, at)
                    ));
                }
            }
        }
    }
    assert!(
        missing.is_empty(),
        "citations of sections that the cited document does not have:\n{}",
        missing.join("\n")
    );
}

/// Every `NAME.md` written in `text` that is not part of a URL: a path (with
/// `/`) or a bare file name.
fn cited_markdown(text: &str) -> Vec<(usize, String)> {
    let allowed = |c: char| c.is_ascii_alphanumeric() || "_./-".contains(c);
    let mut out = Vec::new();
    for (at, _) in text.match_indices(".md") {
        if text[at + 3..]
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphanumeric())
        {
            continue; // `.mdx`, `.md5`, …
        }
        let start = text[..at]
            .char_indices()
            .rev()
            .take_while(|&(_, c)| allowed(c))
            .last()
            .map_or(at, |(i, _)| i);
        let name = text[start..at + 3].trim_start_matches("./");
        if name.starts_with(".md") || text[..start].ends_with(':') {
            continue;
        }
        out.push((start, name.to_string()));
    }
    out
}

#[test]
fn every_cited_markdown_file_exists() {
    // a path is found from the repository root or from the citing file's
    // folder; a bare name must be a tracked file's name. Not citations of this
    // repository: files of other public repositories that
    // docs/data-provenance.md names by repository and path, and the output
    // file of a usage example.
    const NOT_CITATIONS: [&str; 2] = ["crates/validation/", "table4.md"];
    let root = root();
    let files = tracked_files();
    let names: BTreeSet<&str> = files
        .iter()
        .map(|f| f.rsplit('/').next().unwrap_or(f))
        .collect();
    let mut missing = Vec::new();
    for (file, text) in citing_files() {
        let dir = Path::new(&file).parent().unwrap_or(Path::new(""));
        for (at, name) in cited_markdown(&text) {
            if NOT_CITATIONS.iter().any(|n| name.starts_with(n)) {
                continue;
            }
            let found = if name.contains('/') {
                root.join(&name).is_file() || root.join(dir).join(&name).is_file()
            } else {
                names.contains(name.as_str())
            };
            if !found {
                missing.push(format!("{file}:{}: {name}", line_of(&text, at)));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "cited Markdown files that are not in the repository:\n{}",
        missing.join("\n")
    );
}

/// Repository paths in the backticked spans and fenced code of a Markdown text.
fn backticked_paths(text: &str) -> Vec<String> {
    const PREFIXES: [&str; 7] = [
        "sweeps/", "scripts/", "docs/", "data/", "src/", "tests/", "benches/",
    ];
    // odd-numbered pieces between backticks are code (a fence ``` is three
    // backticks: its content lands in a code piece as well)
    let mut out = Vec::new();
    for (i, piece) in text.split('`').enumerate() {
        if i % 2 == 0 {
            continue;
        }
        for token in piece.split_whitespace() {
            let token = token.trim_matches(|c: char| ",;:()[]\"'".contains(c));
            let token = token.trim_end_matches('.');
            if !PREFIXES.iter().any(|p| token.starts_with(p))
                || token.contains(['<', '{', '$', '…'])
            {
                continue;
            }
            out.push(token.to_string());
        }
    }
    out
}

#[test]
fn every_path_in_the_readme_exists() {
    let root = root();
    let readme = std::fs::read_to_string(root.join("README.md")).expect("README.md");
    let paths = backticked_paths(&readme);
    assert!(!paths.is_empty(), "the README names no repository path");
    let mut missing = Vec::new();
    for p in paths {
        // a glob (`data/configurations/*.toml`): its folder must exist
        let checked = match p.find('*') {
            Some(star) => p[..star].rsplit_once('/').map_or("", |(dir, _)| dir),
            None => p.as_str(),
        };
        if !root.join(checked).exists() {
            missing.push(p);
        }
    }
    assert!(
        missing.is_empty(),
        "README paths that do not exist: {missing:?}"
    );
}

#[test]
fn the_interface_document_has_every_table_and_column() {
    let doc = std::fs::read_to_string(root().join("docs/interface.md"))
        .expect("docs/interface.md exists (the command-line, spec and table contract)");
    let mut missing = Vec::new();
    for table in rotorsweep::sweep::REGISTRY {
        if !doc
            .lines()
            .any(|l| l.trim() == format!("### {}", table.name))
        {
            missing.push(format!("heading `### {}`", table.name));
        }
        for c in table.columns {
            if !doc.contains(&format!("`{}`", c.name)) {
                missing.push(format!("column `{}` of `{}`", c.name, table.name));
            }
        }
    }
    let key_columns = [
        "baseline",
        "baseline_key",
        "configuration",
        "speed_kt",
        "gj_scale",
        "ei_flap_scale",
        "ei_lag_scale",
    ];
    for k in key_columns {
        if !doc.contains(&format!("`{k}`")) {
            missing.push(format!("key column `{k}`"));
        }
    }
    assert!(
        missing.is_empty(),
        "docs/interface.md does not document: {missing:?}"
    );
}

#[test]
fn the_interface_document_has_every_spec_key() {
    use rotorsweep::sweep::spec::{AnalysisSettings, HqSettings, SensitivitySettings};
    let doc = std::fs::read_to_string(root().join("docs/interface.md"))
        .expect("docs/interface.md exists");
    let mut keys: Vec<String> = ["name", "configurations", "speeds_kt"]
        .map(String::from)
        .to_vec();
    for (section, value) in [
        (
            "analysis",
            serde_json::to_value(AnalysisSettings::default()),
        ),
        (
            "sensitivities",
            serde_json::to_value(SensitivitySettings::default()),
        ),
        ("hq", serde_json::to_value(HqSettings::default())),
    ] {
        let value = value.expect("settings serialise");
        let object = value.as_object().expect("settings are a table");
        keys.extend(object.keys().map(|k| format!("{section}.{k}")));
    }
    // keys skipped when empty by serde
    keys.extend(
        [
            "sensitivities.elements",
            "sensitivities.extrapolation_steps",
        ]
        .map(String::from),
    );
    // written `[section] key` in the spec table, top-level keys as `key`
    let missing: Vec<&String> = keys
        .iter()
        .filter(|k| {
            let written = match k.split_once('.') {
                Some((section, leaf)) => format!("`[{section}] {leaf}`"),
                None => format!("`{k}`"),
            };
            !doc.contains(&written)
        })
        .collect();
    assert!(
        missing.is_empty(),
        "docs/interface.md does not document the spec keys {missing:?}"
    );
}

#[test]
fn the_scanners_find_what_they_should() {
    // the helpers themselves, on known text
    let t = "see docs/model.md §3.1, §4 and §6.2. Also (docs/interface.md).";
    let docs: Vec<String> = cited_docs(t).into_iter().map(|d| d.1).collect();
    assert_eq!(docs, ["docs/model.md", "docs/interface.md"]);
    let sections: Vec<String> = cited_sections(t, "docs/model.md")
        .into_iter()
        .map(|s| s.1)
        .collect();
    assert_eq!(sections, ["3.1", "4", "6.2"]);
    let t2 = "(`docs/model.md` §6.3) and docs/model.md\n//! §3.4 but docs/model.md, §9";
    let sections: Vec<String> = cited_sections(t2, "docs/model.md")
        .into_iter()
        .map(|s| s.1)
        .collect();
    assert_eq!(sections, ["6.3", "3.4", "9"]);
    let md: Vec<String> =
        cited_markdown("see README.md, ../a/b.md and https://x.org/c.md or d.mdx")
            .into_iter()
            .map(|m| m.1)
            .collect();
    assert_eq!(md, ["README.md", "../a/b.md"]);
    let h = heading_numbers("# Title\n## 3 Model\n### 3.1 Blade\n## 10. End\ntext 4.2\n");
    assert_eq!(
        h,
        ["10", "3", "3.1"]
            .map(String::from)
            .into_iter()
            .collect::<BTreeSet<_>>()
    );
    let p = backticked_paths(
        "Run `sweeps/a.toml`, then\n```sh\npython scripts/b.py x\n```\n`out/x` `data/*.csv`.",
    );
    assert_eq!(p, ["sweeps/a.toml", "scripts/b.py", "data/*.csv"]);
}
