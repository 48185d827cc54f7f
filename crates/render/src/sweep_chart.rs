//! A sweep's chart: one measure against the first varied key, one line per combination of the
//! other keys, each point the mean with its 95 % interval as a band.

use std::path::Path;

use plotters::prelude::*;

use crate::RenderError;
use crate::charts::{padded, tick_label, write_chart};
use crate::plot::font;

/// Line colours (Okabe–Ito), reused in turn.
const COLOURS: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

/// A point of a sweep chart: `(x, mean, low, high)`.
pub type ChartPoint = (f64, f64, f64, f64);

/// One line of a sweep chart: its label and points.
pub type ChartLine = (String, Vec<ChartPoint>);

/// `measure` against `key`: each line is `(label, points)` with points `(x, mean, low, high)`.
pub fn measure_chart(key: &str, measure: &str, lines: &[ChartLine], path: impl AsRef<Path>) -> Result<(), RenderError> {
    let mut lines: Vec<ChartLine> = lines
        .iter()
        .map(|(l, pts)| {
            let mut pts: Vec<_> = pts.iter().copied().filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            (l.clone(), pts)
        })
        .filter(|(_, pts)| !pts.is_empty())
        .collect();
    if lines.is_empty() {
        return Err(RenderError::Empty("no points to chart"));
    }
    let lo_of = |p: &ChartPoint| if p.2.is_finite() { p.2.min(p.1) } else { p.1 };
    let hi_of = |p: &ChartPoint| if p.3.is_finite() { p.3.max(p.1) } else { p.1 };
    let all = || lines.iter().flat_map(|(_, pts)| pts.iter());
    let (x_lo, x_hi) =
        padded(all().map(|p| p.0).fold(f64::INFINITY, f64::min), all().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max));
    let (y_lo, y_hi) =
        padded(all().map(lo_of).fold(f64::INFINITY, f64::min), all().map(hi_of).fold(f64::NEG_INFINITY, f64::max));
    lines.truncate(COLOURS.len() * 3);
    let caption = format!("{measure} against {key}");
    write_chart(path.as_ref(), "the sweep chart", |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(caption, font(24))
            .margin(18)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)?;
        let x_tick = tick_label(x_hi - x_lo);
        let y_tick = tick_label(y_hi - y_lo);
        chart
            .configure_mesh()
            .x_desc(key)
            .y_desc(format!("{measure} (mean, 95 % interval)"))
            .x_label_formatter(&x_tick)
            .y_label_formatter(&y_tick)
            .label_style(font(14))
            .axis_desc_style(font(17))
            .light_line_style(RGBColor(244, 244, 244))
            .draw()?;
        for (k, (label, pts)) in lines.iter().enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            let band: Vec<(f64, f64)> =
                pts.iter().map(|p| (p.0, hi_of(p))).chain(pts.iter().rev().map(|p| (p.0, lo_of(p)))).collect();
            chart.draw_series(std::iter::once(Polygon::new(band, colour.mix(0.18).filled())))?;
            let name = if label.is_empty() { measure.to_owned() } else { label.clone() };
            chart
                .draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), colour.stroke_width(2)))?
                .label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], colour.stroke_width(3)));
            chart.draw_series(pts.iter().map(|p| Circle::new((p.0, p.1), 4, colour.filled())))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(font(14))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(150, 150, 150))
            .draw()?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_a_png_and_refuses_an_empty_chart() {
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
