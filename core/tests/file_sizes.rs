//! Files of one idea: no source file of the library, the nodes or the tools holds more than
//! [`MAX_LINES`] lines of production code (a file's `#[cfg(test)]` module and `*_tests.rs`
//! files are tests, not counted). Function length is clippy's `too_many_lines` (clippy.toml).

use std::fs;
use std::path::{Path, PathBuf};

/// The most lines a production source file may hold.
const MAX_LINES: usize = 600;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

/// Lines before the file's `#[cfg(test)]` module (all of them without one).
fn production_lines(text: &str) -> usize {
    text.lines().take_while(|l| !l.trim_start().starts_with("#[cfg(test)]")).count()
}

#[test]
fn no_production_source_file_is_longer_than_600_lines() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    for dir in ["core/src", "src", "nodes"] {
        rust_files(&root.join(dir), &mut files);
    }
    assert!(files.len() > 50, "too few sources found under {}: {}", root.display(), files.len());
    let mut long: Vec<String> = files
        .iter()
        .filter(|f| !f.file_name().unwrap().to_string_lossy().ends_with("_tests.rs"))
        .filter_map(|f| {
            let n = production_lines(&fs::read_to_string(f).unwrap());
            (n > MAX_LINES).then(|| format!("{}: {n} lines", f.strip_prefix(&root).unwrap_or(f).display()))
        })
        .collect();
    long.sort();
    assert!(long.is_empty(), "source files over {MAX_LINES} lines of production code:\n{}", long.join("\n"));
}

#[test]
fn the_count_stops_at_the_test_module() {
    let text = "fn a() {}\nfn b() {}\n#[cfg(test)]\nmod tests {\n}\n";
    assert_eq!(production_lines(text), 2);
    assert_eq!(production_lines("fn a() {}\n"), 1);
}
