//! Where a batch tool runs its cases: in this process, or each case as three processes (the
//! plant and the controller receive the case as it is in memory, so a study's changed mass,
//! noise or delay runs across processes with the same bytes as in one); and how many at once
//! ([`Runner::run_each`]).
//!
//! Parallel cases are threads of this process, a small pool that takes the next case index from
//! a counter. Each case writes only into its own folder and its outcome goes to its index's
//! slot, so the tables, written after the last case in index order, are the same bytes whatever
//! the number of jobs and whichever case finished first. A case run as three processes gets its
//! own iceoryx2 service prefix (`runtime::services::run_prefix`: the pid, a per-process counter
//! and the clock), so cases running at once never share a service.
//!
//! With `--processes` and the pair layout, each worker keeps to its own share of the cores
//! (its launches inherit it): on 2 cores with 2 jobs, each case's three processes take turns on
//! one core, instead of every case's plant and controller piling onto the last core.

use super::jobs::Jobs;
use runtime::supervisor::{Layout, MultiOptions, run_multi};
use simulation::run::{self, Controls, Outputs, RunError, RunReport};
use simulation::scenario::Scenario;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering::Relaxed};

/// How a batch runs each case.
#[derive(Debug, Clone, Default)]
pub enum Runner {
    /// Plant and controller in this process.
    #[default]
    InProcess,
    /// Plant and controller in their own processes, under these options and controls.
    Processes {
        /// The multi-process options.
        options: MultiOptions,
        /// Stop (Ctrl-C) reaches every case.
        controls: Controls,
    },
}

impl Runner {
    /// Runs one case into `out_dir` without `trace.bin` (a batch keeps none).
    pub fn run(&self, scenario: &Scenario, out_dir: &Path) -> Result<RunReport, RunError> {
        match self {
            Runner::InProcess => run::run_without_binary(scenario, out_dir),
            Runner::Processes { options, controls } => run_multi(
                scenario,
                out_dir,
                options,
                controls,
                &mut (),
                Outputs::WithoutBinary,
            ),
        }
    }

    /// Calls `work` on every item, `jobs.count` at once on a small pool of workers
    /// (each on its share of the cores), and returns the results in the items' order, whichever
    /// finished first: for a tool whose cases are more than a scenario (a case that also judges
    /// its trace, a case of several runs). After an error no further item starts; those running
    /// finish, and the error is that of the first failed item in the items' order
    /// (`not_started` of an item that never started, which only an earlier failure leaves).
    pub fn run_each<I, T, E>(
        &self,
        items: &[I],
        jobs: &Jobs,
        work: impl Fn(&I) -> Result<T, E> + Sync,
        not_started: impl Fn(&I) -> E,
    ) -> Result<Vec<T>, E>
    where
        I: Sync,
        T: Send,
        E: Send,
    {
        let n = items.len();
        let workers = jobs.count.get().min(n.max(1));
        let bar = &jobs.progress;
        bar.set_message("0 running");
        bar.set_length(n as u64);
        // From the start, and drawn again after an earlier call's finish (a tool of two phases).
        bar.reset();
        let next = AtomicUsize::new(0);
        let running = AtomicUsize::new(0);
        let failed = AtomicBool::new(false);
        let slots: Mutex<Vec<Option<Result<T, E>>>> = Mutex::new((0..n).map(|_| None).collect());
        let shares = self.core_shares(workers);
        std::thread::scope(|scope| {
            for w in 0..workers {
                let share = shares.get(w).cloned();
                let (next, running, failed, slots, work) =
                    (&next, &running, &failed, &slots, &work);
                scope.spawn(move || {
                    // A share the system refuses leaves the worker where it was: slower, the
                    // same bytes.
                    let _pin = share.and_then(|cores| runtime::affinity::pin_to_cores(&cores).ok());
                    while !failed.load(Relaxed) {
                        let i = next.fetch_add(1, Relaxed);
                        let Some(item) = items.get(i) else { break };
                        let now = running.fetch_add(1, Relaxed) + 1;
                        bar.set_message(format!("{now} running"));
                        let result = work(item);
                        let now = running.fetch_sub(1, Relaxed) - 1;
                        bar.inc(1);
                        bar.set_message(format!("{now} running"));
                        if result.is_err() {
                            failed.store(true, Relaxed);
                        }
                        if let Ok(mut slots) = slots.lock() {
                            slots[i] = Some(result);
                        }
                    }
                });
            }
        });
        bar.finish_and_clear();
        let slots = slots.into_inner().unwrap_or_else(|e| e.into_inner());
        let mut results = Vec::with_capacity(n);
        let mut first_missing = None;
        for (i, slot) in slots.into_iter().enumerate() {
            match slot {
                Some(Ok(r)) => results.push(r),
                Some(Err(e)) => return Err(e),
                None => {
                    first_missing.get_or_insert(i);
                }
            }
        }
        match first_missing {
            None => Ok(results),
            Some(i) => Err(not_started(&items[i])),
        }
    }

    /// The cores of each of `workers` workers: with three processes in the pair layout and
    /// more than one worker, the cores this thread may use, split into `workers` contiguous
    /// shares (one core each, round robin, when there are more workers than cores); otherwise
    /// none (every worker where the scheduler puts it).
    fn core_shares(&self, workers: usize) -> Vec<Vec<usize>> {
        let Runner::Processes { options, .. } = self else {
            return Vec::new();
        };
        let cores = runtime::affinity::allowed_cores();
        if options.layout != Layout::Pair || workers < 2 || cores.len() < 2 {
            return Vec::new();
        }
        shares(&cores, workers)
    }

    /// "in-process" or "in three processes", for reports.
    pub fn describe(&self) -> &'static str {
        match self {
            Runner::InProcess => "in-process",
            Runner::Processes { .. } => "in three processes",
        }
    }
}

/// `cores` split into `workers` contiguous shares, or one core each, round robin, when there
/// are more workers than cores.
/// No cores, no shares.
fn shares(cores: &[usize], workers: usize) -> Vec<Vec<usize>> {
    if cores.is_empty() {
        return Vec::new();
    }
    (0..workers)
        .map(|w| {
            if cores.len() >= workers {
                cores[w * cores.len() / workers..(w + 1) * cores.len() / workers].to_vec()
            } else {
                vec![cores[w % cores.len()]]
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::shares;

    #[test]
    fn workers_get_disjoint_shares_of_the_cores_while_there_are_enough() {
        assert_eq!(shares(&[0, 1], 2), [vec![0], vec![1]]);
        assert_eq!(shares(&[0, 1, 2, 3, 4], 2), [vec![0, 1], vec![2, 3, 4]]);
        assert_eq!(shares(&[2, 5, 7], 3), [vec![2], vec![5], vec![7]]);
        // More workers than cores: one core each, in turn.
        assert_eq!(shares(&[0, 1], 3), [vec![0], vec![1], vec![0]]);
        assert!(shares(&[], 2).is_empty());
    }
}
