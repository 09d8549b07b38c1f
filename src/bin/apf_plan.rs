//! `apf_plan`: plans an end-effector path with the APF planner and writes the data file.
//!
//! ```text
//! apf_plan --scene FILE [--method traditional|modified] [--lambda L] --out PATH [--svg DIR]
//! ```
//! Prints a summary (iterations, path length, clearance to every obstacle, total time, planning
//! wall time). Exit status: 0 goal reached without collision (file written); 2 bad arguments or
//! scene; 3 local minimum; 4 end-effector collision; 5 iteration limit; 6 an arm link
//! collides or a path point has no IK solution (unless `--allow-arm-collision`, which writes
//! the path anyway with a warning in the summary and in the file's header); 7 the arm cannot
//! follow the path: the feasibility pass the trajectory node runs before any motion
//! (`motomini_dik::arm::feasibility`: every 25 ms sample of the reference the file makes, IK
//! with the scene's tool orientation inside the joint limits on a continuous joint path)
//! refuses it, naming the line the file would have, the time and the joint (unless
//! `--allow-infeasible`, which writes it with a WARNING line in the file's header); on 6 and 7
//! the refusal adds that `--whole-arm` plans the arm around what the tool-point path cannot
//! (docs/planning.md); 1 the
//! output could not be written. On any non-zero status nothing is at PATH: the data file is
//! written atomically, last, and a file already at PATH from an earlier run is removed.
//!
//! ```text
//! apf_plan --scene FILE --whole-arm [--seed N] [--robot-description FILE] --out PATH [--allow-infeasible]
//! ```
//! plans with the whole-arm planner (`motomini_dik::planner::whole_arm`): every link and the
//! base column clear of every sphere by the scene's `arm.min_clearance_m`, certified
//! continuously, the tool tilted by at most `arm.tool_tilt_max_deg` and turned about its axis
//! when `arm.tool_yaw: free`; the rpy columns are written when the orientation varies. Exit
//! status: 0 written; 2 bad arguments or scene (a start or goal pose where every IK solution
//! puts a link inside the margin, an unreachable `arm.tool_rpy`, start and goal on opposite
//! sides of a singularity: refused before planning, naming the reason); 5 no path (the field
//! stalled and RRT-Connect found no connection within its iterations, on every attempt); 6 the
//! final check of the written segments failed; 7 the planner's own feasibility pass (from its
//! first configuration) refused every attempt's path, or the one here refuses it; 1 as above.
//! `--seed` picks the sampling planner's first seed (default 1: the same scene gives the same
//! path; refused paths are replanned with the next seeds). `--robot-description FILE` checks
//! the arm of that URDF (to `tool0`; every link's collision geometry, the tool's included,
//! `package://` meshes found on ROS_PACKAGE_PATH) instead of the bundled one's capsules; a URDF
//! the arm model refuses is exit status 2, naming the file, link and field.

use std::path::PathBuf;

use clap::{CommandFactory, Parser, ValueEnum};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use motomini_dik::arm::feasibility::{check, ArmSetup, FeasibilityOptions};
use motomini_dik::arm::limits::JointLimiter;
use motomini_dik::arm::model::ArmRadii;
use motomini_dik::arm::scene::{Scene, ToolYaw};
use motomini_dik::arm::validity::REFERENCE_PERIOD_S;
use motomini_dik::datafile;
use motomini_dik::kinematics::{JointVector, DEFAULT_TIP_FRAME};
use motomini_dik::planner::whole_arm::{
    plan_whole_arm, plan_whole_arm_for, WholeArmError, WholeArmMethod, WholeArmOptions, WholeArmPlan, WholeArmStats,
};
use motomini_dik::planner::{self, arm_clearance, metrics, Method, Outcome, PlanOptions, PlanSummary, Trace};
use motomini_dik::reference::Reference;
use motomini_dik_ros::node::robot_model;
use nalgebra::Rotation3;

/// What the end-effector planners' refusals (exit 6, 7) add: the paper's method plans the tool
/// point only, the whole-arm planner the arm's configuration.
const WHOLE_ARM_HINT: &str = "the end-effector planners (the paper's method) plan the tool point only, not the arm that carries it; `apf_plan --scene FILE --whole-arm --out PATH` plans the arm's configuration around the obstacles, the joint limits and the singularities (every link clear, a path the tracker can follow; docs/planning.md)";
/// Header lines of the data file written (the feasibility pass names lines of the file).
const HEADER_LINES: usize = 6;

/// Which end-effector planner.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum MethodArg {
    Traditional,
    Modified,
}

/// The command line (module doc: statuses and output).
#[derive(Parser, Debug)]
#[command(
    name = "apf_plan",
    about = "Plans a path with the APF planners (or the whole-arm planner) and writes the paper's data file",
    override_usage = "apf_plan --scene FILE [--method traditional|modified] [--lambda L] --out PATH [--svg DIR] [--arm-aware] [--allow-arm-collision] [--allow-infeasible]\n       apf_plan --scene FILE --whole-arm [--seed N] [--robot-description FILE] --out PATH [--allow-infeasible]"
)]
struct Cli {
    /// Scene YAML (start, goal, obstacles, planner and arm keys).
    #[arg(long, value_name = "FILE")]
    scene: Option<PathBuf>,
    /// The data file to write.
    #[arg(long, value_name = "PATH")]
    out: Option<PathBuf>,
    /// End-effector planner (default modified).
    #[arg(long, value_enum)]
    method: Option<MethodArg>,
    /// Constant step λ of the traditional planner (s), > 0.
    #[arg(long, value_name = "L", value_parser = parse_lambda, allow_negative_numbers = true)]
    lambda: Option<f64>,
    /// Write the figures (Figs. 10-12) into DIR.
    #[arg(long, value_name = "DIR")]
    svg: Option<PathBuf>,
    /// Keep the arm's links clear while planning (end-effector space heuristic).
    #[arg(long)]
    arm_aware: bool,
    /// Write the path even when an arm link collides (exit 0, with a WARNING).
    #[arg(long)]
    allow_arm_collision: bool,
    /// Write the path even when the arm cannot follow it (with a WARNING header line).
    #[arg(long)]
    allow_infeasible: bool,
    /// Plan with the whole-arm planner (every link clear: scene keys arm.*).
    #[arg(long)]
    whole_arm: bool,
    /// Seed of the whole-arm planner's sampling (default 1).
    #[arg(long, value_name = "N")]
    seed: Option<u64>,
    /// The robot's URDF (robot_description; its collision geometry, the tool's included) for
    /// the whole-arm planner's arm model (default: the bundled urdf/motomini.urdf).
    #[arg(long, value_name = "FILE")]
    robot_description: Option<PathBuf>,
}

fn parse_lambda(text: &str) -> Result<f64, String> {
    let l: f64 = text.parse().map_err(|_| format!("`{text}` is not a number"))?;
    if l.is_finite() && l > 0.0 {
        Ok(l)
    } else {
        Err(format!("{text} must be a finite number > 0"))
    }
}

struct Args {
    scene: PathBuf,
    method: Method,
    lambda_s: Option<f64>,
    out: PathBuf,
    svg: Option<PathBuf>,
    allow_arm_collision: bool,
    allow_infeasible: bool,
    arm_aware: bool,
    whole_arm: bool,
    seed: Option<u64>,
    robot_description: Option<PathBuf>,
}

/// The parsed and cross-checked arguments; `Err(None)` after --help.
fn parse_args() -> Result<Args, Option<String>> {
    let cli: Cli = motomini_dik_ros::cli::parse()?;
    let scene = cli.scene.ok_or(Some("--scene FILE is required".to_string()))?;
    let out = cli.out.ok_or(Some("--out PATH is required".to_string()))?;
    if cli.whole_arm {
        // The end-effector planners' options mean nothing to the whole-arm planner.
        for (given, flag) in [
            (cli.method.is_some(), "--method"),
            (cli.lambda.is_some(), "--lambda"),
            (cli.svg.is_some(), "--svg"),
            (cli.arm_aware, "--arm-aware"),
            (cli.allow_arm_collision, "--allow-arm-collision"),
        ] {
            if given {
                return Err(Some(format!("{flag} is an option of the end-effector planners, not of --whole-arm (the whole-arm planner keeps every link clear: scene keys arm.*)")));
            }
        }
    } else if cli.seed.is_some() {
        return Err(Some("--seed is an option of --whole-arm (the end-effector planners are deterministic)".into()));
    } else if cli.robot_description.is_some() {
        return Err(Some("--robot-description is an option of --whole-arm (the end-effector planners check the bundled arm's capsules)".into()));
    }
    let method = match cli.method {
        Some(MethodArg::Traditional) => Method::Traditional,
        Some(MethodArg::Modified) | None => Method::Modified,
    };
    Ok(Args {
        scene,
        method,
        lambda_s: cli.lambda,
        out,
        svg: cli.svg,
        allow_arm_collision: cli.allow_arm_collision,
        allow_infeasible: cli.allow_infeasible,
        arm_aware: cli.arm_aware,
        whole_arm: cli.whole_arm,
        seed: cli.seed,
        robot_description: cli.robot_description,
    })
}

/// The `--out` given on the command line, even when the arguments are otherwise bad.
fn out_argument() -> Option<PathBuf> {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == "--out").and_then(|i| args.get(i + 1)).map(PathBuf::from)
}

fn main() -> ExitCode {
    let code = match parse_args() {
        Ok(args) => run(&args),
        Err(None) => return ExitCode::SUCCESS,
        Err(Some(e)) => {
            eprintln!("apf_plan: {e}");
            eprintln!("{}", Cli::command().render_usage());
            2
        }
    };
    if code != 0 {
        // Nothing at PATH after a failure: not even the file of an earlier run.
        if let Some(out) = out_argument() {
            if out.is_file() {
                match std::fs::remove_file(&out) {
                    Ok(()) => eprintln!(
                        "apf_plan: removed {} (from an earlier run): nothing is at PATH after a failure",
                        out.display()
                    ),
                    Err(e) => eprintln!("apf_plan: cannot remove the earlier {}: {e}", out.display()),
                }
            }
        }
    }
    ExitCode::from(code)
}

/// The feasibility pass on the path as the trajectory node would receive it: the header line
/// for the file (`Ok`), or why it is refused (`Err`).
fn feasibility(
    scene: &Scene,
    points: &[datafile::PathPoint],
    q_start: &JointVector,
) -> Result<(String, String), String> {
    let chain = arm_clearance::chain_for(scene).map_err(|e| format!("arm model: {e}"))?;
    let lines: Vec<usize> = (0..points.len()).map(|i| HEADER_LINES + i + 1).collect();
    let reference = Reference::from_path(points, REFERENCE_PERIOD_S)
        .and_then(|r| r.with_source_lines(&lines))
        .map_err(|e| format!("reference: {e}"))?;
    let [r, p, y] = scene.arm.tool_rpy;
    let rd = *Rotation3::from_euler_angles(r, p, y).matrix();
    // The trajectory node's defaults (velocity fraction, joint-limit margin).
    let limiter = JointLimiter::with_defaults(&chain).map_err(|e| format!("joint limits: {e}"))?;
    let started = Instant::now();
    let f = check(&ArmSetup::new(&chain, &rd, &limiter), &reference, q_start, &FeasibilityOptions::default())
        .map_err(|e| e.to_string())?;
    let line = format!(
        "feasibility: all {} samples ({} s apart) reachable with the tool orientation inside the joint limits on a continuous joint path clear of singularities (largest joint step {:.4} rad; {:.1} ms)",
        reference.samples().len(),
        REFERENCE_PERIOD_S,
        f.max_joint_step_rad,
        started.elapsed().as_secs_f64() * 1e3
    );
    let timing = f.timing_warning(&chain.joint_names()).map(|w| format!("WARNING: {w}")).unwrap_or_else(|| {
        format!("timing: within the joint speed limits (at most {:.2} of them)", f.worst_speed_ratio)
    });
    Ok((line, timing))
}

/// `--lambda` applied to the traditional planner's scene; `Err(2)` when λ k_att >= 1.
fn apply_lambda(args: &Args, scene: &mut Scene) -> Result<(), u8> {
    if let (Some(l), Method::Traditional) = (args.lambda_s, args.method) {
        if l * scene.traditional.k_att >= 1.0 {
            eprintln!("apf_plan: --lambda: λ k_att = {} must be < 1", l * scene.traditional.k_att);
            return Err(2);
        }
        scene.traditional.lambda = l;
    } else if args.lambda_s.is_some() {
        eprintln!("apf_plan: note: --lambda only applies to --method traditional (modified uses eq. 13)");
    }
    Ok(())
}

/// The end-effector plan's summary lines (outcome, length, clearances, oscillation, times).
fn print_plan_summary(args: &Args, scene: &Scene, summary: &PlanSummary, trace: &Trace, wall: Duration) {
    println!("apf_plan: {} APF, scene {} (frame {})", args.method.name(), args.scene.display(), scene.frame);
    println!("  outcome:        {}", summary.outcome);
    println!("  iterations:     {}", summary.iterations);
    println!("  path length:    {:.4} m", summary.path_length_m);
    let r_thick = match args.method {
        Method::Traditional => scene.traditional.r_thick,
        Method::Modified => scene.modified.r_thick,
    };
    for j in 0..scene.obstacles.len() {
        println!(
            "  clearance obstacles[{j}]: {:.2} mm (min over the path of |p - c| - r_obs - r_thick, r_thick = {} m)",
            trace.min_clearance_m(j) * 1e3,
            r_thick
        );
    }
    println!(
        "  oscillation:    {} excess distance extrema, {} direction reversals",
        metrics::excess_oscillations(trace, metrics::OSCILLATION_BAND_M),
        metrics::direction_reversals(trace)
    );
    println!("  total time:     {:.2} s (Σ λ)", summary.total_time_s);
    println!("  planning time:  {:.1} µs (wall)", wall.as_secs_f64() * 1e6);
    if summary.escapes > 0 {
        println!("  escapes:        {} local-minimum escapes ({} steps)", summary.escapes, trace.escape_steps());
    }
}

/// `--svg DIR`: the planner's figures (a failure is reported, not fatal).
fn write_svg_figures(args: &Args, scene: &Scene, trace: &Trace) {
    if let Some(dir) = &args.svg {
        match motomini_dik::plot::write_figures(dir, scene, args.method, trace) {
            Ok(files) => {
                for f in files {
                    println!("  figure:         {}", f.display());
                }
            }
            Err(e) => eprintln!("apf_plan: --svg {}: {e}", dir.display()),
        }
    }
}

/// The exit status of an end-effector plan's outcome (module doc); 0 only when it reached.
fn outcome_code(outcome: &Outcome) -> u8 {
    match outcome {
        Outcome::Reached => 0,
        Outcome::LocalMinimum { .. } => 3,
        Outcome::Collision { .. } => 4,
        Outcome::IterationLimit => 5,
        Outcome::ArmCollision { .. } | Outcome::Unreachable { .. } => 6,
    }
}

/// The arm's check along the tool path: the header line, or `Err(6)` (refused, printed) when a
/// link collides or the check fails and `--allow-arm-collision` is not given.
fn arm_check_line(args: &Args, scene: &Scene, trace: &Trace) -> Result<String, u8> {
    let report = match arm_clearance::check_path(scene, &trace.positions_m) {
        Ok(report) => report,
        Err(e) => {
            if !args.allow_arm_collision {
                eprintln!("apf_plan: not writing {}: {e}", args.out.display());
                eprintln!("apf_plan: {WHOLE_ARM_HINT}");
                return Err(6);
            }
            eprintln!("apf_plan: WARNING: arm check failed: {e}; writing anyway (--allow-arm-collision)");
            return Ok(format!("WARNING: arm check failed: {e}"));
        }
    };
    let line = format!(
        "arm clearance {:.2} mm (link `{}` to obstacles[{}] at point {}; capsules, IK along the path, max joint step {:.3} rad)",
        report.min_clearance_m * 1e3,
        arm_clearance::LINK_NAMES[report.link],
        report.obstacle,
        report.point,
        report.max_joint_step_rad
    );
    println!("  arm:            {line}");
    if report.min_clearance_m >= 0.0 {
        return Ok(line);
    }
    let reason = format!(
        "arm link `{}` collides with obstacles[{}] at point {} (clearance {:.2} mm)",
        arm_clearance::LINK_NAMES[report.link],
        report.obstacle,
        report.point,
        report.min_clearance_m * 1e3
    );
    if !args.allow_arm_collision {
        eprintln!("apf_plan: not writing {}: {reason}", args.out.display());
        eprintln!("apf_plan: {WHOLE_ARM_HINT}");
        return Err(6);
    }
    eprintln!("apf_plan: WARNING: {reason}; writing anyway (--allow-arm-collision)");
    Ok(format!("WARNING: {reason}; written with --allow-arm-collision"))
}

/// The end-effector plan: planned, reported, checked (arm, feasibility) and written; the exit
/// status (module doc).
fn run(args: &Args) -> u8 {
    let mut scene = match Scene::read(&args.scene) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("apf_plan: {e}");
            return 2;
        }
    };
    if args.whole_arm {
        return run_whole_arm(args, &scene);
    }
    if let Err(e) = scene.check_spheres_only(&args.scene.display().to_string()) {
        eprintln!("apf_plan: {e}");
        return 2;
    }
    if let Err(code) = apply_lambda(args, &mut scene) {
        return code;
    }

    let mut trace = Trace::default();
    let started = Instant::now();
    let options = PlanOptions { arm_aware: args.arm_aware, ..PlanOptions::default() };
    let summary = planner::plan_into(&scene, args.method, &options, &mut trace);
    let wall = started.elapsed();
    print_plan_summary(args, &scene, &summary, &trace, wall);
    write_svg_figures(args, &scene, &trace);

    let code = outcome_code(&summary.outcome);
    if code != 0 {
        eprintln!("apf_plan: not writing {}: {}", args.out.display(), summary.outcome);
        if code == 6 {
            eprintln!("apf_plan: {WHOLE_ARM_HINT}");
        }
        return code;
    }
    let arm_line = match arm_check_line(args, &scene, &trace) {
        Ok(line) => line,
        Err(code) => return code,
    };

    let points = trace.path_points();
    // The tracker starts from the arm's configuration; here the start pose's IK from q = 0.
    let Some((feasibility_line, timing_line)) = feasibility_lines(args, &scene, &points, &JointVector::zeros()) else {
        return 7;
    };
    let header = vec![
        format!("{} APF path, apf_plan --scene {} --method {}", args.method.name(), args.scene.display(), args.method.name()),
        format!("frame {}; x y z (m) dt (s); dt = λ of the step leaving the point (the last line repeats the last step's λ)", scene.frame),
        format!(
            "{} iterations, path length {:.4} m, total time {:.2} s, min clearance {:.4} m",
            summary.iterations, summary.path_length_m, summary.total_time_s, trace.min_clearance_all_m()
        ),
        arm_line,
        feasibility_line,
        timing_line,
    ];
    write(args, &points, &header)
}

/// The feasibility pass's two header lines, printed; `None` (exit 7) when the arm cannot
/// follow the path and `--allow-infeasible` is not given.
fn feasibility_lines(
    args: &Args,
    scene: &Scene,
    points: &[datafile::PathPoint],
    q_start: &JointVector,
) -> Option<(String, String)> {
    match feasibility(scene, points, q_start) {
        Ok((line, timing)) => {
            println!("  feasibility:    {}", line.trim_start_matches("feasibility: "));
            if timing.starts_with("WARNING") {
                eprintln!("apf_plan: {timing}");
            }
            Some((line, timing))
        }
        Err(e) => {
            if !args.allow_infeasible {
                eprintln!("apf_plan: not writing {}: the arm cannot follow the path: {e} (lines of the file as it would be written)", args.out.display());
                if !args.whole_arm {
                    eprintln!("apf_plan: {WHOLE_ARM_HINT}");
                }
                return None;
            }
            eprintln!("apf_plan: WARNING: the arm cannot follow the path: {e}; writing anyway (--allow-infeasible)");
            Some((format!("WARNING: the arm cannot follow this path (the trajectory node will refuse it): {e}; written with --allow-infeasible"), "timing: not checked".to_string()))
        }
    }
}

/// Writes the data file with its header (exit status 0, or 1 when it cannot be written).
fn write(args: &Args, points: &[datafile::PathPoint], header: &[String]) -> u8 {
    debug_assert_eq!(header.len(), HEADER_LINES);
    if let Err(e) = datafile::write(&args.out, points, header) {
        eprintln!("apf_plan: cannot write {}: {e}", args.out.display());
        return 1;
    }
    println!("  wrote:          {} ({} points)", args.out.display(), points.len());
    0
}

/// The whole-arm planner's constraints line (the clearance it certifies, the tool's freedom).
fn print_whole_arm_constraints(args: &Args, scene: &Scene, options: &WholeArmOptions) {
    let a = &scene.arm;
    let yaw = match a.tool_yaw {
        ToolYaw::Fixed => "fixed",
        ToolYaw::Free => "free",
    };
    println!("apf_plan: whole-arm planner, scene {} (frame {})", args.scene.display(), scene.frame);
    println!(
        "  constraints:    every link and the base column (r = {} m) >= {:.2} mm from every sphere (arm.min_clearance_m {:.2} mm + {:.2} mm tracking allowance); tool tilt <= {} deg from arm.tool_rpy, yaw {yaw}",
        a.base_column_radius_m,
        (a.min_clearance_m + options.tracking_allowance_m) * 1e3,
        a.min_clearance_m * 1e3,
        options.tracking_allowance_m * 1e3,
        a.tool_tilt_max_deg
    );
}

/// The exit status of a whole-arm planner's refusal (module doc).
fn whole_arm_error_code(e: &WholeArmError) -> u8 {
    match e {
        WholeArmError::Option { .. }
        | WholeArmError::Scene { .. }
        | WholeArmError::Kinematics(_)
        | WholeArmError::Arm(_)
        | WholeArmError::Impossible { .. } => 2,
        WholeArmError::NoPath { .. } => 5,
        WholeArmError::Uncertified { .. } => 6,
        WholeArmError::NotTrackable { .. } => 7,
    }
}

/// How the whole-arm path was found (the field or RRT-Connect, the attempt, the repairs).
fn whole_arm_method(st: &WholeArmStats) -> String {
    let mut method = match st.method {
        WholeArmMethod::Field => format!("joint-space modified field ({} steps)", st.field_iterations),
        WholeArmMethod::RrtConnect => format!(
            "the field {}; RRT-Connect {} iterations ({} nodes), {} of {} shortcuts kept",
            st.field_outcome, st.rrt_iterations, st.rrt_nodes, st.shortcuts_accepted, st.shortcut_attempts
        ),
    };
    if st.attempts > 1 {
        method =
            format!("attempt {} (seed {}; the earlier paths refused or none found): {method}", st.attempts, st.seed);
    }
    if st.repaired_segments > 0 {
        method = format!("{method}; {} written segment(s) split for the tracker's tool line", st.repaired_segments);
    }
    method
}

/// The smallest certified clearance of the plan's segments (m) and the first segment with it.
fn worst_segment(plan: &WholeArmPlan) -> (f64, usize) {
    plan.segment_clearance_m.iter().enumerate().map(|(i, c)| (*c, i)).fold((f64::INFINITY, 0), |best, x| {
        if x.0 < best.0 {
            x
        } else {
            best
        }
    })
}

/// The whole-arm plan's summary lines (method, length, clearance, tilt, times).
fn print_whole_arm_summary(plan: &WholeArmPlan, method: &str, (worst, segment): (f64, usize), wall: Duration) {
    println!("  method:         {method}");
    println!("  path length:    {:.4} m ({} samples)", plan.path_length_m(), plan.q_rad.len());
    println!("  arm clearance:  {:.2} mm certified over the whole motion (smallest on segment {segment})", worst * 1e3);
    println!(
        "  tool tilt:      {:.2} deg at most; orientation {}",
        plan.max_tilt_rad.to_degrees(),
        if plan.orientation_varies() { "varies (rpy columns written)" } else { "constant (no rpy columns)" }
    );
    println!("  total time:     {:.2} s (Σ Δt)", plan.total_time_s());
    println!("  planning time:  {:.2} ms (wall, plan + continuous check)", wall.as_secs_f64() * 1e3);
}

/// `--whole-arm`: the joint-space planner, every link clear (module doc).
fn run_whole_arm(args: &Args, scene: &Scene) -> u8 {
    let options =
        WholeArmOptions { seed: args.seed.unwrap_or(WholeArmOptions::default().seed), ..WholeArmOptions::default() };
    let started = Instant::now();
    let result = match &args.robot_description {
        None => plan_whole_arm(scene, &options),
        Some(path) => {
            let radii = ArmRadii::of(&scene.arm);
            match robot_model::arm_model_from_file(path, &scene.frame, DEFAULT_TIP_FRAME, &radii) {
                Ok(model) => plan_whole_arm_for(scene, model, &options),
                Err(e) => {
                    eprintln!("apf_plan: not writing {}: --robot-description {e}", args.out.display());
                    return 2;
                }
            }
        }
    };
    let wall = started.elapsed();
    print_whole_arm_constraints(args, scene, &options);
    let plan = match result {
        Ok(plan) => plan,
        Err(e) => {
            eprintln!("apf_plan: not writing {}: {e}", args.out.display());
            return whole_arm_error_code(&e);
        }
    };
    let method = whole_arm_method(&plan.stats);
    let (worst, segment) = worst_segment(&plan);
    print_whole_arm_summary(&plan, &method, (worst, segment), wall);
    let points = plan.path_points();
    // From the plan's own first configuration (the one it planned from).
    let Some((feasibility_line, timing_line)) = feasibility_lines(args, scene, &points, &plan.q_rad[0]) else {
        return 7;
    };
    let a = &scene.arm;
    let header = vec![
        format!("whole-arm path, apf_plan --scene {} --whole-arm --seed {}", args.scene.display(), options.seed),
        format!(
            "frame {}; x y z (m){} dt (s); dt = time of the move to the next point (the last line repeats the one before)",
            scene.frame,
            if plan.orientation_varies() { " roll pitch yaw (rad, fixed axes)" } else { "" }
        ),
        format!("{method}; path length {:.4} m, total time {:.2} s", plan.path_length_m(), plan.total_time_s()),
        format!(
            "arm clearance {:.2} mm certified continuously (every link and the base column; arm.min_clearance_m {:.2} mm + {:.2} mm tracking allowance); tool tilt <= {:.2} deg",
            worst * 1e3,
            a.min_clearance_m * 1e3,
            options.tracking_allowance_m * 1e3,
            plan.max_tilt_rad.to_degrees()
        ),
        feasibility_line,
        timing_line,
    ];
    write(args, &points, &header)
}
