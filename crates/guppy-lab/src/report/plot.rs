//! A small SVG line-plot writer for the report: axes with "nice" ticks, grid, title, legend,
//! polylines downsampled to the pixel grid (min and max per column, so spikes survive), shaded
//! bands, horizontal reference lines and point markers.
//!
//! Colours and line styles come from CSS classes (`s0`..`s2`, `ref`, `band`, `mark`) that the
//! page defines once, which keeps each plot small. Output is deterministic: the same data give
//! the same bytes.

use std::fmt::Write;

use super::escape;

/// How a series is drawn (a CSS class of the page).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// Solid blue: the measured or true quantity.
    Actual,
    /// Dashed orange: the target, command or desired quantity.
    Target,
    /// Solid green: a second measured quantity (applied thrust).
    Second,
}

impl Style {
    fn class(self) -> &'static str {
        match self {
            Self::Actual => "s0",
            Self::Target => "s1",
            Self::Second => "s2",
        }
    }
}

/// One line of a plot.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Points in drawing order (x ascending for time series). Non-finite points break the line.
    pub points: Vec<(f64, f64)>,
    /// Line style.
    pub style: Style,
    /// Break the line where consecutive y differ by more than this (angles that wrap).
    pub break_above: Option<f64>,
    /// Leave the points as they are (a path in the plane), not downsampled per pixel column.
    pub keep_points: bool,
}

impl Series {
    /// A time series drawn in `style`.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        Self {
            label: label.into(),
            points,
            style,
            break_above: None,
            keep_points: false,
        }
    }
}

/// A line plot.
#[derive(Clone, Debug)]
pub struct Plot {
    /// Title (top left).
    pub title: String,
    /// Label of the x axis, with its unit.
    pub x_label: String,
    /// Label of the y axis, with its unit.
    pub y_label: String,
    /// Size in px.
    pub width: f64,
    /// Size in px.
    pub height: f64,
    /// The lines.
    pub series: Vec<Series>,
    /// Horizontal reference lines, shown in the legend as `ref_label`; included in the y range.
    pub ref_lines: Vec<f64>,
    /// Legend text of the reference lines.
    pub ref_label: String,
    /// Shaded x intervals (saturation), shown in the legend as `band_label`.
    pub bands: Vec<(f64, f64)>,
    /// Legend text of the bands.
    pub band_label: String,
    /// Point markers (waypoints), shown in the legend as `marker_label`.
    pub markers: Vec<(f64, f64)>,
    /// Legend text of the markers.
    pub marker_label: String,
    /// The x range, if fixed (a time axis); otherwise from the data.
    pub x_range: Option<(f64, f64)>,
    /// The y range, if fixed (plots that share a scale); otherwise from the data.
    pub y_range: Option<(f64, f64)>,
    /// The smallest y span shown, so round-off noise is not blown up to fill the plot.
    pub min_span: f64,
    /// The same scale on both axes (a path in the plane).
    pub equal_aspect: bool,
    /// Draw the y axis ticks and labels (false for a 0/1 strip).
    pub y_ticks: bool,
}

const MARGIN_LEFT: f64 = 62.0;
const MARGIN_RIGHT: f64 = 14.0;
const MARGIN_TOP: f64 = 40.0;
const MARGIN_BOTTOM: f64 = 36.0;
/// Pixel columns per downsampling bucket: each bucket keeps its minimum and maximum.
const BUCKET_PX: f64 = 2.0;

impl Plot {
    /// An empty time plot `width` x `height` px.
    pub fn new(
        title: impl Into<String>,
        y_label: impl Into<String>,
        width: f64,
        height: f64,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: "t (s)".to_owned(),
            y_label: y_label.into(),
            width,
            height,
            series: Vec::new(),
            ref_lines: Vec::new(),
            ref_label: String::new(),
            bands: Vec::new(),
            band_label: String::new(),
            markers: Vec::new(),
            marker_label: String::new(),
            x_range: None,
            y_range: None,
            min_span: 0.0,
            equal_aspect: false,
            y_ticks: true,
        }
    }

    fn inner(&self) -> (f64, f64, f64, f64) {
        let left = MARGIN_LEFT;
        let top = MARGIN_TOP;
        let right = self.width - MARGIN_RIGHT;
        let bottom = self.height - MARGIN_BOTTOM;
        (left, top, right.max(left + 1.0), bottom.max(top + 1.0))
    }

    /// The data bounds over series, reference lines and markers: (x min, x max, y min, y max).
    fn data_bounds(&self) -> Option<(f64, f64, f64, f64)> {
        let mut bounds = None;
        for series in &self.series {
            for &(x, y) in &series.points {
                extend(&mut bounds, x, y);
            }
        }
        for &(x, y) in &self.markers {
            extend(&mut bounds, x, y);
        }
        if let Some(x) = bounds.map(|b| b.0).or(self.x_range.map(|r| r.0)) {
            for &y in &self.ref_lines {
                extend(&mut bounds, x, y);
            }
        }
        bounds
    }

    /// The axis ranges: x (lo, hi) and y (lo, hi), finite with a finite span whatever the
    /// data (values near +-1e308 would overflow a span, and then the ticks).
    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let (x, y) = self.raw_ranges();
        (finite_range(x), finite_range(y))
    }

    fn raw_ranges(&self) -> ((f64, f64), (f64, f64)) {
        let (x0, x1, y0, y1) = self.data_bounds().unwrap_or((0.0, 1.0, -1.0, 1.0));
        let (left, top, right, bottom) = self.inner();
        let (w, h) = (right - left, bottom - top);
        if self.equal_aspect {
            let span = (x1 - x0).max(y1 - y0).max(self.min_span).max(1e-9) * 1.08;
            let per_px = (span / w).max(span / h);
            let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
            return (
                (cx - per_px * w / 2.0, cx + per_px * w / 2.0),
                (cy - per_px * h / 2.0, cy + per_px * h / 2.0),
            );
        }
        let x = match self.x_range {
            Some(range) if range.1 > range.0 => range,
            _ if x1 > x0 => (x0, x1),
            _ => (x0 - 0.5, x0 + 0.5),
        };
        let y = match self.y_range {
            Some(range) if range.1 > range.0 => range,
            _ => y_range(y0, y1, self.min_span),
        };
        (x, y)
    }

    /// The plot as an `<svg>` element.
    pub fn to_svg(&self) -> String {
        let (left, top, right, bottom) = self.inner();
        let ((xa, xb), (ya, yb)) = self.ranges();
        let area = Area {
            left,
            top,
            right,
            bottom,
            x: (xa, xb),
            y: (ya, yb),
        };
        let mut svg = String::new();
        let _ = write!(
            svg,
            r#"<svg xmlns="http://www.w3.org/2000/svg" class="plot" width="{w}" height="{h}" viewBox="0 0 {w} {h}" role="img"><title>{title}</title>"#,
            w = self.width,
            h = self.height,
            title = escape(&self.title),
        );
        // Bands below everything, merged at the pixel grid.
        for (a, b) in merge_bands(&self.bands, |x| area.px(x), left, right) {
            let _ = write!(
                svg,
                r#"<rect class="band" x="{:.1}" y="{top:.1}" width="{:.1}" height="{:.1}"/>"#,
                a,
                (b - a).max(1.0),
                bottom - top
            );
        }
        self.svg_grid(&mut svg, &area);
        self.svg_ref_lines(&mut svg, &area);
        self.svg_lines(&mut svg, &area);
        self.svg_markers(&mut svg, &area);
        self.svg_labels(&mut svg, &area);
        self.legend(&mut svg, left, 31.0);
        svg.push_str("</svg>");
        svg
    }

    /// Grid lines and tick labels on both axes (the y ones unless `y_ticks` is off).
    fn svg_grid(&self, svg: &mut String, area: &Area) {
        let (left, top, right, bottom) = (area.left, area.top, area.right, area.bottom);
        let ((xa, xb), (ya, yb)) = (area.x, area.y);
        let mut x_step = tick_step(xa, xb, ((right - left) / 70.0).max(2.0));
        let mut y_step = tick_step(ya, yb, ((bottom - top) / 34.0).max(2.0));
        if self.equal_aspect {
            x_step = x_step.max(y_step);
            y_step = x_step;
        }
        for x in ticks(xa, xb, x_step) {
            let sx = area.px(x);
            let _ = write!(
                svg,
                r#"<line class="grid" x1="{sx:.1}" y1="{top:.1}" x2="{sx:.1}" y2="{bottom:.1}"/><text x="{sx:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
                bottom + 14.0,
                tick_label(x, x_step)
            );
        }
        if self.y_ticks {
            for y in ticks(ya, yb, y_step) {
                let sy = area.py(y);
                let _ = write!(
                    svg,
                    r#"<line class="grid" x1="{left:.1}" y1="{sy:.1}" x2="{right:.1}" y2="{sy:.1}"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"#,
                    left - 5.0,
                    sy + 4.0,
                    tick_label(y, y_step)
                );
            }
        }
    }

    /// The reference lines that fall inside the y range.
    fn svg_ref_lines(&self, svg: &mut String, area: &Area) {
        let (left, right) = (area.left, area.right);
        for &y in &self.ref_lines {
            if y >= area.y.0 && y <= area.y.1 {
                let sy = area.py(y);
                let _ = write!(
                    svg,
                    r#"<line class="ref" x1="{left:.1}" y1="{sy:.1}" x2="{right:.1}" y2="{sy:.1}"/>"#
                );
            }
        }
    }

    /// Each series as polylines, broken at its gaps and thinned at the pixel grid.
    fn svg_lines(&self, svg: &mut String, area: &Area) {
        for series in &self.series {
            for segment in segments(&series.points, series.break_above) {
                let pixels: Vec<(f64, f64)> = segment
                    .iter()
                    .map(|&(x, y)| (area.px(x), area.py(y)))
                    .collect();
                let pixels = if series.keep_points {
                    thin_path(&pixels)
                } else {
                    downsample(&pixels)
                };
                if pixels.is_empty() {
                    continue;
                }
                let _ = write!(
                    svg,
                    r#"<polyline class="{}" points=""#,
                    series.style.class()
                );
                for (i, (x, y)) in pixels.iter().enumerate() {
                    if i > 0 {
                        svg.push(' ');
                    }
                    let _ = write!(svg, "{x:.1},{y:.1}");
                }
                svg.push_str(r#""/>"#);
            }
        }
    }

    /// The finite markers as circles.
    fn svg_markers(&self, svg: &mut String, area: &Area) {
        for &(x, y) in &self.markers {
            if x.is_finite() && y.is_finite() {
                let _ = write!(
                    svg,
                    r#"<circle class="mark" cx="{:.1}" cy="{:.1}" r="3"/>"#,
                    area.px(x),
                    area.py(y)
                );
            }
        }
    }

    /// The frame, the axis labels and the title.
    fn svg_labels(&self, svg: &mut String, area: &Area) {
        let (left, top, right, bottom) = (area.left, area.top, area.right, area.bottom);
        let _ = write!(
            svg,
            r#"<rect class="frame" x="{left:.1}" y="{top:.1}" width="{:.1}" height="{:.1}"/>"#,
            right - left,
            bottom - top
        );
        let _ = write!(
            svg,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            (left + right) / 2.0,
            self.height - 6.0,
            escape(&self.x_label)
        );
        let mid = (top + bottom) / 2.0;
        let _ = write!(
            svg,
            r#"<text x="14" y="{mid:.1}" text-anchor="middle" transform="rotate(-90 14 {mid:.1})">{}</text>"#,
            escape(&self.y_label)
        );
        let _ = write!(
            svg,
            r#"<text class="title" x="{left:.1}" y="15">{}</text>"#,
            escape(&self.title)
        );
    }

    fn legend(&self, svg: &mut String, left: f64, y: f64) {
        let mut entries: Vec<(Swatch, &str)> = self
            .series
            .iter()
            .map(|s| (Swatch::Line(s.style.class()), s.label.as_str()))
            .collect();
        if !self.ref_lines.is_empty() {
            entries.push((Swatch::Line("ref"), &self.ref_label));
        }
        if !self.band_label.is_empty() {
            entries.push((Swatch::Rect, &self.band_label));
        }
        if !self.markers.is_empty() {
            entries.push((Swatch::Circle, &self.marker_label));
        }
        let mut x = left;
        for (swatch, label) in entries {
            if label.is_empty() {
                continue;
            }
            let _ = match swatch {
                Swatch::Line(class) => write!(
                    svg,
                    r#"<line class="{class}" x1="{x:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}"/>"#,
                    x + 18.0
                ),
                Swatch::Rect => write!(
                    svg,
                    r#"<rect class="band" x="{x:.1}" y="{:.1}" width="18" height="10"/>"#,
                    y - 5.0
                ),
                Swatch::Circle => write!(
                    svg,
                    r#"<circle class="mark" cx="{:.1}" cy="{y:.1}" r="3"/>"#,
                    x + 9.0
                ),
            };
            let _ = write!(
                svg,
                r#"<text x="{:.1}" y="{:.1}">{}</text>"#,
                x + 22.0,
                y + 4.0,
                escape(label)
            );
            x += 34.0 + text_width(label);
        }
    }
}

/// The farthest a point is drawn outside the plot (px): a value far off the axis (one over
/// [`AXIS_LIMIT`]) is drawn at the edge of this, not at 1e300 px.
const PIXEL_LIMIT: f64 = 1e5;

/// The plotting area inside the margins (px) and the data ranges it shows.
struct Area {
    left: f64,
    top: f64,
    right: f64,
    bottom: f64,
    x: (f64, f64),
    y: (f64, f64),
}

impl Area {
    /// The pixel column of data `x`.
    fn px(&self, x: f64) -> f64 {
        let px = self.left + (x - self.x.0) / (self.x.1 - self.x.0) * (self.right - self.left);
        px.clamp(-PIXEL_LIMIT, PIXEL_LIMIT)
    }

    /// The pixel row of data `y` (rows grow downward).
    fn py(&self, y: f64) -> f64 {
        let py = self.bottom - (y - self.y.0) / (self.y.1 - self.y.0) * (self.bottom - self.top);
        py.clamp(-PIXEL_LIMIT, PIXEL_LIMIT)
    }
}

/// What a legend entry shows.
enum Swatch {
    /// A line in this CSS class.
    Line(&'static str),
    /// A band.
    Rect,
    /// A marker.
    Circle,
}

/// The largest magnitude an axis shows: far beyond anything physical, and small enough that
/// a span, a padding and a tick count stay finite.
const AXIS_LIMIT: f64 = 1e300;

/// `range` clamped to +-[`AXIS_LIMIT`], not empty, with a finite span ([`AXIS_LIMIT`] when
/// it is not finite at all).
fn finite_range((lo, hi): (f64, f64)) -> (f64, f64) {
    let clamp = |v: f64, fallback: f64| {
        if v.is_nan() {
            fallback
        } else {
            v.clamp(-AXIS_LIMIT, AXIS_LIMIT)
        }
    };
    let (lo, hi) = (clamp(lo, -1.0), clamp(hi, 1.0));
    if hi > lo {
        return (lo, hi);
    }
    let half = (lo.abs() * 1e-6).max(0.5);
    (lo - half, lo + half)
}

/// Grows `bounds` (x min, x max, y min, y max) to hold a finite point.
fn extend(bounds: &mut Option<(f64, f64, f64, f64)>, x: f64, y: f64) {
    if !(x.is_finite() && y.is_finite()) {
        return;
    }
    *bounds = Some(match *bounds {
        None => (x, x, y, y),
        Some((x0, x1, y0, y1)) => (x0.min(x), x1.max(x), y0.min(y), y1.max(y)),
    });
}

/// Rough width of `text` at the plots' 11 px font.
fn text_width(text: &str) -> f64 {
    text.chars().count() as f64 * 6.2
}

/// The y range: the data padded by 5 % on each side, at least `min_span` wide.
pub fn y_range(y0: f64, y1: f64, min_span: f64) -> (f64, f64) {
    let span = y1 - y0;
    let min_span = min_span.max(1e-12 * y0.abs().max(y1.abs())).max(1e-12);
    if span < min_span {
        let mid = (y0 + y1) / 2.0;
        (mid - min_span / 2.0, mid + min_span / 2.0)
    } else {
        (y0 - 0.05 * span, y1 + 0.05 * span)
    }
}

/// 1, 2 or 5 times a power of ten, at least `raw`.
pub fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let magnitude = 10f64.powf(raw.log10().floor());
    let normalised = raw / magnitude;
    let nice = if normalised <= 1.0 {
        1.0
    } else if normalised <= 2.0 {
        2.0
    } else if normalised <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * magnitude
}

/// A 1-2-5 tick step giving about `count` ticks over [lo, hi], and at least three.
fn tick_step(lo: f64, hi: f64, count: f64) -> f64 {
    let mut step = nice_step((hi - lo) / count);
    for _ in 0..6 {
        if ticks(lo, hi, step).len() >= 3 {
            break;
        }
        // The next smaller 1-2-5 step: 5 -> 2, 2 -> 1, 1 -> 0.5.
        let mantissa = step / 10f64.powf(step.log10().floor());
        step *= if mantissa > 4.0 { 0.4 } else { 0.5 };
    }
    step
}

/// The multiples of `step` within [lo, hi].
fn ticks(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let first = (lo / step - 1e-9).ceil();
    let last = (hi / step + 1e-9).floor();
    // Counted in floating point: a step that is 0, NaN or tiny against the range must give
    // no ticks, not an i64 overflow or a billion of them.
    if !(first.is_finite() && last.is_finite() && last >= first && last - first <= 100.0) {
        return Vec::new();
    }
    let (first, last) = (first as i64, last as i64);
    (first..=last).map(|k| k as f64 * step).collect()
}

/// A tick value with as many decimals as its step needs, never `-0`.
pub fn tick_label(value: f64, step: f64) -> String {
    if !(value.is_finite() && step.is_finite() && step > 0.0) {
        return format!("{value}");
    }
    // Beyond these the label would be hundreds of digits: a power of ten says it.
    if value.abs() >= 1e9 || step < 1e-9 {
        return format!("{value:.3e}").replace('-', "\u{2212}");
    }
    let decimals = (-step.log10().floor()).clamp(0.0, 9.0) as usize;
    let text = format!("{value:.decimals$}");
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        text.trim_start_matches('-').to_owned()
    } else {
        text.replace('-', "\u{2212}")
    }
}

/// Runs of finite points, broken also where y jumps by more than `break_above`.
fn segments(points: &[(f64, f64)], break_above: Option<f64>) -> Vec<&[(f64, f64)]> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, &(x, y)) in points.iter().enumerate() {
        let finite = x.is_finite() && y.is_finite();
        let jump = i > 0
            && break_above.is_some_and(|limit| (y - points[i - 1].1).abs() > limit)
            && start.is_some();
        if let Some(s) = start
            && (!finite || jump)
        {
            out.push(&points[s..i]);
            start = None;
        }
        if finite && start.is_none() {
            start = Some(i);
        }
    }
    if let Some(s) = start {
        out.push(&points[s..]);
    }
    out
}

/// Pixel points rounded to 0.1 px, consecutive duplicates dropped.
fn round_points(pixels: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(pixels.len());
    for &(x, y) in pixels {
        let p = (round1(x), round1(y));
        if out.last() != Some(&p) {
            out.push(p);
        }
    }
    out
}

/// A path in the plane thinned to points at least half a pixel apart (the last one kept).
fn thin_path(pixels: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(pixels.len());
    for (k, &p) in pixels.iter().enumerate() {
        let far = out
            .last()
            .is_none_or(|q: &(f64, f64)| (p.0 - q.0).hypot(p.1 - q.1) >= 0.5);
        if far || k + 1 == pixels.len() {
            out.push(p);
        }
    }
    round_points(&out)
}

fn round1(v: f64) -> f64 {
    (v * 10.0).round() / 10.0
}

/// Keeps, per [`BUCKET_PX`] column, the first, lowest, highest and last point (in time
/// order), then drops points in the middle of a horizontal run: the line looks the same at
/// this size and stays small.
fn downsample(pixels: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut kept: Vec<(f64, f64)> = Vec::new();
    let mut i = 0;
    while i < pixels.len() {
        let bucket = (pixels[i].0 / BUCKET_PX).floor();
        let mut j = i;
        while j < pixels.len() && (pixels[j].0 / BUCKET_PX).floor() == bucket {
            j += 1;
        }
        let run = &pixels[i..j];
        let (mut lo, mut hi) = (0, 0);
        for (k, p) in run.iter().enumerate() {
            // Screen y grows downwards: the lowest value has the largest y.
            if p.1 > run[lo].1 {
                lo = k;
            }
            if p.1 < run[hi].1 {
                hi = k;
            }
        }
        let mut picks = vec![0, lo, hi, run.len() - 1];
        picks.sort_unstable();
        picks.dedup();
        kept.extend(picks.into_iter().map(|k| run[k]));
        i = j;
    }
    let rounded = round_points(&kept);
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(rounded.len());
    for (k, &p) in rounded.iter().enumerate() {
        let flat =
            k > 0 && k + 1 < rounded.len() && rounded[k - 1].1 == p.1 && rounded[k + 1].1 == p.1;
        if !flat {
            out.push(p);
        }
    }
    out
}

/// Band intervals in pixels, clipped to [left, right] and merged where they touch.
fn merge_bands(
    bands: &[(f64, f64)],
    px: impl Fn(f64) -> f64,
    left: f64,
    right: f64,
) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for &(a, b) in bands {
        let (a, b) = (px(a).clamp(left, right), px(b).clamp(left, right));
        if !(a.is_finite() && b.is_finite()) || b < a {
            continue;
        }
        match out.last_mut() {
            Some(last) if a <= last.1 + 1.0 => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps_are_one_two_five() {
        assert_eq!(nice_step(0.7), 1.0);
        assert_eq!(nice_step(1.3), 2.0);
        assert_eq!(nice_step(3.0), 5.0);
        assert_eq!(nice_step(7.0), 10.0);
        assert!((nice_step(0.0042) - 0.005).abs() < 1e-15);
        assert_eq!(nice_step(12.0), 20.0);
    }

    #[test]
    fn tick_labels_have_the_step_decimals() {
        assert_eq!(tick_label(0.005, 0.005), "0.005");
        assert_eq!(tick_label(10.0, 10.0), "10");
        assert_eq!(tick_label(-0.0, 0.1), "0.0");
        assert_eq!(tick_label(-1e-17, 0.5), "0.0");
        assert_eq!(tick_label(-2.5, 0.5), "\u{2212}2.5");
    }

    #[test]
    fn at_least_three_ticks() {
        let step = tick_step(-4.6, 4.8, 3.6);
        assert_eq!(step, 2.0);
        assert!(ticks(-4.6, 4.8, step).len() >= 3);
        assert_eq!(tick_step(0.0, 65.0, 5.0), 20.0);
    }

    #[test]
    fn ticks_cover_the_range() {
        assert_eq!(
            ticks(0.0, 65.0, 10.0),
            [0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
        );
        assert_eq!(ticks(-0.3, 0.3, 0.2).len(), 3);
    }

    #[test]
    fn y_range_holds_the_data_and_a_minimum_span() {
        let (lo, hi) = y_range(-0.013, 0.021, 0.0);
        assert!(lo <= -0.013 && hi >= 0.021 && hi - lo < 0.1);
        let (lo, hi) = y_range(1e-17, 2e-17, 0.02);
        assert!(hi - lo >= 0.02 && lo < 1e-17 && hi > 2e-17);
    }

    #[test]
    fn segments_break_at_gaps_and_wraps() {
        let points = [
            (0.0, 170.0),
            (1.0, 179.0),
            (2.0, -178.0),
            (3.0, f64::NAN),
            (4.0, 1.0),
        ];
        let parts = segments(&points, Some(180.0));
        assert_eq!(parts.len(), 3);
        assert_eq!(parts[0].len(), 2);
        assert_eq!(parts[1].len(), 1);
        assert_eq!(parts[2].len(), 1);
    }

    #[test]
    fn downsampling_keeps_extremes_and_shrinks() {
        let pixels: Vec<(f64, f64)> = (0..4000)
            .map(|i| (i as f64 * 0.1, if i == 1234 { 5.0 } else { 100.0 }))
            .collect();
        let out = downsample(&pixels);
        assert!(out.len() < 20, "{}", out.len());
        assert!(out.iter().any(|p| p.1 == 5.0), "the spike survives");
        assert_eq!(out.first(), Some(&(0.0, 100.0)));
        assert_eq!(out.last(), Some(&(399.9, 100.0)));
    }

    #[test]
    fn svg_has_axes_legend_and_escaped_text() {
        let mut plot = Plot::new("x <&> \"y\"", "x (m)", 400.0, 200.0);
        plot.series.push(Series::new(
            "true",
            (0..100)
                .map(|i| (i as f64 * 0.1, (i as f64 * 0.1).sin()))
                .collect(),
            Style::Actual,
        ));
        plot.series.push(Series::new(
            "target",
            vec![(0.0, 0.0), (9.9, 0.0)],
            Style::Target,
        ));
        plot.bands = vec![(2.0, 3.0), (3.0, 4.0)];
        plot.band_label = "saturated".to_owned();
        let svg = plot.to_svg();
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>"));
        assert!(svg.contains("x &lt;&amp;&gt; &quot;y&quot;"));
        assert!(!svg.contains("<&>"));
        assert_eq!(svg.matches("<polyline").count(), 2);
        assert_eq!(
            svg.matches(r#"<rect class="band""#).count(),
            2,
            "one merged band, one swatch"
        );
    }

    /// Issue 24 item 4: +-1e308 made the tick count overflow ("capacity overflow").
    #[test]
    fn extreme_and_non_finite_values_draw_without_panic() {
        let extremes = [
            (-1e308, 1e308),
            (1e308, 1e308),
            (-f64::MAX, f64::MAX),
            (f64::MIN_POSITIVE, 2.0 * f64::MIN_POSITIVE),
            (0.0, 5e-324),
            (f64::NEG_INFINITY, f64::INFINITY),
            (f64::NAN, f64::NAN),
            (0.0, f64::NAN),
            (f64::INFINITY, 1.0),
        ];
        for &(a, b) in &extremes {
            for equal_aspect in [false, true] {
                let mut plot = Plot::new("extreme", "y", 400.0, 200.0);
                plot.equal_aspect = equal_aspect;
                plot.series.push(Series::new(
                    "y",
                    vec![(0.0, a), (1.0, b), (a, 2.0), (b, 3.0)],
                    Style::Actual,
                ));
                plot.ref_lines = vec![a, b];
                plot.bands = vec![(a, b), (0.0, b)];
                plot.markers = vec![(a, b)];
                let svg = plot.to_svg();
                assert!(svg.ends_with("</svg>"), "{a} {b}");
                assert!(
                    !svg.contains("NaN") && !svg.contains("inf"),
                    "{a} {b}: {svg}"
                );
                assert!(svg.len() < 20_000, "{a} {b}: {} bytes", svg.len());
                plot.x_range = Some((a, b));
                plot.y_range = Some((b, a));
                assert!(plot.to_svg().ends_with("</svg>"), "{a} {b} fixed");
            }
        }
    }

    #[test]
    fn ticks_and_labels_of_degenerate_steps_are_empty_or_short() {
        for step in [0.0, -1.0, f64::NAN, f64::INFINITY, 5e-324, 1e-300] {
            assert!(ticks(-1.0, 1.0, step).len() <= 101, "{step}");
            assert!(tick_label(1.0, step).len() < 40, "{step}");
        }
        assert!(ticks(-1e308, 1e308, 1.0).is_empty());
        assert!(ticks(f64::NEG_INFINITY, f64::INFINITY, 1.0).is_empty());
        assert!(tick_label(1e300, 1e299).len() < 20);
        let step = tick_step(-1e300, 1e300, 5.0);
        assert!(step.is_finite() && step > 0.0);
        assert!(!ticks(-1e300, 1e300, step).is_empty());
    }
}
