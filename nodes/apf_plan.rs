//! `apf_plan`: plans an end-effector path with the APF planner and writes the data file.
//!
//! ```text
//! apf_plan --scene FILE [--method traditional|modified] [--lambda L] --out PATH [--svg DIR]
//! ```
//! Prints a summary (iterations, path length, clearance to every obstacle, total time, planning
//! wall time). Exit status: 0 goal reached without collision (file written); 2 bad arguments or
//! scene; 3 local minimum; 4 end-effector collision; 5 iteration limit; 6 an arm link
//! collides or a path point has no IK solution (unless `--allow-arm-collision`, which writes
//! the path anyway with a warning in the summary and in the file's header); 1 the output could
//! not be written. On any
//! non-zero status nothing is written at PATH (the data file is written atomically, last).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use motomini_dik::datafile;
use motomini_dik::planner::{self, arm, metrics, Method, Outcome, PlanOptions, Scene, Trace};

const USAGE: &str = "usage: apf_plan --scene FILE [--method traditional|modified] [--lambda L] --out PATH [--svg DIR] [--arm-aware] [--allow-arm-collision]";

struct Args {
    scene: PathBuf,
    method: Method,
    lambda_s: Option<f64>,
    out: PathBuf,
    svg: Option<PathBuf>,
    allow_arm_collision: bool,
    arm_aware: bool,
}

fn parse_args() -> Result<Args, String> {
    let mut scene = None;
    let mut method = Method::Modified;
    let mut lambda_s = None;
    let mut out = None;
    let mut svg = None;
    let mut allow_arm_collision = false;
    let mut arm_aware = false;
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = |name: &str| it.next().ok_or_else(|| format!("{name} needs a value"));
        match flag.as_str() {
            "--scene" => scene = Some(PathBuf::from(value("--scene")?)),
            "--out" => out = Some(PathBuf::from(value("--out")?)),
            "--svg" => svg = Some(PathBuf::from(value("--svg")?)),
            "--method" => {
                method = match value("--method")?.as_str() {
                    "traditional" => Method::Traditional,
                    "modified" => Method::Modified,
                    other => return Err(format!("--method: `{other}` is not traditional or modified")),
                }
            }
            "--lambda" => {
                let text = value("--lambda")?;
                let l: f64 = text.parse().map_err(|_| format!("--lambda: `{text}` is not a number"))?;
                if !(l.is_finite() && l > 0.0) {
                    return Err(format!("--lambda: {text} must be a finite number > 0"));
                }
                lambda_s = Some(l);
            }
            "--allow-arm-collision" => allow_arm_collision = true,
            "--arm-aware" => arm_aware = true,
            "-h" | "--help" => return Err(String::new()),
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    let scene = scene.ok_or("--scene FILE is required")?;
    let out = out.ok_or("--out PATH is required")?;
    Ok(Args { scene, method, lambda_s, out, svg, allow_arm_collision, arm_aware })
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            if !e.is_empty() {
                eprintln!("apf_plan: {e}");
            }
            eprintln!("{USAGE}");
            return ExitCode::from(2);
        }
    };
    let mut scene = match Scene::read(&args.scene) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("apf_plan: {e}");
            return ExitCode::from(2);
        }
    };
    if let (Some(l), Method::Traditional) = (args.lambda_s, args.method) {
        if l * scene.traditional.k_att >= 1.0 {
            eprintln!("apf_plan: --lambda: λ k_att = {} must be < 1", l * scene.traditional.k_att);
            return ExitCode::from(2);
        }
        scene.traditional.lambda = l;
    } else if args.lambda_s.is_some() {
        eprintln!("apf_plan: note: --lambda only applies to --method traditional (modified uses eq. 13)");
    }

    let mut trace = Trace::default();
    let started = Instant::now();
    let options = PlanOptions { arm_aware: args.arm_aware, ..PlanOptions::default() };
    let summary = planner::plan_into(&scene, args.method, &options, &mut trace);
    let wall = started.elapsed();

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
        metrics::excess_oscillations(&trace, metrics::OSCILLATION_BAND_M),
        metrics::direction_reversals(&trace)
    );
    println!("  total time:     {:.2} s (Σ λ)", summary.total_time_s);
    println!("  planning time:  {:.1} µs (wall)", wall.as_secs_f64() * 1e6);
    if summary.escapes > 0 {
        println!("  escapes:        {} local-minimum escapes ({} steps)", summary.escapes, trace.escape_steps());
    }

    if let Some(dir) = &args.svg {
        match motomini_dik::plot::write_figures(dir, &scene, args.method, &trace) {
            Ok(files) => {
                for f in files {
                    println!("  figure:         {}", f.display());
                }
            }
            Err(e) => eprintln!("apf_plan: --svg {}: {e}", dir.display()),
        }
    }

    let code = match summary.outcome {
        Outcome::Reached => 0,
        Outcome::LocalMinimum { .. } => 3,
        Outcome::Collision { .. } => 4,
        Outcome::IterationLimit => 5,
        Outcome::ArmCollision { .. } | Outcome::Unreachable { .. } => 6,
    };
    if code != 0 {
        eprintln!("apf_plan: not writing {}: {}", args.out.display(), summary.outcome);
        return ExitCode::from(code);
    }

    let arm_line = match arm::check_path(&scene, &trace.positions_m) {
        Ok(report) => {
            let line = format!(
                "arm clearance {:.2} mm (link `{}` to obstacles[{}] at point {}; capsules, IK along the path, max joint step {:.3} rad)",
                report.min_clearance_m * 1e3,
                arm::LINK_NAMES[report.link],
                report.obstacle,
                report.point,
                report.max_joint_step_rad
            );
            println!("  arm:            {line}");
            if report.min_clearance_m < 0.0 {
                let reason = format!(
                    "arm link `{}` collides with obstacles[{}] at point {} (clearance {:.2} mm)",
                    arm::LINK_NAMES[report.link],
                    report.obstacle,
                    report.point,
                    report.min_clearance_m * 1e3
                );
                if !args.allow_arm_collision {
                    eprintln!("apf_plan: not writing {}: {reason}", args.out.display());
                    return ExitCode::from(6);
                }
                eprintln!("apf_plan: WARNING: {reason}; writing anyway (--allow-arm-collision)");
                format!("WARNING: {reason}; written with --allow-arm-collision")
            } else {
                line
            }
        }
        Err(e) => {
            if !args.allow_arm_collision {
                eprintln!("apf_plan: not writing {}: {e}", args.out.display());
                return ExitCode::from(6);
            }
            eprintln!("apf_plan: WARNING: arm check failed: {e}; writing anyway (--allow-arm-collision)");
            format!("WARNING: arm check failed: {e}")
        }
    };

    let points = trace.path_points();
    let header = vec![
        format!("{} APF path, apf_plan --scene {} --method {}", args.method.name(), args.scene.display(), args.method.name()),
        format!("frame {}; x y z (m) dt (s); dt = λ of the step leaving the point (the last line repeats the last step's λ)", scene.frame),
        format!(
            "{} iterations, path length {:.4} m, total time {:.2} s, min clearance {:.4} m",
            summary.iterations, summary.path_length_m, summary.total_time_s, trace.min_clearance_all_m()
        ),
        arm_line,
    ];
    if let Err(e) = datafile::write(&args.out, &points, &header) {
        eprintln!("apf_plan: cannot write {}: {e}", args.out.display());
        return ExitCode::from(1);
    }
    println!("  wrote:          {} ({} points)", args.out.display(), points.len());
    ExitCode::SUCCESS
}
