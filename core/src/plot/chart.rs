//! A minimal SVG line chart: axes with ticks, several series, a legend.

use std::fmt::Write as _;

/// One line of a chart.
#[derive(Clone, Debug)]
pub struct Series {
    pub label: String,
    pub color: String,
    pub points: Vec<(f64, f64)>,
}

impl Series {
    pub fn new(label: &str, color: &str, xs: &[f64], ys: &[f64]) -> Series {
        Series {
            label: label.to_string(),
            color: color.to_string(),
            points: xs
                .iter()
                .copied()
                .zip(ys.iter().copied())
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect(),
        }
    }
}

/// A line chart.
#[derive(Clone, Debug)]
pub struct Chart {
    title: String,
    x_label: String,
    y_label: String,
    series: Vec<Series>,
    hlines: Vec<(f64, String)>,
    y_range: Option<(f64, f64)>,
}

pub(crate) fn header(w: f64, h: f64, title: &str) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{:.1}\" y=\"22\" font-size=\"15\" text-anchor=\"middle\">{}</text>\n",
        w / 2.0,
        escape(title)
    )
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// A "nice" tick step (1, 2 or 5 times a power of ten) for about `target` ticks over `span`.
fn tick_step(span: f64, target: f64) -> f64 {
    let raw = (span / target).max(f64::MIN_POSITIVE);
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    mag * if norm < 1.5 {
        1.0
    } else if norm < 3.5 {
        2.0
    } else if norm < 7.5 {
        5.0
    } else {
        10.0
    }
}

impl Chart {
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Chart {
        Chart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            hlines: Vec::new(),
            y_range: None,
        }
    }

    pub fn add(&mut self, series: Series) {
        self.series.push(series);
    }

    /// A horizontal reference line at `y`.
    pub fn hline(&mut self, y: f64, color: &str) {
        self.hlines.push((y, color.into()));
    }

    /// Fixes the y range (values outside are clipped), e.g. to zoom on the region near 0.
    pub fn y_range(&mut self, lo: f64, hi: f64) {
        self.y_range = Some((lo, hi));
    }

    /// The chart as an SVG document.
    pub fn render(&self) -> String {
        let (w, h) = (720.0, 420.0);
        let area = PlotArea::new(w, h, self.data_range());
        let (left, top, pw, ph) = (area.left, area.top, area.pw, area.ph);
        let mut svg = header(w, h, &self.title);
        let _ = writeln!(
            svg,
            "<rect x=\"{left}\" y=\"{top}\" width=\"{pw}\" height=\"{ph}\" fill=\"none\" stroke=\"#444\"/>"
        );
        let _ = writeln!(
            svg,
            "<clipPath id=\"plot\"><rect x=\"{left}\" y=\"{top}\" width=\"{pw}\" height=\"{ph}\"/></clipPath>"
        );
        area.ticks(&mut svg);
        for (y, color) in &self.hlines {
            let _ = writeln!(svg, "<line x1=\"{left}\" y1=\"{0:.2}\" x2=\"{1}\" y2=\"{0:.2}\" stroke=\"{color}\" stroke-dasharray=\"4 3\"/>", area.sy(*y), left + pw);
        }
        self.lines_and_legend(&mut svg, &area);
        let _ = writeln!(
            svg,
            "<text x=\"{:.1}\" y=\"{}\" font-size=\"13\" text-anchor=\"middle\">{}</text>",
            left + pw / 2.0,
            h - 12.0,
            escape(&self.x_label)
        );
        let _ = writeln!(
            svg,
            "<text x=\"18\" y=\"{0:.1}\" font-size=\"13\" text-anchor=\"middle\" transform=\"rotate(-90 18 {0:.1})\">{1}</text>",
            top + ph / 2.0,
            escape(&self.y_label)
        );
        svg += "</svg>\n";
        svg
    }

    /// The data's range `(x0, x1, y0, y1)` with the reference lines, never empty (a unit range
    /// where there is no data or no spread), y padded by 5 % unless fixed by [`Chart::y_range`].
    fn data_range(&self) -> (f64, f64, f64, f64) {
        let all = self.series.iter().flat_map(|s| s.points.iter());
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for (x, y) in all {
            x0 = x0.min(*x);
            x1 = x1.max(*x);
            y0 = y0.min(*y);
            y1 = y1.max(*y);
        }
        for (y, _) in &self.hlines {
            y0 = y0.min(*y);
            y1 = y1.max(*y);
        }
        if !x0.is_finite() {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        if x1 - x0 <= 0.0 {
            x1 = x0 + 1.0;
        }
        if y1 - y0 <= 0.0 {
            y1 = y0 + 1.0;
        }
        let pad = 0.05 * (y1 - y0);
        let (y0, y1) = self.y_range.unwrap_or((y0 - pad, y1 + pad));
        (x0, x1, y0, y1)
    }

    /// Each series' line (clipped to the plot) and its legend entry.
    fn lines_and_legend(&self, svg: &mut String, area: &PlotArea) {
        let (left, top, pw) = (area.left, area.top, area.pw);
        for (k, s) in self.series.iter().enumerate() {
            let pts: Vec<String> =
                s.points.iter().map(|(x, y)| format!("{:.2},{:.2}", area.sx(*x), area.sy(*y))).collect();
            let _ = writeln!(
                svg,
                "<polyline clip-path=\"url(#plot)\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\" points=\"{}\"/>",
                s.color,
                pts.join(" ")
            );
            let ly = top + 10.0 + 18.0 * k as f64;
            let _ = writeln!(
                svg,
                "<line x1=\"{0}\" y1=\"{1:.1}\" x2=\"{2}\" y2=\"{1:.1}\" stroke=\"{3}\" stroke-width=\"3\"/><text x=\"{4}\" y=\"{5:.1}\" font-size=\"12\">{6}</text>",
                left + pw + 10.0, ly, left + pw + 30.0, s.color, left + pw + 35.0, ly + 4.0, escape(&s.label)
            );
        }
    }
}

/// The plot's rectangle in the document and the data range it shows.
struct PlotArea {
    left: f64,
    top: f64,
    /// Width and height of the plot (px).
    pw: f64,
    ph: f64,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl PlotArea {
    /// The plot in a `w` x `h` document (margins for the ticks, the labels and the legend).
    fn new(w: f64, h: f64, (x0, x1, y0, y1): (f64, f64, f64, f64)) -> Self {
        let (left, right, top, bottom) = (80.0, 150.0, 40.0, 55.0);
        PlotArea { left, top, pw: w - left - right, ph: h - top - bottom, x0, x1, y0, y1 }
    }

    fn sx(&self, x: f64) -> f64 {
        self.left + (x - self.x0) / (self.x1 - self.x0) * self.pw
    }

    fn sy(&self, y: f64) -> f64 {
        self.top + self.ph - (y - self.y0) / (self.y1 - self.y0) * self.ph
    }

    /// The grid lines and tick labels of both axes.
    fn ticks(&self, svg: &mut String) {
        let (left, top, pw, ph) = (self.left, self.top, self.pw, self.ph);
        let xs = tick_step(self.x1 - self.x0, 8.0);
        let mut t = (self.x0 / xs).ceil() * xs;
        while t <= self.x1 + 1e-12 {
            let _ = writeln!(
                svg,
                "<line x1=\"{0:.2}\" y1=\"{1}\" x2=\"{0:.2}\" y2=\"{2}\" stroke=\"#ddd\"/><text x=\"{0:.2}\" y=\"{3}\" font-size=\"11\" text-anchor=\"middle\">{4}</text>",
                self.sx(t), top, top + ph, top + ph + 16.0, format_tick(t, xs)
            );
            t += xs;
        }
        let ys = tick_step(self.y1 - self.y0, 6.0);
        let mut t = (self.y0 / ys).ceil() * ys;
        while t <= self.y1 + 1e-12 {
            let _ = writeln!(
                svg,
                "<line x1=\"{0}\" y1=\"{1:.2}\" x2=\"{2}\" y2=\"{1:.2}\" stroke=\"#ddd\"/><text x=\"{3}\" y=\"{4:.2}\" font-size=\"11\" text-anchor=\"end\">{5}</text>",
                left, self.sy(t), left + pw, left - 6.0, self.sy(t) + 4.0, format_tick(t, ys)
            );
            t += ys;
        }
    }
}

fn format_tick(v: f64, step: f64) -> String {
    let decimals = if step >= 1.0 { 0 } else { (-step.log10().floor()) as usize };
    let v = if v.abs() < step * 1e-9 { 0.0 } else { v };
    format!("{v:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_series_ticks_and_legend() {
        let mut c = Chart::new("t <1>", "x", "y");
        c.add(Series::new("a", "#000", &[0.0, 1.0, 2.0], &[0.0, 0.5, 0.25]));
        c.add(Series::new("b&c", "#f00", &[0.0, 2.0], &[1.0, f64::NAN]));
        let svg = c.render();
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        assert!(svg.contains("t &lt;1&gt;") && svg.contains("b&amp;c"));
        assert_eq!(svg.matches("<polyline").count(), 2);
        assert!(!svg.contains("NaN"));
    }

    #[test]
    fn ticks_are_nice() {
        assert_eq!(tick_step(10.0, 5.0), 2.0);
        assert_eq!(tick_step(0.3, 6.0), 0.05);
        assert_eq!(format_tick(0.15000000001, 0.05), "0.15");
    }
}
