//! bench_report end to end without ROS: the committed plan and the synthetic bag fixture in,
//! the table, CSV and figures out; bad arguments and files are clear errors.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn out_dir(name: &str) -> PathBuf {
    let d = root().join(".target").join("test_bench_report").join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn report(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_bench_report-bin")).args(args).current_dir(root()).output().unwrap()
}

#[test]
fn writes_the_table_csv_and_figures() {
    let out = out_dir("ok");
    let o = report(&[
        "--out",
        out.to_str().unwrap(),
        "--scene",
        "config/paper_scene.yaml",
        "--plan",
        "modified",
        "config/paper_path_modified.txt",
        "modified",
        "--run",
        "fast",
        "test/data/synthetic_run.bag",
        "synthetic fast",
        "--sweep",
        "0.2",
        "auto",
        "test/data/synthetic_run.bag",
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&o.stderr));
    // The plan row against Table II, the tracking row against section V.C.
    assert!(stdout.contains("| modified |") && stdout.contains("(paper 132)"), "{stdout}");
    assert!(stdout.contains("| synthetic fast |") && stdout.contains("(paper < 4.000)"), "{stdout}");
    assert!(stdout.contains("| 0.20 | auto | 0.200 |"), "{stdout}");
    for f in [
        "results.md",
        "results.csv",
        "sweep.csv",
        "tracking_synthetic_run.svg",
        "tracking_synthetic_run.csv",
        "latency_sweep.svg",
        "paths.svg",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let md = std::fs::read_to_string(out.join("results.md")).unwrap();
    assert!(md.contains("![synthetic fast](tracking_synthetic_run.svg)"), "{md}");
    let series = std::fs::read_to_string(out.join("tracking_synthetic_run.csv")).unwrap();
    assert_eq!(series.lines().count(), 121, "header + 120 joint states");
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert!(csv.lines().any(|l| l.starts_with("modified,iterations,1,") && l.ends_with(",132")), "{csv}");
}

#[test]
fn bad_arguments_and_files_are_named() {
    let o = report(&[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--out DIR is required"));

    let o = report(&["--out", "x", "--run", "quick", "a.bag", "l"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("`quick` is not slow, fast, position, default or other"));

    // --run takes three values: two are a usage error naming the flag.
    let o = report(&["--out", "x", "--run", "fast", "a.bag"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--run"), "{}", String::from_utf8_lossy(&o.stderr));

    let out = out_dir("bad");
    let o = report(&["--out", out.to_str().unwrap(), "--run", "fast", "test/data/none.bag", "l"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("test/data/none.bag: cannot open"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );

    let o = report(&[
        "--out",
        out.to_str().unwrap(),
        "--scene",
        "config/paper_scene.yaml",
        "--plan",
        "0.05",
        "Cargo.toml",
        "l",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("Cargo.toml"), "{}", String::from_utf8_lossy(&o.stderr));
}
