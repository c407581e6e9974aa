//! Progress bars (indicatif) for long runs.

use std::sync::Mutex;
use std::time::Duration;

use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use neuromotor_experiments::Progress;

/// An indicatif bar per stage of one run, drawn among the bars of the runs beside it; it
/// appears only after a second, so quick stages stay quiet.
#[derive(Debug)]
pub(crate) struct Bars {
    multi: MultiProgress,
    bar: Mutex<Option<ProgressBar>>,
    quiet: bool,
}

impl Bars {
    /// Bars drawn in `multi` (one `MultiProgress` for runs that go on at the same time).
    pub(crate) fn new(multi: &MultiProgress, quiet: bool) -> Self {
        Bars { multi: multi.clone(), bar: Mutex::new(None), quiet }
    }

    pub(crate) fn finish(&self) {
        if let Some(b) = self.bar.lock().expect("progress lock").take() {
            b.finish_and_clear();
            self.multi.remove(&b);
        }
    }
}

impl Progress for Bars {
    fn stage(&self, label: &str, total: u64) {
        self.finish();
        if self.quiet {
            return;
        }
        let b = ProgressBar::hidden();
        b.set_length(total);
        b.set_style(
            ProgressStyle::with_template("{msg:40} [{bar:30}] {pos}/{len} {elapsed}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        b.set_message(label.to_string());
        let (shown, multi) = (b.clone(), self.multi.clone());
        // Show the bar only if the stage lasts over a second.
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs(1));
            if !shown.is_finished() {
                let shown = multi.add(shown);
                shown.tick();
            }
        });
        *self.bar.lock().expect("progress lock") = Some(b);
    }

    fn advance(&self, n: u64) {
        if let Some(b) = self.bar.lock().expect("progress lock").as_ref() {
            b.inc(n);
        }
    }
}
