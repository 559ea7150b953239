//! One sine-with-dwell run drawn the way FMVSS 126's Figure 1 reads it: the processed
//! steering-wheel angle above, the processed yaw rate below, with the criteria's instants and
//! limits marked (BOS, COS, ψ̇_peak, COS + 1.00 s with 35 % of ψ̇_peak, COS + 1.75 s with 20 %).
//!
//! The general figures of `supervisor plot` show the raw trace; this one shows what the criteria
//! read, so a reader can see why a run passed or failed: the yaw rate must be inside the 35 %
//! band at the first marker and inside the 20 % band at the second.

use super::criteria::{self, Metrics, RATIO_TIME_1_00, RATIO_TIME_1_75};
use super::processing::Processed;
use super::{EscError, TraceSignals};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

/// The figure's file name, in the series' figure directory.
pub const FILE: &str = "sine_with_dwell.svg";

const FONT: &str = "sans-serif";
const WIDTH: u32 = 1100;
const HEIGHT: u32 = 760;
const RUN: RGBColor = RGBColor(31, 119, 180);
const MARK: RGBColor = RGBColor(214, 39, 40);
const LIMIT: RGBColor = RGBColor(96, 96, 96);

/// Draws the run in `run_dir` (its `trace.csv`) into `out_dir/`[`FILE`] with `title`; `None`
/// when the run gives no criteria (nothing to mark: the general figures still show it).
pub fn draw(run_dir: &Path, out_dir: &Path, title: &str) -> Result<Option<PathBuf>, EscError> {
    let trace = TraceSignals::read(run_dir)?;
    let Ok((m, _, p)) = criteria::judge(&trace.signals, &criteria::Limits::light_vehicle(), false)
    else {
        return Ok(None);
    };
    std::fs::create_dir_all(out_dir).map_err(|source| EscError::Write {
        path: out_dir.display().to_string(),
        source,
    })?;
    let file = out_dir.join(FILE);
    let svg = render(&p, &m, title).map_err(|reason| EscError::Draw {
        file: file.display().to_string(),
        reason,
    })?;
    std::fs::write(&file, svg).map_err(|source| EscError::Write {
        path: file.display().to_string(),
        source,
    })?;
    Ok(Some(file))
}

/// Every `step`-th point of (t, scale·y), and the last.
fn points(t: &[f64], y: &[f64], scale: f64) -> Vec<(f64, f64)> {
    let step = (t.len() / 1500).max(1);
    let mut out: Vec<(f64, f64)> = (0..t.len())
        .step_by(step)
        .map(|i| (t[i], scale * y[i]))
        .collect();
    if let (Some(&lt), Some(&ly)) = (t.last(), y.last())
        && !(t.len() - 1).is_multiple_of(step)
    {
        out.push((lt, scale * ly));
    }
    out
}

/// The range of `values` with 8 % headroom either side.
fn span(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    let pad = ((hi - lo) * 0.08).max(1e-3);
    (lo - pad)..(hi + pad)
}

/// The figure: the processed steering-wheel angle above, the processed yaw rate below.
fn render(p: &Processed, m: &Metrics, title: &str) -> Result<String, String> {
    let s = &p.signals;
    let deg = 180.0 / std::f64::consts::PI;
    let steering = points(&s.t, &s.steering_wheel, deg);
    let yaw = points(&s.t, &s.yaw_rate, deg);
    let t_range = s.t[0]..s.t[s.t.len() - 1];
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let body = root.titled(title, (FONT, 22)).map_err(|e| e.to_string())?;
        let (top, bottom) = body.split_vertically(HEIGHT * 2 / 5);
        draw_steering(&top, &steering, t_range.clone(), m)?;
        draw_yaw_rate(&bottom, &yaw, t_range, m, m.first_peak_yaw_rate * deg)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// The steering-wheel angle \[deg\] against t, with BOS and COS marked.
fn draw_steering<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    steering: &[(f64, f64)],
    t_range: std::ops::Range<f64>,
    m: &Metrics,
) -> Result<(), String> {
    let cos = m.completion_of_steer;
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .margin_right(28)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .caption("steering-wheel angle (processed, S7.11)", (FONT, 17))
        .build_cartesian_2d(t_range, span(steering.iter().map(|p| p.1).chain([0.0])))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("time t [s]")
        .y_desc("δ_SW [deg]")
        .axis_desc_style((FONT, 15))
        .label_style((FONT, 13))
        .light_line_style(RGBColor(245, 245, 245))
        .draw()
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(LineSeries::new(
            steering.iter().copied(),
            RUN.stroke_width(2),
        ))
        .map_err(|e| e.to_string())?;
    let y = chart.y_range();
    for (at, label) in [(m.beginning_of_steer, "BOS"), (cos, "COS")] {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(at, y.start), (at, y.end)],
                MARK.stroke_width(1),
            )))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(std::iter::once(Text::new(
                label.to_string(),
                (at, y.end),
                (FONT, 14).into_font().color(&MARK),
            )))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// The yaw rate \[deg/s\] against t, with ψ̇_peak (`peak`) and the two criteria's instants and
/// bands.
fn draw_yaw_rate<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    yaw: &[(f64, f64)],
    t_range: std::ops::Range<f64>,
    m: &Metrics,
    peak: f64,
) -> Result<(), String> {
    let cos = m.completion_of_steer;
    let marks = [
        (
            cos + RATIO_TIME_1_00,
            criteria::YAW_RATIO_LIMIT_1_00,
            "COS + 1.00 s",
        ),
        (
            cos + RATIO_TIME_1_75,
            criteria::YAW_RATIO_LIMIT_1_75,
            "COS + 1.75 s",
        ),
    ];
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .margin_right(28)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .caption(
            format!(
                "yaw rate (processed): ψ̇_peak {peak:.1} deg/s; r(COS + 1.00 s)/ψ̇_peak = \
                 {:.3} (≤ 0.35), r(COS + 1.75 s)/ψ̇_peak = {:.3} (≤ 0.20)",
                m.ratio_1_00, m.ratio_1_75
            ),
            (FONT, 17),
        )
        .build_cartesian_2d(
            t_range.clone(),
            span(yaw.iter().map(|p| p.1).chain([0.0, peak])),
        )
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("time t [s]")
        .y_desc("r [deg/s]")
        .axis_desc_style((FONT, 15))
        .label_style((FONT, 13))
        .light_line_style(RGBColor(245, 245, 245))
        .draw()
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(LineSeries::new(yaw.iter().copied(), RUN.stroke_width(2)))
        .map_err(|e| e.to_string())?;
    let y = chart.y_range();
    for (at, fraction, label) in marks {
        // The band the yaw rate must be inside from this instant (S5.2.1, S5.2.2): up to
        // the fraction of ψ̇_peak on the peak's side.
        chart
            .draw_series(DashedLineSeries::new(
                [(at, fraction * peak), (t_range.end, fraction * peak)],
                6,
                4,
                LIMIT.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(at, y.start), (at, y.end)],
                MARK.stroke_width(1),
            )))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{label}: {:.0} % ", fraction * 100.0),
                (at, y.end),
                (FONT, 14)
                    .into_font()
                    .color(&MARK)
                    .pos(Pos::new(HPos::Right, VPos::Top)),
            )))
            .map_err(|e| e.to_string())?;
    }
    chart
        .draw_series(std::iter::once(Circle::new(
            (m.first_peak_time, peak),
            5,
            MARK.filled(),
        )))
        .map_err(|e| e.to_string())?;
    Ok(())
}
