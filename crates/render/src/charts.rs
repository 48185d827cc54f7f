//! Charts: a run's metrics over time, the experiments (corridor, α) and a sweep's measures.
//!
//! Every chart is a PNG of [`CHART_SIZE`] pixels with a title, axis labels and a legend, drawn by
//! the helpers here (`xy_chart`, `draw_band_line`, `draw_legend`). The experiment and sweep charts
//! take plain data, so they do not depend on the experiments crate.

use std::ops::Range;
use std::path::{Path, PathBuf};

use altruist_sim::{ACTIVITY_NAMES, Metrics};
use plotters::coord::ranged1d::AsRangedCoord;
use plotters::coord::types::RangedCoordf64;
use plotters::data::Quartiles;
use plotters::prelude::*;

use crate::RenderError;
use crate::io::io_error;
use crate::palette::ACTIVITY_COLOURS;
use crate::plot::{Area, PlotError, PlotResult, font, plot, rgb};

/// Width and height of every chart, pixels.
pub const CHART_SIZE: (u32, u32) = (960, 600);

/// The files [`write_run_charts`] writes into its folder, in this order.
pub const RUN_CHARTS: [&str; 4] = ["delivered.png", "mean-personal.png", "mean-interactive.png", "activities.png"];

/// The paper's mean time to the mine for the random robots (type 1, §4.2): 226 iterations.
pub const PAPER_CORRIDOR_RANDOM: f64 = 226.0;

/// The paper's improvement of each robot type over the random one, per cent (§4.2; the types are
/// cumulative): random, + sliding, + altruism vector as goal, + all repulsive signals.
pub const PAPER_CORRIDOR_IMPROVEMENTS: [(&str, f64); 4] =
    [("random", 0.0), ("sliding", 5.9), ("altruism-goal", 13.6), ("repulsion", 17.5)];

/// The paper's corridor values in iterations, by type name: 226, 212.7, 195.3, 186.5.
pub fn paper_corridor_marks() -> Vec<(String, f64)> {
    PAPER_CORRIDOR_IMPROVEMENTS
        .iter()
        .map(|&(name, pct)| (name.to_string(), PAPER_CORRIDOR_RANDOM * (1.0 - pct / 100.0)))
        .collect()
}

const BLUE_LINE: RGBColor = RGBColor(0, 114, 178);
const ORANGE_LINE: RGBColor = RGBColor(213, 94, 0);
const GREEN_LINE: RGBColor = RGBColor(0, 158, 115);
const PAPER_MARK: RGBColor = RGBColor(204, 51, 17);
const LIGHT_MESH: RGBColor = RGBColor(244, 244, 244);

/// A sweep's line colours (Okabe–Ito), reused in turn.
const LINE_COLOURS: [RGBColor; 7] = [
    BLUE_LINE,
    ORANGE_LINE,
    GREEN_LINE,
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

/// A point of a chart with intervals: `(x, mean, low, high)`.
pub type ChartPoint = (f64, f64, f64, f64);

/// One line of a sweep chart: its label and points.
pub type ChartLine = (String, Vec<ChartPoint>);

/// Runs longer than this many steps are drawn as means over windows of steps, so that a line
/// has at most this many points (the counts of a run change from one step to the next, and a
/// line through every step of a long run is a solid band).
const MAX_POINTS: usize = 500;

/// Steps per window for `n` steps.
fn window(n: usize) -> usize {
    n.div_ceil(MAX_POINTS).max(1)
}

/// Means of `(x, y)` over consecutive windows of [`window`] points.
fn window_means(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let w = window(points.len());
    points
        .chunks(w)
        .map(|c| {
            let n = c.len() as f64;
            (c.iter().map(|p| p.0).sum::<f64>() / n, c.iter().map(|p| p.1).sum::<f64>() / n)
        })
        .collect()
}

/// Tick labels: whole numbers on a wide axis, two decimals on a narrow one.
fn tick_label(span: f64) -> impl Fn(&f64) -> String {
    let decimals = if span >= 20.0 {
        0
    } else if span >= 2.0 {
        1
    } else {
        2
    };
    move |v: &f64| {
        let unit = 10f64.powi(decimals);
        // No "-0.0": a value that rounds to zero is written as 0.
        let v = if (v * unit).round() == 0.0 { 0.0 } else { *v };
        format!("{v:.*}", decimals as usize)
    }
}

struct Line {
    name: String,
    colour: RGBColor,
    points: Vec<(f64, f64)>,
}

fn padded(lo: f64, hi: f64) -> (f64, f64) {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    if hi - lo < 1e-9 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = (hi - lo) * 0.05;
    (lo - pad, hi + pad)
}

fn write_chart(path: &Path, what: &'static str, draw: impl FnOnce(&Area<'_>) -> PlotResult) -> Result<(), RenderError> {
    plot(CHART_SIZE.0, CHART_SIZE.1, what, draw)?.write_png(path)
}

/// A chart on a bitmap, `X` and `Y` its coordinates.
type Framed<'a, 'b, X, Y> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<X, Y>>;

/// A chart of numbers against numbers.
type XyChart<'a, 'b> = Framed<'a, 'b, RangedCoordf64, RangedCoordf64>;

/// One axis of an [`XyChart`]: its range, its description and its tick labels.
struct Axis<'t> {
    range: Range<f64>,
    desc: &'t str,
    tick: &'t dyn Fn(&f64) -> String,
}

/// The frame every chart has: the title, the margins and the label areas.
fn framed<'a, 'b, X: AsRangedCoord, Y: AsRangedCoord>(
    root: &'a Area<'b>,
    title: &str,
    x: X,
    y: Y,
) -> Result<Framed<'a, 'b, X::CoordDescType, Y::CoordDescType>, PlotError> {
    ChartBuilder::on(root)
        .caption(title, font(24))
        .margin(18)
        .x_label_area_size(48)
        .y_label_area_size(70)
        .build_cartesian_2d(x, y)
}

/// A chart of `y` against `x`, framed, with its axes described and ticked and a light mesh.
fn xy_chart<'a, 'b>(root: &'a Area<'b>, title: &str, x: Axis<'_>, y: Axis<'_>) -> Result<XyChart<'a, 'b>, PlotError> {
    let mut chart = framed(root, title, x.range, y.range)?;
    chart
        .configure_mesh()
        .x_desc(x.desc)
        .y_desc(y.desc)
        .x_label_formatter(x.tick)
        .y_label_formatter(y.tick)
        .label_style(font(14))
        .axis_desc_style(font(17))
        .light_line_style(LIGHT_MESH)
        .draw()?;
    Ok(chart)
}

/// The legend of the labelled series, at `position`.
fn draw_legend<'a, 'b: 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, BitMapBackend<'b>, CT>,
    position: SeriesLabelPosition,
) -> PlotResult {
    chart
        .configure_series_labels()
        .position(position)
        .label_font(font(14))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(150, 150, 150))
        .draw()
}

/// A point's interval ends, the mean where an end is not finite.
fn interval_low(p: &ChartPoint) -> f64 {
    if p.2.is_finite() { p.2.min(p.1) } else { p.1 }
}

fn interval_high(p: &ChartPoint) -> f64 {
    if p.3.is_finite() { p.3.max(p.1) } else { p.1 }
}

/// The points with a finite `x` and mean, by `x`.
fn finite_sorted(points: &[ChartPoint]) -> Vec<ChartPoint> {
    let mut points: Vec<ChartPoint> = points.iter().copied().filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    points
}

/// A line of means with its intervals as a band of `opacity` (in the legend as `band_label`, if
/// any) and its points as dots.
fn draw_band_line(
    chart: &mut XyChart<'_, '_>,
    points: &[ChartPoint],
    colour: RGBColor,
    (opacity, band_label): (f64, Option<&str>),
    label: String,
) -> PlotResult {
    let band: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (p.0, interval_high(p)))
        .chain(points.iter().rev().map(|p| (p.0, interval_low(p))))
        .collect();
    let band = chart.draw_series(std::iter::once(Polygon::new(band, colour.mix(opacity).filled())))?;
    if let Some(band_label) = band_label {
        band.label(band_label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 22, y + 6)], colour.mix(opacity).filled()));
    }
    chart
        .draw_series(LineSeries::new(points.iter().map(|p| (p.0, p.1)), colour.stroke_width(2)))?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], colour.stroke_width(3)));
    chart.draw_series(points.iter().map(|p| Circle::new((p.0, p.1), 4, colour.filled())))?;
    Ok(())
}

/// A line chart over steps.
fn step_chart(
    path: &Path,
    what: &'static str,
    title: &str,
    y_label: &str,
    y_range: Option<(f64, f64)>,
    steps: usize,
    lines: Vec<Line>,
) -> Result<(), RenderError> {
    let w = window(steps);
    let x_desc = if w > 1 { format!("step (each point: mean over {w} steps)") } else { "step".to_string() };
    let points = || lines.iter().flat_map(|l| l.points.iter());
    if points().next().is_none() {
        return Err(RenderError::Empty("no steps to chart"));
    }
    let x_max = points().map(|p| p.0).fold(1.0, f64::max);
    let x_min = points().map(|p| p.0).fold(x_max, f64::min).min(0.0);
    let (y_min, y_max) = y_range.unwrap_or_else(|| {
        let hi = points().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let lo = points().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let (lo, hi) = padded(lo.min(0.0), hi);
        (lo.max(0.0).min(lo + (hi - lo) * 0.05), hi)
    });
    write_chart(path, what, |root| {
        let x_tick = |v: &f64| format!("{v:.0}");
        let y_tick = tick_label(y_max - y_min);
        let mut chart = xy_chart(
            root,
            title,
            Axis { range: x_min..x_max, desc: &x_desc, tick: &x_tick },
            Axis { range: y_min..y_max, desc: y_label, tick: &y_tick },
        )?;
        for line in &lines {
            let c = line.colour;
            // Separate segments: plotters joins thick polylines with miters that spike far out of
            // the chart at sharp turns.
            chart
                .draw_series(line.points.windows(2).map(|w| PathElement::new(vec![w[0], w[1]], c.stroke_width(2))))?
                .label(line.name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], c.stroke_width(3)));
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)
    })
}

fn series(metrics: &[Metrics], f: impl Fn(&Metrics) -> f64) -> Vec<(f64, f64)> {
    let points: Vec<(f64, f64)> = metrics.iter().map(|m| (m.step as f64, f(m))).collect();
    window_means(&points)
}

/// Material delivered to the base (and extracted from the mines) over the steps.
pub fn delivered_chart(metrics: &[Metrics], path: impl AsRef<Path>) -> Result<(), RenderError> {
    let lines = vec![
        Line { name: "delivered to the base".into(), colour: BLUE_LINE, points: series(metrics, |m| m.delivered) },
        Line { name: "extracted from the mines".into(), colour: ORANGE_LINE, points: series(metrics, |m| m.extracted) },
    ];
    step_chart(path.as_ref(), "the delivered-volume chart", "Delivered volume", "volume", None, metrics.len(), lines)
}

/// The mean personal satisfaction `P` over the steps.
pub fn mean_personal_chart(metrics: &[Metrics], path: impl AsRef<Path>) -> Result<(), RenderError> {
    let lines = vec![Line { name: "mean P".into(), colour: GREEN_LINE, points: series(metrics, |m| m.mean_personal) }];
    step_chart(
        path.as_ref(),
        "the mean-P chart",
        "Mean personal satisfaction P",
        "P",
        Some((-1.05, 1.05)),
        metrics.len(),
        lines,
    )
}

/// The mean interactive satisfaction `I` over the steps.
pub fn mean_interactive_chart(metrics: &[Metrics], path: impl AsRef<Path>) -> Result<(), RenderError> {
    let lines =
        vec![Line { name: "mean I".into(), colour: BLUE_LINE, points: series(metrics, |m| m.mean_interactive) }];
    step_chart(
        path.as_ref(),
        "the mean-I chart",
        "Mean interactive satisfaction I",
        "I",
        Some((-1.05, 1.05)),
        metrics.len(),
        lines,
    )
}

/// The number of robots in each task over the steps, one line per task in its
/// [`ACTIVITY_COLOURS`] colour (tasks no robot ever did are left out).
pub fn activities_chart(metrics: &[Metrics], path: impl AsRef<Path>) -> Result<(), RenderError> {
    let mut lines: Vec<Line> = (0..ACTIVITY_NAMES.len())
        .filter(|&k| metrics.iter().any(|m| m.activities[k] > 0))
        .map(|k| Line {
            name: ACTIVITY_NAMES[k].into(),
            colour: rgb(ACTIVITY_COLOURS[k]),
            points: series(metrics, |m| m.activities[k] as f64),
        })
        .collect();
    if lines.is_empty() && !metrics.is_empty() {
        lines.push(Line {
            name: ACTIVITY_NAMES[8].into(),
            colour: rgb(ACTIVITY_COLOURS[8]),
            points: series(metrics, |_| 0.0),
        });
    }
    step_chart(path.as_ref(), "the activities chart", "Robots in each task", "robots", None, metrics.len(), lines)
}

/// Writes the four run charts ([`RUN_CHARTS`]) into `dir`, creating it if needed; returns the
/// files written.
pub fn write_run_charts(metrics: &[Metrics], dir: impl AsRef<Path>) -> Result<Vec<PathBuf>, RenderError> {
    let dir = dir.as_ref();
    if metrics.is_empty() {
        return Err(RenderError::Empty("no steps to chart"));
    }
    std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
    let paths: Vec<PathBuf> = RUN_CHARTS.iter().map(|n| dir.join(n)).collect();
    delivered_chart(metrics, &paths[0])?;
    mean_personal_chart(metrics, &paths[1])?;
    mean_interactive_chart(metrics, &paths[2])?;
    activities_chart(metrics, &paths[3])?;
    Ok(paths)
}

/// The corridor experiment (§4.2): a box plot of the iterations until the first robot reaches
/// the mine, one box per robot type (`types`: name and the iterations of each run), with each
/// type's mean as a dot and the paper's value (`paper`: type name and iterations, matched by
/// name; see [`paper_corridor_marks`]) as a red bar.
pub fn corridor_chart(
    types: &[(String, Vec<f64>)],
    paper: &[(String, f64)],
    path: impl AsRef<Path>,
) -> Result<(), RenderError> {
    let types: Vec<(&str, Vec<f64>)> =
        types.iter().map(|(n, v)| (n.as_str(), v.iter().copied().filter(|x| x.is_finite()).collect())).collect();
    if types.is_empty() || types.iter().all(|(_, v)| v.is_empty()) {
        return Err(RenderError::Empty("no corridor runs to chart"));
    }
    let marks: Vec<Option<f64>> =
        types.iter().map(|(n, _)| paper.iter().find(|(p, _)| p == n).map(|(_, v)| *v)).collect();
    let all = types.iter().flat_map(|(_, v)| v.iter().copied()).chain(marks.iter().flatten().copied());
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)));
    let (lo, hi) = padded(lo, hi);
    let (lo, hi) = (lo.max(0.0), hi + (hi - lo) * 0.06);
    let n = types.len() as i32;
    let names: Vec<String> = types.iter().map(|(name, v)| format!("{name} (n={})", v.len())).collect();
    write_chart(path.as_ref(), "the corridor chart", |root| {
        let mut chart = framed(
            root,
            "Corridor: iterations until a robot reaches the mine",
            (0..n - 1).into_segmented(),
            (lo as f32)..(hi as f32),
        )?;
        let label = |v: &SegmentValue<i32>| match v {
            SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => names.get(*i as usize).cloned().unwrap_or_default(),
            SegmentValue::Last => String::new(),
        };
        let y_tick = |v: &f32| format!("{v:.0}");
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_desc("robot type")
            .y_desc("iterations")
            .x_labels(types.len())
            .x_label_formatter(&label)
            .y_label_formatter(&y_tick)
            .label_style(font(14))
            .axis_desc_style(font(17))
            .light_line_style(LIGHT_MESH)
            .draw()?;
        let boxes: Vec<(i32, Quartiles)> = types
            .iter()
            .enumerate()
            .filter(|(_, (_, v))| !v.is_empty())
            .map(|(i, (_, v))| (i as i32, Quartiles::new(v)))
            .collect();
        chart
            .draw_series(boxes.iter().map(|(i, q)| {
                Boxplot::new_vertical(SegmentValue::CenterOf(*i), q)
                    .width(60)
                    .whisker_width(0.6)
                    .style(BLUE_LINE.stroke_width(2))
            }))?
            .label("runs: quartiles, whiskers at 1.5 IQR")
            .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 22, y + 6)], BLUE_LINE.stroke_width(2)));
        let means: Vec<(i32, f64)> = types
            .iter()
            .enumerate()
            .filter(|(_, (_, v))| !v.is_empty())
            .map(|(i, (_, v))| (i as i32, v.iter().sum::<f64>() / v.len() as f64))
            .collect();
        chart
            .draw_series(
                means.iter().map(|&(i, m)| Circle::new((SegmentValue::CenterOf(i), m as f32), 5, BLACK.filled())),
            )?
            .label("mean of the runs")
            .legend(|(x, y)| Circle::new((x + 11, y), 5, BLACK.filled()));
        let marked: Vec<(i32, f64)> = marks.iter().enumerate().filter_map(|(i, m)| m.map(|m| (i as i32, m))).collect();
        if !marked.is_empty() {
            chart
                .draw_series(marked.iter().map(|&(i, m)| {
                    let c = chart_bar_ends(i);
                    PathElement::new(vec![(c.0, m as f32), (c.1, m as f32)], PAPER_MARK.stroke_width(4))
                }))?
                .label("paper (mean over 500 runs)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], PAPER_MARK.stroke_width(4)));
            chart.draw_series(marked.iter().map(|&(i, m)| {
                Text::new(
                    format!("paper {m:.1}"),
                    (SegmentValue::Exact(i), m as f32 + (hi - lo) as f32 * 0.012),
                    font(13),
                )
            }))?;
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
    })
}

/// The ends of a paper mark across segment `i`: from its left edge to its centre's right.
fn chart_bar_ends(i: i32) -> (SegmentValue<i32>, SegmentValue<i32>) {
    (SegmentValue::Exact(i), SegmentValue::Exact(i + 1))
}

/// The α experiment: delivered volume against `α`, one point per value as `(α, mean, low, high)`
/// with the 95 % interval `[low, high]` drawn as a band.
pub fn alpha_chart(points: &[ChartPoint], path: impl AsRef<Path>) -> Result<(), RenderError> {
    let points = finite_sorted(points);
    if points.is_empty() {
        return Err(RenderError::Empty("no α values to chart"));
    }
    let x_min = points[0].0.min(0.0);
    let x_max = points[points.len() - 1].0.max(1.0);
    let lo = points.iter().map(interval_low).fold(f64::INFINITY, f64::min);
    let hi = points.iter().map(interval_high).fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = padded(lo.min(0.0), hi);
    let lo = lo.max(0.0).min(lo + (hi - lo) * 0.05);
    write_chart(path.as_ref(), "the α chart", |root| {
        let x_tick = |v: &f64| format!("{v:.1}");
        let y_tick = tick_label(hi - lo);
        let mut chart = xy_chart(
            root,
            "Delivered volume against α",
            Axis { range: x_min..x_max, desc: "α (weight of the interactive satisfaction)", tick: &x_tick },
            Axis { range: lo..hi, desc: "delivered volume", tick: &y_tick },
        )?;
        let band = (0.22, Some("95 % interval"));
        draw_band_line(&mut chart, &points, BLUE_LINE, band, "mean delivered volume".into())?;
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight)
    })
}

/// A sweep's chart: `measure` against `key`, one line per combination of the other keys, each
/// `(label, points)` with points `(x, mean, low, high)`, the 95 % interval `[low, high]` drawn as
/// a band.
pub fn measure_chart(key: &str, measure: &str, lines: &[ChartLine], path: impl AsRef<Path>) -> Result<(), RenderError> {
    let mut lines: Vec<ChartLine> =
        lines.iter().map(|(l, pts)| (l.clone(), finite_sorted(pts))).filter(|(_, pts)| !pts.is_empty()).collect();
    if lines.is_empty() {
        return Err(RenderError::Empty("no points to chart"));
    }
    let all = || lines.iter().flat_map(|(_, pts)| pts.iter());
    let (x_lo, x_hi) =
        padded(all().map(|p| p.0).fold(f64::INFINITY, f64::min), all().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max));
    let (y_lo, y_hi) = padded(
        all().map(interval_low).fold(f64::INFINITY, f64::min),
        all().map(interval_high).fold(f64::NEG_INFINITY, f64::max),
    );
    lines.truncate(LINE_COLOURS.len() * 3);
    let caption = format!("{measure} against {key}");
    let y_desc = format!("{measure} (mean, 95 % interval)");
    write_chart(path.as_ref(), "the sweep chart", |root| {
        let x_tick = tick_label(x_hi - x_lo);
        let y_tick = tick_label(y_hi - y_lo);
        let x = Axis { range: x_lo..x_hi, desc: key, tick: &x_tick };
        let y = Axis { range: y_lo..y_hi, desc: &y_desc, tick: &y_tick };
        let mut chart = xy_chart(root, &caption, x, y)?;
        for (k, (label, pts)) in lines.iter().enumerate() {
            let name = if label.is_empty() { measure.to_owned() } else { label.clone() };
            draw_band_line(&mut chart, pts, LINE_COLOURS[k % LINE_COLOURS.len()], (0.18, None), name)?;
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_marks_follow_the_improvements() {
        let marks = paper_corridor_marks();
        let values: Vec<f64> = marks.iter().map(|m| (m.1 * 10.0).round() / 10.0).collect();
        assert_eq!(values, vec![226.0, 212.7, 195.3, 186.5]);
        assert_eq!(marks[3].0, "repulsion");
    }

    #[test]
    fn long_runs_are_drawn_as_window_means() {
        let points: Vec<(f64, f64)> = (0..10_001).map(|i| (i as f64, (i % 2) as f64)).collect();
        let means = window_means(&points);
        assert!(means.len() <= MAX_POINTS);
        assert_eq!(window(points.len()), 21);
        assert_eq!(means[0], (10.0, 10.0 / 21.0));
        let short = [(0.0, 1.0), (1.0, 3.0)];
        assert_eq!(window_means(&short), short.to_vec());
    }

    #[test]
    fn a_sweep_chart_writes_a_png_and_refuses_an_empty_chart() {
        let dir = std::env::temp_dir().join(format!("altruist-sweep-chart-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("c.png");
        let lines = vec![
            ("robots.count=50".to_string(), vec![(0.0, 10.0, 8.0, 12.0), (0.5, 14.0, 12.0, 16.0)]),
            ("robots.count=100".to_string(), vec![(0.0, 20.0, 18.0, 22.0), (0.5, 21.0, 19.0, 23.0)]),
        ];
        measure_chart("model.alpha", "delivered", &lines, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        assert!(measure_chart("a", "b", &[("x".into(), vec![])], dir.join("e.png")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
