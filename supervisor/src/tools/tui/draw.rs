//! Drawing: one frame of the monitor as a pure function of its [`MonitorView`], so that
//! ratatui's `TestBackend` renders exactly what a terminal shows.
//!
//! The frame: a title with the panel tabs, the run's progress, the panel's plots (ratatui's
//! `Chart`, Braille line plots), a status line with the newest row's numbers, and the keys.

use super::view::{MonitorView, Panel, RunEnd};
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Block, Chart, Dataset, Gauge, GraphType, Paragraph, Tabs};

/// The wheels' colours, 1 front left to 4 rear right.
const WHEEL_COLOURS: [Color; 4] = [Color::Cyan, Color::Magenta, Color::Yellow, Color::Green];
/// The wheels' names in legends.
const WHEEL_NAMES: [&str; 4] = ["1 FL", "2 FR", "3 RL", "4 RR"];

/// The keys, as the bottom line lists them.
pub const KEYS_HELP: &str =
    "p/space pause view · Tab/←/→ or 1-3 switch panel · q/Esc quit (the run goes on)";

/// Draws one frame of `view`.
pub fn draw(frame: &mut Frame, view: &MonitorView) {
    let [title, progress, body, status, keys] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Length(1),
        Constraint::Min(4),
        Constraint::Length(1),
        Constraint::Length(1),
    ])
    .areas(frame.area());
    draw_title(frame, title, view);
    draw_progress(frame, progress, view);
    match view.panel {
        Panel::Vehicle => draw_vehicle(frame, body, view),
        Panel::Actuators => draw_actuators(frame, body, view),
        Panel::Controller => draw_controller(frame, body, view),
    }
    draw_status(frame, status, view);
    frame.render_widget(
        Paragraph::new(KEYS_HELP).style(Style::new().fg(Color::DarkGray)),
        keys,
    );
}

fn draw_title(frame: &mut Frame, area: Rect, view: &MonitorView) {
    let run = &view.run;
    let name = format!(
        " {} · {} controller · {} ",
        run.scenario, run.controller, run.out_dir
    );
    let tabs_width = Panel::ALL
        .iter()
        .map(|p| p.title().len() as u16 + 3)
        .sum::<u16>()
        + 1;
    let [left, right] =
        Layout::horizontal([Constraint::Min(10), Constraint::Length(tabs_width)]).areas(area);
    frame.render_widget(
        Paragraph::new(Line::from(vec![
            Span::styled(
                " vdyn monitor ",
                Style::new().add_modifier(Modifier::REVERSED),
            ),
            Span::raw(name),
        ])),
        left,
    );
    let selected = Panel::ALL
        .iter()
        .position(|&p| p == view.panel)
        .unwrap_or(0);
    frame.render_widget(
        Tabs::new(Panel::ALL.map(|p| p.title()))
            .select(selected)
            .highlight_style(Style::new().fg(Color::Black).bg(Color::Cyan)),
        right,
    );
}

fn draw_progress(frame: &mut Frame, area: Rect, view: &MonitorView) {
    let latest = view.live.latest;
    let (step, time) = latest.map_or((0, 0.0), |l| (l.step, l.time));
    let (state, colour) = match &view.end {
        RunEnd::Running if latest.is_none() => {
            ("waiting for the first row".to_string(), Color::Blue)
        }
        RunEnd::Running => ("running".to_string(), Color::Blue),
        RunEnd::Completed => ("the run completed; q quits".to_string(), Color::Green),
        RunEnd::Stopped => (
            "the run stopped early (see its summary.json); q quits".to_string(),
            Color::Red,
        ),
        RunEnd::Gone(why) => (format!("{why}; q quits"), Color::Red),
    };
    let paused = if view.paused() {
        " · VIEW PAUSED (p resumes)"
    } else {
        ""
    };
    let label = format!(
        "step {step} of {} ({:.0} %) · t {time:.3} s · {state}{paused}",
        view.run.steps,
        view.progress() * 100.0
    );
    frame.render_widget(
        Gauge::default()
            .ratio(view.progress())
            .label(label)
            .gauge_style(Style::new().fg(colour).bg(Color::Black)),
        area,
    );
}

fn draw_status(frame: &mut Frame, area: Rect, view: &MonitorView) {
    let text = match view.shown().latest {
        None => "no row yet".to_string(),
        Some(l) => format!(
            "vx {:.2} m/s · r {:+.4} rad/s (ref {:+.4}) · β {:+.2}° · off path {:+.2} m · ‖θ‖ {:.3} · \
             step {:.2} µs · rows {} (lost {})",
            l.speed,
            l.yaw_rate,
            l.yaw_rate_ref,
            l.side_slip_deg,
            l.lateral_deviation,
            l.theta_norm,
            l.step_latency_us,
            view.received,
            view.lost
        ),
    };
    frame.render_widget(Paragraph::new(text), area);
}

/// The x axis of the time plots: 0 to the run's length.
fn time_axis(view: &MonitorView) -> Axis<'static> {
    let end = view.duration();
    Axis::default().title("t (s)").bounds([0.0, end]).labels([
        "0".to_string(),
        format!("{:.1}", end / 2.0),
        format!("{end:.1}"),
    ])
}

/// The smallest and largest y of `sets` (x of the path plots with `pick` = 0), widened by 5 %
/// and to a span of at least `min_span` around their middle.
fn bounds(sets: &[&[(f64, f64)]], pick: usize, min_span: f64) -> [f64; 2] {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in sets.iter().flat_map(|s| s.iter()) {
        let y = if pick == 0 { v.0 } else { v.1 };
        if y.is_finite() {
            lo = lo.min(y);
            hi = hi.max(y);
        }
    }
    if lo > hi {
        return [-min_span / 2.0, min_span / 2.0];
    }
    let margin = (hi - lo) * 0.05;
    let (mut lo, mut hi) = (lo - margin, hi + margin);
    if hi - lo < min_span {
        let mid = (lo + hi) / 2.0;
        lo = mid - min_span / 2.0;
        hi = mid + min_span / 2.0;
    }
    [lo, hi]
}

/// A number for an axis label: as many decimals as its span needs (never "-0.0").
fn label(v: f64, span: f64) -> String {
    let s = label_digits(v, span);
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

fn label_digits(v: f64, span: f64) -> String {
    if span >= 100.0 {
        format!("{v:.0}")
    } else if span >= 1.0 {
        format!("{v:.1}")
    } else if span >= 0.01 {
        format!("{v:.3}")
    } else {
        format!("{v:.1e}")
    }
}

fn value_axis(title: &'static str, b: [f64; 2]) -> Axis<'static> {
    let span = b[1] - b[0];
    Axis::default().title(title).bounds(b).labels([
        label(b[0], span),
        label((b[0] + b[1]) / 2.0, span),
        label(b[1], span),
    ])
}

fn line<'a>(name: &'a str, colour: Color, data: &'a [(f64, f64)]) -> Dataset<'a> {
    Dataset::default()
        .name(name)
        .marker(Marker::Braille)
        .graph_type(GraphType::Line)
        .style(Style::new().fg(colour))
        .data(data)
}

/// A chart with its legend shown whenever it fits in half the chart (ratatui hides it past a
/// quarter by default: four wheels' names would never show).
fn chart<'a>(sets: Vec<Dataset<'a>>, title: &'a str) -> Chart<'a> {
    Chart::new(sets)
        .block(Block::bordered().title(title))
        .hidden_legend_constraints((Constraint::Ratio(1, 2), Constraint::Ratio(1, 2)))
}

fn time_chart<'a>(
    view: &MonitorView,
    title: &'a str,
    y_title: &'static str,
    min_span: f64,
    sets: Vec<Dataset<'a>>,
    data: &[&[(f64, f64)]],
) -> Chart<'a> {
    chart(sets, title)
        .x_axis(time_axis(view))
        .y_axis(value_axis(y_title, bounds(data, 1, min_span)))
}

fn draw_vehicle(frame: &mut Frame, area: Rect, view: &MonitorView) {
    let s = &view.shown().series;
    let [top, bottom] =
        Layout::vertical([Constraint::Percentage(50), Constraint::Percentage(50)]).areas(area);
    let [yaw, slip] =
        Layout::horizontal([Constraint::Percentage(50), Constraint::Percentage(50)]).areas(top);
    let [path, speed] =
        Layout::horizontal([Constraint::Percentage(60), Constraint::Percentage(40)]).areas(bottom);
    frame.render_widget(
        time_chart(
            view,
            "yaw rate r and its reference r_ref",
            "rad/s",
            0.02,
            vec![
                line("r_ref", Color::Gray, &s.yaw_rate_ref),
                line("r", Color::Yellow, &s.yaw_rate),
            ],
            &[&s.yaw_rate, &s.yaw_rate_ref],
        ),
        yaw,
    );
    frame.render_widget(
        time_chart(
            view,
            "side slip β",
            "deg",
            1.0,
            vec![line("β", Color::Cyan, &s.side_slip_deg)],
            &[&s.side_slip_deg],
        ),
        slip,
    );
    // The obstacle as a closed outline.
    let outline: Vec<(f64, f64)> = view
        .run
        .obstacle
        .map(|[x0, x1, y0, y1]| vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)])
        .unwrap_or_default();
    let mut sets = vec![
        line("reference", Color::Gray, &s.path_ref),
        line("car", Color::Yellow, &s.path),
    ];
    if !outline.is_empty() {
        sets.push(line("obstacle", Color::Red, &outline));
    }
    let all: [&[(f64, f64)]; 3] = [&s.path, &s.path_ref, &outline];
    let xb = bounds(&all, 0, 10.0);
    let yb = bounds(&all, 1, 4.0);
    frame.render_widget(
        chart(sets, "path (X, Y) with the obstacle")
            .x_axis(value_axis("X (m)", xb))
            .y_axis(value_axis("Y (m)", yb)),
        path,
    );
    frame.render_widget(
        time_chart(
            view,
            "speed V_x",
            "m/s",
            1.0,
            vec![line("V_x", Color::Green, &s.speed)],
            &[&s.speed],
        ),
        speed,
    );
}

fn wheel_sets<'a>(series: &'a [Vec<(f64, f64)>; 4]) -> Vec<Dataset<'a>> {
    (0..4)
        .map(|w| line(WHEEL_NAMES[w], WHEEL_COLOURS[w], &series[w]))
        .collect()
}

fn draw_actuators(frame: &mut Frame, area: Rect, view: &MonitorView) {
    let s = &view.shown().series;
    let [steer, torque] =
        Layout::vertical([Constraint::Percentage(50), Constraint::Percentage(50)]).areas(area);
    let steer_data: Vec<&[(f64, f64)]> = s.steer_deg.iter().map(|v| v.as_slice()).collect();
    let torque_data: Vec<&[(f64, f64)]> = s.torque.iter().map(|v| v.as_slice()).collect();
    frame.render_widget(
        time_chart(
            view,
            "steering angles δ_1..δ_4 that acted",
            "deg",
            1.0,
            wheel_sets(&s.steer_deg),
            &steer_data,
        ),
        steer,
    );
    frame.render_widget(
        time_chart(
            view,
            "drive torques T_1..T_4 that acted",
            "N m",
            10.0,
            wheel_sets(&s.torque),
            &torque_data,
        ),
        torque,
    );
}

fn draw_controller(frame: &mut Frame, area: Rect, view: &MonitorView) {
    let s = &view.shown().series;
    let [theta, latency] =
        Layout::vertical([Constraint::Percentage(50), Constraint::Percentage(50)]).areas(area);
    let adaptive = view.run.controller.starts_with("adaptive");
    let theta_title = if adaptive {
        "‖θ‖_F of the adaptive allocation"
    } else {
        "‖θ‖_F (0: this controller has no θ)"
    };
    frame.render_widget(
        time_chart(
            view,
            theta_title,
            "‖θ‖",
            0.1,
            vec![line("‖θ‖", Color::Magenta, &s.theta_norm)],
            &[&s.theta_norm],
        ),
        theta,
    );
    frame.render_widget(
        time_chart(
            view,
            "wall-clock time per step between rows",
            "µs",
            1.0,
            vec![line("step", Color::Blue, &s.step_latency_us)],
            &[&s.step_latency_us],
        ),
        latency,
    );
}
