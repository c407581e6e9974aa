//! The table of experiments the CLI lists and runs.

use crate::context::{Context, Outcome};
use crate::{
    dynamics, inverse_dynamics, newton_xu, sayers, teleop, tsuji_arm, tsuji_table1, visuomotor,
    Result,
};

/// One registered experiment.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    /// Name used on the command line and as the output directory.
    pub name: &'static str,
    /// One-line description.
    pub title: &'static str,
    /// Runs it.
    pub run: fn(&Context<'_>) -> Result<Outcome>,
    /// Rough processor-seconds of a full run (measured on a 2-core machine): `reproduce`
    /// starts the longest first, so that a long one does not begin last.
    pub cost: u32,
}

/// Every experiment, in report order (with the `mujoco` feature, `mujoco` last).
pub const EXPERIMENTS: &[Entry] = &[
    Entry { name: dynamics::NAME, title: dynamics::TITLE, run: dynamics::outcome, cost: 1 },
    Entry {
        name: tsuji_table1::NAME,
        title: tsuji_table1::TITLE,
        run: tsuji_table1::outcome,
        cost: 2,
    },
    Entry { name: tsuji_arm::NAME, title: tsuji_arm::TITLE, run: tsuji_arm::outcome, cost: 7 },
    Entry {
        name: inverse_dynamics::NAME,
        title: inverse_dynamics::TITLE,
        run: inverse_dynamics::outcome,
        cost: 54,
    },
    Entry { name: newton_xu::NAME, title: newton_xu::TITLE, run: newton_xu::outcome, cost: 22 },
    Entry { name: teleop::NAME, title: teleop::TITLE, run: teleop::outcome, cost: 15 },
    Entry { name: sayers::NAME, title: sayers::TITLE, run: sayers::outcome, cost: 7 },
    Entry { name: visuomotor::NAME, title: visuomotor::TITLE, run: visuomotor::outcome, cost: 17 },
    #[cfg(feature = "mujoco")]
    Entry {
        name: crate::mujoco::NAME,
        title: crate::mujoco::TITLE,
        run: crate::mujoco::outcome,
        cost: 10,
    },
];

/// The experiment called `name`.
pub fn find(name: &str) -> Option<&'static Entry> {
    EXPERIMENTS.iter().find(|e| e.name == name)
}
