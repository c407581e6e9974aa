//! The table of experiments the CLI lists and runs.

use crate::report::Report;
use crate::{dynamics, inverse_dynamics, newton_xu, sayers, tsuji_arm, tsuji_table1, Result};

/// Reports progress of a long run (the CLI draws a bar).
pub trait Progress: Sync {
    /// A new stage with `total` steps.
    fn stage(&self, label: &str, total: u64);
    /// `n` more steps done.
    fn advance(&self, n: u64);
}

/// Progress that goes nowhere.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn stage(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {}
}

/// What an experiment run gets.
pub struct Context<'a> {
    /// Progress sink.
    pub progress: &'a dyn Progress,
    /// Base seed of every random thing in the run.
    pub seed: u64,
}

impl std::fmt::Debug for Context<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Context").field("seed", &self.seed).finish_non_exhaustive()
    }
}

/// A finished run: the typed results (as JSON, for `results.json`) and the report.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The experiment's typed results, serialised.
    pub results: serde_json::Value,
    /// The report to render.
    pub report: Report,
    /// Extra files to write beside the report: (file name, contents), e.g. a trained map.
    pub artifacts: Vec<(String, String)>,
}

/// One registered experiment.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    /// Name used on the command line and as the output directory.
    pub name: &'static str,
    /// One-line description.
    pub title: &'static str,
    /// Runs it.
    pub run: fn(&Context<'_>) -> Result<Outcome>,
}

/// Every experiment, in report order.
pub const EXPERIMENTS: &[Entry] = &[
    Entry { name: dynamics::NAME, title: dynamics::TITLE, run: dynamics::outcome },
    Entry { name: tsuji_table1::NAME, title: tsuji_table1::TITLE, run: tsuji_table1::outcome },
    Entry { name: tsuji_arm::NAME, title: tsuji_arm::TITLE, run: tsuji_arm::outcome },
    Entry {
        name: inverse_dynamics::NAME,
        title: inverse_dynamics::TITLE,
        run: inverse_dynamics::outcome,
    },
    Entry { name: newton_xu::NAME, title: newton_xu::TITLE, run: newton_xu::outcome },
    Entry { name: sayers::NAME, title: sayers::TITLE, run: sayers::outcome },
];

/// The experiment called `name`.
pub fn find(name: &str) -> Option<&'static Entry> {
    EXPERIMENTS.iter().find(|e| e.name == name)
}
