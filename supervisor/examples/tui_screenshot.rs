//! Draws the live monitor (`supervisor monitor --tui`) of the thesis' combined-fault case at
//! t = 6.5 s into ratatui's headless `TestBackend` and writes the frame as an SVG (one text
//! element per cell, the terminal's colours), the screenshot in docs/cli.md:
//!
//! ```sh
//! cargo run --release -p supervisor --example tui_screenshot -- out/monitor.svg
//! rsvg-convert -z 1.5 out/monitor.svg -o docs/monitor-tui.png
//! ```
//!
//! The samples are the run's own rows, made in this process (the plant and controller in-process)
//! and fed through the same update the live monitor uses; the step latency is this process's
//! wall-clock time per step between rows, as the run's monitor publisher measures it.

use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::buffer::Buffer;
use ratatui::style::{Color, Modifier};
use runtime::wire::{MonitorSample, run_state};
use simulation::record::trace::LoopRow;
use simulation::run::{Controls, Observer, Outputs};
use simulation::scenario::Scenario;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;
use supervisor::tools::tui::draw::draw;
use supervisor::tools::tui::view::MonitorView;

/// Every sample the run's monitor publisher would send, timed as it times them.
struct Recorder {
    template: MonitorSample,
    samples: Vec<MonitorSample>,
    opened: Instant,
    last: Option<(Instant, u64)>,
}

impl Recorder {
    fn push(&mut self, state: u32, truth: &plant::TruthState, row: &LoopRow) {
        let now = Instant::now();
        let mut s = self.template;
        s.state = state;
        s.truth = *truth;
        s.row = row.values();
        s.wall_time = now.duration_since(self.opened).as_secs_f64();
        if let Some((then, step)) = self.last
            && truth.step > step
        {
            s.step_wall_time = now.duration_since(then).as_secs_f64() / (truth.step - step) as f64;
        }
        self.last = Some((now, truth.step));
        self.samples.push(s);
    }
}

impl Observer for Recorder {
    fn row(&mut self, truth: &plant::TruthState, row: &LoopRow) {
        self.push(run_state::RUNNING, truth, row);
    }
    fn end(&mut self, completed: bool, truth: &plant::TruthState, row: &LoopRow) {
        let state = if completed {
            run_state::COMPLETED
        } else {
            run_state::STOPPED
        };
        self.push(state, truth, row);
    }
}

/// A terminal colour as SVG (xterm's palette for the named ones).
fn rgb(c: Color, default: &'static str) -> String {
    match c {
        Color::Reset => default.to_string(),
        Color::Black => "#000000".into(),
        Color::Red => "#cd3131".into(),
        Color::Green => "#0dbc79".into(),
        Color::Yellow => "#e5e510".into(),
        Color::Blue => "#2472c8".into(),
        Color::Magenta => "#bc3fbc".into(),
        Color::Cyan => "#11a8cd".into(),
        Color::Gray => "#c0c0c0".into(),
        Color::DarkGray => "#767676".into(),
        Color::White => "#ffffff".into(),
        Color::Rgb(r, g, b) => format!("#{r:02x}{g:02x}{b:02x}"),
        _ => default.to_string(),
    }
}

/// The buffer as an SVG: cells of 8.4 × 17 px, DejaVu Sans Mono at 14 px.
fn svg(b: &Buffer) -> String {
    const W: f64 = 8.4;
    const H: f64 = 17.0;
    let (cols, rows) = (b.area.width, b.area.height);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{}" font-family="DejaVu Sans Mono, monospace" font-size="14">"#,
        f64::from(cols) * W + 16.0,
        f64::from(rows) * H + 16.0
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="#1e1e1e"/>"##);
    let _ = writeln!(s, r#"<g transform="translate(8 8)">"#);
    // The backgrounds first, then the text, so that no cell's background covers a glyph that
    // reaches into it (an underscore).
    let mut text = String::new();
    for y in 0..rows {
        for x in 0..cols {
            let cell = &b[(x, y)];
            let (mut fg, mut bg) = (rgb(cell.fg, "#d4d4d4"), rgb(cell.bg, "none"));
            if cell.modifier.contains(Modifier::REVERSED) {
                (fg, bg) = (if bg == "none" { "#1e1e1e".into() } else { bg }, fg);
            }
            let (px, py) = (f64::from(x) * W, f64::from(y) * H);
            if bg != "none" {
                let _ = writeln!(
                    s,
                    r#"<rect x="{px:.1}" y="{py:.1}" width="{:.1}" height="{H}" fill="{bg}"/>"#,
                    W + 0.1
                );
            }
            let sym = cell.symbol();
            if sym.trim().is_empty() {
                continue;
            }
            let escaped = sym
                .replace('&', "&amp;")
                .replace('<', "&lt;")
                .replace('>', "&gt;");
            let _ = writeln!(
                text,
                r#"<text x="{px:.1}" y="{:.1}" fill="{fg}">{escaped}</text>"#,
                py + H - 5.0
            );
        }
    }
    s.push_str(&text);
    s.push_str("</g>\n</svg>\n");
    s
}

fn main() {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "out/monitor-tui.svg".into());
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let scenario = Scenario::from_file(root.join("scenarios/14dof_20ms_combined_fault.toml"))
        .expect("scenario");
    let dir = tempfile::tempdir().expect("a temporary directory");
    let mut template = runtime::monitor::sample_template(&scenario, Path::new("out"));
    // The output directory as a user's run would have it, not this machine's.
    template.out_dir_len =
        runtime::wire::write_text(&mut template.out_dir, "/home/me/out/combined_fault");
    let mut rec = Recorder {
        template,
        samples: Vec::new(),
        opened: Instant::now(),
        last: None,
    };
    let mut stepper = simulation::in_process::InProcess::new(&scenario).expect("stepper");
    simulation::run::run_stepper(
        &scenario,
        dir.path(),
        &mut stepper,
        &Controls::default(),
        &mut rec,
        Outputs::WithoutBinary,
    )
    .expect("the run");
    let mut view = MonitorView::new(MonitorView::header_of(&rec.samples[0]));
    for s in rec.samples.iter().take_while(|s| s.truth.time <= 6.5) {
        view.ingest(s);
    }
    let mut terminal = Terminal::new(TestBackend::new(140, 42)).expect("a test terminal");
    terminal.draw(|f| draw(f, &view)).expect("a frame");
    let svg = svg(terminal.backend().buffer());
    if let Some(parent) = Path::new(&out).parent() {
        std::fs::create_dir_all(parent).expect("the output directory");
    }
    std::fs::write(&out, svg).expect("the SVG");
    println!("{out}: the monitor at t = 6.5 s of {}", scenario.name);
}
