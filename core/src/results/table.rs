//! The comparison table against the paper's numbers (Table II and section V.C), as Markdown
//! and CSV. One row per run (a planner run or a tracking run), one column per quantity; each
//! cell shows the measured value and, where the paper states one, the paper's.

use std::fmt::Write as _;

use super::delay::DelayStats;
use super::metrics::TrackingMetrics;

/// A quantity of the table (a column).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Quantity {
    Iterations,
    PathLength,
    PlannedTime,
    MinSphereDistance,
    MaxErrorInMotion,
    MaxOrientationErrorInMotion,
    FinalError,
    ConvergenceTime,
    MeanDelay,
    ExecutionTime,
}

impl Quantity {
    /// All columns, in table order.
    pub const ALL: [Quantity; 10] = [
        Quantity::Iterations,
        Quantity::PathLength,
        Quantity::PlannedTime,
        Quantity::MinSphereDistance,
        Quantity::MaxErrorInMotion,
        Quantity::MaxOrientationErrorInMotion,
        Quantity::FinalError,
        Quantity::ConvergenceTime,
        Quantity::MeanDelay,
        Quantity::ExecutionTime,
    ];

    /// Column heading (with its unit).
    pub fn heading(self) -> &'static str {
        match self {
            Quantity::Iterations => "Iterations",
            Quantity::PathLength => "Path length (m)",
            Quantity::PlannedTime => "Planned time (s)",
            Quantity::MinSphereDistance => "Min distance to a sphere surface (mm)",
            Quantity::MaxErrorInMotion => "Max error in motion (cm)",
            Quantity::MaxOrientationErrorInMotion => "Max orientation error in motion (rad)",
            Quantity::FinalError => "Final error (cm)",
            Quantity::ConvergenceTime => "Error < 0.25 cm from (s)",
            Quantity::MeanDelay => "Mean delay (s) [min, max]",
            Quantity::ExecutionTime => "Execution time (s)",
        }
    }

    /// CSV name and unit of the stored (SI) value.
    pub fn csv_name(self) -> (&'static str, &'static str) {
        match self {
            Quantity::Iterations => ("iterations", "1"),
            Quantity::PathLength => ("path_length", "m"),
            Quantity::PlannedTime => ("planned_time", "s"),
            Quantity::MinSphereDistance => ("min_sphere_distance", "m"),
            Quantity::MaxErrorInMotion => ("max_error_in_motion", "m"),
            Quantity::MaxOrientationErrorInMotion => ("max_orientation_error_in_motion", "rad"),
            Quantity::FinalError => ("final_error", "m"),
            Quantity::ConvergenceTime => ("convergence_time", "s"),
            Quantity::MeanDelay => ("mean_delay", "s"),
            Quantity::ExecutionTime => ("execution_time", "s"),
        }
    }

    /// Display value of an SI value in the column's unit.
    fn show(self, si: f64) -> String {
        match self {
            Quantity::Iterations => format!("{si:.0}"),
            Quantity::PathLength => format!("{si:.4}"),
            Quantity::PlannedTime | Quantity::ExecutionTime | Quantity::ConvergenceTime => {
                format!("{si:.2}")
            }
            Quantity::MinSphereDistance => format!("{:.2}", si * 1e3),
            Quantity::MaxErrorInMotion | Quantity::FinalError => format!("{:.3}", si * 1e2),
            Quantity::MaxOrientationErrorInMotion => format!("{si:.4}"),
            Quantity::MeanDelay => format!("{si:.3}"),
        }
    }
}

/// What the paper states for a quantity (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Paper {
    /// A value (Table II, the 14.2 s plan).
    Value(f64),
    /// "below" a bound (errors below 6 cm / 4 cm).
    Below(f64),
    /// "about", "nearly" (nearly 100 s in position mode).
    About(f64),
    /// A mean with its range (delay 0.49 s, 0.46 to 0.52 s).
    Range { mean: f64, min: f64, max: f64 },
}

impl Paper {
    fn show(self, q: Quantity) -> String {
        match self {
            Paper::Value(v) => q.show(v),
            Paper::Below(v) => format!("< {}", q.show(v)),
            Paper::About(v) => format!("≈ {}", q.show(v)),
            Paper::Range { mean, min, max } => {
                format!("{} [{}, {}]", q.show(mean), q.show(min), q.show(max))
            }
        }
    }

    fn csv(self) -> String {
        match self {
            Paper::Value(v) => format!("{v}"),
            Paper::Below(v) => format!("<{v}"),
            Paper::About(v) => format!("~{v}"),
            Paper::Range { mean, min, max } => format!("{mean} [{min};{max}]"),
        }
    }
}

/// One cell: measured value (None: not measured, e.g. never converged), an optional range
/// (the delay's min and max) and the paper's value.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub quantity: Quantity,
    pub measured: Option<f64>,
    pub range: Option<(f64, f64)>,
    pub paper: Option<Paper>,
    /// Shown instead of a missing measurement ("never", "not matched").
    pub missing: &'static str,
}

/// One run: a label and its cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub run: String,
    pub cells: Vec<Cell>,
}

/// The paper's planner numbers (Table II): path length (m), iterations, time (s).
pub fn paper_plan(lambda: Option<f64>) -> Option<(f64, f64, f64)> {
    match lambda {
        None => Some((0.383, 132.0, 14.2)),
        Some(l) if (l - 0.05).abs() < 1e-9 => Some((0.3824, 1829.0, 91.5)),
        Some(l) if (l - 0.1).abs() < 1e-9 => Some((0.4221, 914.0, 91.4)),
        Some(l) if (l - 0.2).abs() < 1e-9 => Some((0.5291, 459.0, 91.8)),
        Some(_) => None,
    }
}

/// A planner run: `lambda` None for the modified planner, Some(λ) for the traditional one.
pub fn plan_row(
    run: &str,
    lambda: Option<f64>,
    iterations: usize,
    path_length_m: f64,
    planned_time_s: f64,
    min_sphere_distance_m: f64,
) -> Row {
    let paper = paper_plan(lambda);
    let cell = |quantity, v: f64, p: Option<f64>| Cell {
        quantity,
        measured: Some(v),
        range: None,
        paper: p.map(Paper::Value),
        missing: "",
    };
    Row {
        run: run.to_string(),
        cells: vec![
            cell(Quantity::Iterations, iterations as f64, paper.map(|p| p.1)),
            cell(Quantity::PathLength, path_length_m, paper.map(|p| p.0)),
            cell(Quantity::PlannedTime, planned_time_s, paper.map(|p| p.2)),
            cell(Quantity::MinSphereDistance, min_sphere_distance_m, None),
        ],
    }
}

/// Which of the paper's tracking experiments a run corresponds to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Experiment {
    /// Streaming, K = 2.0, k = 0.05 (Fig. 14).
    Slow,
    /// Streaming, K = 3.25, k = 0.05 (Fig. 15) and the delay paragraph.
    Fast,
    /// Position mode, each point awaited (Fig. 13).
    Position,
    /// No paper counterpart (the project's default configuration, the latency sweep).
    Other,
}

/// The paper's numbers for a tracking experiment.
pub fn paper_tracking(e: Experiment, q: Quantity) -> Option<Paper> {
    use Experiment::*;
    use Quantity::*;
    match (e, q) {
        (Slow | Fast | Position, PlannedTime) => Some(Paper::Value(14.2)),
        (Slow, MaxErrorInMotion) => Some(Paper::Below(0.06)),
        (Fast, MaxErrorInMotion) => Some(Paper::Below(0.04)),
        (Fast, ConvergenceTime) => Some(Paper::Value(16.0)),
        (Fast, MeanDelay) => Some(Paper::Range { mean: 0.49, min: 0.46, max: 0.52 }),
        (Position, ExecutionTime) => Some(Paper::About(100.0)),
        _ => None,
    }
}

/// A tracking run. The orientation error column is there when the run's bag recorded it
/// ([`TrackingMetrics::max_orientation_error_in_motion_rad`]).
pub fn tracking_row(run: &str, experiment: Experiment, m: &TrackingMetrics, delay: Option<&DelayStats>) -> Row {
    let cell = |quantity, measured: Option<f64>, missing| Cell {
        quantity,
        measured,
        range: None,
        paper: paper_tracking(experiment, quantity),
        missing,
    };
    // Position mode falls further behind with every awaited point: a mean delay over the few
    // points matched near the start would mislead; its execution time tells it.
    let (delay, missing) = match experiment {
        Experiment::Position => (None, "grows per point"),
        _ => (delay, "not matched"),
    };
    let mut delay_cell = cell(Quantity::MeanDelay, delay.map(|d| d.mean_s), missing);
    delay_cell.range = delay.map(|d| (d.min_s, d.max_s));
    let mut cells = vec![
        cell(Quantity::PlannedTime, Some(m.planned_duration_s), ""),
        cell(Quantity::MaxErrorInMotion, Some(m.max_error_in_motion_m), ""),
    ];
    if m.max_orientation_error_in_motion_rad.is_some() {
        cells.push(cell(Quantity::MaxOrientationErrorInMotion, m.max_orientation_error_in_motion_rad, ""));
    }
    cells.extend([
        cell(Quantity::FinalError, Some(m.final_error_m), ""),
        cell(Quantity::ConvergenceTime, m.convergence_time_s, "never"),
        delay_cell,
        cell(Quantity::ExecutionTime, m.arrival_time_s, "not arrived"),
    ]);
    Row { run: run.to_string(), cells }
}

fn cell_text(c: &Cell) -> String {
    let mut s = match c.measured {
        Some(v) => c.quantity.show(v),
        None => c.missing.to_string(),
    };
    if let (Some(_), Some((lo, hi))) = (c.measured, c.range) {
        let _ = write!(s, " [{}, {}]", c.quantity.show(lo), c.quantity.show(hi));
    }
    if let Some(p) = c.paper {
        let _ = write!(s, " (paper {})", p.show(c.quantity));
    }
    s
}

/// The columns any row uses, in table order.
fn columns(rows: &[Row]) -> Vec<Quantity> {
    Quantity::ALL.into_iter().filter(|q| rows.iter().any(|r| r.cells.iter().any(|c| c.quantity == *q))).collect()
}

/// A Markdown table: a column per quantity, "measured (paper X)" cells, blank where a run has
/// no such quantity.
pub fn markdown(rows: &[Row]) -> String {
    let cols = columns(rows);
    let mut s = String::from("| Run |");
    for q in &cols {
        let _ = write!(s, " {} |", q.heading());
    }
    s.push_str("\n|---|");
    for _ in &cols {
        s.push_str("---|");
    }
    s.push('\n');
    for r in rows {
        let _ = write!(s, "| {} |", r.run);
        for q in &cols {
            let text = r.cells.iter().find(|c| c.quantity == *q).map(cell_text);
            let _ = write!(s, " {} |", text.unwrap_or_default());
        }
        s.push('\n');
    }
    s
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// CSV, one line per cell: `run,quantity,unit,measured,min,max,paper` (SI units; empty
/// `measured` when not measured; `paper` like `0.383`, `<0.06`, `~100`, `0.49 [0.46;0.52]`).
pub fn csv(rows: &[Row]) -> String {
    let mut s = String::from("run,quantity,unit,measured,min,max,paper\n");
    for r in rows {
        for c in &r.cells {
            let (name, unit) = c.quantity.csv_name();
            let num = |v: Option<f64>| v.map(|v| format!("{v}")).unwrap_or_default();
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{}",
                csv_field(&r.run),
                name,
                unit,
                num(c.measured),
                num(c.range.map(|r| r.0)),
                num(c.range.map(|r| r.1)),
                csv_field(&c.paper.map(Paper::csv).unwrap_or_default())
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metrics() -> TrackingMetrics {
        TrackingMetrics {
            planned_duration_s: 14.23,
            max_error_in_motion_m: 0.0123,
            max_error_time_s: 3.0,
            final_error_m: 0.0004,
            convergence_time_s: None,
            arrival_time_s: Some(14.61),
            threshold_m: 0.0025,
            max_orientation_error_in_motion_rad: None,
        }
    }

    #[test]
    fn the_orientation_error_column_is_there_when_recorded() {
        let m = TrackingMetrics { max_orientation_error_in_motion_rad: Some(0.0042), ..metrics() };
        let rows = vec![
            tracking_row("tilted", Experiment::Other, &m, None),
            tracking_row("old bag", Experiment::Other, &metrics(), None),
        ];
        let md = markdown(&rows);
        let lines: Vec<&str> = md.lines().collect();
        assert!(
            lines[0]
                .contains("| Max error in motion (cm) | Max orientation error in motion (rad) | Final error (cm) |"),
            "{md}"
        );
        assert!(lines[2].contains("| 1.230 | 0.0042 | 0.040 |"), "{md}");
        assert!(lines[3].contains("| 1.230 |  | 0.040 |"), "{md}");
        assert!(
            csv(&rows).lines().any(|l| l == "tilted,max_orientation_error_in_motion,rad,0.0042,,,"),
            "{}",
            csv(&rows)
        );
    }

    #[test]
    fn markdown_has_the_paper_numbers_beside_ours() {
        let d = DelayStats { mean_s: 0.2, min_s: 0.15, max_s: 0.25, samples: 10, candidates: 12 };
        let rows = vec![
            plan_row("traditional λ = 0.05", Some(0.05), 1830, 0.38, 91.5, 0.001),
            plan_row("modified", None, 120, 0.37, 13.1, 0.004),
            tracking_row("fast K = 3.25", Experiment::Fast, &metrics(), Some(&d)),
        ];
        let md = markdown(&rows);
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(lines.len(), 5);
        assert!(lines[0].starts_with("| Run | Iterations | Path length (m) |"), "{md}");
        assert!(lines[2].contains("| 1830 (paper 1829) | 0.3800 (paper 0.3824) | 91.50 (paper 91.50) |"), "{md}");
        assert!(lines[3].contains("120 (paper 132)"), "{md}");
        assert!(lines[4].contains("| 1.230 (paper < 4.000) |"), "{md}");
        assert!(lines[4].contains("| never (paper 16.00) |"), "{md}");
        assert!(lines[4].contains("0.200 [0.150, 0.250] (paper 0.490 [0.460, 0.520])"), "{md}");
        // Every line has the same number of cells.
        let n = lines[0].matches('|').count();
        assert!(lines.iter().all(|l| l.matches('|').count() == n), "{md}");
    }

    #[test]
    fn csv_is_long_format_in_si_units() {
        let rows = vec![tracking_row("position, mode", Experiment::Position, &metrics(), None)];
        let csv = csv(&rows);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "run,quantity,unit,measured,min,max,paper");
        assert_eq!(lines.len(), 7);
        assert!(lines.contains(&"\"position, mode\",max_error_in_motion,m,0.0123,,,"), "{csv}");
        assert!(lines.contains(&"\"position, mode\",convergence_time,s,,,,"), "{csv}");
        assert!(lines.contains(&"\"position, mode\",execution_time,s,14.61,,,~100"), "{csv}");
        assert!(lines.contains(&"\"position, mode\",mean_delay,s,,,,"), "{csv}");
    }

    #[test]
    fn paper_table_ii_lookup() {
        assert_eq!(paper_plan(Some(0.1)), Some((0.4221, 914.0, 91.4)));
        assert_eq!(paper_plan(None).unwrap().1, 132.0);
        assert_eq!(paper_plan(Some(0.3)), None);
    }
}
