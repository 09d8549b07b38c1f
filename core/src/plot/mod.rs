//! SVG figures of a plan, like the paper's Figs. 10-12, written without any plotting crate.
//!
//! - `NAME_path.svg`: the path among the spheres: 3-D view (Fig. 10a), top, front and side views.
//! - `NAME_position.svg`: x, y, z of the end-effector per iteration (Fig. 10b).
//! - `NAME_forces.svg`: |F_att|, |F_rep|, |F_all| per iteration (Fig. 11).
//! - `NAME_distance.svg`: distance (eq. 9) to each obstacle surface per iteration (Fig. 12).

mod chart;

pub use chart::{Chart, Series};

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use crate::arm::scene::Scene;
use crate::planner::{Method, Trace};

const COLORS: [&str; 8] = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"];

/// Writes the four figures of `trace` into `dir` (created if missing); returns their paths.
pub fn write_figures(dir: &Path, scene: &Scene, method: Method, trace: &Trace) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let name = method.name();
    let iterations: Vec<f64> = (0..trace.positions_m.len()).map(|i| i as f64).collect();
    let mut files = Vec::new();
    let mut save = |file: String, svg: String| -> std::io::Result<()> {
        let path = dir.join(file);
        std::fs::write(&path, svg)?;
        files.push(path);
        Ok(())
    };

    save(format!("{name}_path.svg"), path_view(scene, trace, &format!("{name} APF: path (Fig. 10a)")))?;

    let mut chart = Chart::new(&format!("{name} APF: end-effector position (Fig. 10b)"), "iteration", "position (m)");
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let ys: Vec<f64> = trace.positions_m.iter().map(|p| p[k]).collect();
        chart.add(Series::new(axis, COLORS[k], &iterations, &ys));
    }
    save(format!("{name}_position.svg"), chart.render())?;

    let mut chart = Chart::new(&format!("{name} APF: forces (Fig. 11)"), "iteration", "force magnitude (m/s)");
    for (k, (label, forces)) in
        [("|F_att|", &trace.f_att), ("|F_rep|", &trace.f_rep), ("|F_all|", &trace.f_total)].into_iter().enumerate()
    {
        let ys: Vec<f64> = forces.iter().map(|f| f.norm()).collect();
        chart.add(Series::new(label, COLORS[k], &iterations, &ys));
    }
    save(format!("{name}_forces.svg"), chart.render())?;

    let mut chart = Chart::new(
        &format!("{name} APF: distance to obstacle surfaces (Fig. 12)"),
        "iteration",
        "distance, eq. 9 (mm)",
    );
    for j in 0..trace.n_obstacles {
        let ys: Vec<f64> = trace.distance_series(j).map(|d| d * 1e3).collect();
        chart.add(Series::new(&format!("obstacle {j}"), COLORS[j % COLORS.len()], &iterations, &ys));
    }
    chart.hline(0.0, "#000000");
    // Zoom on the repulsive region (as Fig. 12): 0 to 6 d0.
    let d0_mm = match method {
        Method::Traditional => scene.traditional.d0,
        Method::Modified => scene.modified.d0,
    } * 1e3;
    chart.y_range(-0.5 * d0_mm, 6.0 * d0_mm);
    save(format!("{name}_distance.svg"), chart.render())?;
    Ok(files)
}

/// The path among the spheres in four orthographic panels: a 3-D view (azimuth -37.5°,
/// elevation 30°, MATLAB's default, like Fig. 10a), the top view (x-y), the front view (x-z)
/// and the side view (y-z). A sphere's outline is a circle of its radius in every panel.
pub fn path_view(scene: &Scene, trace: &Trace, title: &str) -> String {
    let (az, el) = ((-37.5f64).to_radians(), 30f64.to_radians());
    let right = Vector3::new(az.cos(), az.sin(), 0.0);
    let up = Vector3::new(-el.sin() * az.sin(), el.sin() * az.cos(), el.cos());
    let view = Vector3::new(-el.cos() * az.sin(), el.cos() * az.cos(), -el.sin());
    let (w, h) = (1000.0, 900.0);
    let mut svg = chart::header(w, h, title);
    // (name, horizontal label, vertical label, projection onto the panel, x and y offset).
    type Projection = Box<dyn Fn(&Vector3<f64>) -> (f64, f64)>;
    let panels: [(&str, &str, &str, Projection, f64, f64); 4] = [
        ("3-D view", "", "", Box::new(move |p: &Vector3<f64>| (p.dot(&right), p.dot(&up))), 0.0, 40.0),
        ("top view", "x (m)", "y (m)", Box::new(|p: &Vector3<f64>| (p.x, p.y)), 500.0, 40.0),
        ("front view", "x (m)", "z (m)", Box::new(|p: &Vector3<f64>| (p.x, p.z)), 0.0, 470.0),
        ("side view", "y (m)", "z (m)", Box::new(|p: &Vector3<f64>| (p.y, p.z)), 500.0, 470.0),
    ];
    for (k, (name, h_label, v_label, project, ox, oy)) in panels.iter().enumerate() {
        svg += &panel(
            scene,
            trace,
            project.as_ref(),
            (*ox, *oy, 500.0, 430.0),
            name,
            h_label,
            v_label,
            (k == 0).then_some(&view),
        );
    }
    svg += "</svg>\n";
    svg
}

/// One orthographic panel of [`path_view`] in the box (x, y, width, height).
#[allow(clippy::too_many_arguments)]
fn panel(
    scene: &Scene,
    trace: &Trace,
    project: &dyn Fn(&Vector3<f64>) -> (f64, f64),
    (ox, oy, w, h): (f64, f64, f64, f64),
    name: &str,
    h_label: &str,
    v_label: &str,
    depth: Option<&Vector3<f64>>,
) -> String {
    let fit = PanelFit::new(scene, trace, project, (ox, oy, w, h));
    let mut svg = format!(
        "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"#bbb\"/>\n<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"14\">{name}</text>\n",
        ox + 5.0, oy + 5.0, w - 10.0, h - 10.0, ox + 15.0, oy + 24.0
    );
    panel_obstacles(&mut svg, scene, project, &fit, depth);
    panel_path(&mut svg, scene, trace, project, &fit);
    if depth.is_some() {
        panel_triad(&mut svg, scene, project, &fit);
    } else {
        panel_ranges(&mut svg, &fit, h_label, v_label);
    }
    svg
}

/// A panel's box and the scale and centring that fit the path, the start, the goal and the
/// obstacles into it.
struct PanelFit {
    ox: f64,
    oy: f64,
    w: f64,
    h: f64,
    /// The projected bounds (m).
    lo: (f64, f64),
    hi: (f64, f64),
    /// Pixels per metre, and the pixel position of the projection's origin.
    scale: f64,
    cx: f64,
    cy: f64,
}

impl PanelFit {
    fn new(
        scene: &Scene,
        trace: &Trace,
        project: &dyn Fn(&Vector3<f64>) -> (f64, f64),
        (ox, oy, w, h): (f64, f64, f64, f64),
    ) -> Self {
        let mut lo = (f64::INFINITY, f64::INFINITY);
        let mut hi = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        let mut grow = |(x, y): (f64, f64), r: f64| {
            lo = (lo.0.min(x - r), lo.1.min(y - r));
            hi = (hi.0.max(x + r), hi.1.max(y + r));
        };
        for p in trace.positions_m.iter().chain([&scene.start_m, &scene.goal_m]) {
            grow(project(p), 0.0);
        }
        for s in &scene.obstacles {
            grow(project(&s.center_m), s.radius_m);
        }
        let m = 55.0;
        let scale = ((w - 2.0 * m) / (hi.0 - lo.0).max(1e-6)).min((h - 2.0 * m) / (hi.1 - lo.1).max(1e-6));
        // Centre the drawing in the panel.
        let cx = ox + w / 2.0 - (lo.0 + hi.0) / 2.0 * scale;
        let cy = oy + h / 2.0 + (lo.1 + hi.1) / 2.0 * scale;
        PanelFit { ox, oy, w, h, lo, hi, scale, cx, cy }
    }

    fn sx(&self, x: f64) -> f64 {
        self.cx + x * self.scale
    }

    fn sy(&self, y: f64) -> f64 {
        self.cy - y * self.scale
    }
}

/// The obstacles' circles, back to front along `depth` when given.
fn panel_obstacles(
    svg: &mut String,
    scene: &Scene,
    project: &dyn Fn(&Vector3<f64>) -> (f64, f64),
    fit: &PanelFit,
    depth: Option<&Vector3<f64>>,
) {
    let mut order: Vec<usize> = (0..scene.obstacles.len()).collect();
    if let Some(view) = depth {
        order.sort_by(|a, b| {
            let da = scene.obstacles[*a].center_m.dot(view);
            let db = scene.obstacles[*b].center_m.dot(view);
            db.partial_cmp(&da).unwrap_or(std::cmp::Ordering::Equal)
        });
    }
    for j in order {
        let s = &scene.obstacles[j];
        let (x, y) = project(&s.center_m);
        *svg += &format!(
            "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"{:.2}\" fill=\"#d62728\" fill-opacity=\"0.2\" stroke=\"#d62728\"/>\n<text x=\"{:.2}\" y=\"{:.2}\" font-size=\"11\" text-anchor=\"middle\">obstacle {j}</text>\n",
            fit.sx(x), fit.sy(y), s.radius_m * fit.scale, fit.sx(x), fit.sy(y) + 4.0
        );
    }
}

/// The path (a polyline and its points), the start and the goal.
fn panel_path(
    svg: &mut String,
    scene: &Scene,
    trace: &Trace,
    project: &dyn Fn(&Vector3<f64>) -> (f64, f64),
    fit: &PanelFit,
) {
    let pts: Vec<String> = trace
        .positions_m
        .iter()
        .map(|p| {
            let (x, y) = project(p);
            format!("{:.2},{:.2}", fit.sx(x), fit.sy(y))
        })
        .collect();
    *svg +=
        &format!("<polyline fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"1.5\" points=\"{}\"/>\n", pts.join(" "));
    for p in &trace.positions_m {
        let (x, y) = project(p);
        *svg += &format!("<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"1.1\" fill=\"#1f77b4\"/>\n", fit.sx(x), fit.sy(y));
    }
    for (label, p, color) in [("start", &scene.start_m, "#2ca02c"), ("goal", &scene.goal_m, "#000000")] {
        let (x, y) = project(p);
        *svg += &format!(
            "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"4\" fill=\"{color}\"/>\n<text x=\"{:.2}\" y=\"{:.2}\" font-size=\"11\">{label}</text>\n",
            fit.sx(x), fit.sy(y), fit.sx(x) + 6.0, fit.sy(y) - 5.0
        );
    }
}

/// The 3-D panel's axis triad (5 cm) in the lower left corner, with the view and the frame.
fn panel_triad(svg: &mut String, scene: &Scene, project: &dyn Fn(&Vector3<f64>) -> (f64, f64), fit: &PanelFit) {
    let (ox, oy, h, scale) = (fit.ox, fit.oy, fit.h, fit.scale);
    let origin = (ox + 40.0, oy + h - 40.0);
    for (label, axis, color) in
        [("x", Vector3::x(), "#d62728"), ("y", Vector3::y(), "#2ca02c"), ("z", Vector3::z(), "#1f77b4")]
    {
        let (x, y) = project(&(axis * 0.05));
        let (ex, ey) = (origin.0 + x * scale, origin.1 - y * scale);
        *svg += &format!(
            "<line x1=\"{:.2}\" y1=\"{:.2}\" x2=\"{:.2}\" y2=\"{:.2}\" stroke=\"{color}\" stroke-width=\"2\"/><text x=\"{:.2}\" y=\"{:.2}\" font-size=\"11\">{label}</text>\n",
            origin.0, origin.1, ex, ey, ex + 3.0, ey
        );
    }
    *svg += &format!(
        "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\">axes 5 cm; az -37.5°, el 30°; frame {}</text>\n",
        ox + 15.0,
        oy + h - 12.0,
        scene.frame
    );
}

/// A flat panel's axis names with their value ranges, and a 5 cm scale bar.
fn panel_ranges(svg: &mut String, fit: &PanelFit, h_label: &str, v_label: &str) {
    let (ox, oy, w, h, lo, hi) = (fit.ox, fit.oy, fit.w, fit.h, fit.lo, fit.hi);
    *svg += &format!(
        "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"middle\">{h_label}: {:.3} .. {:.3}</text>\n",
        ox + w / 2.0,
        oy + h - 14.0,
        lo.0,
        hi.0
    );
    *svg += &format!(
        "<text x=\"{0:.1}\" y=\"{1:.1}\" font-size=\"11\" text-anchor=\"middle\" transform=\"rotate(-90 {0:.1} {1:.1})\">{v_label}: {2:.3} .. {3:.3}</text>\n",
        ox + 22.0, oy + h / 2.0, lo.1, hi.1
    );
    // 5 cm scale bar.
    let (bx, by) = (ox + w - 40.0 - 0.05 * fit.scale, oy + h - 30.0);
    *svg += &format!(
        "<line x1=\"{bx:.1}\" y1=\"{by:.1}\" x2=\"{:.1}\" y2=\"{by:.1}\" stroke=\"#000\" stroke-width=\"2\"/><text x=\"{bx:.1}\" y=\"{:.1}\" font-size=\"10\">5 cm</text>\n",
        bx + 0.05 * fit.scale,
        by - 4.0
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::plan;

    #[test]
    fn path_view_draws_every_panel_with_every_point_and_sphere() {
        let scene = Scene::parse(
            "start: [0.25, 0.0, 0.0]\ngoal: [0.15, 0.1, -0.05]\nobstacles: [{center: [0.2, 0.05, -0.02], radius: 0.01}, {center: [0.3, 0.1, 0.0], radius: 0.02}]\n",
            "t",
        )
        .unwrap();
        let (_, trace) = plan(&scene, Method::Modified);
        let svg = path_view(&scene, &trace, "t");
        assert_eq!(svg.matches("<polyline").count(), 4);
        assert_eq!(svg.matches("obstacle 1</text>").count(), 4);
        let dots = svg.matches("r=\"1.1\"").count();
        assert_eq!(dots, 4 * trace.positions_m.len());
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }
}
