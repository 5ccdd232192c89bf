//! Tidy: the docs that describe the tree stay true to it.
//!
//! * Every Rust source file of the repository has a row in ARCHITECTURE.md's
//!   code map (a `mod.rs` or `lib.rs` may instead be covered by a row for its
//!   folder), and every path a row names exists.
//! * Every model shipped in `models/` is named in the README and in the code
//!   map's `models/` row.
//! * No source file outside tests and generated code is over the size budget.
//! * No hand-written function (tests aside) is over [`MAX_FN_LINES`] lines,
//!   but those in [`ALLOWED_LONG`], each of which must still be over it.
//! * Per-run output (`results/`, the default output folders) is never
//!   tracked and is ignored by git; the reference runs are in `docs/results/`.

#[path = "tidy/fn_extents.rs"]
mod fn_extents;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Lines a hand-written source file may have (tests aside).
const MAX_SOURCE_LINES: usize = 600;

/// Lines a hand-written function may have, from `fn` to its closing brace.
const MAX_FN_LINES: usize = 150;

/// Functions over [`MAX_FN_LINES`] that are being split: `(file, function)`.
/// These entries are to be removed: delete one when its function is split;
/// the test fails while an entry is no longer over the limit (or gone), so
/// the list only shrinks. Never add to it.
const ALLOWED_LONG: &[(&str, &str)] = &[];

/// Where the function-length rule applies: these folders' hand-written
/// sources (`runtime/` only under a `src/` folder), tests and build output
/// aside.
const FN_RULE_DIRS: [&str; 8] = [
    "src/",
    "codegen/src/",
    "runtime/",
    "embed/",
    "scaling/",
    "benches/",
    "examples/",
    "build.rs",
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()))
}

/// The paths named by the code map: the first backticked span of the first
/// column of each table row under `## Code map`.
fn code_map_paths() -> Vec<String> {
    let text = read(&root().join("ARCHITECTURE.md"));
    let section = text
        .split("\n## Code map")
        .nth(1)
        .expect("ARCHITECTURE.md has a '## Code map' section");
    let section = section.split("\n## ").next().unwrap_or(section);
    let mut paths = Vec::new();
    for line in section.lines() {
        let Some(rest) = line.strip_prefix('|') else {
            continue;
        };
        let first = rest.split('|').next().unwrap_or("");
        let mut spans = first.split('`');
        if let (Some(_), Some(path)) = (spans.next(), spans.next()) {
            paths.push(path.trim().to_string());
        }
    }
    assert!(
        paths.len() > 10,
        "ARCHITECTURE.md's code map has only {} rows: is the table's format intact?",
        paths.len()
    );
    paths
}

/// Every `.rs` file under `dir`, relative to the repository root, skipping
/// build output and fixtures.
fn rust_files(dir: &Path, out: &mut Vec<String>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if path.is_dir() {
            if matches!(name.as_str(), "target" | "fixtures" | "results" | ".git")
                || name.starts_with('.')
            {
                continue;
            }
            rust_files(&path, out);
        } else if name.ends_with(".rs") {
            let rel = path.strip_prefix(root()).expect("under the root");
            out.push(rel.to_string_lossy().replace('\\', "/"));
        }
    }
}

fn all_sources() -> Vec<String> {
    let mut files = Vec::new();
    rust_files(&root(), &mut files);
    files.sort();
    files
}

#[test]
fn every_code_map_row_names_an_existing_path() {
    let paths = code_map_paths();
    let mut seen = BTreeSet::new();
    let twice: Vec<&String> = paths.iter().filter(|p| !seen.insert(*p)).collect();
    assert!(
        twice.is_empty(),
        "ARCHITECTURE.md's code map lists these paths more than once: {twice:?}; merge the rows"
    );
    let missing: Vec<String> = paths
        .into_iter()
        .filter(|p| !root().join(p.trim_end_matches('/')).exists())
        .collect();
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md's code map names paths that do not exist: {missing:?}; \
         fix the rows (or the tree)"
    );
}

#[test]
fn every_source_file_has_a_code_map_row() {
    let rows: BTreeSet<String> = code_map_paths()
        .into_iter()
        .map(|p| p.trim_end_matches('/').to_string())
        .collect();
    let uncovered: Vec<String> = all_sources()
        .into_iter()
        .filter(|file| {
            if rows.contains(file) {
                return false;
            }
            let path = Path::new(file);
            let stem = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
            let dir = path.parent().map(|d| d.to_string_lossy().into_owned());
            let folder_row = |d: &str| rows.contains(d);
            match (stem, dir) {
                // A folder module, or a crate root covered by its crate's row.
                ("mod.rs", Some(d)) => !folder_row(&d),
                ("lib.rs" | "main.rs", Some(d)) => {
                    let krate = d.strip_suffix("/src").unwrap_or(&d);
                    !(folder_row(&d) || folder_row(krate) || d == "src")
                }
                _ => true,
            }
        })
        .collect();
    assert!(
        uncovered.is_empty(),
        "these source files have no row in ARCHITECTURE.md's code map: {uncovered:?}; \
         add a row saying what each holds"
    );
}

#[test]
fn every_shipped_model_is_documented() {
    let readme = read(&root().join("README.md"));
    let arch = read(&root().join("ARCHITECTURE.md"));
    let models_row = arch
        .lines()
        .find(|l| l.starts_with("| `models/`"))
        .expect("ARCHITECTURE.md's code map has a `models/` row");
    let mut names = Vec::new();
    for entry in std::fs::read_dir(root().join("models")).expect("models/") {
        let path = entry.expect("entry").path();
        if path.extension().and_then(|e| e.to_str()) == Some("urdf") {
            names.push(path.file_stem().unwrap().to_string_lossy().into_owned());
        }
    }
    assert!(!names.is_empty(), "models/ has no URDF");
    for name in &names {
        let quoted = format!("`{name}`");
        assert!(
            readme.contains(&quoted),
            "README.md does not name the shipped model {quoted}"
        );
        assert!(
            models_row.contains(&quoted),
            "ARCHITECTURE.md's models/ row does not name {quoted}"
        );
    }
}

#[test]
fn no_source_file_is_over_budget() {
    let over: Vec<String> = all_sources()
        .into_iter()
        .filter(|f| !f.starts_with("tests/") && !f.contains("/tests/"))
        .filter_map(|f| {
            let lines = read(&root().join(&f)).lines().count();
            (lines > MAX_SOURCE_LINES).then(|| format!("{f} ({lines} lines)"))
        })
        .collect();
    assert!(
        over.is_empty(),
        "source files over {MAX_SOURCE_LINES} lines (split them by stage or concern): {over:?}"
    );
}

/// Backticked repository paths in a document (a file `dir/name.rs`, a
/// folder `dir/`, one brace group `dir/{a,b}.rs`), skipping
/// globs, placeholders and paths outside the repository.
fn doc_paths(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (i, span) in text.split('`').enumerate() {
        if i % 2 == 0 || span.contains(char::is_whitespace) || !span.contains('/') {
            continue;
        }
        let looks_like_path = [".rs", ".toml", ".md", ".py", ".cpp", ".urdf", "/"]
            .iter()
            .any(|ext| span.ends_with(ext));
        let placeholder = ["*", "$", "..", "NAME", "::", "~", "…"]
            .iter()
            .any(|p| span.contains(p))
            || span.starts_with('/')
            || span.chars().any(|c| c.is_ascii_uppercase());
        // `results/...` is per-run output (ignored by git, absent from a
        // clean checkout): `per_run_output_is_not_tracked` checks it.
        if !looks_like_path || placeholder || span.starts_with("results/") {
            continue;
        }
        // One brace group, as in `dir/{a,b}.rs`, names each alternative.
        match (span.find('{'), span.find('}')) {
            (Some(open), Some(close)) if open < close => {
                let (head, tail) = (&span[..open], &span[close + 1..]);
                for alt in span[open + 1..close].split(',') {
                    out.push(format!("{head}{alt}{tail}"));
                }
            }
            _ => out.push(span.to_string()),
        }
    }
    out
}

#[test]
fn paths_named_in_the_docs_exist() {
    for doc in ["README.md", "ARCHITECTURE.md", "embed/README.md"] {
        let text = read(&root().join(doc));
        let base = root().join(doc).parent().unwrap().to_path_buf();
        let missing: Vec<String> = doc_paths(&text)
            .into_iter()
            .filter(|p| {
                let p = p.trim_end_matches('/');
                !root().join(p).exists() && !base.join(p).exists()
            })
            .collect();
        assert!(
            missing.is_empty(),
            "{doc} names paths that do not exist: {missing:?}; fix the text (or the tree)"
        );
    }
}

/// The crate root (nearest folder with a `Cargo.toml`) of a repository file.
fn crate_root(file: &Path) -> PathBuf {
    let mut dir = root().join(file);
    while dir.pop() {
        if dir.join("Cargo.toml").is_file() {
            return dir;
        }
    }
    root()
}

#[test]
fn paths_named_in_doc_comments_exist() {
    let mut missing = Vec::new();
    for file in all_sources() {
        if file == "tests/tidy.rs" {
            continue; // its docs show the path syntax it checks
        }
        let text = read(&root().join(&file));
        let comments: String = text
            .lines()
            .map(str::trim_start)
            .filter(|l| l.starts_with("//"))
            .map(|l| format!("{l}\n"))
            .collect();
        let path = Path::new(&file);
        let bases = [
            root(),
            crate_root(path),
            root().join(path.parent().unwrap()),
        ];
        for p in doc_paths(&comments) {
            let p = p.trim_end_matches('/').to_string();
            if !bases.iter().any(|b| b.join(&p).exists()) {
                missing.push(format!("{file}: {p}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "doc comments name paths that do not exist (relative to the repository, the crate \
         or the file): {missing:?}; fix the comment (or the tree)"
    );
}

/// The sources the function-length rule reads: [`FN_RULE_DIRS`], without
/// tests (`tests/` folders, `tests.rs`, `*_tests.rs`).
fn fn_rule_sources() -> Vec<String> {
    all_sources()
        .into_iter()
        .filter(|f| FN_RULE_DIRS.iter().any(|d| f.starts_with(d)))
        .filter(|f| !f.starts_with("runtime/") || f.contains("/src/"))
        .filter(|f| !f.starts_with("tests/") && !f.contains("/tests/"))
        .filter(|f| {
            let stem = Path::new(f)
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("");
            stem != "tests" && !stem.ends_with("_tests")
        })
        .collect()
}

#[test]
fn no_function_is_over_budget() {
    let mut over = Vec::new();
    let mut still_long = BTreeSet::new();
    for file in fn_rule_sources() {
        for f in fn_extents::fn_extents(&read(&root().join(&file))) {
            if f.lines() <= MAX_FN_LINES {
                continue;
            }
            if ALLOWED_LONG.contains(&(file.as_str(), f.name.as_str())) {
                still_long.insert((file.clone(), f.name.clone()));
            } else {
                over.push(format!(
                    "{file}: fn {} (line {}, {} lines)",
                    f.name,
                    f.first,
                    f.lines()
                ));
            }
        }
    }
    assert!(
        over.is_empty(),
        "functions over {MAX_FN_LINES} lines (split them into named steps): {over:?}"
    );
    let stale: Vec<String> = ALLOWED_LONG
        .iter()
        .filter(|(file, name)| !still_long.contains(&(file.to_string(), name.to_string())))
        .map(|(file, name)| format!("{file}: fn {name}"))
        .collect();
    assert!(
        stale.is_empty(),
        "tests/tidy.rs's ALLOWED_LONG names functions that are no longer over {MAX_FN_LINES} \
         lines (or no longer exist): {stale:?}; remove these entries"
    );
}

#[test]
fn the_function_rule_reads_the_named_folders_without_tests() {
    let files = fn_rule_sources();
    for expected in [
        "src/main.rs",
        "codegen/src/emit/bodies.rs",
        "runtime/src/robot.rs",
        "runtime/ddp/src/solver/mod.rs",
        "build.rs",
    ] {
        assert!(
            files.iter().any(|f| f == expected),
            "{expected} not read: {files:?}"
        );
    }
    for f in &files {
        assert!(
            !f.contains("/tests/") && !f.ends_with("tests.rs") && !f.starts_with("tests/"),
            "{f} is a test"
        );
    }
}

/// The module path of a source file under its crate's `src/` (`a/b.rs` and
/// `a/b/mod.rs` are `[a, b]`; `lib.rs` and `main.rs` are `[]`).
fn module_path(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap_or_default();
    let stem = last.trim_end_matches(".rs");
    if !matches!(stem, "mod" | "lib" | "main") || !parts.is_empty() && stem != "mod" {
        parts.push(stem.to_string());
    }
    parts
}

/// The module paths a file's code (comments skipped) names through
/// `crate::`, `super::` and `self::`, and through its own child modules,
/// each with `{a, b::c}` groups expanded one level.
fn referenced_paths(text: &str, me: &[String]) -> Vec<Vec<String>> {
    let code: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .map(|l| format!("{l}\n"))
        .collect();
    let children: Vec<String> = code
        .lines()
        .filter_map(|l| {
            let l = l
                .trim()
                .trim_start_matches("pub ")
                .trim_start_matches("pub(crate) ");
            let name = l.strip_prefix("mod ")?.strip_suffix(';')?;
            Some(name.trim().to_string())
        })
        .collect();
    // the module a `super::` is relative to
    let parent: Vec<String> = me[..me.len().saturating_sub(1)].to_vec();
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut out = Vec::new();
    let bytes: Vec<char> = code.chars().collect();
    let mut i = 0;
    while i < bytes.len() {
        if !ident(bytes[i]) || (i > 0 && (ident(bytes[i - 1]) || bytes[i - 1] == ':')) {
            i += 1;
            continue;
        }
        let start = i;
        while i < bytes.len() && ident(bytes[i]) {
            i += 1;
        }
        let word: String = bytes[start..i].iter().collect();
        let base: Vec<String> = match word.as_str() {
            "crate" => Vec::new(),
            "super" => parent.clone(),
            "self" => me.to_vec(),
            w if children.iter().any(|c| c == w) => {
                let mut p = me.to_vec();
                p.push(w.to_string());
                out.push(p.clone());
                continue;
            }
            _ => continue,
        };
        // the rest of the path: `::a::b` or `::{a::b, c}`
        let rest: String = bytes[i..].iter().take(400).collect();
        let Some(rest) = rest.strip_prefix("::") else {
            continue;
        };
        let segs = |s: &str| -> Vec<String> {
            s.split("::")
                .map(|p| {
                    p.trim()
                        .chars()
                        .take_while(|&c| ident(c))
                        .collect::<String>()
                })
                .take_while(|p| !p.is_empty() && p != "super")
                .collect()
        };
        if let Some(group) = rest.strip_prefix('{') {
            let group = group.split('}').next().unwrap_or("");
            for item in group.split(',') {
                let mut p = base.clone();
                p.extend(segs(item));
                out.push(p);
            }
        } else {
            let mut p = base.clone();
            p.extend(segs(rest));
            out.push(p);
        }
    }
    out
}

/// No two source files of a crate import each other, directly or through
/// others: every `use crate::...`, `super::...`, `self::...` path of
/// `src/**/*.rs` is resolved to the file of its longest module prefix, and
/// the graph of those edges must have no cycle (each loop is reported as
/// the files that reach each other). A module's use of its own
/// submodules (it declares them) and the crate roots (they declare the
/// modules) are not edges.
#[test]
fn no_import_cycle_between_source_files() {
    let mut cycles = Vec::new();
    // every crate of the workspace
    for src in [
        "src",
        "codegen/src",
        "runtime/src",
        "runtime/ddp/src",
        "runtime/gaits/src",
        "embed/src",
    ] {
        let dir = root().join(src);
        let mut files = Vec::new();
        rust_files(&dir, &mut files);
        let modules: Vec<(String, Vec<String>)> = files
            .iter()
            .map(|f| {
                let rel = root().join(f);
                let rel = rel.strip_prefix(&dir).unwrap().to_path_buf();
                (f.clone(), module_path(&rel))
            })
            .collect();
        let find = |path: &[String]| -> Option<usize> {
            (1..=path.len())
                .rev()
                .find_map(|n| modules.iter().position(|(_, m)| m.as_slice() == &path[..n]))
        };
        let edges: Vec<BTreeSet<usize>> = modules
            .iter()
            .map(|(f, me)| {
                referenced_paths(&read(&root().join(f)), me)
                    .iter()
                    .filter_map(|p| find(p))
                    // a module may use the submodules it declares
                    .filter(|&j| !modules[j].1.is_empty() && !modules[j].1.starts_with(me))
                    .collect()
            })
            .collect();
        // the strongly connected components with more than one file: files
        // that reach each other (every loop, not only the first)
        let reach: Vec<Vec<bool>> = (0..modules.len())
            .map(|v| {
                let mut seen = vec![false; modules.len()];
                let mut todo = vec![v];
                while let Some(u) = todo.pop() {
                    for &w in &edges[u] {
                        if !seen[w] {
                            seen[w] = true;
                            todo.push(w);
                        }
                    }
                }
                seen
            })
            .collect();
        let mut done = vec![false; modules.len()];
        for v in 0..modules.len() {
            if done[v] || !reach[v][v] {
                continue;
            }
            let scc: Vec<usize> = (0..modules.len())
                .filter(|&w| reach[v][w] && reach[w][v])
                .collect();
            for &w in &scc {
                done[w] = true;
            }
            let names: Vec<&str> = scc.iter().map(|&i| modules[i].0.as_str()).collect();
            cycles.push(names.join(" <-> "));
        }
    }
    assert!(
        cycles.is_empty(),
        "source files import each other in a loop: {cycles:?}; move what both need into a leaf module"
    );
}

/// `git ARGS` in the repository: `None` when git cannot run here.
fn git(args: &[&str]) -> Option<std::process::Output> {
    std::process::Command::new("git")
        .arg("-C")
        .arg(root())
        .args(args)
        .output()
        .ok()
}

/// The default output folders the sources name (`"results/..."` string
/// literals) and the README's `results/...` paths.
fn default_output_folders() -> Vec<String> {
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    let mut out = BTreeSet::new();
    for f in files {
        let text = read(&root().join(&f));
        for piece in text.split("\"results/").skip(1) {
            let name = piece.split('"').next().unwrap_or("");
            out.insert(format!("results/{name}"));
        }
    }
    let readme = read(&root().join("README.md"));
    for (i, span) in readme.split('`').enumerate() {
        if i % 2 == 1 && span.starts_with("results/") && !span.contains(' ') {
            out.insert(span.trim_end_matches('/').to_string());
        }
    }
    // `--gait FILE`'s default, `results/<the file's stem>`
    out.insert("results/solo12_bound".into());
    out.into_iter().collect()
}

#[test]
fn per_run_output_is_not_tracked() {
    let inside = git(&["rev-parse", "--is-inside-work-tree"]);
    if !inside.is_some_and(|o| o.status.success()) {
        eprintln!(
            "skipped: {} is not a git checkout (or git is absent)",
            root().display()
        );
        return;
    }
    let tracked = git(&["ls-files", "--", "results"]).expect("git ran once");
    let tracked = String::from_utf8_lossy(&tracked.stdout).into_owned();
    assert!(
        tracked.is_empty(),
        "per-run output is tracked under results/ (a run rewrites it and dirties the tree):\n{tracked}\
         fix: `git rm -r --cached results` and keep reference runs in docs/results/"
    );
    let reference = git(&["ls-files", "--", "docs/results"]).expect("git ran once");
    assert!(
        !reference.stdout.is_empty(),
        "docs/results/ holds no committed reference run"
    );
    let folders = default_output_folders();
    assert!(folders.len() > 5, "found only {folders:?}");
    for folder in folders {
        let file = format!("{folder}/trajectory.json");
        let ignored = git(&["check-ignore", "-q", &file]).expect("git ran once");
        assert!(
            ignored.status.success(),
            "{file} (a default output folder) is not ignored by git; fix: `/results/` in .gitignore"
        );
    }
}

/// Every `include_str!` / `include_bytes!` of a crate's source names a file
/// inside that crate (not in another member, not above it), so `cargo
/// package` of each crate finds what it includes.
#[test]
fn included_files_are_inside_their_crate() {
    let crates = [
        "codegen",
        "runtime/ddp",
        "runtime/gaits",
        "runtime",
        "embed",
    ];
    let crate_of = |f: &str| -> String {
        let member = crates.iter().find(|c| f.starts_with(&format!("{c}/")));
        member.map_or(String::new(), |c| c.to_string())
    };
    let mut outside = Vec::new();
    for f in all_sources() {
        let text = read(&root().join(&f));
        for macro_name in ["include_str!(\"", "include_bytes!(\""] {
            for part in text.split(macro_name).skip(1) {
                let Some(arg) = part.split('"').next() else {
                    continue;
                };
                // resolve `..` lexically from the including file's folder
                let mut path: Vec<&str> = f.split('/').collect();
                path.pop();
                for seg in arg.split('/') {
                    match seg {
                        ".." => _ = path.pop(),
                        "." => {}
                        s => path.push(s),
                    }
                }
                let target = path.join("/");
                let (home, there) = (crate_of(&f), crate_of(&target));
                let escapes = arg.split('/').filter(|s| *s == "..").count() >= f.split('/').count();
                if home != there || escapes {
                    outside.push(format!("{f}: {arg} (resolves to {target})"));
                }
            }
        }
    }
    assert!(
        outside.is_empty(),
        "files included from outside their crate (cargo package would miss them): {outside:?}; move the file into the crate"
    );
}
