//! Line charts as PNG and SVG with plotters, fonts embedded (no system library or installed
//! font needed).

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};

/// One line (or set of markers) on a chart.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// Dashed line instead of solid.
    pub dashed: bool,
    /// Markers instead of a line.
    pub markers: bool,
}

impl Series {
    /// A solid line.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Series {
            name: name.into(),
            points,
            color,
            dashed: false,
            markers: false,
        }
    }
    /// A dashed line.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
    /// Markers only.
    pub fn markers(mut self) -> Self {
        self.markers = true;
        self
    }
}

/// The minimum and the maximum of each run of `per` consecutive points of a long series, in
/// time order: a line through them draws what a line through every point would at the
/// figure's resolution (every peak kept, unlike taking every `per`-th point), with two
/// points per run.
#[derive(Debug, Clone)]
pub struct Envelope {
    per: usize,
    /// Runs by time instead of by count: the width of a run and the current run's number.
    width: Option<(f64, f64)>,
    count: usize,
    lo: (f64, f64),
    hi: (f64, f64),
    points: Vec<(f64, f64)>,
}

impl Envelope {
    /// Runs of `per` points (at least 1).
    pub fn new(per: usize) -> Self {
        Envelope {
            per: per.max(1),
            width: None,
            count: 0,
            lo: (0.0, f64::INFINITY),
            hi: (0.0, f64::NEG_INFINITY),
            points: Vec::new(),
        }
    }

    /// Runs of equal duration, `runs` of them over `[0, t_end]`: at most two points per run
    /// however many are pushed (a run with its events, where rows come at every event, stays
    /// bounded).
    pub fn over(t_end: f64, runs: usize) -> Self {
        let mut e = Envelope::new(usize::MAX);
        let w = t_end / runs.max(1) as f64;
        e.width = (w.is_finite() && w > 0.0).then_some((w, f64::NAN));
        e
    }

    /// Add the point `(t, v)` (in increasing `t`).
    pub fn push(&mut self, t: f64, v: f64) {
        if let Some((w, run)) = self.width {
            let now = (t / w).floor();
            if now != run {
                self.flush();
                self.width = Some((w, now));
            }
        }
        if v < self.lo.1 {
            self.lo = (t, v);
        }
        if v > self.hi.1 {
            self.hi = (t, v);
        }
        self.count += 1;
        if self.count == self.per {
            self.flush();
        }
    }

    fn flush(&mut self) {
        if self.count == 0 {
            return;
        }
        let (a, b) = if self.lo.0 <= self.hi.0 {
            (self.lo, self.hi)
        } else {
            (self.hi, self.lo)
        };
        self.points.push(a);
        if b != a {
            self.points.push(b);
        }
        self.count = 0;
        self.lo = (0.0, f64::INFINITY);
        self.hi = (0.0, f64::NEG_INFINITY);
    }

    /// The points.
    pub fn finish(mut self) -> Vec<(f64, f64)> {
        self.flush();
        self.points
    }
}

/// A chart: axes, series, optional shaded x-intervals.
#[derive(Debug, Clone, Default)]
pub struct Chart {
    /// Title (top).
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// The series, drawn in order.
    pub series: Vec<Series>,
    /// Shaded x-intervals (e.g. damper rebound) and their legend entry.
    pub bands: Vec<(f64, f64)>,
    /// Legend entry of the bands.
    pub band_label: String,
    /// Logarithmic x and y axes (a spectrum); points with a coordinate <= 0 are left out.
    pub log_log: bool,
}

/// A column name as a reader says it: `front_damper.travel` is "front damper travel",
/// `road.rear` "road under rear", `body.front.acc.wk` "body front acceleration, weighted wk",
/// `body.z` "body displacement"; a name of no known form is kept, underscores as spaces.
pub fn readable(name: &str) -> String {
    let words = |s: &str| s.replace(['_', '.'], " ");
    if let Some(track) = name.strip_prefix("road.") {
        return format!("road under {}", words(track));
    }
    if let Some((point, w)) = name.rsplit_once(".acc.") {
        return format!("{} acceleration, weighted {w}", words(point));
    }
    let suffixes = [
        (".acc", "acceleration"),
        (".force", "force"),
        (".travel", "travel"),
        (".velocity", "extension rate"),
        (".vz", "vertical velocity"),
        (".z", "displacement"),
        (".pitch_rate", "pitch rate"),
        (".roll_rate", "roll rate"),
    ];
    for (suffix, what) in suffixes {
        if let Some(who) = name.strip_suffix(suffix) {
            return format!("{} {what}", words(who));
        }
    }
    words(name)
}

/// A legend entry: [`readable`] name and unit, `front damper travel [m]`.
pub fn legend(name: &str, unit: &str) -> String {
    format!("{} [{unit}]", readable(name))
}

/// Colours used across the figures.
pub mod colors {
    use plotters::style::RGBColor;
    /// Non-linear (asymmetric damper) results.
    pub const NONLINEAR: RGBColor = RGBColor(200, 30, 30);
    /// Linearised model.
    pub const LINEAR: RGBColor = RGBColor(30, 70, 200);
    /// Estimates and fits.
    pub const ESTIMATE: RGBColor = RGBColor(20, 140, 60);
    /// A fourth series.
    pub const OTHER: RGBColor = RGBColor(120, 60, 160);
    /// Rebound shading.
    pub const BAND: RGBColor = RGBColor(255, 228, 196);
    /// Marked points (unstable orbits).
    pub const MARK: RGBColor = RGBColor(0, 0, 0);
    /// The colours of a figure's lines, taken in turn.
    pub const CYCLE: [RGBColor; 4] = [LINEAR, NONLINEAR, ESTIMATE, OTHER];
}

fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font shipped by the dejavu crate.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

fn ranges(chart: &Chart) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for s in &chart.series {
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if !x0.is_finite() {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let pad = 0.06 * (y1 - y0).max(1e-12 * y0.abs().max(1.0));
    if y1 - y0 < 1e-12 {
        (y0, y1) = (y0 - 1.0, y1 + 1.0);
    }
    // Extra headroom at the top keeps the legend (upper right) off the curves.
    let entries = chart.series.iter().filter(|s| !s.name.is_empty()).count();
    let legend = 0.07 * (y1 - y0) * (entries + usize::from(!chart.bands.is_empty())) as f64;
    ((x0, x1), (y0 - pad, y1 + pad + legend))
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    chart: &Chart,
) -> std::result::Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(&chart.title, ("sans-serif", 20))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(78);
    if chart.log_log {
        let points = || chart.series.iter().flat_map(|s| s.points.iter());
        let (x0, x1) = positive_range(points().map(|p| p.0));
        let (y0, y1) = positive_range(points().map(|p| p.1));
        let entries = chart.series.iter().filter(|s| !s.name.is_empty()).count();
        // headroom for the legend, in decades
        let y1 = y1 * (y1 / y0).powf(0.08 * entries as f64);
        let ctx = builder
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| e.to_string())?;
        fill(ctx, chart, (y0, y1), true)?;
    } else {
        let ((x0, x1), (y0, y1)) = ranges(chart);
        let ctx = builder
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        fill(ctx, chart, (y0, y1), false)?;
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// Draw the mesh, bands, series and legend of `chart` into `ctx`.
fn fill<'a, DB, X, Y>(
    mut ctx: ChartContext<'a, DB, Cartesian2d<X, Y>>,
    chart: &Chart,
    (y0, y1): (f64, f64),
    log: bool,
) -> std::result::Result<(), String>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let keep =
        |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite() && (!log || (p.0 > 0.0 && p.1 > 0.0));
    ctx.configure_mesh()
        .x_desc(&chart.x_label)
        .y_desc(&chart.y_label)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    if !chart.bands.is_empty() {
        let band = colors::BAND.filled();
        ctx.draw_series(
            chart
                .bands
                .iter()
                .map(|&(a, b)| Rectangle::new([(a, y0), (b, y1)], band)),
        )
        .map_err(|e| e.to_string())?
        .label(&chart.band_label)
        .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], colors::BAND.filled()));
    }
    for s in &chart.series {
        let color = s.color;
        let style = color.stroke_width(2);
        let pts = s.points.iter().copied().filter(keep);
        let anno = if s.markers || s.points.len() == 1 {
            ctx.draw_series(pts.map(|p| Circle::new(p, 3, color.filled())))
                .map_err(|e| e.to_string())?
        } else if s.dashed {
            ctx.draw_series(DashedLineSeries::new(pts, 8, 5, style))
                .map_err(|e| e.to_string())?
        } else {
            ctx.draw_series(LineSeries::new(pts, style))
                .map_err(|e| e.to_string())?
        };
        if !s.name.is_empty() {
            anno.label(&s.name).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        }
    }
    ctx.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// Render `chart` to `<stem>.png` and `<stem>.svg` (1000 x 640). Returns both paths.
pub fn render(chart: &Chart, stem: &Path) -> Result<[PathBuf; 2]> {
    register_fonts();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    draw(
        BitMapBackend::new(&png, (1000, 640)).into_drawing_area(),
        chart,
    )
    .map_err(|why| Error::Plot {
        path: png.clone(),
        why,
    })?;
    draw(
        SVGBackend::new(&svg, (1000, 640)).into_drawing_area(),
        chart,
    )
    .map_err(|why| Error::Plot {
        path: svg.clone(),
        why,
    })?;
    Ok([png, svg])
}

/// One output's frequency response: magnitude on log-log axes above the phase on a log
/// frequency axis.
#[derive(Debug, Clone, Default)]
pub struct Bode {
    /// Title (top).
    pub title: String,
    /// A smaller second line under the title (what ran).
    pub subtitle: String,
    /// Magnitude axis label with unit.
    pub mag_label: String,
    /// (frequency \[Hz\], magnitude) points; non-positive magnitudes are left out.
    pub magnitude: Vec<(f64, f64)>,
    /// (frequency \[Hz\], phase \[deg\]) points.
    pub phase: Vec<(f64, f64)>,
}

/// A tick label with at most three significant digits (`0.25`, `120`, `3e-5`).
fn tick(v: &f64) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() {
        return format!("{v}");
    }
    // A tick meant to be zero, off by rounding in the axis' arithmetic (6.9e-18 on an axis
    // of centimetres): no figure here has data on the scale of 1e-15.
    if a < 1e-15 {
        return "0".into();
    }
    if !(1e-3..1e5).contains(&a) {
        let text = format!("{v:.2e}");
        let (m, e) = text.split_once('e').unwrap_or((&text, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        return format!("{m}e{e}");
    }
    let digits = (2 - a.log10().floor() as i32).max(0) as usize;
    let text = format!("{v:.digits$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

fn positive_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (1e-3, 1.0);
    }
    if hi <= lo * 1.0001 {
        (lo / 2.0, hi * 2.0)
    } else {
        // a little room either side, in decades
        (lo / (hi / lo).powf(0.04), hi * (hi / lo).powf(0.04))
    }
}

fn draw_bode<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    b: &Bode,
) -> std::result::Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let root = root.titled(&b.title, ("sans-serif", 22)).map_err(e)?;
    let root = root.titled(&b.subtitle, ("sans-serif", 15)).map_err(e)?;
    let (top, bottom) = root.split_vertically((58).percent());
    let freqs = || {
        b.magnitude
            .iter()
            .chain(&b.phase)
            .map(|p| p.0)
            .filter(|f| f.is_finite() && *f > 0.0)
    };
    let (f0, f1) = (
        freqs().fold(f64::INFINITY, f64::min),
        freqs().fold(f64::NEG_INFINITY, f64::max),
    );
    let (f0, f1) = if f0.is_finite() && f1 > f0 {
        (f0, f1)
    } else {
        positive_range(freqs())
    };
    let (m0, m1) = positive_range(b.magnitude.iter().map(|p| p.1));
    let mut mag = ChartBuilder::on(&top)
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(86)
        .build_cartesian_2d((f0..f1).log_scale(), (m0..m1).log_scale())
        .map_err(e)?;
    mag.configure_mesh()
        .x_desc("frequency [Hz]")
        .y_desc(&b.mag_label)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    mag.draw_series(LineSeries::new(
        b.magnitude
            .iter()
            .copied()
            .filter(|p| p.0 > 0.0 && p.1 > 0.0 && p.1.is_finite()),
        colors::LINEAR.stroke_width(2),
    ))
    .map_err(e)?;
    let mut ph = ChartBuilder::on(&bottom)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(86)
        .build_cartesian_2d((f0..f1).log_scale(), -180.0..180.0)
        .map_err(e)?;
    ph.configure_mesh()
        .x_desc("frequency [Hz]")
        .y_desc("phase [deg]")
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .y_labels(9)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    // A wrapped phase is drawn without the vertical jump at +-180 deg.
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut runs = Vec::new();
    for &(f, p) in b.phase.iter().filter(|p| p.0 > 0.0 && p.1.is_finite()) {
        if let Some(&(_, q)) = run.last()
            && (p - q).abs() > 180.0
        {
            runs.push(std::mem::take(&mut run));
        }
        run.push((f, p));
    }
    runs.push(run);
    for r in runs {
        ph.draw_series(LineSeries::new(r, colors::NONLINEAR.stroke_width(2)))
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Render `bode` to `<stem>.png` and `<stem>.svg` (1000 x 760). Returns both paths.
pub fn render_bode(bode: &Bode, stem: &Path) -> Result<[PathBuf; 2]> {
    register_fonts();
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    draw_bode(
        BitMapBackend::new(&png, (1000, 760)).into_drawing_area(),
        bode,
    )
    .map_err(|why| Error::Plot {
        path: png.clone(),
        why,
    })?;
    draw_bode(SVGBackend::new(&svg, (1000, 760)).into_drawing_area(), bode).map_err(|why| {
        Error::Plot {
            path: svg.clone(),
            why,
        }
    })?;
    Ok([png, svg])
}

#[cfg(test)]
mod tests {
    #[test]
    fn names_read_as_words() {
        for (name, said) in [
            ("front_damper.travel", "front damper travel"),
            ("front_damper.velocity", "front damper extension rate"),
            ("tyre.force", "tyre force"),
            ("road.rear_left", "road under rear left"),
            ("body.front.acc.wk", "body front acceleration, weighted wk"),
            ("body.acc", "body acceleration"),
            ("body.z", "body displacement"),
            ("body.pitch", "body pitch"),
            ("wheel.vz", "wheel vertical velocity"),
            ("t", "t"),
        ] {
            assert_eq!(super::readable(name), said);
        }
        assert_eq!(super::legend("tyre.force", "N"), "tyre force [N]");
    }

    use super::Envelope;

    /// A run by time holds at most two points however many come in it, and keeps every
    /// run's extremes.
    #[test]
    fn an_envelope_by_time_is_bounded_and_keeps_the_peaks() {
        let mut e = Envelope::over(10.0, 100);
        let n = 1_000_000;
        let mut top = f64::NEG_INFINITY;
        for i in 0..n {
            let t = 10.0 * i as f64 / n as f64;
            let v = (37.0 * t).sin() + if i == 123_457 { 5.0 } else { 0.0 };
            top = top.max(v);
            e.push(t, v);
        }
        let pts = e.finish();
        assert!(pts.len() <= 2 * 101, "{}", pts.len());
        assert_eq!(
            pts.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max),
            top
        );
        assert!(pts.windows(2).all(|w| w[0].0 <= w[1].0), "in time order");
    }
}
