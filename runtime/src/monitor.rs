//! The read-only monitor: every run publishes its recorded trace rows on a service of its own
//! (`vdyn/monitor/<id>`), and `supervisor monitor` attaches to a running simulation, shows it
//! live, and detaches, at any time.
//!
//! The monitor service is lossy by design (iceoryx2's safe overflow: a full subscriber queue
//! drops its oldest sample), has no event service (the supervisor never makes a system call
//! for a monitor) and is never watched by the lock-step: a monitor that is slow, stopped
//! (SIGSTOP) or killed costs the loop one loan and one send per recorded row, and never changes
//! what the run computes or writes. A run goes on without a monitor service if iceoryx2 cannot
//! create one (the run prints a warning).
//!
//! Every sample also carries the scenario's obstacle (for a monitor's path plot) and the run's
//! wall-clock pace (seconds per step between two rows: one clock read a recorded row, never in
//! the outputs).
//!
//! Discovery lists the services under [`MONITOR_PREFIX`]; each carries the scenario, the
//! controller and the output directory in every sample (and the last one in its history), so
//! `supervisor monitor --out <dir>` attaches to the run that writes there, and plain
//! `supervisor monitor` to the only one running.

use crate::channel::{ChannelError, Svc, node, service_error};
use crate::liveness::{PollError, poll_until};
use crate::services::{MONITOR_PREFIX, run_prefix};
use crate::wire::{MonitorSample, read_text, run_state, write_text};
use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::PortFactory as _;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use plant::TruthState;
use simulation::record::trace::LoopRow;
use simulation::run::Observer;
use simulation::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// Samples a monitor's queue holds: a monitor polling every 10 ms keeps up with a run that
/// records 12 800 rows per second; a slower one loses the oldest, never the run's time.
pub const MONITOR_QUEUE: usize = 128;
/// Subscribers one run's monitor service takes at once: attached monitors, and the short-lived
/// ones of `--list` and of monitors looking for their run.
pub const MAX_MONITORS: usize = 8;

/// The absolute form of an output directory, as runs announce it and monitors match it.
pub fn absolute(dir: &Path) -> PathBuf {
    std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf())
}

/// The sample a run's rows are published in, before its first row: the run's names, steps,
/// obstacle and output directory (what [`MonitorPublisher`] sends with every row; a test of a
/// monitor's view builds its samples from it).
pub fn sample_template(scenario: &Scenario, out_dir: &Path) -> MonitorSample {
    let mut template = MonitorSample {
        steps: scenario.steps,
        pid: std::process::id(),
        ..MonitorSample::default()
    };
    template.scenario_len = write_text(&mut template.scenario, &scenario.name);
    template.controller_len = write_text(
        &mut template.controller,
        scenario.closed_loop.controller.name(),
    );
    if let Some(o) = &scenario.closed_loop.obstacle {
        template.has_obstacle = 1;
        template.obstacle = [o.x_min, o.x_max, o.y_min, o.y_max];
    }
    let dir = absolute(out_dir);
    template.out_dir_len = write_text(&mut template.out_dir, &dir.to_string_lossy());
    template
}

/// The supervisor's end: publishes every recorded row of a run.
pub struct MonitorPublisher {
    _node: Node<Svc>,
    _service: PortFactory<Svc, MonitorSample, ()>,
    publisher: Publisher<Svc, MonitorSample, ()>,
    template: MonitorSample,
    /// When the service was created: the origin of [`MonitorSample::wall_time`].
    opened: Instant,
    /// The previous row's publication, for [`MonitorSample::step_wall_time`].
    last: Option<(Instant, u64)>,
    /// Rows a monitor could not be given (no free sample): never the run's concern.
    pub dropped: u64,
}

impl MonitorPublisher {
    /// Creates the run's monitor service and its publisher.
    pub fn open(scenario: &Scenario, out_dir: &Path) -> Result<Self, ChannelError> {
        let node = node("vdyn-run-monitor")?;
        let id = run_prefix();
        let id = id.strip_prefix("vdyn/").unwrap_or(&id);
        let full = format!("{MONITOR_PREFIX}{id}");
        let name = ServiceName::new(&full).map_err(service_error(&full, "name the service"))?;
        let service = node
            .service_builder(&name)
            .publish_subscribe::<MonitorSample>()
            .enable_safe_overflow(true)
            .history_size(1)
            .subscriber_max_buffer_size(MONITOR_QUEUE)
            .subscriber_max_borrowed_samples(2)
            .max_publishers(1)
            .max_subscribers(MAX_MONITORS)
            .create()
            .map_err(service_error(&full, "create the service"))?;
        let publisher = service
            .publisher_builder()
            .max_loaned_samples(1)
            .create()
            .map_err(service_error(&full, "create a publisher"))?;
        let template = sample_template(scenario, out_dir);
        Ok(Self {
            _node: node,
            _service: service,
            publisher,
            template,
            opened: Instant::now(),
            last: None,
            dropped: 0,
        })
    }

    fn publish(&mut self, state: u32, truth: &TruthState, row: &LoopRow) {
        // One clock read a recorded row (a vDSO call, no system call): the pace a monitor shows.
        let now = Instant::now();
        self.template.wall_time = now.duration_since(self.opened).as_secs_f64();
        self.template.step_wall_time = match self.last {
            Some((then, step)) if truth.step > step => {
                now.duration_since(then).as_secs_f64() / (truth.step - step) as f64
            }
            _ => self.template.step_wall_time,
        };
        self.last = Some((now, truth.step));
        self.template.state = state;
        self.template.truth = *truth;
        self.template.row = row.values();
        let sent = self
            .publisher
            .loan_uninit()
            .map(|s| s.write_payload(self.template))
            .map(|s| s.send());
        if !matches!(sent, Ok(Ok(_))) {
            self.dropped += 1;
        }
    }
}

impl Observer for MonitorPublisher {
    fn row(&mut self, truth: &TruthState, row: &LoopRow) {
        self.publish(run_state::RUNNING, truth, row);
    }

    fn end(&mut self, completed: bool, truth: &TruthState, row: &LoopRow) {
        let state = if completed {
            run_state::COMPLETED
        } else {
            run_state::STOPPED
        };
        self.publish(state, truth, row);
    }
}

/// A running simulation, as a monitor finds it.
#[derive(Debug, Clone, PartialEq)]
pub struct RunInfo {
    /// Its monitor service.
    pub service: String,
    /// The scenario's name.
    pub scenario: String,
    /// The controller's name.
    pub controller: String,
    /// The output directory (absolute).
    pub out_dir: PathBuf,
    /// The supervisor's process id.
    pub pid: u32,
    /// The last step published.
    pub step: u64,
    /// Steps of the run.
    pub steps: u64,
}

impl RunInfo {
    fn from_sample(service: String, s: &MonitorSample) -> Self {
        Self {
            service,
            scenario: read_text(&s.scenario, s.scenario_len),
            controller: read_text(&s.controller, s.controller_len),
            out_dir: PathBuf::from(read_text(&s.out_dir, s.out_dir_len)),
            pid: s.pid,
            step: s.truth.step,
            steps: s.steps,
        }
    }
}

/// Why a monitor could not attach or read.
#[derive(Debug, thiserror::Error)]
pub enum MonitorError {
    /// iceoryx2 failed.
    #[error(transparent)]
    Channel(#[from] ChannelError),
    /// No simulation is running (or none writes to the given directory).
    #[error(
        "no running simulation{which} found within {seconds} s (start one with `supervisor run`)"
    )]
    NotFound {
        /// `" writing to <dir>"` when the monitor looked for one output directory, else nothing.
        which: String,
        /// How long the monitor looked.
        seconds: f64,
    },
    /// Several simulations run and none was chosen.
    #[error("{count} simulations are running; choose one with --out <dir>:\n{list}")]
    Ambiguous {
        /// How many simulations are running.
        count: usize,
        /// One line per running simulation: its scenario, controller and output directory.
        list: String,
    },
    /// The run's supervisor went away without saying the run ended.
    #[error("the supervisor of {scenario} (pid {pid}) went away without ending the run (killed?)")]
    SupervisorGone {
        /// The run's scenario name.
        scenario: String,
        /// The supervisor's process id.
        pid: u32,
    },
}

/// A monitor attached to one run.
pub struct Monitor {
    node: Node<Svc>,
    service: PortFactory<Svc, MonitorSample, ()>,
    subscriber: Subscriber<Svc, MonitorSample, ()>,
    /// The run's supervisor, whose death (even by SIGKILL) ends the monitor.
    publisher: Option<UniqueNodeId>,
    /// The run it is attached to, as its samples describe it.
    pub info: RunInfo,
}

/// A run's monitor service and a subscriber on it.
type Attached = (
    PortFactory<Svc, MonitorSample, ()>,
    Subscriber<Svc, MonitorSample, ()>,
);

fn open_run(node: &Node<Svc>, name: &ServiceName) -> Option<Attached> {
    let service = node
        .service_builder(name)
        .publish_subscribe::<MonitorSample>()
        .open()
        .ok()?;
    // A service whose supervisor died (its files not yet cleaned up) has no live publisher.
    if service.dynamic_config().number_of_publishers() == 0 {
        return None;
    }
    let subscriber = service
        .subscriber_builder()
        .buffer_size(MONITOR_QUEUE)
        .create()
        .ok()?;
    Some((service, subscriber))
}

/// The names of the monitor services that exist now.
fn monitor_services(node: &Node<Svc>) -> Result<Vec<ServiceName>, ChannelError> {
    let mut names = Vec::new();
    Svc::list(node.config(), |d| {
        let name = d.static_details.name();
        if name.as_str().starts_with(MONITOR_PREFIX) {
            names.push(*name);
        }
        CallbackProgression::Continue
    })
    .map_err(service_error(MONITOR_PREFIX, "list the services"))?;
    names.sort_by(|a, b| a.as_str().cmp(b.as_str()));
    Ok(names)
}

/// The simulations running now, each with its last published step.
pub fn list_runs() -> Result<Vec<RunInfo>, MonitorError> {
    let node = node("vdyn-monitor")?;
    let mut runs = Vec::new();
    for name in monitor_services(&node)? {
        if let Some((_, sub)) = open_run(&node, &name) {
            // History 1: the newest row is there at once (unless the run has not recorded yet).
            let never = AtomicBool::new(false);
            let newest = poll_until(
                Duration::from_millis(200),
                Duration::from_millis(5),
                &never,
                || {
                    let Ok(Some(s)) = sub.receive() else {
                        return Ok::<_, ChannelError>(None);
                    };
                    let mut last = *s;
                    while let Ok(Some(s)) = sub.receive() {
                        last = *s;
                    }
                    Ok(Some(last))
                },
            );
            if let Ok(last) = newest {
                runs.push(RunInfo::from_sample(name.as_str().to_string(), &last));
            }
        }
    }
    Ok(runs)
}

impl Monitor {
    /// Attaches to the run writing to `out_dir` (or the only run, without it), waiting up to
    /// `wait` for it to appear.
    pub fn attach(out_dir: Option<&Path>, wait: Duration) -> Result<Self, MonitorError> {
        let wanted = out_dir.map(absolute);
        let never = AtomicBool::new(false);
        let attached = poll_until(wait, Duration::from_millis(20), &never, || {
            let runs = list_runs()?;
            let matching: Vec<&RunInfo> = runs
                .iter()
                .filter(|r| wanted.as_ref().is_none_or(|w| *w == r.out_dir))
                .collect();
            if matching.len() > 1 {
                let list = matching
                    .iter()
                    .map(|r| {
                        format!(
                            "  {} ({} controller) writing to {}",
                            r.scenario,
                            r.controller,
                            r.out_dir.display()
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("\n");
                return Err(MonitorError::Ambiguous {
                    count: matching.len(),
                    list,
                });
            }
            let Some(info) = matching.first() else {
                return Ok(None);
            };
            let node = node("vdyn-monitor")?;
            let name = ServiceName::new(&info.service)
                .map_err(service_error(&info.service, "name the service"))?;
            let Some((service, subscriber)) = open_run(&node, &name) else {
                return Ok(None);
            };
            let mut publisher = None;
            service.dynamic_config().list_publishers(|p| {
                publisher = Some(p.node_id);
                CallbackProgression::Stop
            });
            Ok(Some(Self {
                node,
                service,
                subscriber,
                publisher,
                info: (*info).clone(),
            }))
        });
        attached.map_err(|e| match e {
            PollError::Failed(e) => e,
            PollError::Timeout(_) | PollError::Interrupted => MonitorError::NotFound {
                which: wanted
                    .map(|w| format!(" writing to {}", w.display()))
                    .unwrap_or_default(),
                seconds: wait.as_secs_f64(),
            },
        })
    }

    /// Whether the run's supervisor still lives: its node's state (a SIGKILLed process's node
    /// reads dead at once; its publisher port would be counted until someone cleans up).
    fn supervisor_alive(&self) -> bool {
        match self.publisher {
            Some(id) => !matches!(
                Node::<Svc>::state_of(self.node.config(), id),
                Ok(Some(NodeState::Dead(_)) | None)
            ),
            None => self.service.dynamic_config().number_of_publishers() > 0,
        }
    }

    /// Takes every sample that arrived since the last call, oldest first, into `out` (cleared
    /// first). An error means the supervisor went away without a final sample.
    pub fn drain(&mut self, out: &mut Vec<MonitorSample>) -> Result<(), MonitorError> {
        out.clear();
        // Liveness first, then the queue: a final sample sent just before the supervisor left
        // is taken, not mistaken for its absence.
        let alive = self.supervisor_alive();
        while let Some(s) = self
            .subscriber
            .receive()
            .map_err(service_error(&self.info.service, "receive"))?
        {
            out.push(*s);
        }
        if out.is_empty() && !alive {
            let _ = self.node.try_cleanup_dead_nodes();
            return Err(MonitorError::SupervisorGone {
                scenario: self.info.scenario.clone(),
                pid: self.info.pid,
            });
        }
        Ok(())
    }
}
