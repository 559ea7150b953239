//! The thesis' result figures, drawn from run outputs as SVG pictures.
//!
//! A comparison is easier to judge on a figure than in a table: the thesis shows its results as
//! the yaw rate against its reference, the path through the obstacle avoidance, the side slip
//! and the actuators over time. [`plot_runs`] reads the `trace.csv` of one or more runs (columns
//! by name, see docs/file-formats.md, "Outputs") and overlays them, one colour per run and a legend, in
//! these files:
//!
//! | file | what | when |
//! |---|---|---|
//! | `yaw_rate.svg` | r [rad/s] vs t, and the first run's r_ref (dashed grey) | always |
//! | `path.svg` | y vs x \[m\], the first run's reference path (dashed grey) and the obstacle | always |
//! | `side_slip.svg` | β \[deg\] vs t | always |
//! | `steering.svg` | δ_1..δ_4 \[deg\] vs t, one panel per wheel | always |
//! | `torque.svg` | T_1..T_4 [N m] vs t, one panel per wheel | always |
//! | `suspension.svg` | active suspension forces \[N\] vs t, one panel per wheel | a run has a non-zero one |
//! | `roll_pitch.svg` | roll and pitch \[deg\] vs t, one panel each | a run has a non-zero one |
//! | `theta_norm.svg` | ‖θ‖_F vs t of the runs that report it | a run has a non-zero one |
//!
//! The legend sits in a column of its own right of the panels, so it never hides a curve. Every
//! series is one SVG `<polyline>` (and every legend entry one more, in the series' colour),
//! decimated to at most [`MAX_POINTS`] points (the first and the last kept). The output is
//! deterministic: the same traces give the same bytes (integer pixel coordinates, no clock, no
//! hash order). Text is left to the SVG viewer's `sans-serif` font: no system font is read.
//!
//! # Examples
//! ```
//! use supervisor::tools::plot::{Run, plot_runs};
//! let dir = tempfile::tempdir().unwrap();
//! let cols = supervisor::tools::plot::COLUMNS.join(",");
//! let row = |t: f64| supervisor::tools::plot::COLUMNS.iter()
//!     .map(|c| if *c == "t" { t.to_string() } else { "0".to_string() })
//!     .collect::<Vec<_>>().join(",");
//! std::fs::write(dir.path().join("trace.csv"), format!("{cols}\n{}\n{}\n", row(0.0), row(1.0))).unwrap();
//! let runs = [Run { label: "open loop".into(), dir: dir.path().to_path_buf() }];
//! let written = plot_runs(&runs, &dir.path().join("fig"), "doc", None).unwrap();
//! assert_eq!(written.len(), 5); // nothing non-zero: no suspension, roll/pitch or θ figure
//! assert!(written[0].ends_with("yaw_rate.svg"));
//! ```

use plotters::coord::Shift;
use plotters::prelude::*;
use simulation::record::TRACE_FILE;
use simulation::record::reader::{Columns, TraceError, TraceReader};
use std::path::{Path, PathBuf};

/// A run to plot: its output directory (holding `trace.csv`) and its name in the legends.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Run {
    /// The legend's name for the run, e.g. `"adaptive"`.
    pub label: String,
    /// The run's output directory, which holds `trace.csv`.
    pub dir: PathBuf,
}

/// Why the figures could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// No run was given.
    #[error("no run to plot")]
    NoRuns,
    /// A run's `trace.csv` could not be read: missing or unreadable, rows of unequal length, a
    /// column the figures need not in the header, a field not a finite number, no rows.
    #[error(transparent)]
    Trace(#[from] TraceError),
    /// The obstacle box is not finite or has a minimum above its maximum.
    #[error("bad obstacle box {0:?}: expected finite [x_min, x_max, y_min, y_max], min ≤ max")]
    BadObstacle([f64; 4]),
    /// The output directory could not be created.
    #[error("{dir}: cannot create the output directory: {source}")]
    OutputDir {
        /// The directory the figures go to.
        dir: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A figure could not be drawn (its values span no drawable range, or the plotting library
    /// failed).
    #[error("{file}: cannot draw the figure: {reason}")]
    Draw {
        /// The figure file.
        file: String,
        /// What went wrong.
        reason: String,
    },
    /// A figure file could not be written.
    #[error("{file}: cannot write the figure: {source}")]
    Write {
        /// The figure file.
        file: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

/// The most points drawn per series; longer series are decimated evenly, keeping the first and
/// the last point.
pub const MAX_POINTS: usize = 2000;

/// The `trace.csv` columns the figures read, by name; a trace without one of them is refused.
pub const COLUMNS: [&str; 23] = [
    "t",
    "x",
    "y",
    "yaw_rate",
    "yaw_rate_ref",
    "x_ref",
    "y_ref",
    "side_slip",
    "roll",
    "pitch",
    "steer_1",
    "steer_2",
    "steer_3",
    "steer_4",
    "torque_1",
    "torque_2",
    "torque_3",
    "torque_4",
    "suspension_force_1",
    "suspension_force_2",
    "suspension_force_3",
    "suspension_force_4",
    "theta_norm",
];

const WHEELS: [&str; 4] = [
    "wheel 1 (front left)",
    "wheel 2 (front right)",
    "wheel 3 (rear left)",
    "wheel 4 (rear right)",
];

/// One colour per run (Tableau 10 without its grey, which is the reference's).
const PALETTE: [RGBColor; 9] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
/// The reference's colour; its polylines are made dashed after drawing (the SVG backend has no
/// dash style), found by this colour, which nothing else uses.
const REFERENCE: RGBColor = RGBColor(96, 96, 96);
const REFERENCE_STROKE: &str = "stroke=\"#606060\"";
const OBSTACLE_FILL: RGBAColor = RGBAColor(0, 0, 0, 0.15);
const OBSTACLE_EDGE: RGBColor = RGBColor(0, 0, 0);
const FONT: &str = "sans-serif";

/// Reads every run's `trace.csv` and writes the figures (see the module doc) into `out_dir`,
/// created if needed, with `title` in every figure's title; `obstacle` is a box
/// `[x_min, x_max, y_min, y_max]` in m drawn on the path figure. Returns the files written, in
/// the module doc's order. Existing files of those names are replaced; a figure that is skipped
/// (no non-zero value) is not removed if an earlier call left one.
pub fn plot_runs(
    runs: &[Run],
    out_dir: &Path,
    title: &str,
    obstacle: Option<[f64; 4]>,
) -> Result<Vec<PathBuf>, PlotError> {
    if runs.is_empty() {
        return Err(PlotError::NoRuns);
    }
    if let Some(b) = obstacle
        && (b.iter().any(|v| !v.is_finite()) || b[0] > b[1] || b[2] > b[3])
    {
        return Err(PlotError::BadObstacle(b));
    }
    let traces = runs
        .iter()
        .map(|r| Trace::read(&r.dir.join(TRACE_FILE)))
        .collect::<Result<Vec<_>, _>>()?;
    std::fs::create_dir_all(out_dir).map_err(|source| PlotError::OutputDir {
        dir: out_dir.display().to_string(),
        source,
    })?;
    let labels: Vec<&str> = runs.iter().map(|r| r.label.as_str()).collect();
    let mut written = Vec::new();
    for figure in figures(&traces, &labels, title, obstacle) {
        let file = out_dir.join(figure.file_name);
        let svg = render(&figure).map_err(|reason| PlotError::Draw {
            file: file.display().to_string(),
            reason,
        })?;
        std::fs::write(&file, svg).map_err(|source| PlotError::Write {
            file: file.display().to_string(),
            source,
        })?;
        written.push(file);
    }
    Ok(written)
}

/// The columns of one trace the figures read ([`COLUMNS`]).
struct Trace {
    cols: Columns,
}

impl Trace {
    fn read(path: &Path) -> Result<Self, PlotError> {
        let cols = TraceReader::open(path)?.select(&COLUMNS)?.columns()?;
        Ok(Self { cols })
    }

    fn col(&self, c: &str) -> &[f64] {
        self.cols.get(c)
    }

    fn any_nonzero(&self, cols: &[String]) -> bool {
        cols.iter().any(|c| self.col(c).iter().any(|&v| v != 0.0))
    }

    /// (col_a · scale_a, col_b · scale_b) pairs, decimated.
    fn xy(&self, a: &str, b: &str, scale: f64) -> Vec<(f64, f64)> {
        decimate(self.col(a), self.col(b), scale)
    }
}

/// The names of a per-wheel group's four columns.
fn wheel_columns(group: &str) -> Vec<String> {
    (1..=4).map(|w| format!("{group}_{w}")).collect()
}

/// At most `MAX_POINTS` evenly spaced points of (x, y·scale), the first and the last included.
fn decimate(x: &[f64], y: &[f64], scale: f64) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    let point = |i: usize| (x[i], y[i] * scale);
    if n <= MAX_POINTS {
        return (0..n).map(point).collect();
    }
    // Integer arithmetic: the same indices on every machine.
    (0..MAX_POINTS)
        .map(|k| point((k * (n - 1) + (MAX_POINTS - 1) / 2) / (MAX_POINTS - 1)))
        .collect()
}

struct Series {
    color: RGBColor,
    points: Vec<(f64, f64)>,
}

struct Panel {
    caption: Option<String>,
    x_desc: &'static str,
    y_desc: &'static str,
    series: Vec<Series>,
    boxes: Vec<[f64; 4]>,
}

enum Swatch {
    Line(RGBColor),
    Box,
}

struct Figure {
    file_name: &'static str,
    title: String,
    /// Panels in rows × columns.
    grid: (usize, usize),
    panels: Vec<Panel>,
    legend: Vec<(String, Swatch)>,
}

fn color(run: usize) -> RGBColor {
    PALETTE[run % PALETTE.len()]
}

/// Degrees per radian, for the angles the figures show in degrees.
const DEG: f64 = 180.0 / std::f64::consts::PI;

/// The figures for these traces, in the module doc's order.
fn figures(
    traces: &[Trace],
    labels: &[&str],
    title: &str,
    obstacle: Option<[f64; 4]>,
) -> Vec<Figure> {
    let runs = Runs {
        traces,
        labels,
        title,
    };
    let mut out = vec![
        runs.yaw_rate(),
        runs.path(obstacle),
        runs.side_slip(),
        runs.steering(),
        runs.torque(),
    ];
    out.extend(runs.suspension());
    out.extend(runs.roll_pitch());
    out.extend(runs.theta_norm());
    out
}

/// A panel of series against time t.
fn time_panel(caption: Option<String>, y_desc: &'static str, series: Vec<Series>) -> Panel {
    Panel {
        caption,
        x_desc: "time t [s]",
        y_desc,
        series,
        boxes: Vec::new(),
    }
}

/// The runs the figures overlay: their traces, their legend names (in the same order) and the
/// figures' title.
struct Runs<'a> {
    traces: &'a [Trace],
    labels: &'a [&'a str],
    title: &'a str,
}

impl Runs<'_> {
    /// One legend entry per run, in its colour.
    fn legend(&self) -> Vec<(String, Swatch)> {
        self.labels
            .iter()
            .enumerate()
            .map(|(i, l)| (l.to_string(), Swatch::Line(color(i))))
            .collect()
    }

    /// One series per run of column `c` (times `scale`) against t.
    fn over_time(&self, c: &str, scale: f64) -> Vec<Series> {
        self.traces
            .iter()
            .enumerate()
            .map(|(i, tr)| Series {
                color: color(i),
                points: tr.xy("t", c, scale),
            })
            .collect()
    }

    /// A figure of one panel per wheel (2 × 2) of the per-wheel column group `group` (times
    /// `scale`) against t.
    fn wheel_figure(
        &self,
        file_name: &'static str,
        what: &str,
        group: &str,
        y_desc: &'static str,
        scale: f64,
    ) -> Figure {
        Figure {
            file_name,
            title: format!("{}: {what}", self.title),
            grid: (2, 2),
            panels: wheel_columns(group)
                .iter()
                .enumerate()
                .map(|(w, c)| time_panel(Some(WHEELS[w].into()), y_desc, self.over_time(c, scale)))
                .collect(),
            legend: self.legend(),
        }
    }

    /// `yaw_rate.svg`: r against t, and the first run's r_ref dashed grey.
    fn yaw_rate(&self) -> Figure {
        let mut series = self.over_time("yaw_rate", 1.0);
        series.push(Series {
            color: REFERENCE,
            points: self.traces[0].xy("t", "yaw_rate_ref", 1.0),
        });
        let mut legend = self.legend();
        legend.push((
            format!("reference r_ref ({})", self.labels[0]),
            Swatch::Line(REFERENCE),
        ));
        Figure {
            file_name: "yaw_rate.svg",
            title: format!("{}: yaw rate", self.title),
            grid: (1, 1),
            panels: vec![time_panel(None, "yaw rate r [rad/s]", series)],
            legend,
        }
    }

    /// `path.svg`: y against x, the first run's reference path dashed grey, and the obstacle
    /// box if there is one.
    fn path(&self, obstacle: Option<[f64; 4]>) -> Figure {
        let mut series: Vec<Series> = self
            .traces
            .iter()
            .enumerate()
            .map(|(i, tr)| Series {
                color: color(i),
                points: tr.xy("x", "y", 1.0),
            })
            .collect();
        series.push(Series {
            color: REFERENCE,
            points: self.traces[0].xy("x_ref", "y_ref", 1.0),
        });
        let mut legend = self.legend();
        legend.push((
            format!("reference path ({})", self.labels[0]),
            Swatch::Line(REFERENCE),
        ));
        if obstacle.is_some() {
            legend.push(("obstacle".into(), Swatch::Box));
        }
        Figure {
            file_name: "path.svg",
            title: format!("{}: path (axes not to scale)", self.title),
            grid: (1, 1),
            panels: vec![Panel {
                caption: None,
                x_desc: "x [m]",
                y_desc: "y [m]",
                series,
                boxes: obstacle.into_iter().collect(),
            }],
            legend,
        }
    }

    /// `side_slip.svg`: β in degrees against t.
    fn side_slip(&self) -> Figure {
        Figure {
            file_name: "side_slip.svg",
            title: format!("{}: side slip", self.title),
            grid: (1, 1),
            panels: vec![time_panel(
                None,
                "side slip β [deg]",
                self.over_time("side_slip", DEG),
            )],
            legend: self.legend(),
        }
    }

    /// `steering.svg`: the road-wheel angles δ_1..δ_4 in degrees against t.
    fn steering(&self) -> Figure {
        self.wheel_figure(
            "steering.svg",
            "road-wheel angles",
            "steer",
            "steer δ [deg]",
            DEG,
        )
    }

    /// `torque.svg`: the wheel drive torques T_1..T_4 against t.
    fn torque(&self) -> Figure {
        self.wheel_figure(
            "torque.svg",
            "wheel drive torques",
            "torque",
            "torque T [N m]",
            1.0,
        )
    }

    /// `suspension.svg`: the active suspension forces against t, if a run has a non-zero one.
    fn suspension(&self) -> Option<Figure> {
        let suspension = wheel_columns("suspension_force");
        self.traces
            .iter()
            .any(|tr| tr.any_nonzero(&suspension))
            .then(|| {
                self.wheel_figure(
                    "suspension.svg",
                    "active suspension forces",
                    "suspension_force",
                    "force [N]",
                    1.0,
                )
            })
    }

    /// `roll_pitch.svg`: roll and pitch in degrees against t, one panel each, if a run has a
    /// non-zero one.
    fn roll_pitch(&self) -> Option<Figure> {
        if !self
            .traces
            .iter()
            .any(|tr| tr.any_nonzero(&["roll".into(), "pitch".into()]))
        {
            return None;
        }
        Some(Figure {
            file_name: "roll_pitch.svg",
            title: format!("{}: roll and pitch", self.title),
            grid: (2, 1),
            panels: vec![
                time_panel(
                    Some("roll (> 0 lifts the left side)".into()),
                    "roll φ [deg]",
                    self.over_time("roll", DEG),
                ),
                time_panel(
                    Some("pitch (> 0 nose down)".into()),
                    "pitch θ [deg]",
                    self.over_time("pitch", DEG),
                ),
            ],
            legend: self.legend(),
        })
    }

    /// `theta_norm.svg`: ‖θ‖_F against t of the runs that report a θ (the others write zeros),
    /// in the runs' colours; none if no run does.
    fn theta_norm(&self) -> Option<Figure> {
        let with_theta: Vec<usize> = (0..self.traces.len())
            .filter(|&i| self.traces[i].any_nonzero(&["theta_norm".into()]))
            .collect();
        if with_theta.is_empty() {
            return None;
        }
        Some(Figure {
            file_name: "theta_norm.svg",
            title: format!("{}: adaptive allocation parameters", self.title),
            grid: (1, 1),
            panels: vec![time_panel(
                None,
                "‖θ‖_F",
                with_theta
                    .iter()
                    .map(|&i| Series {
                        color: color(i),
                        points: self.traces[i].xy("t", "theta_norm", 1.0),
                    })
                    .collect(),
            )],
            legend: with_theta
                .iter()
                .map(|&i| (self.labels[i].to_string(), Swatch::Line(color(i))))
                .collect(),
        })
    }
}

/// The axis range of some values: their span plus 5 % each side; a span of nothing gets ±1 (or
/// ±5 % of the value) so that flat series stay drawable.
fn range(values: impl Iterator<Item = f64>) -> Result<std::ops::Range<f64>, String> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !(lo.is_finite() && hi.is_finite()) {
        return Err("no values".into());
    }
    let span = hi - lo;
    let pad = if span > 1e-9 * lo.abs().max(hi.abs()) {
        0.05 * span
    } else if lo.abs() > 0.0 {
        0.05 * lo.abs()
    } else {
        1.0
    };
    let (a, b) = (lo - pad, hi + pad);
    if a.is_finite() && b.is_finite() && a < b {
        Ok(a..b)
    } else {
        Err(format!("values from {lo} to {hi} span no drawable range"))
    }
}

/// Decimals enough for ticks over `range` (ticks are 1, 2 or 5 times a power of ten apart,
/// about a tenth of the range).
fn decimals(range: &std::ops::Range<f64>) -> usize {
    let span = range.end - range.start;
    (2.0 - span.log10().floor()).clamp(0.0, 12.0) as usize
}

/// A tick value with at most `decimals` decimals, trailing zeros dropped, never `-0`.
fn tick_label(v: f64, decimals: usize) -> String {
    let mut s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.truncate(s.trim_end_matches('0').trim_end_matches('.').len());
    }
    if s == "-0" { "0".into() } else { s }
}

const PANEL_W: u32 = 900;
const PANEL_H: u32 = 540;
const GRID_PANEL_W: u32 = 560;
const GRID_PANEL_H: u32 = 340;
const TITLE_H: u32 = 44;
const LEGEND_LINE_H: i32 = 24;

/// The figure as SVG text; errors are the plotting library's, as text.
fn render(fig: &Figure) -> Result<String, String> {
    let (rows, cols) = fig.grid;
    let pw = if cols == 1 { PANEL_W } else { GRID_PANEL_W };
    let ph = if rows == 1 { PANEL_H } else { GRID_PANEL_H };
    // The legend column: wide enough for the longest label (about 0.6 em a character).
    let longest = fig
        .legend
        .iter()
        .map(|(l, _)| l.chars().count())
        .max()
        .unwrap_or(0);
    let legend_w = (70 + 9 * longest as u32).clamp(160, 480);
    let width = pw * cols as u32 + legend_w;
    let height = TITLE_H + ph * rows as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let body = root
            .titled(&fig.title, (FONT, 24))
            .map_err(|e| e.to_string())?;
        let (plots, legend) = body.split_horizontally(width - legend_w);
        for (panel, area) in fig
            .panels
            .iter()
            .zip(plots.split_evenly((rows, cols)).iter())
        {
            draw_panel(panel, area)?;
        }
        draw_legend(&fig.legend, &legend)?;
        root.present().map_err(|e| e.to_string())?;
    }
    // Dashed reference lines (and their legend swatch).
    Ok(svg.replace(
        REFERENCE_STROKE,
        &format!("{REFERENCE_STROKE} stroke-dasharray=\"9 5\""),
    ))
}

fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    let xs = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .chain(panel.boxes.iter().flat_map(|b| [b[0], b[1]]));
    let ys = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .chain(panel.boxes.iter().flat_map(|b| [b[2], b[3]]));
    let x_range = range(xs)?;
    let y_range = range(ys)?;
    let (x_decimals, y_decimals) = (decimals(&x_range), decimals(&y_range));
    let x_label = |v: &f64| tick_label(*v, x_decimals);
    let y_label = |v: &f64| tick_label(*v, y_decimals);
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(12)
        .margin_right(24)
        .x_label_area_size(48)
        .y_label_area_size(78);
    if let Some(caption) = &panel.caption {
        builder.caption(caption, (FONT, 18));
    }
    let mut chart = builder
        .build_cartesian_2d(x_range, y_range)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(panel.x_desc)
        .y_desc(panel.y_desc)
        .axis_desc_style((FONT, 16))
        .label_style((FONT, 14))
        .x_labels(10)
        .y_labels(8)
        .x_label_formatter(&x_label)
        .y_label_formatter(&y_label)
        .bold_line_style(RGBColor(225, 225, 225))
        .light_line_style(RGBColor(245, 245, 245))
        .draw()
        .map_err(|e| e.to_string())?;
    for b in &panel.boxes {
        let corners = [(b[0], b[2]), (b[1], b[3])];
        chart
            .draw_series(std::iter::once(Rectangle::new(
                corners,
                OBSTACLE_FILL.filled(),
            )))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                corners,
                OBSTACLE_EDGE.stroke_width(1),
            )))
            .map_err(|e| e.to_string())?;
    }
    for s in &panel.series {
        chart
            .draw_series(LineSeries::new(
                s.points.iter().copied(),
                s.color.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn draw_legend<DB: DrawingBackend>(
    entries: &[(String, Swatch)],
    area: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    let x0 = 8;
    let mut y = 40;
    for (label, swatch) in entries {
        match swatch {
            Swatch::Line(c) => area
                .draw(&PathElement::new(
                    vec![(x0, y), (x0 + 34, y)],
                    c.stroke_width(3),
                ))
                .map_err(|e| e.to_string())?,
            Swatch::Box => {
                let corners = [(x0 + 6, y - 8), (x0 + 28, y + 8)];
                area.draw(&Rectangle::new(corners, OBSTACLE_FILL.filled()))
                    .map_err(|e| e.to_string())?;
                area.draw(&Rectangle::new(corners, OBSTACLE_EDGE.stroke_width(1)))
                    .map_err(|e| e.to_string())?;
            }
        }
        area.draw(&Text::new(
            label.clone(),
            (x0 + 44, y),
            (FONT, 16)
                .into_font()
                .color(&BLACK)
                .pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Left,
                    plotters::style::text_anchor::VPos::Center,
                )),
        ))
        .map_err(|e| e.to_string())?;
        y += LEGEND_LINE_H;
    }
    Ok(())
}
