//! Every node binary as a ROS user meets it without a master (`ROS_MASTER_URI` at a closed
//! port): `--help` and `-h` print what the node is and every parameter its sources read, and
//! exit 0; started normally, it says in one line that the master at that URI did not answer
//! and exits non-zero, without a panic.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The node binaries and the source files whose parameter reads each binary makes.
fn nodes() -> Vec<(&'static str, &'static str, Vec<&'static str>)> {
    let driver = [
        "src/driver_node.rs",
        "src/driver_node/io.rs",
        "src/driver_node/state.rs",
        "src/driver_node/trajectory_action.rs",
    ];
    let stg = std::fs::read_dir(root().join("nodes/smooth_trajectory_generation"))
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            &*Box::leak(
                format!("nodes/smooth_trajectory_generation/{}", p.file_name().unwrap().to_string_lossy())
                    .into_boxed_str(),
            )
        })
        .collect();
    vec![
        ("smooth_trajectory_generation", env!("CARGO_BIN_EXE_smooth_trajectory_generation-bin"), stg),
        (
            "mock_motoman_driver",
            env!("CARGO_BIN_EXE_mock_motoman_driver-bin"),
            [&["nodes/mock_motoman_driver.rs"][..], &driver].concat(),
        ),
        (
            "motoros_driver",
            env!("CARGO_BIN_EXE_motoros_driver-bin"),
            [&["nodes/motoros_driver.rs"][..], &driver].concat(),
        ),
        ("path_planning_input", env!("CARGO_BIN_EXE_path_planning_input-bin"), vec!["nodes/path_planning_input.rs"]),
        ("scene_visualizer", env!("CARGO_BIN_EXE_scene_visualizer-bin"), vec!["nodes/scene_visualizer.rs"]),
    ]
}

/// The parameter names in `source`: the first argument, a string literal, of every call of a
/// function named `param...` or `describe` (the readers of `node::params` and the nodes' own;
/// not `rosrust::param`).
fn read_names(source: &str) -> Vec<String> {
    let b = source.as_bytes();
    let ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut names = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if !ident(b[i]) || (i > 0 && ident(b[i - 1])) {
            i += 1;
            continue;
        }
        let start = i;
        while i < b.len() && ident(b[i]) {
            i += 1;
        }
        let name = &source[start..i];
        // rosrust's own `rosrust::param` is the master's API (the launch watch's probe).
        if !(name.starts_with("param") || name == "describe")
            || name == "params"
            || source[..start].ends_with("rosrust::")
        {
            continue;
        }
        let mut j = i;
        if source[j..].starts_with("::<") {
            // The turbofish, nested brackets included.
            let mut depth = 0;
            for (k, c) in source[j..].char_indices() {
                match c {
                    '<' => depth += 1,
                    '>' => depth -= 1,
                    _ => {}
                }
                if c == '>' && depth == 0 {
                    j += k + 1;
                    break;
                }
            }
        }
        if b.get(j) != Some(&b'(') {
            continue;
        }
        j += 1;
        while j < b.len() && b[j].is_ascii_whitespace() {
            j += 1;
        }
        if b.get(j) != Some(&b'"') {
            continue;
        }
        let end = source[j + 1..].find('"').unwrap() + j + 1;
        names.push(source[j + 1..end].to_string());
        i = end;
    }
    names
}

/// Runs `bin args` with the master at a closed port; (output, the URI), killed after 30 s.
fn run(bin: &str, args: &[&str]) -> (Output, String) {
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let uri = format!("http://127.0.0.1:{port}/");
    let mut child = Command::new(bin)
        .args(args)
        .env("ROS_MASTER_URI", &uri)
        .env("ROS_HOME", std::env::temp_dir())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > Duration::from_secs(30) {
            child.kill().unwrap();
            panic!("{bin} {args:?} still runs after 30 s without a master");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    (child.wait_with_output().unwrap(), uri)
}

#[test]
fn the_scanner_finds_the_reads_of_each_form() {
    let src = r#"param_f64("~a", 1.0, "x")?; params::param_bool(
        "~b", true, "y"); param::<Vec<f64>>("c", "k", "d", "m"); describe("~d", ..); rosrust::param("/rosdistro"); fn param_x(name: &str) {} format!("parameter ~e: {v}")"#;
    assert_eq!(read_names(src), ["~a", "~b", "c", "~d"]);
}

#[test]
fn help_lists_every_parameter_each_node_reads_and_exits_0_without_a_master() {
    for (node, bin, files) in nodes() {
        let mut read = Vec::new();
        for f in &files {
            read.extend(read_names(&std::fs::read_to_string(root().join(f)).unwrap()));
        }
        assert!(read.len() >= 3, "{node}: only {read:?} found in {files:?}");
        for flag in ["--help", "-h"] {
            let (out, _) = run(bin, &[flag]);
            let text = String::from_utf8_lossy(&out.stdout);
            assert_eq!(out.status.code(), Some(0), "{node} {flag}: {out:?}");
            assert!(text.starts_with(&format!("{node}: ")), "{node} {flag} does not say what it is:\n{text}");
            for name in &read {
                assert!(text.contains(&format!("\n  {name}  (")), "{node} {flag}: parameter {name} missing:\n{text}");
            }
        }
    }
}

#[test]
fn without_a_master_each_node_says_so_in_one_line_and_exits_non_zero() {
    for (node, bin, _) in nodes() {
        let (out, uri) = run(bin, &[]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!matches!(out.status.code(), Some(0) | None), "{node}: {out:?}");
        assert!(!err.contains("panicked"), "{node} panicked:\n{err}");
        assert_eq!(err.lines().count(), 1, "{node}: more than one line:\n{err}");
        assert!(err.contains(&format!("the ROS master at {uri} did not answer")), "{node}: {err}");
    }
}
