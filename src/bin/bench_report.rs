//! `bench_report`: the paper comparison (Table II, section V.C) from planner data files and
//! the rosbags of tracking runs; `scripts/bench` runs everything and then calls it, and a user
//! can call it on any bag recorded with `record:=true` (the real arm included).
//!
//! ```text
//! bench_report --out DIR [--scene FILE] [--path FILE]
//!              [--plan LAMBDA|modified FILE LABEL]...
//!              [--run slow|fast|position|default|other BAG LABEL]...
//!              [--sweep LATENCY_S COMPENSATION BAG]...
//! ```
//! - `--plan`: a planner run's data file; LAMBDA for the traditional planner, `modified` for
//!   the modified one (the paper's Table II column it is compared with). Needs `--scene` for
//!   the clearance to the obstacles.
//! - `--run`: a tracking run's bag and which of the paper's experiments it is compared with.
//! - `--sweep`: a run of the latency sweep (the mock's latency, the compensation setting).
//! - `--path`: the planned data file, for bags without the `reference` message.
//!
//! Writes DIR/results.md (the table, the sweep table, the figures), DIR/results.csv,
//! DIR/sweep.csv, DIR/tracking_NAME.svg and .csv (NAME: the bag's file name) (the series: t, planned and actual x y z,
//! error; the figure also the orientation error |e_o| (rad) the trajectory node reported on
//! `tracking_error`, whose maximum while the plan moves is a column of the table) per run, DIR/latency_sweep.svg, DIR/paths.svg (plans and the default run's tool path in three
//! projections); prints the tables.
//! Exit 0 when every input was read; 2 bad arguments; 1 an input could not be read or an
//! output written (the message names the file). A damaged bag (truncated, or the `.bag.active`
//! of a killed recorder) is read as far as its chunks are whole, with a WARNING saying how much
//! was skipped (`results::bag::BagDamage`); a bag with no whole chunk is an error naming it. A
//! panic below (a dependency's) is caught per bag and becomes an error naming the file.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{ArgAction, CommandFactory, Parser};

use motomini_dik::arm::scene::Scene;
use motomini_dik::datafile;
use motomini_dik::kinematics::Chain;
use motomini_dik::results::figures::{self, Ball, Path3, SweepPoint};
use motomini_dik::results::metrics::CONVERGENCE_THRESHOLD_M;
use motomini_dik::results::table::{self, Experiment, Row};
use motomini_dik::results::{tracking_delay, DelayOptions, TrackingMetrics, Trajectory};
use motomini_dik_ros::bag::{self, TimeOrigin};

struct Plan {
    lambda: Option<f64>,
    file: PathBuf,
    label: String,
}

struct Run {
    experiment: Experiment,
    bag: PathBuf,
    label: String,
}

struct Sweep {
    latency_s: f64,
    compensation: String,
    bag: PathBuf,
}

struct Args {
    out: PathBuf,
    scene: Option<PathBuf>,
    path: Option<PathBuf>,
    plans: Vec<Plan>,
    runs: Vec<Run>,
    sweeps: Vec<Sweep>,
}

/// The command line (module doc).
#[derive(Parser, Debug)]
#[command(
    name = "bench_report",
    about = "The paper comparison from planner data files and tracking bags",
    override_usage = "bench_report --out DIR [--scene FILE] [--path FILE] [--plan LAMBDA|modified FILE LABEL]... [--run slow|fast|position|default|other BAG LABEL]... [--sweep LATENCY_S COMPENSATION BAG]..."
)]
struct Cli {
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Scene YAML (the obstacles, for the plans' clearance).
    #[arg(long, value_name = "FILE")]
    scene: Option<PathBuf>,
    /// Planned data file, for bags without the `reference` message.
    #[arg(long, value_name = "FILE")]
    path: Option<PathBuf>,
    /// A planner run: LAMBDA (traditional) or `modified`, its data file, its label.
    #[arg(long, num_args = 3, value_names = ["LAMBDA|modified", "FILE", "LABEL"], action = ArgAction::Append, allow_hyphen_values = true)]
    plan: Vec<String>,
    /// A tracking run: slow|fast|position|default|other, its bag, its label.
    #[arg(long, num_args = 3, value_names = ["EXPERIMENT", "BAG", "LABEL"], action = ArgAction::Append, allow_hyphen_values = true)]
    run: Vec<String>,
    /// A run of the latency sweep: the mock's latency (s), the compensation setting, its bag.
    #[arg(long, num_args = 3, value_names = ["LATENCY_S", "COMPENSATION", "BAG"], action = ArgAction::Append, allow_hyphen_values = true)]
    sweep: Vec<String>,
}

/// The parsed and checked arguments; `Err(None)` after --help.
fn parse_args() -> Result<Args, Option<String>> {
    let cli: Cli = motomini_dik_ros::cli::parse()?;
    let mut a =
        Args { out: PathBuf::new(), scene: cli.scene, path: cli.path, plans: vec![], runs: vec![], sweeps: vec![] };
    for v in cli.plan.chunks(3) {
        let lambda = match v[0].as_str() {
            "modified" => None,
            l => Some(
                l.parse::<f64>()
                    .ok()
                    .filter(|l| l.is_finite() && *l > 0.0)
                    .ok_or_else(|| format!("--plan: `{l}` is neither `modified` nor a λ > 0"))?,
            ),
        };
        a.plans.push(Plan { lambda, file: PathBuf::from(&v[1]), label: v[2].clone() });
    }
    for v in cli.run.chunks(3) {
        let experiment = match v[0].as_str() {
            "slow" => Experiment::Slow,
            "fast" => Experiment::Fast,
            "position" => Experiment::Position,
            "default" | "other" => Experiment::Other,
            e => return Err(Some(format!("--run: `{e}` is not slow, fast, position, default or other"))),
        };
        a.runs.push(Run { experiment, bag: PathBuf::from(&v[1]), label: v[2].clone() });
    }
    for v in cli.sweep.chunks(3) {
        let l = &v[0];
        let latency_s = l
            .parse::<f64>()
            .ok()
            .filter(|l| l.is_finite() && *l >= 0.0)
            .ok_or_else(|| format!("--sweep: latency `{l}` is not a number >= 0"))?;
        a.sweeps.push(Sweep { latency_s, compensation: v[1].clone(), bag: PathBuf::from(&v[2]) });
    }
    a.out = cli.out.ok_or_else(|| "--out DIR is required".to_string())?;
    if !a.plans.is_empty() && a.scene.is_none() {
        return Err(Some("--plan needs --scene (clearance to the obstacles)".into()));
    }
    Ok(a)
}

/// File-name-safe form of a label.
fn slug(label: &str) -> String {
    let mut s: String = label
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || c == '.' { c.to_ascii_lowercase() } else { '_' })
        .collect();
    while s.contains("__") {
        s = s.replace("__", "_");
    }
    s.trim_matches('_').to_string()
}

/// One analysed tracking bag.
struct Analysis {
    metrics: TrackingMetrics,
    delay: Option<motomini_dik::results::DelayStats>,
    latency_estimate_s: Option<f64>,
    figure: String,
    /// The actual tool path from t = 0 on.
    actual_points: Vec<nalgebra::Vector3<f64>>,
    /// The run's series: t, planned and actual x y z, |error| (CSV).
    series_csv: String,
}

/// [`analyse_bag`] with a panic anywhere below it (a dependency's) turned into an error naming
/// the bag: the report never ends in a panic.
fn analyse(
    bag_file: &Path,
    label: &str,
    chain: &Chain,
    fallback_plan: Option<&Trajectory>,
) -> Result<Analysis, String> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| analyse_bag(bag_file, label, chain, fallback_plan)))
    {
        Ok(result) => result,
        Err(panic) => {
            let what = bag::panic_text(panic.as_ref());
            Err(format!("{}: cannot be analysed (an internal failure: {what})", bag_file.display()))
        }
    }
}

fn analyse_bag(
    bag_file: &Path,
    label: &str,
    chain: &Chain,
    fallback_plan: Option<&Trajectory>,
) -> Result<Analysis, String> {
    let run = bag::read_run(bag_file, chain).map_err(|e| e.to_string())?;
    if let Some(d) = &run.damage {
        eprintln!("bench_report: WARNING: {}: {d}; the run is analysed from what was read", bag_file.display());
    }
    let planned = match (&run.planned, fallback_plan) {
        (Some(p), _) => p.clone(),
        (None, Some(p)) => p.clone(),
        (None, None) => {
            return Err(format!("{}: no reference message in the bag; pass --path FILE", bag_file.display()))
        }
    };
    if run.t0_source == TimeOrigin::FirstJointState {
        eprintln!(
            "bench_report: {}: no reference clock and no desired pose: t = 0 is the first joint state",
            bag_file.display()
        );
    }
    // The node's figure from the same stamps: each joint state against the plan at the
    // reference time the node had for it (tracking_error's stamp and reference_time_s).
    let metrics =
        TrackingMetrics::compute_on_clock(&planned, &run.actual, &run.reference_clock, CONVERGENCE_THRESHOLD_M)
            .with_orientation_errors(&planned, &run.reported_orientation_error);
    let delay = tracking_delay(&planned, &run.actual, &DelayOptions::default());
    let latency_estimate_s = run.status.iter().rev().map(|s| s.latency_estimate_s).find(|l| l.is_finite());
    let figure = figures::tracking_figure(label, &planned, &run.actual, &run.reported_orientation_error);
    let mut series_csv =
        String::from("t_s,planned_x_m,planned_y_m,planned_z_m,actual_x_m,actual_y_m,actual_z_m,error_m\n");
    for (&t, p) in run.actual.times_s().iter().zip(run.actual.positions_m()) {
        let d = planned.at(t);
        let _ = writeln!(
            series_csv,
            "{t:.4},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
            d.x,
            d.y,
            d.z,
            p.x,
            p.y,
            p.z,
            (d - p).norm()
        );
    }
    let actual_points = run
        .actual
        .times_s()
        .iter()
        .zip(run.actual.positions_m())
        .filter(|(t, _)| **t >= 0.0)
        .map(|(_, p)| *p)
        .collect();
    Ok(Analysis { metrics, delay, latency_estimate_s, figure, actual_points, series_csv })
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

/// The planner runs' rows and paths: `TRADITIONAL_COLORS` cycle through the traditional plans.
fn report_plans(a: &Args, scene: Option<&Scene>, rows: &mut Vec<Row>, paths: &mut Vec<Path3>) -> Result<(), String> {
    const TRADITIONAL_COLORS: [&str; 4] = ["#9467bd", "#8c564b", "#e377c2", "#7f7f7f"];
    for p in &a.plans {
        let pts = datafile::read(&p.file).map_err(|e| e.to_string())?;
        let tr = Trajectory::from_path_points(&pts).map_err(|e| format!("{}: {e}", p.file.display()))?;
        let scene = scene.expect("checked in parse_args");
        let clearance = tr
            .positions_m()
            .iter()
            .flat_map(|q| scene.obstacles.iter().map(move |s| (q - s.center_m).norm() - s.radius_m))
            .fold(f64::INFINITY, f64::min);
        rows.push(table::plan_row(
            &p.label,
            p.lambda,
            pts.len().saturating_sub(1),
            tr.path_length_m(),
            tr.end_s(),
            clearance,
        ));
        paths.push(Path3 {
            label: format!("planned: {}", p.label),
            points: tr.positions_m().to_vec(),
            color: match p.lambda {
                None => "#1f77b4".to_string(),
                Some(_) => TRADITIONAL_COLORS[paths.len() % TRADITIONAL_COLORS.len()].to_string(),
            },
        });
    }
    Ok(())
}

/// The inputs every part of the report shares.
struct Inputs {
    chain: Chain,
    scene: Option<Scene>,
    fallback: Option<Trajectory>,
}

/// What the report collects before it writes results.md: the table's rows, the figures' links.
#[derive(Default)]
struct Report {
    rows: Vec<Row>,
    figure_links: Vec<(String, String)>,
}

/// The output directory created, the chain, the scene and the `--path` fallback plan read.
fn read_inputs(a: &Args) -> Result<Inputs, String> {
    std::fs::create_dir_all(&a.out).map_err(|e| format!("{}: cannot create: {e}", a.out.display()))?;
    let chain = Chain::motomini().map_err(|e| e.to_string())?;
    let scene = match &a.scene {
        Some(f) => Some(Scene::read(f).map_err(|e| e.to_string())?),
        None => None,
    };
    let fallback = match &a.path {
        Some(f) => {
            let pts = datafile::read(f).map_err(|e| e.to_string())?;
            Some(Trajectory::from_path_points(&pts).map_err(|e| format!("{}: {e}", f.display()))?)
        }
        None => None,
    };
    Ok(Inputs { chain, scene, fallback })
}

/// Each tracking run analysed: its figure and series written, its row, the first `Other`
/// run's tool path added to `paths`.
fn report_runs(a: &Args, inputs: &Inputs, report: &mut Report, paths: &mut Vec<Path3>) -> Result<(), String> {
    for r in &a.runs {
        let an = analyse(&r.bag, &r.label, &inputs.chain, inputs.fallback.as_ref())?;
        let stem = r.bag.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let name = slug(if stem.is_empty() { &r.label } else { &stem });
        let file = format!("tracking_{name}.svg");
        write(&a.out.join(&file), &an.figure)?;
        write(&a.out.join(format!("tracking_{name}.csv")), &an.series_csv)?;
        report.figure_links.push((r.label.clone(), file));
        report.rows.push(table::tracking_row(&r.label, r.experiment, &an.metrics, an.delay.as_ref()));
        if r.experiment == Experiment::Other && !paths.iter().any(|p| p.label.starts_with("actual")) {
            paths.push(Path3 {
                label: format!("actual tool path: {}", r.label),
                points: an.actual_points,
                color: "#d62728".into(),
            });
        }
    }
    Ok(())
}

/// DIR/paths.svg, when there is a scene and at least one path.
fn write_paths_figure(a: &Args, scene: Option<&Scene>, paths: &[Path3], report: &mut Report) -> Result<(), String> {
    if let (Some(scene), false) = (scene, paths.is_empty()) {
        let balls: Vec<Ball> =
            scene.obstacles.iter().map(|s| Ball { center_m: s.center_m, radius_m: s.radius_m }).collect();
        let svg = figures::projections_figure(
            "Paths among the obstacles (Fig. 10), three projections at one scale",
            paths,
            &balls,
        );
        write(&a.out.join("paths.svg"), &svg)?;
        report.figure_links.push(("paths".into(), "paths.svg".into()));
    }
    Ok(())
}

/// One sweep run's row of the markdown table and of sweep.csv.
fn sweep_lines(s: &Sweep, an: &Analysis, md: &mut String, sweep_csv: &mut String) {
    let m = &an.metrics;
    let opt = |v: Option<f64>, f: &dyn Fn(f64) -> String| v.map(f).unwrap_or_else(|| "—".into());
    let delay = an
        .delay
        .map(|d| format!("{:.3} [{:.3}, {:.3}]", d.mean_s, d.min_s, d.max_s))
        .unwrap_or_else(|| "not matched".into());
    let _ = writeln!(
        md,
        "| {:.2} | {} | {} | {} | {:.3} | {:.3} | {} (planned {:.2}) |",
        s.latency_s,
        s.compensation,
        opt(an.latency_estimate_s, &|v| format!("{v:.3}")),
        delay,
        m.max_error_in_motion_m * 100.0,
        m.final_error_m * 100.0,
        opt(m.arrival_time_s, &|v| format!("{v:.2}")),
        m.planned_duration_s
    );
    let num = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
    let _ = writeln!(
        sweep_csv,
        "{},{},{},{},{},{},{},{},{}",
        s.latency_s,
        s.compensation,
        num(an.latency_estimate_s),
        num(an.delay.map(|d| d.mean_s)),
        num(an.delay.map(|d| d.min_s)),
        num(an.delay.map(|d| d.max_s)),
        m.max_error_in_motion_m,
        m.final_error_m,
        num(m.arrival_time_s)
    );
}

/// The latency sweep (when there is one): its table appended to `md`, DIR/latency_sweep.svg
/// and DIR/sweep.csv written.
fn report_sweeps(a: &Args, inputs: &Inputs, md: &mut String, report: &mut Report) -> Result<(), String> {
    if a.sweeps.is_empty() {
        return Ok(());
    }
    let mut sweep_points = Vec::new();
    let mut sweep_csv = String::from("latency_s,compensation,latency_estimate_s,mean_delay_s,min_delay_s,max_delay_s,max_error_in_motion_m,final_error_m,execution_time_s\n");
    let _ = writeln!(md, "Latency sweep (the mock's command-to-motion latency; the node is not told it):\n");
    let _ = writeln!(md, "| Mock latency (s) | Compensation | Node's latency estimate (s) | Mean delay (s) [min, max] | Max error in motion (cm) | Final error (cm) | Execution time (s) |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    for s in &a.sweeps {
        let label = format!("latency {} s, compensation {}", s.latency_s, s.compensation);
        let an = analyse(&s.bag, &label, &inputs.chain, inputs.fallback.as_ref())?;
        sweep_lines(s, &an, md, &mut sweep_csv);
        sweep_points.push(SweepPoint {
            latency_s: s.latency_s,
            compensation: s.compensation.clone(),
            mean_delay_s: an.delay.map(|d| d.mean_s),
            max_error_m: an.metrics.max_error_in_motion_m,
        });
    }
    md.push('\n');
    write(
        &a.out.join("latency_sweep.svg"),
        &figures::latency_figure("Latency sweep: tracking delay and error vs the mock's latency", &sweep_points),
    )?;
    write(&a.out.join("sweep.csv"), &sweep_csv)?;
    report.figure_links.push(("latency sweep".into(), "latency_sweep.svg".into()));
    Ok(())
}

fn run(a: Args) -> Result<(), String> {
    let inputs = read_inputs(&a)?;
    let mut report = Report::default();
    let mut paths: Vec<Path3> = Vec::new();
    report_plans(&a, inputs.scene.as_ref(), &mut report.rows, &mut paths)?;
    report_runs(&a, &inputs, &mut report, &mut paths)?;
    write_paths_figure(&a, inputs.scene.as_ref(), &paths, &mut report)?;

    let mut md = String::new();
    let _ = writeln!(md, "{}", table::markdown(&report.rows));
    report_sweeps(&a, &inputs, &mut md, &mut report)?;
    print!("{md}");
    for (label, file) in &report.figure_links {
        let _ = writeln!(md, "![{label}]({file})\n");
    }
    write(&a.out.join("results.md"), &md)?;
    write(&a.out.join("results.csv"), &table::csv(&report.rows))?;
    println!(
        "bench_report: wrote {}/results.md, results.csv and {} figures",
        a.out.display(),
        report.figure_links.len()
    );
    Ok(())
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(None) => return ExitCode::SUCCESS,
        Err(Some(e)) => {
            eprintln!("bench_report: {e}");
            eprintln!("{}", Cli::command().render_usage());
            return ExitCode::from(2);
        }
    };
    match run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bench_report: {e}");
            ExitCode::from(1)
        }
    }
}
