//! SVG figures like the paper's (Figs. 10-15), drawn with plotters' SVG backend.
//!
//! - [`path_figure`]: the 3-D path with the obstacles (Fig. 10): an oblique 3-D view and the
//!   three projections (x-y, x-z, y-z, equal scales), obstacles as wire spheres / discs.
//! - [`line_figure`]: stacked panels of time or iteration series sharing the x axis: distance to
//!   each obstacle surface per iteration (Fig. 12), forces (Fig. 11), planned vs actual x, y, z
//!   over time and the position error (Figs. 13-15), the latency sweep.

use nalgebra::Vector3;
use plotters::coord::Shift;
use plotters::prelude::*;

/// A drawing failed (plotters' message).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlotError(pub String);

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "plot: {}", self.0)
    }
}

impl std::error::Error for PlotError {}

fn err<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError(format!("{e:?}"))
}

/// The figures' colours, in order of use.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// One line of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Index into [`PALETTE`] (wraps).
    pub color: usize,
    pub dashed: bool,
}

impl Line {
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, color: usize) -> Self {
        Self { label: label.into(), points, color, dashed: false }
    }

    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// One panel: a y-axis label, its lines and optional horizontal reference lines (value, label).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    pub title: String,
    pub y_label: String,
    pub lines: Vec<Line>,
    pub hlines: Vec<(f64, String)>,
}

/// Range of the finite values, padded by 5 % (and at least a little when flat).
fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9_f64.max(hi.abs().max(lo.abs()) * 0.01));
    (lo - pad, hi + pad)
}

/// Stacked panels sharing one x axis, as an SVG document. Each panel has its own legend.
pub fn line_figure(title: &str, x_label: &str, panels: &[Panel], width: u32) -> Result<String, PlotError> {
    let panel_h = 300u32;
    let height = 40 + panel_h * panels.len().max(1) as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 22)).map_err(err)?;
        let areas = root.split_evenly((panels.len().max(1), 1));
        let x_all = || panels.iter().flat_map(|p| p.lines.iter().flat_map(|l| l.points.iter().map(|q| q.0)));
        let (x0, x1) = padded_range(x_all());
        let x0 = if x_all().all(|x| x >= 0.0) { x0.max(0.0) } else { x0 };
        for (area, panel) in areas.iter().zip(panels) {
            draw_panel(area, panel, x_label, (x0, x1))?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

fn draw_panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    panel: &Panel,
    x_label: &str,
    (x0, x1): (f64, f64),
) -> Result<(), PlotError> {
    let ys = panel
        .lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.1))
        .chain(panel.hlines.iter().map(|h| h.0));
    let (y0, y1) = padded_range(ys);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(&panel.y_label)
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(err)?;
    for (v, label) in &panel.hlines {
        let style = ShapeStyle::from(&BLACK.mix(0.6)).stroke_width(1);
        chart
            .draw_series(DashedLineSeries::new(vec![(x0, *v), (x1, *v)], 6, 4, style))
            .map_err(err)?
            .label(label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
    }
    for line in &panel.lines {
        let color = PALETTE[line.color % PALETTE.len()];
        let style = ShapeStyle::from(&color).stroke_width(2);
        let pts: Vec<(f64, f64)> =
            line.points.iter().copied().filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
        let series = if line.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 8, 5, style)).map_err(err)?
        } else {
            chart.draw_series(LineSeries::new(pts, style)).map_err(err)?
        };
        series
            .label(line.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    Ok(())
}

/// A sphere obstacle (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    pub center_m: Vector3<f64>,
    pub radius_m: f64,
}

/// A labelled path (m).
#[derive(Debug, Clone, PartialEq)]
pub struct PathLine {
    pub label: String,
    pub points: Vec<Vector3<f64>>,
    pub color: usize,
}

/// Fig. 10: the paths and the obstacles, in an oblique 3-D view and the three projections
/// with equal axis scales, start (circle) and goal (cross) marked.
pub fn path_figure(
    title: &str,
    paths: &[PathLine],
    obstacles: &[Sphere],
    start_m: Vector3<f64>,
    goal_m: Vector3<f64>,
) -> Result<String, PlotError> {
    // One cube holding every path point and obstacle, so all projections share a scale.
    let mut lo = start_m.inf(&goal_m);
    let mut hi = start_m.sup(&goal_m);
    for p in paths.iter().flat_map(|p| &p.points) {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    for s in obstacles {
        lo = lo.inf(&s.center_m.add_scalar(-s.radius_m));
        hi = hi.sup(&s.center_m.add_scalar(s.radius_m));
    }
    let span = (hi - lo).max() * 1.1 + 1e-6;
    let mid = (lo + hi) / 2.0;
    let range = |i: usize| (mid[i] - span / 2.0)..(mid[i] + span / 2.0);

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 1040)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 22)).map_err(err)?;
        let areas = root.split_evenly((2, 2));

        // Oblique 3-D view.
        let mut chart = ChartBuilder::on(&areas[0])
            .caption("3-D view", ("sans-serif", 16))
            .margin(10)
            .build_cartesian_3d(range(0), range(2), range(1))
            .map_err(err)?;
        chart.with_projection(|mut pb| {
            pb.yaw = 0.7;
            pb.pitch = 0.35;
            pb.scale = 0.85;
            pb.into_matrix()
        });
        chart
            .configure_axes()
            .light_grid_style(BLACK.mix(0.1))
            .max_light_lines(3)
            .label_style(("sans-serif", 11))
            .draw()
            .map_err(err)?;
        // plotters' 3-D axes are (x, y up, z): plot (x, z_up, y).
        let to3 = |p: &Vector3<f64>| (p[0], p[2], p[1]);
        for s in obstacles {
            for circle in sphere_wire(s) {
                chart
                    .draw_series(LineSeries::new(circle.iter().map(to3), BLACK.mix(0.35)))
                    .map_err(err)?;
            }
        }
        for path in paths {
            let color = PALETTE[path.color % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(path.points.iter().map(to3), color.stroke_width(2)))
                .map_err(err)?
                .label(path.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
        }
        chart
            .draw_series([Circle::new(to3(&start_m), 5, BLACK.filled())])
            .map_err(err)?
            .label("start")
            .legend(|(x, y)| Circle::new((x + 10, y), 4, BLACK.filled()));
        chart
            .draw_series([Cross::new(to3(&goal_m), 6, BLACK.stroke_width(2))])
            .map_err(err)?
            .label("goal")
            .legend(|(x, y)| Cross::new((x + 10, y), 5, BLACK.stroke_width(2)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(err)?;

        // The three projections.
        for (area, (a, b)) in areas[1..].iter().zip([(0usize, 1usize), (0, 2), (1, 2)]) {
            let names = ["x (m)", "y (m)", "z (m)"];
            let mut chart = ChartBuilder::on(area)
                .caption(format!("{}-{} projection", &names[a][..1], &names[b][..1]), ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(45)
                .y_label_area_size(60)
                .right_y_label_area_size(15)
                .top_x_label_area_size(0)
                .build_cartesian_2d(range(a), range(b))
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc(names[a])
                .y_desc(names[b])
                .light_line_style(BLACK.mix(0.05))
                .draw()
                .map_err(err)?;
            for s in obstacles {
                let disc: Vec<(f64, f64)> = (0..64)
                    .map(|i| {
                        let t = i as f64 / 64.0 * std::f64::consts::TAU;
                        (s.center_m[a] + s.radius_m * t.cos(), s.center_m[b] + s.radius_m * t.sin())
                    })
                    .collect();
                chart.draw_series([Polygon::new(disc, BLACK.mix(0.15).filled())]).map_err(err)?;
            }
            for path in paths {
                let color = PALETTE[path.color % PALETTE.len()];
                chart
                    .draw_series(LineSeries::new(path.points.iter().map(|p| (p[a], p[b])), color.stroke_width(2)))
                    .map_err(err)?;
            }
            chart
                .draw_series([Circle::new((start_m[a], start_m[b]), 5, BLACK.filled())])
                .map_err(err)?;
            chart
                .draw_series([Cross::new((goal_m[a], goal_m[b]), 6, BLACK.stroke_width(2))])
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Three great circles and two latitude circles of a sphere, for the wire view.
fn sphere_wire(s: &Sphere) -> Vec<Vec<Vector3<f64>>> {
    let n = 48;
    let ring = |f: &dyn Fn(f64) -> Vector3<f64>| -> Vec<Vector3<f64>> {
        (0..=n).map(|i| s.center_m + f(i as f64 / n as f64 * std::f64::consts::TAU) * s.radius_m).collect()
    };
    let lat = 0.5_f64;
    vec![
        ring(&|t| Vector3::new(t.cos(), t.sin(), 0.0)),
        ring(&|t| Vector3::new(t.cos(), 0.0, t.sin())),
        ring(&|t| Vector3::new(0.0, t.cos(), t.sin())),
        ring(&|t| Vector3::new(lat.cos() * t.cos(), lat.cos() * t.sin(), lat.sin())),
        ring(&|t| Vector3::new(lat.cos() * t.cos(), lat.cos() * t.sin(), -lat.sin())),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_figure_draws_every_line_and_legend() {
        let panels = vec![
            Panel {
                title: "x".into(),
                y_label: "x (m)".into(),
                lines: vec![
                    Line::new("planned", vec![(0.0, 0.1), (1.0, 0.2), (2.0, 0.15)], 0),
                    Line::new("actual", vec![(0.0, 0.1), (1.0, 0.18), (2.0, 0.16)], 1).dashed(),
                ],
                hlines: vec![(0.12, "bound".into())],
            },
            Panel { title: "e".into(), y_label: "error (cm)".into(), lines: vec![Line::new("|e|", vec![(0.0, 1.0), (2.0, 0.0)], 2)], hlines: vec![] },
        ];
        let svg = line_figure("Tracking", "t (s)", &panels, 800).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..100]);
        assert!(svg.trim_end().ends_with("</svg>"));
        for text in ["Tracking", "planned", "actual", "bound", "|e|", "t (s)", "error (cm)"] {
            assert!(svg.contains(text), "missing {text}");
        }
        // Solid lines are one polyline each; the dashed ones are many short segments.
        assert!(svg.matches("<polyline").count() >= 2, "{svg}");
    }

    #[test]
    fn path_figure_has_the_obstacles_and_paths() {
        let path = PathLine {
            label: "modified".into(),
            points: vec![Vector3::new(0.2, 0.1, 0.0), Vector3::new(0.15, 0.0, -0.05), Vector3::new(0.1, -0.2, -0.14)],
            color: 0,
        };
        let obstacles = [Sphere { center_m: Vector3::new(0.168, 0.017, 0.04), radius_m: 0.03 }];
        let svg = path_figure("Fig. 10", &[path.clone()], &obstacles, path.points[0], path.points[2]).unwrap();
        for text in ["Fig. 10", "modified", "3-D view", "x-y projection", "x-z projection", "y-z projection", "goal"] {
            assert!(svg.contains(text), "missing {text}");
        }
        // One disc per projection per obstacle.
        assert_eq!(svg.matches(r##"<polygon opacity="0.15" fill="#000000""##).count(), 3, "{svg}");
    }

    #[test]
    fn empty_or_non_finite_data_still_draws() {
        let panels = vec![Panel { title: "p".into(), y_label: "y".into(), lines: vec![Line::new("nan", vec![(0.0, f64::NAN)], 0)], hlines: vec![] }];
        assert!(line_figure("t", "x", &panels, 600).is_ok());
        assert!(line_figure("t", "x", &[], 600).is_ok());
    }
}
