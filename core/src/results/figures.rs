//! The tracking figures of the bench, like the paper's Figs. 13-15, and the latency sweep,
//! drawn with the project's SVG chart ([`crate::plot::Chart`], also used by the planner's
//! Figs. 10-12). Several charts of one figure are stacked into one SVG document.

use nalgebra::Vector3;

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
    let title = escape(title);
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{y}\" viewBox=\"0 0 {width} {y}\" font-family=\"sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{:.1}\" y=\"24\" font-size=\"18\" font-weight=\"bold\" text-anchor=\"middle\">{title}</text>\n{body}</svg>\n",
        width / 2.0
    )
}

/// Planned vs actual x, y, z over time and the position error |p_d - p| (cm) with the
/// paper's 0.25 cm line, like Figs. 13-15, and below it the orientation error |e_o| (rad) the
/// trajectory node reported (`orientation_error_rad`: t s, rad; no chart when empty). Time 0
/// is the start of the planned motion; the samples before it (the approach to the start
/// point) are left out.
pub fn tracking_figure(
    title: &str,
    planned: &Trajectory,
    actual: &Trajectory,
    orientation_error_rad: &[(f64, f64)],
) -> String {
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
    let (ts, es): (Vec<f64>, Vec<f64>) =
        orientation_error_rad.iter().filter(|(t, e)| *t >= 0.0 && e.is_finite()).copied().unzip();
    if !ts.is_empty() {
        let mut c =
            Chart::new("orientation error |e_o| (rotation vector of R_d R^T, as reported)", "time (s)", "error (rad)");
        c.add(Series::new("|e_o|", ACTUAL, &ts, &es));
        docs.push(c.render());
    }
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

/// A labelled 3-D path (m) for [`projections_figure`].
#[derive(Debug, Clone, PartialEq)]
pub struct Path3 {
    pub label: String,
    pub points: Vec<Vector3<f64>>,
    pub color: String,
}

/// A sphere obstacle (m) for [`projections_figure`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ball {
    pub center_m: Vector3<f64>,
    pub radius_m: f64,
}

/// The paths among the spheres in the three orthographic projections (x-y, x-z, y-z), side by
/// side with one common scale, so distances and clearances read true (a sphere is a circle
/// of its radius in every view). Start (circle) and goal (cross) of the first path marked.
pub fn projections_figure(title: &str, paths: &[Path3], balls: &[Ball]) -> String {
    let layout = Projections::fit(paths, balls);
    let (margin_l, margin_t, panel, legend_h) = (layout.margin_l, layout.margin_t, layout.panel, layout.legend_h);
    let width = margin_l + 3.0 * panel + 2.0 * layout.gap + 20.0;
    let height = margin_t + panel + 50.0 + legend_h * paths.len() as f64;
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" viewBox=\"0 0 {width} {height}\" font-family=\"sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{:.1}\" y=\"24\" font-size=\"16\" text-anchor=\"middle\">{}</text>\n",
        width / 2.0,
        escape(title)
    );
    for (k, (a, b)) in [(0usize, 1usize), (0, 2), (1, 2)].into_iter().enumerate() {
        layout.panel(&mut svg, k, (a, b), paths, balls);
    }
    for (i, path) in paths.iter().enumerate() {
        let y = margin_t + panel + 58.0 + legend_h * i as f64;
        svg += &format!(
            "<line x1=\"{margin_l}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"{}\" stroke-width=\"3\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\">{}</text>\n",
            margin_l + 24.0, path.color, margin_l + 30.0, y + 4.0, escape(&path.label)
        );
    }
    svg += "</svg>\n";
    svg
}

/// The layout of [`projections_figure`]: the panels' size and margins, and the cube (centre
/// `mid`, side `span`, m) every panel shows at `scale` (px/m).
struct Projections {
    panel: f64,
    margin_l: f64,
    margin_t: f64,
    gap: f64,
    legend_h: f64,
    mid: Vector3<f64>,
    span: f64,
    scale: f64,
}

impl Projections {
    /// The smallest cube around the paths and the spheres, 8 % larger (a unit cube when empty).
    fn fit(paths: &[Path3], balls: &[Ball]) -> Self {
        let panel = 300.0;
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for p in paths.iter().flat_map(|p| &p.points) {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        for b in balls {
            lo = lo.inf(&b.center_m.add_scalar(-b.radius_m));
            hi = hi.sup(&b.center_m.add_scalar(b.radius_m));
        }
        if !lo.iter().all(|v| v.is_finite()) {
            lo = Vector3::zeros();
            hi = Vector3::repeat(1.0);
        }
        let span = (hi - lo).max().max(1e-6) * 1.08;
        let mid = (lo + hi) / 2.0;
        Projections { panel, margin_l: 55.0, margin_t: 50.0, gap: 60.0, legend_h: 22.0, mid, span, scale: panel / span }
    }

    /// Panel k, the projection on axes `a` (horizontal) and `b` (vertical): its frame and
    /// labels, ticks every 5 cm, the spheres, the paths, and the first path's start and goal.
    fn panel(&self, svg: &mut String, k: usize, (a, b): (usize, usize), paths: &[Path3], balls: &[Ball]) {
        let (panel, margin_t, scale) = (self.panel, self.margin_t, self.scale);
        let axes = ["x", "y", "z"];
        let x0 = self.margin_l + k as f64 * (panel + self.gap);
        let sx = |v: f64| x0 + (v - (self.mid[a] - self.span / 2.0)) * scale;
        let sy = |v: f64| margin_t + panel - (v - (self.mid[b] - self.span / 2.0)) * scale;
        *svg += &format!(
            "<rect x=\"{x0}\" y=\"{margin_t}\" width=\"{panel}\" height=\"{panel}\" fill=\"none\" stroke=\"#444\"/>\n<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"13\" text-anchor=\"middle\">{} (m)</text>\n<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"13\" text-anchor=\"middle\" transform=\"rotate(-90 {:.1} {:.1})\">{} (m)</text>\n<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"13\" text-anchor=\"middle\">{}-{} projection</text>\n",
            x0 + panel / 2.0, margin_t + panel + 36.0, axes[a],
            x0 - 40.0, margin_t + panel / 2.0, x0 - 40.0, margin_t + panel / 2.0, axes[b],
            x0 + panel / 2.0, margin_t - 8.0, axes[a], axes[b]
        );
        self.ticks(svg, x0, (a, b), &sx, &sy);
        for ball in balls {
            *svg += &format!(
                "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"{:.2}\" fill=\"#d62728\" fill-opacity=\"0.2\" stroke=\"#d62728\"/>\n",
                sx(ball.center_m[a]), sy(ball.center_m[b]), ball.radius_m * scale
            );
        }
        for path in paths {
            let pts: Vec<String> = path.points.iter().map(|p| format!("{:.2},{:.2}", sx(p[a]), sy(p[b]))).collect();
            *svg += &format!(
                "<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\" points=\"{}\"/>\n",
                path.color,
                pts.join(" ")
            );
        }
        if let Some(first) = paths.first().filter(|p| !p.points.is_empty()) {
            let (s, g) = (first.points[0], first.points[first.points.len() - 1]);
            *svg += &format!("<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"4\" fill=\"#2ca02c\"/>\n", sx(s[a]), sy(s[b]));
            let (gx, gy) = (sx(g[a]), sy(g[b]));
            *svg += &format!(
                "<path d=\"M{:.1},{:.1} l8,8 m0,-8 l-8,8\" stroke=\"black\" stroke-width=\"2\"/>\n",
                gx - 4.0,
                gy - 4.0
            );
        }
    }

    /// A panel's grid lines and tick labels every 5 cm on both of its axes.
    fn ticks(
        &self,
        svg: &mut String,
        x0: f64,
        (a, b): (usize, usize),
        sx: &dyn Fn(f64) -> f64,
        sy: &dyn Fn(f64) -> f64,
    ) {
        let (panel, margin_t) = (self.panel, self.margin_t);
        for (axis, is_x) in [(a, true), (b, false)] {
            let (vlo, vhi) = (self.mid[axis] - self.span / 2.0, self.mid[axis] + self.span / 2.0);
            let mut t = (vlo / 0.05).ceil() * 0.05;
            while t <= vhi {
                let t_label = if t.abs() < 1e-9 { 0.0 } else { t };
                if is_x {
                    *svg += &format!("<line x1=\"{0:.1}\" y1=\"{1}\" x2=\"{0:.1}\" y2=\"{2}\" stroke=\"#ddd\"/><text x=\"{0:.1}\" y=\"{3}\" font-size=\"10\" text-anchor=\"middle\">{4:.2}</text>\n", sx(t), margin_t, margin_t + panel, margin_t + panel + 14.0, t_label);
                } else {
                    *svg += &format!("<line x1=\"{0}\" y1=\"{1:.1}\" x2=\"{2}\" y2=\"{1:.1}\" stroke=\"#ddd\"/><text x=\"{3}\" y=\"{4:.1}\" font-size=\"10\" text-anchor=\"end\">{5:.2}</text>\n", x0, sy(t), x0 + panel, x0 - 4.0, sy(t) + 3.0, t_label);
                }
                t += 0.05;
            }
        }
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let svg = tracking_figure("fast K = 3.25", &line(0.0, 50), &line(0.5, 80), &[]);
        for text in [
            "fast K = 3.25",
            "x: planned vs actual",
            "y: planned vs actual",
            "z: planned vs actual",
            "position error",
            "0.25 cm",
        ] {
            assert!(svg.contains(text), "missing {text}");
        }
        // planned + actual per axis, error + threshold.
        assert_eq!(svg.matches("<polyline").count(), 8);
        assert!(!svg.contains("orientation error"));
        // With the reported orientation error: one more chart under the position error.
        let errors: Vec<(f64, f64)> = (-4..40).map(|k| (k as f64 * 0.025, 0.001 * k as f64)).collect();
        let svg = tracking_figure("tilted", &line(0.0, 50), &line(0.5, 80), &errors);
        assert!(svg.contains("orientation error |e_o|") && svg.contains("error (rad)"));
        assert_eq!(svg.matches("<polyline").count(), 9);
        assert!(svg.find("position error").unwrap() < svg.find("orientation error").unwrap());
    }

    #[test]
    fn projections_share_one_scale() {
        let path = Path3 {
            label: "a & b".into(),
            points: vec![Vector3::new(0.2, 0.1, 0.0), Vector3::new(0.1, -0.2, -0.1)],
            color: "#1f77b4".into(),
        };
        let ball = Ball { center_m: Vector3::new(0.15, 0.0, -0.05), radius_m: 0.03 };
        let svg = projections_figure("paths", &[path], &[ball]);
        assert!(svg.contains("a &amp; b") && svg.contains("x-y projection") && svg.contains("y-z projection"));
        // One circle per view for the sphere, all of the same radius (common scale), plus the start.
        let radii: Vec<&str> = svg
            .match_indices("fill=\"#d62728\"")
            .map(|(i, _)| {
                let before = &svg[..i];
                let r = before.rfind(" r=\"").unwrap() + 4;
                &svg[r..r + before[r..].find('"').unwrap()]
            })
            .collect();
        assert_eq!(radii.len(), 3);
        assert!(radii.iter().all(|r| r == &radii[0]), "{radii:?}");
        // Span: 0.3 m (y) * 1.08 over 300 px: r = 0.03 * 300 / 0.324 = 27.78 px.
        assert_eq!(radii[0], "27.78");
        assert_eq!(svg.matches("<polyline").count(), 3);
    }

    #[test]
    fn latency_figure_has_a_line_per_setting() {
        let p = |l: f64, c: &str, d: Option<f64>| SweepPoint {
            latency_s: l,
            compensation: c.into(),
            mean_delay_s: d,
            max_error_m: 0.01,
        };
        let svg = latency_figure(
            "sweep",
            &[p(0.0, "auto", Some(0.0)), p(0.2, "auto", Some(0.01)), p(0.0, "off", Some(0.05)), p(0.2, "off", None)],
        );
        assert!(svg.contains("compensation auto") && svg.contains("compensation off"));
        assert_eq!(svg.matches("<polyline").count(), 4);
    }
}
