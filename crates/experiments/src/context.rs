//! What every experiment gets (seed, progress, data folders) and gives back (its outcome): the
//! layer below the registry and the experiments, so that none of them imports another.

use std::path::PathBuf;

use crate::report::Report;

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

/// How large a run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// The sizes of the report: the papers' iteration counts, trials and training times.
    #[default]
    Full,
    /// Every long loop cut short (iterations, trials, simulated seconds, data rows), so that
    /// all experiments run in seconds: for tests of reproducibility (same seed, any thread
    /// count, same results), not for reading — the report texts still describe the full run.
    Smoke,
}

impl Scale {
    /// `full` at [`Scale::Full`], `smoke` at [`Scale::Smoke`].
    pub fn pick<T>(self, full: T, smoke: T) -> T {
        match self {
            Scale::Full => full,
            Scale::Smoke => smoke,
        }
    }
}

/// What an experiment run gets.
pub struct Context<'a> {
    /// Progress sink.
    pub progress: &'a dyn Progress,
    /// Base seed of every random thing in the run.
    pub seed: u64,
    /// Folders searched, in order, for the data sets an experiment reads (the DeLaN copy in
    /// the project's `data/`, the iCub logs in `icub-arm-dynamics/`). The CLI sets them from
    /// `--data-dir` or `NEUROMOTOR_DATA`.
    pub data_dirs: &'a [PathBuf],
    /// How large the run is ([`Scale::Full`] unless a test asks otherwise).
    pub scale: Scale,
}

impl<'a> Context<'a> {
    /// A context with no data folders (experiments that read data sets report them absent).
    pub fn new(progress: &'a dyn Progress, seed: u64) -> Self {
        Context { progress, seed, data_dirs: &[], scale: Scale::Full }
    }

    /// The first `name` (a file or folder) found in the data folders.
    pub fn find_data(&self, name: &str) -> Option<PathBuf> {
        self.data_dirs.iter().map(|d| d.join(name)).find(|p| p.exists())
    }
}

impl std::fmt::Debug for Context<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Context")
            .field("seed", &self.seed)
            .field("data_dirs", &self.data_dirs)
            .field("scale", &self.scale)
            .finish_non_exhaustive()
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
