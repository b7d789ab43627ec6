//! Every relative link in the top-level Markdown files and under `docs/` points at a file or
//! folder that exists, and every `#anchor` into a Markdown file names one of its headings
//! (GitHub's heading ids). Web links are not followed.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The Markdown files checked: the top-level ones and everything under `docs/`.
fn files() -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = [
        "README.md",
        "CONTRIBUTING.md",
        "CHANGELOG.md",
        "SECURITY.md",
    ]
    .iter()
    .map(|f| root().join(f))
    .filter(|p| p.is_file())
    .collect();
    let mut stack = vec![root().join("docs")];
    while let Some(dir) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The lines outside fenced code blocks, with their numbers.
fn prose(text: &str) -> Vec<(usize, &str)> {
    let mut fenced = false;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if !fenced {
            out.push((i + 1, line));
        }
    }
    out
}

/// A heading's id as GitHub writes it: lower case, every character but letters, digits,
/// `_`, `-` and spaces dropped, spaces turned into `-`.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | ' '))
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The ids of a Markdown file's headings; a repeated id gets `-1`, `-2`, ... as on GitHub.
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    let mut out = BTreeSet::new();
    for (_, line) in prose(text) {
        let hashes = line.chars().take_while(|&c| c == '#').count();
        if !(1..=6).contains(&hashes) || !line[hashes..].starts_with(' ') {
            continue;
        }
        let s = slug(&line[hashes..]);
        let n = seen.entry(s.clone()).or_insert(0);
        out.insert(if *n == 0 { s } else { format!("{s}-{n}") });
        *n += 1;
    }
    out
}

/// A line without its inline code spans (a span's text is not a link).
fn without_code(line: &str) -> String {
    let mut out = String::new();
    let mut rest = line;
    while let Some(start) = rest.find('`') {
        out.push_str(&rest[..start]);
        let ticks = rest[start..].chars().take_while(|&c| c == '`').count();
        let fence = "`".repeat(ticks);
        let after = &rest[start + ticks..];
        match after.find(&fence) {
            Some(end) => rest = &after[end + ticks..],
            None => {
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// The link targets of one line: `[text](target)`, `![alt](target)`, and HTML `src="..."`
/// and `href="..."`.
fn targets(line: &str) -> Vec<String> {
    let line = without_code(line);
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(i) = line[from..].find("](") {
        let start = from + i + 2;
        let mut depth = 0usize;
        let mut end = None;
        for (j, c) in line[start..].char_indices() {
            match c {
                '(' => depth += 1,
                ')' if depth == 0 => {
                    end = Some(start + j);
                    break;
                }
                ')' => depth -= 1,
                _ => {}
            }
        }
        let Some(end) = end else {
            break;
        };
        let t = line[start..end].split_whitespace().next().unwrap_or("");
        out.push(t.trim_matches(|c| c == '<' || c == '>').to_string());
        from = end;
    }
    for attr in ["src=\"", "href=\""] {
        let mut from = 0;
        while let Some(i) = line[from..].find(attr) {
            let start = from + i + attr.len();
            let Some(len) = line[start..].find('"') else {
                break;
            };
            out.push(line[start..start + len].to_string());
            from = start + len;
        }
    }
    out
}

/// Whether a target leaves the repository (a web or mail link).
fn external(t: &str) -> bool {
    t.contains("://") || t.starts_with("mailto:")
}

#[test]
fn every_relative_link_in_the_docs_resolves() {
    let files = files();
    assert!(
        files.iter().any(|f| f.ends_with("README.md")) && files.len() >= 10,
        "found only {} Markdown files",
        files.len()
    );
    let mut checked = 0;
    let mut broken = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let rel = f.strip_prefix(root()).unwrap_or(f).display().to_string();
        let dir = f.parent().unwrap();
        for (n, line) in prose(&text) {
            for t in targets(line) {
                if t.is_empty() || external(&t) {
                    continue;
                }
                checked += 1;
                let (path, anchor) = match t.split_once('#') {
                    Some((p, a)) => (p, Some(a)),
                    None => (t.as_str(), None),
                };
                let target = if path.is_empty() {
                    f.clone()
                } else {
                    dir.join(path)
                };
                if !target.exists() {
                    broken.push(format!("{rel}:{n}: {t}: no such file"));
                    continue;
                }
                if let Some(a) = anchor
                    && target.extension().is_some_and(|x| x == "md")
                {
                    let other = std::fs::read_to_string(&target).unwrap();
                    if !anchors(&other).contains(a) {
                        broken.push(format!("{rel}:{n}: {t}: no heading with id \"{a}\""));
                    }
                }
            }
        }
    }
    assert!(checked > 100, "checked only {checked} links");
    assert!(
        broken.is_empty(),
        "{} broken links:\n{}",
        broken.len(),
        broken.join("\n")
    );
}

#[test]
fn heading_ids_follow_github() {
    assert_eq!(slug(" `natmo/nav/{world}`"), "natmonavworld");
    assert_eq!(
        slug(" Satellite files (`*.satellite.toml`)"),
        "satellite-files-satellitetoml"
    );
    assert_eq!(
        slug(" Over several services (`--remote ENDPOINT`)"),
        "over-several-services---remote-endpoint"
    );
    assert_eq!(
        slug(" Satellite attitude on SO(3)"),
        "satellite-attitude-on-so3"
    );
    let ids = anchors("# A\n## B b\n```\n# not a heading\n```\n## B b\n");
    assert_eq!(
        ids,
        ["a", "b-b", "b-b-1"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    );
    assert_eq!(
        targets("see [x](a.md#b) and `[y](not.md)` and <img src=\"i.png\"> [z](f(1).md)"),
        vec!["a.md#b", "f(1).md", "i.png"]
    );
}
