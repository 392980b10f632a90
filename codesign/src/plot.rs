//! The report's figures with plotters: line plots with legends (training curves, disturbance
//! sweeps, MEE validation scatter), tool outlines of the designs a search went through, and
//! the writer of every figure as SVG and, with a TrueType font, PNG. Axis ticks never show float
//! noise (0.30000000000000004 is 0.3, -0.0 is 0).
//!
//! PNG text needs a TrueType font: DejaVu Sans from the system (Debian's fonts-dejavu-core), or
//! the file named by `CAGECOOPT_FONT`.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use shared::task::geometry::{Basket, ScoopTip, UTool, VTool};
use shared::task::{ShapeId, ShapeKind, TaskId};

use crate::error::Error;

/// A drawing backend's failure, in its own words.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct DrawError(pub String);

/// Why no TrueType font could be registered (PNG text needs one; the SVGs do not).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct FontMissing(pub String);

/// Where a TrueType font is looked for when `CAGECOOPT_FONT` names none.
const FONT_CANDIDATES: [&str; 2] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
];

/// Registers a font for text in bitmaps; returns why not if none is found.
pub fn register_font() -> Result<(), FontMissing> {
    let candidates: Vec<PathBuf> = std::env::var_os("CAGECOOPT_FONT")
        .map(PathBuf::from)
        .into_iter()
        .chain(FONT_CANDIDATES.iter().map(PathBuf::from))
        .collect();
    for path in &candidates {
        if let Ok(bytes) = std::fs::read(path) {
            // The font lives as long as the process: plotters keeps a reference to it.
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            return plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
                .map_err(|_| FontMissing(format!("{}: not a TrueType font", path.display())));
        }
    }
    Err(FontMissing(format!(
        "no TrueType font found (tried {}; set CAGECOOPT_FONT)",
        candidates
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    )))
}

/// One curve of a plot.
pub struct Series {
    /// The legend's text.
    pub label: String,
    /// The points, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// The colour of line and markers.
    pub color: RGBColor,
    /// Join the points with a line.
    pub line: bool,
    /// Draw markers at the points.
    pub markers: bool,
}

/// A line plot: title, axis labels with units, ranges, curves with a legend.
pub struct LinePlot {
    /// The caption.
    pub title: String,
    /// The x axis's label, with its unit.
    pub x_label: String,
    /// The y axis's label, with its unit.
    pub y_label: String,
    /// The x range.
    pub x: (f64, f64),
    /// The y range.
    pub y: (f64, f64),
    /// The curves.
    pub series: Vec<Series>,
    /// Shaded spreads drawn under the curves.
    pub bands: Vec<Band>,
}

/// A shaded spread: between `lo` and `hi` at each x, in a light tint of `color`.
pub struct Band {
    /// `(x, lo, hi)`, in x order.
    pub points: Vec<(f64, f64, f64)>,
    /// The colour, drawn at a fifth of its strength.
    pub color: RGBColor,
}

/// An axis tick: whole numbers from 1000 up, otherwise at most three decimals without trailing
/// zeros (0.30000000000000004 is 0.3, -0.0 is 0).
pub fn tick(v: f64) -> String {
    if v.abs() >= 1000.0 {
        return format!("{v:.0}");
    }
    let t = format!("{v:.3}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    if t == "-0" { "0".into() } else { t.into() }
}

/// A corner of a plot's area, where its legend goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Corner {
    /// Lower right: where rising curves (training success) leave room.
    LowerRight,
    /// Upper right: where falling curves (success against disturbance) leave room.
    UpperRight,
    /// Lower left.
    LowerLeft,
    /// Upper left.
    UpperLeft,
}

impl Corner {
    /// In the order of preference when two corners are equally empty.
    const ALL: [Corner; 4] = [
        Corner::LowerRight,
        Corner::UpperRight,
        Corner::LowerLeft,
        Corner::UpperLeft,
    ];

    fn position(self) -> SeriesLabelPosition {
        match self {
            Corner::LowerRight => SeriesLabelPosition::LowerRight,
            Corner::UpperRight => SeriesLabelPosition::UpperRight,
            Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
            Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
        }
    }
}

/// The corner whose box (the outer 45 % of the x range by the outer 40 % of the y range) the
/// fewest of `p`'s points and drawn lines pass through, so that the legend hides the least data:
/// every point counts, and a line (a curve drawn as one, a band's edges) also at 15 places
/// between each two of its points.
pub fn legend_corner(p: &LinePlot) -> Corner {
    const SAMPLES: usize = 16;
    let (w, h) = (p.x.1 - p.x.0, p.y.1 - p.y.0);
    let inside = |c: Corner, (x, y): (f64, f64)| {
        let right = matches!(c, Corner::LowerRight | Corner::UpperRight);
        let upper = matches!(c, Corner::UpperRight | Corner::UpperLeft);
        let in_x = if right {
            x >= p.x.1 - 0.45 * w
        } else {
            x <= p.x.0 + 0.45 * w
        };
        let in_y = if upper {
            y >= p.y.1 - 0.4 * h
        } else {
            y <= p.y.0 + 0.4 * h
        };
        in_x && in_y
    };
    // (points, joined by a line)
    let mut drawn: Vec<(Vec<(f64, f64)>, bool)> = p
        .series
        .iter()
        .map(|s| (s.points.clone(), s.line))
        .collect();
    for b in &p.bands {
        drawn.push((b.points.iter().map(|&(x, lo, _)| (x, lo)).collect(), true));
        drawn.push((b.points.iter().map(|&(x, _, hi)| (x, hi)).collect(), true));
    }
    let count = |c: Corner| {
        let mut n = 0usize;
        for (points, line) in &drawn {
            n += points.iter().filter(|&&q| inside(c, q)).count();
            if !line {
                continue;
            }
            for pair in points.windows(2) {
                let ((x0, y0), (x1, y1)) = (pair[0], pair[1]);
                n += (1..SAMPLES)
                    .map(|k| k as f64 / SAMPLES as f64)
                    .filter(|t| inside(c, (x0 + t * (x1 - x0), y0 + t * (y1 - y0))))
                    .count();
            }
        }
        n
    };
    // The first of the emptiest, in the order of preference.
    Corner::ALL
        .into_iter()
        .min_by_key(|&c| count(c))
        .unwrap_or(Corner::LowerRight)
}

/// Draws `p` on `root`, its legend in the corner that hides the least of it ([`legend_corner`]).
pub fn draw_lines<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    p: &LinePlot,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| DrawError(e.to_string());
    root.fill(&WHITE).map_err(e)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(&p.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(p.x.0..p.x.1, p.y.0..p.y.1)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    for b in &p.bands {
        let outline: Vec<(f64, f64)> = b
            .points
            .iter()
            .map(|&(x, _, hi)| (x, hi))
            .chain(b.points.iter().rev().map(|&(x, lo, _)| (x, lo)))
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(
                outline,
                b.color.mix(0.2).filled(),
            )))
            .map_err(e)?;
    }
    for s in &p.series {
        let color = s.color;
        if s.line {
            let series = chart
                .draw_series(LineSeries::new(
                    s.points.iter().copied(),
                    color.stroke_width(2),
                ))
                .map_err(e)?
                .label(&s.label);
            let with_markers = s.markers;
            series.legend(move |(x, y)| {
                let line = PathElement::new(vec![(0, 0), (20, 0)], color.stroke_width(2));
                let dot = Circle::new((10, 0), if with_markers { 3 } else { 0 }, color.filled());
                EmptyElement::at((x, y)) + line + dot
            });
        }
        if s.markers {
            let markers = chart
                .draw_series(
                    s.points
                        .iter()
                        .map(|&(x, y)| Circle::new((x, y), 3, color.filled())),
                )
                .map_err(e)?;
            if !s.line {
                markers
                    .label(&s.label)
                    .legend(move |(x, y)| Circle::new((x + 10, y), 3, color.filled()));
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(legend_corner(p).position())
        .draw()
        .map_err(e)?;
    root.present().map_err(e)
}

/// Outlines (polylines, tool frame) of a design, m or the task's units.
pub fn tool_outline(task: TaskId, values: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let pts = |v: &[[f64; 2]]| v.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>();
    match task {
        TaskId::Catch => vec![pts(&Basket::from_values(values).polygon())],
        TaskId::VPush => {
            // The two fingers: upper tip, apex, lower tip (the triangle's open side is the mouth).
            let [apex, upper, lower] = VTool::from_values(values).triangle();
            vec![pts(&[upper, apex, lower])]
        }
        TaskId::PandaUPush => {
            let upper = UTool::from_values(values).upper_polyline();
            let lower: Vec<[f64; 2]> = upper.iter().map(|p| [p[0], -p[1]]).collect();
            vec![pts(&upper), pts(&lower)]
        }
        TaskId::Scoop => {
            let tip = ScoopTip::from_values(values).polyline(0.0, 0.0);
            let mirror: Vec<[f64; 2]> = tip.iter().map(|p| [-p[0], p[1]]).collect();
            vec![pts(&tip), pts(&mirror)]
        }
    }
}

/// Designs drawn as the tool (every MTBO iteration's, say), light to dark, the last one red and
/// labelled `final_label`, under `caption`.
pub fn draw_designs<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    task: TaskId,
    designs: &[Vec<f64>],
    caption: &str,
    final_label: &str,
) -> Result<(), DrawError>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| DrawError(e.to_string());
    let outlines: Vec<Vec<Vec<(f64, f64)>>> =
        designs.iter().map(|d| tool_outline(task, d)).collect();
    let all = outlines.iter().flatten().flatten();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in all {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    let pad = 0.08 * (x1 - x0).max(y1 - y0).max(1e-6);
    root.fill(&WHITE).map_err(e)?;
    let unit = if task == TaskId::Catch {
        "world units"
    } else {
        "m"
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((x0 - pad)..(x1 + pad), (y0 - pad)..(y1 + pad))
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .x_desc(format!("x in the tool frame ({unit})"))
        .y_desc(format!("y in the tool frame ({unit})"))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    let n = outlines.len().max(1);
    for (k, outline) in outlines.iter().enumerate() {
        let last = k + 1 == n;
        let shade = (200.0 * (1.0 - k as f64 / n as f64)) as u8;
        let color = if last {
            RED
        } else {
            RGBColor(shade, shade, 255)
        };
        for (j, line) in outline.iter().enumerate() {
            let series = chart
                .draw_series(LineSeries::new(
                    line.iter().copied(),
                    color.stroke_width(if last { 3 } else { 1 }),
                ))
                .map_err(e)?;
            if last && j == 0 {
                series.label(final_label).legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(3))
                });
            }
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)
}

/// Writes `<stem>.svg` and, with a font, `<stem>.png`.
pub fn both(
    stem: &Path,
    png: bool,
    draw_svg: impl Fn(DrawingArea<SVGBackend, Shift>) -> Result<(), DrawError>,
    draw_png: impl Fn(DrawingArea<BitMapBackend, Shift>) -> Result<(), DrawError>,
) -> Result<(), Error> {
    let figure = |path: &Path| {
        let path = path.to_path_buf();
        move |reason: &dyn std::fmt::Display| Error::Figure {
            path: path.clone(),
            reason: reason.to_string(),
        }
    };
    let svg = stem.with_extension("svg");
    let tmp = stem.with_extension("svg.tmp");
    draw_svg(SVGBackend::new(&tmp, (900, 560)).into_drawing_area())
        .map_err(|e| figure(&svg)(&e))?;
    std::fs::rename(&tmp, &svg).map_err(|e| figure(&svg)(&e))?;
    if png {
        let path = stem.with_extension("png");
        // plotters picks the image format from the extension: the temporary name ends in .png.
        let tmp = stem.with_extension("tmp.png");
        draw_png(BitMapBackend::new(&tmp, (900, 560)).into_drawing_area())
            .map_err(|e| figure(&path)(&e))?;
        std::fs::rename(&tmp, &path).map_err(|e| figure(&path)(&e))?;
    }
    Ok(())
}

/// Writes `plot` as `<stem>.svg` and, with a font (`png`), `<stem>.png`.
pub fn write_lines(stem: &Path, png: bool, plot: &LinePlot) -> Result<(), Error> {
    both(stem, png, |r| draw_lines(r, plot), |r| draw_lines(r, plot))
}

/// The range `(lo, hi)` of `points` (extended down to `floor`), never empty.
pub fn range(points: impl Iterator<Item = f64>, floor: Option<f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for v in points {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if let Some(f) = floor {
        lo = lo.min(f);
    }
    if lo >= hi {
        hi = lo + 1.0;
    }
    (lo, hi)
}

/// The colours of the paper's four conditions (matplotlib's first four).
pub const PAPER_COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

/// One colour per condition of the paper's figure, the same for our curve and the paper's:
/// w/ MEE and disturbance, w/o MEE, w/o disturbance, neither.
pub fn condition_color(mee: bool, disturbed: bool) -> RGBColor {
    PAPER_COLORS[match (mee, disturbed) {
        (true, true) => 0,
        (false, true) => 1,
        (true, false) => 2,
        (false, false) => 3,
    }]
}

/// What an escape picture shows besides the path: the tool's outlines, the object's start
/// (u, v, angle) and the search box, in the escape problem's plane and units.
#[derive(Clone, Debug)]
pub struct EscapeScene {
    /// The tool's outlines (polylines).
    pub tool_outlines: Vec<Vec<[f64; 2]>>,
    /// The object's start pose.
    pub start: [f64; 3],
    /// The search box: [u range, v range].
    pub bounds: [[f64; 2]; 2],
    /// The counter-clockwise turn in the (u, v) plane of the object's outline per unit of the
    /// configuration's angle (`CageGeometry::planar_turn(1.0)`): 1, or -1 in Scoop's gripper
    /// plane, where a turn about y takes x toward -z.
    pub turn_per_angle: f64,
}

/// The object's outline at `q` in the (u, v) plane, turned `turn_per_angle` times its angle:
/// the outline the reference's goal test uses (`ShapeKind::outline_points`), closed, or a
/// disk's rim.
fn object_outline(kind: ShapeKind, q: [f64; 3], turn_per_angle: f64) -> Vec<(f64, f64)> {
    let pts: Vec<[f64; 2]> = match kind {
        ShapeKind::Disk { radius } => (0..=48)
            .map(|k| {
                let a = k as f64 / 48.0 * std::f64::consts::TAU;
                [radius * a.cos(), radius * a.sin()]
            })
            .collect(),
        _ => {
            let mut pts: Vec<[f64; 2]> = kind.outline_points(turn_per_angle * q[2]).collect();
            pts.push(pts[0]);
            pts
        }
    };
    pts.into_iter()
        .map(|p| (q[0] + p[0], q[1] + p[1]))
        .collect()
}

/// Draws tool, object at start (and at the path's end) and the escape path into `file` (SVG,
/// and PNG with a font).
pub fn draw_escape(
    problem: &EscapeScene,
    path: &[[f64; 3]],
    task: TaskId,
    shape: ShapeId,
    file: &Path,
) -> Result<(), Error> {
    let kind = task.spec().shapes[shape.0 as usize].kind;
    let mut series: Vec<Series> = problem
        .tool_outlines
        .iter()
        .cloned()
        .enumerate()
        .map(|(k, o)| Series {
            label: if k == 0 { "tool".into() } else { String::new() },
            points: o.into_iter().map(|p| (p[0], p[1])).collect(),
            color: BLACK,
            line: true,
            markers: false,
        })
        .collect();
    series.push(Series {
        label: "object at the start".into(),
        points: object_outline(kind, problem.start, problem.turn_per_angle),
        color: RGBColor(31, 119, 180),
        line: true,
        markers: false,
    });
    if let Some(end) = path.last() {
        series.push(Series {
            label: "escape path (object centre)".into(),
            points: path.iter().map(|q| (q[0], q[1])).collect(),
            color: RGBColor(214, 39, 40),
            line: true,
            markers: false,
        });
        series.push(Series {
            label: "object at the goal".into(),
            points: object_outline(kind, *end, problem.turn_per_angle),
            color: RGBColor(255, 127, 14),
            line: true,
            markers: false,
        });
    }
    let [bu, bv] = problem.bounds;
    let unit = if task == TaskId::Catch { "units" } else { "m" };
    let (u_name, v_name) = if task == TaskId::Scoop {
        ("x across the gripper", "z")
    } else {
        ("x (tool frame)", "y (tool frame)")
    };
    let plot = LinePlot {
        title: format!("{task}: escape path"),
        x_label: format!("{u_name}, {unit}"),
        y_label: format!("{v_name}, {unit}"),
        x: (bu[0], bu[1]),
        y: (bv[0], bv[1]),
        series,
        bands: Vec::new(),
    };
    write_lines(&file.with_extension(""), register_font().is_ok(), &plot)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plot(points: Vec<(f64, f64)>) -> LinePlot {
        LinePlot {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            x: (0.0, 1.0),
            y: (0.0, 1.0),
            series: vec![Series {
                label: String::new(),
                points,
                color: BLACK,
                line: true,
                markers: false,
            }],
            bands: vec![],
        }
    }

    #[test]
    fn the_legend_goes_where_the_curves_are_not() {
        // A training curve rises from the lower left to the upper right.
        assert_eq!(
            legend_corner(&plot(vec![(0.0, 0.0), (0.3, 0.9), (1.0, 0.95)])),
            Corner::LowerRight
        );
        // A disturbance sweep holds, then falls to the lower right: the upper right and the
        // lower left are both empty, and the upper right comes first.
        assert_eq!(
            legend_corner(&plot(vec![
                (0.0, 0.95),
                (0.4, 0.85),
                (0.6, 0.3),
                (1.0, 0.02)
            ])),
            Corner::UpperRight
        );
        // One that falls early leaves the lower left empty too, but not the upper right.
        assert_eq!(
            legend_corner(&plot(vec![(0.0, 0.95), (0.5, 0.8), (1.0, 0.02)])),
            Corner::LowerLeft
        );
        // Neither point is in the lower right's box, the segment between them crosses it.
        assert_eq!(
            legend_corner(&plot(vec![(0.5, 0.0), (1.0, 0.5)])),
            Corner::UpperRight
        );
        // Nothing drawn: the default corner.
        assert_eq!(legend_corner(&plot(vec![])), Corner::LowerRight);
    }

    #[test]
    fn ticks_are_short() {
        assert_eq!(tick(0.30000000000000004), "0.3");
        assert_eq!(tick(0.7999999999999999), "0.8");
        assert_eq!(tick(-0.0000001), "0");
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(-0.25), "-0.25");
        assert_eq!(tick(2048.0), "2048");
        assert_eq!(tick(1.0), "1");
    }
}
