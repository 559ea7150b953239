//! The process's controls: Ctrl-C, SIGINT from a terminal, and `pause`, `resume`, `stop` typed
//! on standard input. They are the binary's to own (a library never installs a signal handler);
//! the run loop and the runtime's waits receive them as a [`Controls`] value.

use simulation::run::Controls;
use std::sync::OnceLock;
use std::sync::atomic::Ordering::Relaxed;

static CONTROLS: OnceLock<Controls> = OnceLock::new();

/// This process's controls; the first call installs the Ctrl-C handler, which asks the run to
/// stop: the run loop and every wait see the flag, stop the children, flush the trace and mark
/// the summary incomplete.
pub fn shared() -> &'static Controls {
    CONTROLS.get_or_init(|| {
        let controls = Controls::default();
        let stop = controls.stop.clone();
        let _ = ctrlc::set_handler(move || stop.store(true, Relaxed));
        controls
    })
}

/// Reads `pause`, `resume` and `stop` from standard input while a run goes (an interactive
/// terminal, or a program driving the supervisor). End of input changes nothing.
pub fn listen_to_stdin(controls: &Controls) {
    use std::io::BufRead;
    let (pause, stop) = (controls.pause.clone(), controls.stop.clone());
    std::thread::spawn(move || {
        for line in std::io::stdin().lock().lines() {
            let Ok(line) = line else { break };
            match line.trim() {
                "pause" | "p" => pause.store(true, Relaxed),
                "resume" | "r" => pause.store(false, Relaxed),
                "stop" | "q" => stop.store(true, Relaxed),
                _ => {}
            }
        }
    });
}

/// A child process leaves Ctrl-C to its supervisor (the terminal's Ctrl-C reaches the whole
/// process group): the supervisor tells it to stop.
pub fn ignore_ctrl_c() {
    let _ = ctrlc::set_handler(|| {});
}
