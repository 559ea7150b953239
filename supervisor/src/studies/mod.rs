//! The studies: a study as data ([`study::Study`], each with its own outcome type), how its
//! cases run ([`runner`], [`jobs`]), case by case on a cluster ([`sweep`]), and the studies
//! themselves.
//!
//! - [`study`]: the trait, a case, the one-command run ([`study::run`]); how to add a study.
//! - [`runs`]: the cases of a study whose case is one scenario run, and their outcome.
//! - [`runner`]: in-process or three processes, one case or `--jobs` at once.
//! - [`jobs`]: how many at once, and the progress bar.
//! - [`sweep`]: a study case by case, for a cluster's job arrays (`deploy/`).
//! - [`compare`], [`sensitivity`], [`results`]: every controller over scenarios; Appendix B's
//!   studies and the dead-time study; the README's whole Results section, a study made of the
//!   other two.
//! - [`esc`]: FMVSS 126's sine with dwell as a study, a case per controller (the test itself is
//!   [`crate::tools::esc`]).
//! - [`realtime`]: the machine's own timing against the seeded jitter model.
//!
//! # A module tree, not a crate
//! A `studies` crate would have to take with it what the studies' merges and cases call: the
//! figures ([`crate::tools::plot`], plotters), the ESC test ([`crate::tools::esc`]: its
//! criteria, series and report), the controller choice, and the runtime's `run_multi` (so
//! iceoryx2). That is every dependency of the supervisor but clap, ratatui and mcap, so a
//! crate would separate nothing: it would build no faster, keep iceoryx2 in its tree, and have
//! one user, this binary. What a crate would give, a boundary the rest cannot reach through, this
//! tree has already: nothing here imports `cli` (the process's controls come in as values), and
//! `scripts/module-cycles.py` keeps the tree free of cycles. Should a second user appear (the
//! Python package, a driver study run from elsewhere), `studies/` with `tools/plot.rs` and
//! `tools/esc/` moves out as it is: its imports name only `crate::tools` and the crates below.

pub mod compare;
pub mod esc;
pub mod jobs;
pub mod realtime;
pub mod results;
pub mod runner;
pub mod runs;
pub mod sensitivity;
pub mod study;
pub mod sweep;
