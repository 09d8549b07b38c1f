//! The library's dependency directions, read from the sources: `dik` does not use `motoros`;
//! `planner` and `dik` do not use each other; `arm`, below both, uses neither (nor `motoros`);
//! `motoros` (its driver included) does not use `dik`; `os` and `controller` use nothing of the
//! crate; in `motoros`, the wire depends on nothing else in the crate, and the PC-side driver
//! never uses the emulated controller outside its tests (the emulator is the controller's
//! stand-in, not product code); the library's calls into the operating system (`libc`,
//! `unsafe`) are in `os` alone (the control law, the modes and the checks hold none); the rules
//! on the controller's status and on a trajectory's start, which the driver, the dik modes and
//! the nodes share, are defined once, in `controller`, and taken from there; the `arm` room's files
//! import each other in no loop. Comments may name
//! anything; only code lines count.

use std::fs;
use std::path::{Path, PathBuf};

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|x| x == "rs") {
                out.push(path);
            }
        }
    }
    out.sort();
    assert!(!out.is_empty(), "no Rust files under {}", dir.display());
    out
}

/// `(line number, line)` of the code lines of `path` (comments dropped) that contain `needle`,
/// up to the file's `#[cfg(test)]` module when `production_only`.
fn code_lines_with(path: &Path, needle: &str, production_only: bool) -> Vec<(usize, String)> {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut hits = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if production_only && line.trim_start().starts_with("#[cfg(test)]") {
            break;
        }
        let code = line.split("//").next().unwrap_or("");
        if code.contains(needle) {
            hits.push((i + 1, line.to_string()));
        }
    }
    hits
}

/// Whether a code line names module `room` as a path: `room::`, `::room` or `room` in a `use`
/// (`use crate::{room, ..}`); a longer name (`motomini_dik::`, `dik_tests`) is not `dik`.
fn names_room(code: &str, room: &str) -> bool {
    let bytes = code.as_bytes();
    let ident = |i: usize| bytes.get(i).is_some_and(|b| b.is_ascii_alphanumeric() || *b == b'_');
    let mut from = 0;
    while let Some(k) = code[from..].find(room) {
        let (start, end) = (from + k, from + k + room.len());
        from = end;
        if (start > 0 && ident(start - 1)) || ident(end) {
            continue;
        }
        let before = &code[..start];
        if code[end..].starts_with("::") || before.ends_with("::") || code.trim_start().starts_with("use ") {
            return true;
        }
    }
    false
}

/// `(line number, line)` of the code lines of `path` (comments dropped) that name module `room`
/// ([`names_room`]).
fn code_lines_naming(path: &Path, room: &str) -> Vec<(usize, String)> {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut hits = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let code = line.split("//").next().unwrap_or("");
        if names_room(code, room) {
            hits.push((i + 1, line.to_string()));
        }
    }
    hits
}

/// No code line under `src/<dir>` (a folder or one file) names module `room`.
fn assert_no_room(dir: &str, room: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("src").join(dir);
    let files = if path.is_dir() { rust_files(&path) } else { vec![path] };
    let mut found = Vec::new();
    for file in files {
        for (n, line) in code_lines_naming(&file, room) {
            found.push(format!("{}:{n}: {}", file.display(), line.trim()));
        }
    }
    assert!(found.is_empty(), "src/{dir} uses `{room}`:\n{}", found.join("\n"));
}

fn src(room: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src").join(room)
}

fn assert_none(room: &str, needle: &str, production_only: bool, skip_file: impl Fn(&Path) -> bool) {
    let mut found = Vec::new();
    for file in rust_files(&src(room)).into_iter().filter(|f| !skip_file(f)) {
        for (n, line) in code_lines_with(&file, needle, production_only) {
            found.push(format!("{}:{n}: {}", file.display(), line.trim()));
        }
    }
    assert!(found.is_empty(), "src/{room} uses `{needle}`:\n{}", found.join("\n"));
}

#[test]
fn dik_does_not_use_motoros() {
    assert_none("dik", "motoros", false, |_| false);
}

#[test]
fn planner_and_dik_do_not_use_each_other() {
    assert_no_room("planner", "dik");
    assert_no_room("dik", "planner");
}

#[test]
fn the_arm_uses_neither_planner_nor_dik_nor_motoros() {
    for room in ["planner", "dik", "motoros"] {
        assert_no_room("arm", room);
    }
}

#[test]
fn motoros_and_its_driver_do_not_use_dik() {
    assert_no_room("motoros", "dik");
    assert_no_room("motoros/driver", "dik");
}

#[test]
fn os_and_controller_use_nothing_of_the_crate() {
    for needle in ["crate::", "super::super", "motomini_dik::"] {
        assert_none("os", needle, false, |_| false);
    }
    let controller = src("controller.rs");
    for needle in ["crate::", "super::", "motomini_dik::"] {
        assert!(code_lines_with(&controller, needle, false).is_empty(), "src/controller.rs uses `{needle}`");
    }
}

/// Every `.rs` file of the library (`core/src`), the ROS library (`src`) and the nodes (`nodes`).
fn every_source_file() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("the workspace above core").to_path_buf();
    ["core/src", "src", "nodes"].iter().flat_map(|d| rust_files(&root.join(d))).collect()
}

#[test]
fn the_os_calls_are_in_os_alone() {
    let os = src("os");
    let mut found = Vec::new();
    for file in rust_files(&src("")).into_iter().filter(|f| !f.starts_with(&os)) {
        for needle in ["libc::", "unsafe {", "unsafe fn", "unsafe impl"] {
            for (n, line) in code_lines_with(&file, needle, false) {
                found.push(format!("{}:{n}: {}", file.display(), line.trim()));
            }
        }
    }
    assert!(found.is_empty(), "OS calls outside src/os:\n{}", found.join("\n"));
    // The scan sees them where they are.
    assert!(!code_lines_with(&os.join("realtime.rs"), "libc::", true).is_empty());
}

#[test]
fn the_shared_controller_rules_are_defined_once_in_controller_and_taken_from_there() {
    let controller = src("controller.rs");
    let files = every_source_file();
    for (definition, name) in [
        ("fn robot_status_fault", "robot_status_fault"),
        ("struct StatusFault", "StatusFault"),
        ("const PATH_START_TOLERANCE_RAD", "PATH_START_TOLERANCE_RAD"),
    ] {
        let defined: Vec<&PathBuf> =
            files.iter().filter(|f| !code_lines_with(f, definition, false).is_empty()).collect();
        assert_eq!(defined, [&controller], "`{definition}` defined elsewhere than src/controller.rs");
        let mut imports = 0;
        let mut elsewhere = Vec::new();
        for file in &files {
            for (n, line) in code_lines_with(file, name, false) {
                let code = line.trim_start();
                if code.starts_with("use ") || code.starts_with("pub use ") || code.starts_with("pub(crate) use ") {
                    imports += 1;
                    if !code.contains("controller::") {
                        elsewhere.push(format!("{}:{n}: {}", file.display(), line.trim()));
                    }
                }
            }
        }
        assert!(elsewhere.is_empty(), "`{name}` imported from elsewhere than `controller`:\n{}", elsewhere.join("\n"));
        assert!(imports > 0, "`{name}`: no import found (the driver, the modes or a node take it)");
    }
}

#[test]
fn the_wire_depends_on_nothing_else_in_the_crate() {
    for needle in ["crate::", "super::super", "motomini_dik::"] {
        assert_none("motoros/wire", needle, false, |_| false);
    }
}

#[test]
fn the_driver_uses_the_emulator_only_in_its_tests() {
    assert_none("motoros/driver", "emulator", true, |f| {
        f.file_name().is_some_and(|n| n.to_string_lossy().ends_with("_tests.rs"))
    });
}

#[test]
fn the_checks_see_a_use_where_there_is_one() {
    // The emulator's in-process links do use the driver's link traits: the scan finds them.
    let sim_link = src("motoros/emulator").join("sim_link.rs");
    assert!(!code_lines_with(&sim_link, "motoros::driver::link", true).is_empty());
    // A comment alone is no use: dik's comments name motoros.
    let ahead = src("dik/modes").join("ahead.rs");
    assert!(fs::read_to_string(&ahead).unwrap().contains("motoros"));
    assert!(code_lines_with(&ahead, "motoros", false).is_empty());
    // A path names the room, a longer name or a word in a message does not.
    for line in [
        "use crate::planner::whole_arm;",
        "use super::super::dik::guard::Guard;",
        "dik::guard::Guard::new(",
        "use crate::{arm, dik};",
    ] {
        assert!(names_room(line, if line.contains("planner") { "planner" } else { "dik" }), "{line}");
    }
    for line in ["use motomini_dik::kinematics;", "let dik_tests = 1;", "format!(\"the planner's path\")"] {
        assert!(!names_room(line, "dik") && !names_room(line, "planner"), "{line}");
    }
    // The planner's approach uses the arm room: the scan finds it.
    assert!(!code_lines_naming(&src("planner").join("approach.rs"), "arm").is_empty());
}

/// The modules of `names` that a production code line of `path` names as `super::m` or
/// `crate::arm::m` (a longer name, `super::model_x`, is not `model`).
fn sibling_modules_used(path: &Path, names: &[String]) -> Vec<usize> {
    let ident = |b: Option<&u8>| b.is_some_and(|b| b.is_ascii_alphanumeric() || *b == b'_');
    let mut used = Vec::new();
    for (k, name) in names.iter().enumerate() {
        let hit = ["super::", "crate::arm::"].iter().any(|prefix| {
            let needle = format!("{prefix}{name}");
            code_lines_with(path, &needle, true).iter().any(|(_, line)| {
                let code = line.split("//").next().unwrap_or("");
                code.match_indices(&needle).any(|(i, _)| !ident(code.as_bytes().get(i + needle.len())))
            })
        });
        if hit {
            used.push(k);
        }
    }
    used
}

/// A loop of `edges` (node -> the nodes it uses), as the node indices along it, if any.
fn find_loop(edges: &[Vec<usize>]) -> Option<Vec<usize>> {
    fn visit(n: usize, edges: &[Vec<usize>], state: &mut [u8], path: &mut Vec<usize>) -> Option<Vec<usize>> {
        state[n] = 1;
        path.push(n);
        for &m in &edges[n] {
            if state[m] == 1 {
                let from = path.iter().position(|&p| p == m).unwrap();
                let mut cycle = path[from..].to_vec();
                cycle.push(m);
                return Some(cycle);
            }
            if state[m] == 0 {
                if let Some(c) = visit(m, edges, state, path) {
                    return Some(c);
                }
            }
        }
        path.pop();
        state[n] = 2;
        None
    }
    let mut state = vec![0u8; edges.len()];
    (0..edges.len()).find_map(|n| if state[n] == 0 { visit(n, edges, &mut state, &mut Vec::new()) } else { None })
}

#[test]
fn the_arm_files_import_each_other_in_no_loop() {
    let files: Vec<PathBuf> = rust_files(&src("arm"))
        .into_iter()
        .filter(|f| f.parent() == Some(src("arm").as_path()))
        .filter(|f| !f.ends_with("mod.rs") && !f.to_string_lossy().ends_with("_tests.rs"))
        .collect();
    let names: Vec<String> = files.iter().map(|f| f.file_stem().unwrap().to_string_lossy().into_owned()).collect();
    let edges: Vec<Vec<usize>> = files.iter().map(|f| sibling_modules_used(f, &names)).collect();
    assert!(edges.iter().any(|e| !e.is_empty()), "no imports between the arm's files were seen");
    if let Some(cycle) = find_loop(&edges) {
        let words: Vec<&str> = cycle.iter().map(|&k| names[k].as_str()).collect();
        panic!("the arm's files import each other in a loop: {}", words.join(" -> "));
    }
}

#[test]
fn the_loop_check_sees_a_loop_where_there_is_one() {
    assert_eq!(find_loop(&[vec![1], vec![2], vec![]]), None);
    assert_eq!(find_loop(&[vec![1], vec![2], vec![1]]), Some(vec![1, 2, 1]));
    assert_eq!(find_loop(&[vec![0]]), Some(vec![0, 0]));
}
