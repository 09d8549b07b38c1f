//! The tracking figures of the bench, like the paper's Figs. 13-15, and the latency sweep,
//! drawn with the project's SVG chart ([`crate::plot::Chart`], also used by the planner's
//! Figs. 10-12). Several charts of one figure are stacked into one SVG document.

use crate::plot::{Chart, Series};

use super::metrics::{error_series, CONVERGENCE_THRESHOLD_M};
use super::series::Trajectory;

const PLANNED: &str = "#1f77b4";
const ACTUAL: &str = "#d62728";
const COLORS: [&str; 6] = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"];

/// Value of attribute `name` in the first tag of an SVG document, as a number.
fn attribute(svg: &str, name: &str) -> Option<f64> {
    let tag_end = svg.find('>')?;
    let tag = &svg[..tag_end];
    let start = tag.find(&format!(" {name}=\""))? + name.len() + 3;
    let len = tag[start..].find('"')?;
    tag[start..start + len].parse().ok()
}

/// SVG documents stacked top to bottom under a title, as one SVG document (each becomes a
/// nested `<svg>` at its offset).
pub fn stack(title: &str, docs: &[String]) -> String {
    let title_h = 34.0;
    let mut y = title_h;
    let mut width: f64 = 0.0;
    let mut body = String::new();
    for doc in docs {
        let w = attribute(doc, "width").unwrap_or(720.0);
        let h = attribute(doc, "height").unwrap_or(420.0);
        width = width.max(w);
        let nested = doc.trim_end().replacen("<svg ", &format!("<svg x=\"0\" y=\"{y}\" "), 1);
        body.push_str(&nested);
        body.push('\n');
        y += h;
    }
    let width = if width > 0.0 { width } else { 720.0 };
    let title = title.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;");
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{y}\" viewBox=\"0 0 {width} {y}\" font-family=\"sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{:.1}\" y=\"24\" font-size=\"18\" font-weight=\"bold\" text-anchor=\"middle\">{title}</text>\n{body}</svg>\n",
        width / 2.0
    )
}

/// Planned vs actual x, y, z over time and the position error |p_d - p| (cm) with the
/// paper's 0.25 cm line, like Figs. 13-15. Time 0 is the start of the planned motion; the
/// actual samples before it (the approach to the start point) are left out.
pub fn tracking_figure(title: &str, planned: &Trajectory, actual: &Trajectory) -> String {
    let t_end = actual.end_s().max(planned.end_s());
    let actual_t: Vec<f64> = actual.times_s().iter().copied().filter(|&t| t >= 0.0).collect();
    let actual_p: Vec<_> = actual_t.iter().map(|&t| actual.at(t)).collect();
    let plan = planned.resampled(0.025);
    let mut plan_t: Vec<f64> = plan.times_s().to_vec();
    let mut plan_p = plan.positions_m().to_vec();
    if t_end > plan.end_s() {
        plan_t.push(t_end); // the plan holds its goal
        plan_p.push(plan.last());
    }
    let mut docs = Vec::new();
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let mut c = Chart::new(&format!("{axis}: planned vs actual"), "time (s)", &format!("{axis} (m)"));
        let ys: Vec<f64> = plan_p.iter().map(|p| p[k]).collect();
        c.add(Series::new("planned", PLANNED, &plan_t, &ys));
        let ys: Vec<f64> = actual_p.iter().map(|p| p[k]).collect();
        c.add(Series::new("actual", ACTUAL, &actual_t, &ys));
        docs.push(c.render());
    }
    let errors: Vec<(f64, f64)> = error_series(planned, actual).into_iter().filter(|(t, _)| *t >= 0.0).collect();
    let mut c = Chart::new("position error |p_d - p|", "time (s)", "error (cm)");
    let (ts, es): (Vec<f64>, Vec<f64>) = errors.iter().map(|(t, e)| (*t, e * 100.0)).unzip();
    c.add(Series::new("|e|", ACTUAL, &ts, &es));
    c.add(Series::new("0.25 cm", "#000000", &[0.0, t_end], &[CONVERGENCE_THRESHOLD_M * 100.0; 2]));
    docs.push(c.render());
    stack(title, &docs)
}

/// One point of the latency sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    /// The mock's command-to-motion latency (s).
    pub latency_s: f64,
    /// Compensation setting label (`auto`, `off`, ...).
    pub compensation: String,
    /// Mean tracking delay (s), None when not matched.
    pub mean_delay_s: Option<f64>,
    /// Max error in motion (m).
    pub max_error_m: f64,
}

/// Mean tracking delay and max error in motion against the mock's latency, one line per
/// compensation setting.
pub fn latency_figure(title: &str, points: &[SweepPoint]) -> String {
    let mut settings: Vec<&str> = Vec::new();
    for p in points {
        if !settings.contains(&p.compensation.as_str()) {
            settings.push(&p.compensation);
        }
    }
    let mut delay = Chart::new("mean tracking delay", "mock latency (s)", "delay (s)");
    let mut error = Chart::new("max position error in motion", "mock latency (s)", "error (cm)");
    for (i, s) in settings.iter().enumerate() {
        let mine: Vec<&SweepPoint> = points.iter().filter(|p| p.compensation == *s).collect();
        let (xs, ys): (Vec<f64>, Vec<f64>) =
            mine.iter().filter_map(|p| p.mean_delay_s.map(|d| (p.latency_s, d))).unzip();
        delay.add(Series::new(&format!("compensation {s}"), COLORS[i % COLORS.len()], &xs, &ys));
        let (xs, ys): (Vec<f64>, Vec<f64>) = mine.iter().map(|p| (p.latency_s, p.max_error_m * 100.0)).unzip();
        error.add(Series::new(&format!("compensation {s}"), COLORS[i % COLORS.len()], &xs, &ys));
    }
    stack(title, &[delay.render(), error.render()])
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn line(delay: f64, n: usize) -> Trajectory {
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.1).collect();
        let p = t.iter().map(|&t| Vector3::new(0.01 * (t - delay).max(0.0), 0.0, 0.1)).collect();
        Trajectory::new(t, p).unwrap()
    }

    #[test]
    fn stack_nests_each_document_at_its_offset() {
        let a = Chart::new("a", "x", "y").render();
        let b = Chart::new("b", "x", "y").render();
        let svg = stack("both", &[a, b]);
        assert!(svg.starts_with("<svg xmlns") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("<svg x=\"0\" y=\"34\" "), "{svg}");
        assert!(svg.contains("<svg x=\"0\" y=\"454\" "), "{svg}");
        assert_eq!(attribute(&svg, "height"), Some(874.0));
        assert_eq!(svg.matches("<svg").count(), 3);
        assert_eq!(svg.matches("</svg>").count(), 3);
    }

    #[test]
    fn tracking_figure_has_three_axes_and_the_error() {
        let svg = tracking_figure("fast K = 3.25", &line(0.0, 50), &line(0.5, 80));
        for text in ["fast K = 3.25", "x: planned vs actual", "y: planned vs actual", "z: planned vs actual", "position error", "0.25 cm"] {
            assert!(svg.contains(text), "missing {text}");
        }
        // planned + actual per axis, error + threshold.
        assert_eq!(svg.matches("<polyline").count(), 8);
    }

    #[test]
    fn latency_figure_has_a_line_per_setting() {
        let p = |l: f64, c: &str, d: Option<f64>| SweepPoint { latency_s: l, compensation: c.into(), mean_delay_s: d, max_error_m: 0.01 };
        let svg = latency_figure("sweep", &[p(0.0, "auto", Some(0.0)), p(0.2, "auto", Some(0.01)), p(0.0, "off", Some(0.05)), p(0.2, "off", None)]);
        assert!(svg.contains("compensation auto") && svg.contains("compensation off"));
        assert_eq!(svg.matches("<polyline").count(), 4);
    }
}
