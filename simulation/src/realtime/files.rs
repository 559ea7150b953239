//! The command log's files, written by a real-time run (and by its replay, the same bytes) and
//! read by the replay: `commands.csv`, one row per control period,
//!
//! ```text
//! control_period,measurement_step,arrival_step,acting_step,delay_steps
//! 0,0,0,0,0
//! 1,10,12,12,2
//! 2,20,,,
//! ```
//!
//! (the arrival step is empty when the command never arrived; the acting step and the delay are
//! empty when it never acted), and `overruns.csv`, one row per step that started after its own
//! deadline, `step,late_ns`. Both load as they are in MATLAB (`readtable`) or pandas
//! (`read_csv`). Everything in them is an integer, so they read back to the same log exactly.
//!
//! A log is trusted no further than it is checked ([`read`]): every row in order, every number an
//! integer in its range, arrivals in order and never before their measurement, the acting step
//! and the delay those the arrivals imply, as many rows as the run has control periods.

use super::{CommandLog, MAX_ARRIVALS, Overrun, periods};
use sha2::{Digest, Sha256};
use std::io::{BufWriter, Read, Write};
use std::path::Path;

/// The per-control-period file of the log.
pub const COMMANDS_FILE: &str = "commands.csv";
/// The per-overrun file of the log.
pub const OVERRUNS_FILE: &str = "overruns.csv";

const COMMANDS_HEADER: &str =
    "control_period,measurement_step,arrival_step,acting_step,delay_steps";
const OVERRUNS_HEADER: &str = "step,late_ns";

/// Largest log file read \[bytes\]: a row is at most 5 numbers of 20 digits; 2^22 rows is far
/// beyond any run's control periods and steps a scenario's size check admits.
const MAX_FILE_BYTES: u64 = 512 << 20;

/// Why a command log could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// A file could not be written.
    #[error("{path}: cannot write the command log: {source}")]
    Write {
        /// The file.
        path: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A file could not be read.
    #[error("{path}: cannot read the command log: {source}")]
    Read {
        /// The file.
        path: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A file holds what no real-time run of the scenario logs.
    #[error("{path}: {where_}: {reason}")]
    Invalid {
        /// The file.
        path: String,
        /// Where in it (a line and a column, or the file).
        where_: String,
        /// What is wrong.
        reason: String,
    },
}

/// The SHA-256 digests of a log's two files, as written.
pub type LogDigests = ([u8; 32], [u8; 32]);

/// Writes `log` into `dir` as `commands.csv` and `overruns.csv`; returns their digests.
pub fn write(dir: &Path, log: &CommandLog) -> Result<LogDigests, LogError> {
    let commands = dir.join(COMMANDS_FILE);
    let c = write_file(&commands, |w| {
        writeln!(w, "{COMMANDS_HEADER}")?;
        for (p, (arrival, acting)) in log.arrivals.iter().zip(log.acting_steps()).enumerate() {
            let m = log.measurement_step(p as u64);
            let field = |v: Option<u64>| v.map_or(String::new(), |v| v.to_string());
            writeln!(
                w,
                "{p},{m},{},{},{}",
                field(*arrival),
                field(acting),
                field(acting.map(|a| a - m))
            )?;
        }
        Ok(())
    })?;
    let o = write_file(&dir.join(OVERRUNS_FILE), |w| {
        writeln!(w, "{OVERRUNS_HEADER}")?;
        for o in &log.overruns {
            writeln!(w, "{},{}", o.step, o.late_ns)?;
        }
        Ok(())
    })?;
    Ok((c, o))
}

/// A writer that hashes what goes through it.
struct Hashing<W: Write> {
    inner: W,
    hash: Sha256,
}

impl<W: Write> Write for Hashing<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.hash.update(&buf[..n]);
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

fn write_file(
    path: &Path,
    body: impl FnOnce(&mut Hashing<BufWriter<std::fs::File>>) -> std::io::Result<()>,
) -> Result<[u8; 32], LogError> {
    let err = |source| LogError::Write {
        path: path.display().to_string(),
        source,
    };
    let mut w = Hashing {
        inner: BufWriter::new(std::fs::File::create(path).map_err(err)?),
        hash: Sha256::new(),
    };
    body(&mut w).and_then(|()| w.flush()).map_err(err)?;
    Ok(w.hash.finalize().into())
}

/// The digests of the log's files in `dir`, as they are now (`None` for a file that is missing).
pub fn digests(dir: &Path) -> Result<Option<LogDigests>, LogError> {
    let one = |name: &str| -> Result<Option<[u8; 32]>, LogError> {
        let path = dir.join(name);
        if !path.is_file() {
            return Ok(None);
        }
        Ok(Some(Sha256::digest(read_text(&path)?.as_bytes()).into()))
    };
    Ok(one(COMMANDS_FILE)?.zip(one(OVERRUNS_FILE)?))
}

fn read_text(path: &Path) -> Result<String, LogError> {
    let err = |source| LogError::Read {
        path: path.display().to_string(),
        source,
    };
    let file = std::fs::File::open(path).map_err(err)?;
    let mut text = String::new();
    file.take(MAX_FILE_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(err)?;
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(LogError::Invalid {
            path: path.display().to_string(),
            where_: "the file".into(),
            reason: format!("longer than {MAX_FILE_BYTES} bytes"),
        });
    }
    Ok(text)
}

/// Whether `dir` holds a command log (a real-time run's output directory).
pub fn present(dir: &Path) -> bool {
    dir.join(COMMANDS_FILE).is_file()
}

/// Reads and checks the command log in `dir` of a real-time run that ran `steps_run` steps,
/// `control_ratio` plant steps a control period.
pub fn read(dir: &Path, control_ratio: u64, steps_run: u64) -> Result<CommandLog, LogError> {
    let mut log = CommandLog::new(steps_run, control_ratio);
    let path = dir.join(COMMANDS_FILE);
    let name = path.display().to_string();
    let text = read_text(&path)?;
    let stated = read_commands(&name, &text, &mut log)?;
    check_stated(&name, &log, &stated)?;
    log.overruns = read_overruns(&dir.join(OVERRUNS_FILE), log.steps)?;
    debug_assert_eq!(
        log.arrivals.len() as u64,
        periods(log.steps, log.control_ratio)
    );
    Ok(log)
}

/// The acting step and the delay a row of `commands.csv` states.
type Stated = (Option<u64>, Option<u64>);

/// The refusal of `commands.csv` (the file `path`) at `line`, and at `column` unless it is empty.
fn invalid(path: &str, line: usize, column: &str, reason: String) -> LogError {
    LogError::Invalid {
        path: path.to_string(),
        where_: if column.is_empty() {
            format!("line {line}")
        } else {
            format!("line {line}, column `{column}`")
        },
        reason,
    }
}

/// Reads the rows of `commands.csv` (`text`, of the file `path`) into `log`'s arrivals, each
/// checked as it comes (its period, its measurement step, its arrival's range and order), and
/// then that there is one row per control period. Returns what the rows state of the acting
/// step and the delay, for [`check_stated`].
fn read_commands(path: &str, text: &str, log: &mut CommandLog) -> Result<Vec<Stated>, LogError> {
    let mut lines = text.lines();
    if lines.next() != Some(COMMANDS_HEADER) {
        return Err(invalid(
            path,
            1,
            "",
            format!("the header must be `{COMMANDS_HEADER}`"),
        ));
    }
    let columns: Vec<&str> = COMMANDS_HEADER.split(',').collect();
    let mut order = ArrivalOrder {
        previous: 0,
        at_previous: 0,
    };
    let mut rows = 0usize;
    let mut stated = Vec::with_capacity(log.arrivals.len());
    for (i, line) in lines.enumerate() {
        let row = Row::new(path, &columns, i + 2, line)?;
        let p = i as u64;
        let m = row.period(p, log)?;
        let arrival = row.arrival(m, log.steps)?;
        if let Some(a) = arrival {
            order.admit(&row, a, p > 0 && rows > 0)?;
        }
        log.arrivals[p as usize] = arrival;
        stated.push((row.number(3)?, row.number(4)?));
        rows += 1;
    }
    if rows != log.arrivals.len() {
        return Err(LogError::Invalid {
            path: path.to_string(),
            where_: "the file".into(),
            reason: format!("{rows} control periods, the run has {}", log.arrivals.len()),
        });
    }
    Ok(stated)
}

/// One row of `commands.csv` as it is read: its line number and its fields, each parsed when it
/// is asked for (so a row's first fault is the one reported).
struct Row<'a> {
    path: &'a str,
    columns: &'a [&'a str],
    line: usize,
    fields: Vec<&'a str>,
}

impl<'a> Row<'a> {
    /// The row at line `line` of the file `path`, refused unless it has a field per column.
    fn new(
        path: &'a str,
        columns: &'a [&'a str],
        line: usize,
        text: &'a str,
    ) -> Result<Self, LogError> {
        let fields: Vec<&str> = text.split(',').collect();
        if fields.len() != columns.len() {
            return Err(invalid(
                path,
                line,
                "",
                format!("{} fields, not {}", fields.len(), columns.len()),
            ));
        }
        Ok(Self {
            path,
            columns,
            line,
            fields,
        })
    }

    /// The refusal of column `c` of this row.
    fn invalid(&self, c: usize, reason: String) -> LogError {
        invalid(self.path, self.line, self.columns[c], reason)
    }

    /// Field `c`: a whole number of steps, or `None` when it is empty.
    fn number(&self, c: usize) -> Result<Option<u64>, LogError> {
        if self.fields[c].is_empty() {
            return Ok(None);
        }
        self.fields[c].parse::<u64>().map(Some).map_err(|_| {
            self.invalid(
                c,
                format!("{:?} is not a whole number of steps", self.fields[c]),
            )
        })
    }

    /// Checks that the row is period `p` of the run's and states its measurement step; returns
    /// that step.
    fn period(&self, p: u64, log: &CommandLog) -> Result<u64, LogError> {
        if self.number(0)? != Some(p) {
            return Err(self.invalid(0, format!("must be {p}, the row's period")));
        }
        if p >= log.arrivals.len() as u64 {
            return Err(invalid(
                self.path,
                self.line,
                "",
                format!(
                    "the run has {} control periods, the log more",
                    log.arrivals.len()
                ),
            ));
        }
        let m = log.measurement_step(p);
        if self.number(1)? != Some(m) {
            return Err(self.invalid(
                1,
                format!("must be {m} (the period times the control ratio)"),
            ));
        }
        Ok(m)
    }

    /// The row's arrival step, if it has one, checked to lie between the measurement step `m`
    /// and the run's last step (of `steps`).
    fn arrival(&self, m: u64, steps: u64) -> Result<Option<u64>, LogError> {
        let arrival = self.number(2)?;
        if let Some(a) = arrival
            && (a < m || a >= steps)
        {
            return Err(self.invalid(
                2,
                format!(
                    "{a} is outside the steps a command for the measurement of step {m} can \
                     arrive at ({m} to {})",
                    steps.saturating_sub(1)
                ),
            ));
        }
        Ok(arrival)
    }
}

/// The order the arrivals must keep: none before an earlier period's, and no more at one step
/// than the plant's command queue holds ([`MAX_ARRIVALS`]).
struct ArrivalOrder {
    /// The latest arrival so far (0 before the first).
    previous: u64,
    /// How many commands arrive at `previous`.
    at_previous: usize,
}

impl ArrivalOrder {
    /// Admits arrival `a` of `row` after those before it (`later`: the row is not the first).
    fn admit(&mut self, row: &Row, a: u64, later: bool) -> Result<(), LogError> {
        if a < self.previous {
            return Err(row.invalid(
                2,
                format!(
                    "{a} is before an earlier period's arrival at {}",
                    self.previous
                ),
            ));
        }
        self.at_previous = if a == self.previous && later {
            self.at_previous + 1
        } else {
            1
        };
        if self.at_previous > MAX_ARRIVALS {
            return Err(row.invalid(
                2,
                format!(
                    "more than {MAX_ARRIVALS} commands arrive at step {a}, more than the \
                     plant's command queue holds"
                ),
            ));
        }
        self.previous = a;
        Ok(())
    }
}

/// Checks that the acting step and the delay each row states (`stated`) are what the arrivals
/// imply, or the file was edited.
fn check_stated(path: &str, log: &CommandLog, stated: &[Stated]) -> Result<(), LogError> {
    for (p, (acting, (stated_acting, stated_delay))) in
        log.acting_steps().zip(stated.iter()).enumerate()
    {
        let delay = acting.map(|a| a - log.measurement_step(p as u64));
        if (acting, delay) != (*stated_acting, *stated_delay) {
            return Err(invalid(
                path,
                p + 2,
                "acting_step",
                format!(
                    "the arrivals say the command acted {} (delay {}), the row says {:?} ({:?})",
                    acting.map_or("never".into(), |a| format!("from step {a}")),
                    delay.map_or("none".into(), |d| d.to_string()),
                    stated_acting,
                    stated_delay
                ),
            ));
        }
    }
    Ok(())
}

fn read_overruns(path: &Path, steps: u64) -> Result<Vec<Overrun>, LogError> {
    let name = path.display().to_string();
    let text = read_text(path)?;
    let invalid = |line: usize, reason: String| LogError::Invalid {
        path: name.clone(),
        where_: format!("line {line}"),
        reason,
    };
    let mut lines = text.lines();
    if lines.next() != Some(OVERRUNS_HEADER) {
        return Err(invalid(
            1,
            format!("the header must be `{OVERRUNS_HEADER}`"),
        ));
    }
    let mut overruns: Vec<Overrun> = Vec::new();
    for (i, line) in lines.enumerate() {
        let n = i + 2;
        let parsed = line
            .split_once(',')
            .and_then(|(s, l)| Some((s.parse::<u64>().ok()?, l.parse::<u64>().ok()?)));
        let Some((step, late_ns)) = parsed else {
            return Err(invalid(
                n,
                format!("{line:?} is not `step,late_ns` in whole numbers"),
            ));
        };
        if step >= steps || overruns.last().is_some_and(|o| o.step >= step) {
            return Err(invalid(
                n,
                format!("step {step} is not after the previous overrun and below {steps}"),
            ));
        }
        overruns.push(Overrun { step, late_ns });
    }
    Ok(overruns)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A log of 10 steps, one control period each, written and read back: the same log; each
    /// damage refused, naming the line and, where one is at fault, the column.
    #[test]
    fn a_log_reads_back_and_damage_is_refused_by_line() {
        let mut log = CommandLog::new(10, 1);
        assert_eq!(log.arrivals.len(), 10);
        log.arrivals[0] = Some(0);
        log.arrivals[1] = Some(3);
        log.arrivals[2] = Some(3);
        log.overruns.push(Overrun {
            step: 4,
            late_ns: 1234,
        });
        let dir = tempfile::tempdir().unwrap();
        write(dir.path(), &log).unwrap();
        assert_eq!(read(dir.path(), 1, 10).unwrap(), log);
        let text = std::fs::read_to_string(dir.path().join(COMMANDS_FILE)).unwrap();
        assert!(text.contains("\n1,1,3,,\n2,2,3,3,1\n3,3,,,\n"), "{text}");
        for (from, to, words) in [
            (
                "\n1,1,3,,\n",
                "\n1,1,0,,\n",
                "line 3, column `arrival_step`",
            ),
            (
                "\n2,2,3,3,1\n",
                "\n2,2,3,3,2\n",
                "line 4, column `acting_step`",
            ),
            ("\n3,3,,,\n", "\n3,3,x,,\n", "not a whole number"),
            ("\n3,3,,,\n", "\n3,4,,,\n", "column `measurement_step`"),
            ("\n9,9,,,\n", "\n", "9 control periods, the run has 10"),
        ] {
            std::fs::write(dir.path().join(COMMANDS_FILE), text.replacen(from, to, 1)).unwrap();
            let e = read(dir.path(), 1, 10).unwrap_err().to_string();
            assert!(e.contains(words), "{to:?}: {e}");
        }
        // Ten commands arriving in one step: within the plant's queue of 16, accepted.
        let crowded: String = std::iter::once(COMMANDS_HEADER.to_string())
            .chain((0..10).map(|p| {
                format!(
                    "{p},{p},9,{},{}",
                    if p == 9 { "9" } else { "" },
                    if p == 9 { "0" } else { "" }
                )
            }))
            .map(|l| l + "\n")
            .collect();
        std::fs::write(dir.path().join(COMMANDS_FILE), crowded).unwrap();
        let s16 = CommandLog::new(10, 1);
        assert_eq!(s16.arrivals.len(), 10);
        assert!(
            read(dir.path(), 1, 10).is_ok(),
            "10 arrivals in one step fit the queue"
        );
        // A run that stopped after 4 steps logs 4 periods.
        let mut short = log.clone();
        short.truncate(4);
        write(dir.path(), &short).unwrap();
        assert_eq!(read(dir.path(), 1, 4).unwrap(), short);
        assert!(
            read(dir.path(), 1, 10).is_err(),
            "the rows must be the run's periods"
        );
        std::fs::write(dir.path().join(COMMANDS_FILE), &text).unwrap();
        std::fs::write(dir.path().join(OVERRUNS_FILE), "step,late_ns\n4,1\n4,2\n").unwrap();
        let e = read(dir.path(), 1, 10).unwrap_err().to_string();
        assert!(e.contains("overruns.csv: line 3"), "{e}");
    }
}
