//! The formulas in the doc comments reach KaTeX intact on docs.rs.
//!
//! rustdoc renders Markdown before the KaTeX header sees the page, and Markdown takes a
//! backslash before ASCII punctuation as an escape: `\{`, `\}`, `\|`, `\,`, `\;` lose their
//! backslash (set braces vanish, norms become absolute values, spacing turns into commas) and
//! `\\` becomes `\` (matrix rows merge). The sources therefore write `\lbrace`, `\rbrace`,
//! `\Vert`, `\thinspace`, `\thickspace` and `\\\\`. This test reads every doc comment of the
//! crate and fails on any backslash that Markdown would eat.

use std::path::Path;

/// Every `(file, line number, text)` of a `///` or `//!` line under `dir`.
fn doc_lines(dir: &Path, out: &mut Vec<(String, usize, String)>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            doc_lines(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            let text = std::fs::read_to_string(&path).unwrap_or_default();
            for (k, line) in text.lines().enumerate() {
                let t = line.trim_start();
                if t.starts_with("///") || t.starts_with("//!") {
                    out.push((path.display().to_string(), k + 1, t[3..].to_owned()));
                }
            }
        }
    }
}

/// The first backslash run in `text` that Markdown would change: one backslash before ASCII
/// punctuation, or exactly two (which render as one).
fn eaten_escape(text: &str) -> Option<String> {
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        if chars[i] != '\\' {
            i += 1;
            continue;
        }
        let start = i;
        while i < chars.len() && chars[i] == '\\' {
            i += 1;
        }
        let run = i - start;
        let next = chars.get(i).copied();
        let punct = next.is_some_and(|c| c.is_ascii_punctuation());
        if (run % 2 == 1 && punct) || run == 2 {
            let end = (i + 1).min(chars.len());
            return Some(chars[start..end].iter().collect());
        }
    }
    None
}

#[test]
fn no_doc_formula_loses_a_backslash_to_markdown() {
    let mut lines = Vec::new();
    doc_lines(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
        &mut lines,
    );
    assert!(lines.len() > 500, "the crate's doc comments were not found");
    let bad: Vec<String> = lines
        .iter()
        .filter_map(|(file, k, text)| eaten_escape(text).map(|e| format!("{file}:{k}: `{e}`")))
        .collect();
    assert!(
        bad.is_empty(),
        "Markdown would eat these backslashes:\n{}",
        bad.join("\n")
    );
}

#[test]
fn the_check_catches_what_it_should() {
    for bad in [r"$\{q\}$", r"$\|x\|$", r"$a\,b$", r"$a\;b$", r"$a \\ b$"] {
        assert!(eaten_escape(bad).is_some(), "{bad}");
    }
    for good in [
        r"$\lbrace q \rbrace$",
        r"$\Vert x \Vert$",
        r"$a \\\\ b$",
        r"$\sqrt{q}$",
    ] {
        assert!(eaten_escape(good).is_none(), "{good}");
    }
}
