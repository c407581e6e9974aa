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
}

/// Every experiment, in report order (with the `mujoco` feature, `mujoco` last).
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
    Entry { name: teleop::NAME, title: teleop::TITLE, run: teleop::outcome },
    Entry { name: sayers::NAME, title: sayers::TITLE, run: sayers::outcome },
    Entry { name: visuomotor::NAME, title: visuomotor::TITLE, run: visuomotor::outcome },
    #[cfg(feature = "mujoco")]
    Entry { name: crate::mujoco::NAME, title: crate::mujoco::TITLE, run: crate::mujoco::outcome },
];

/// The experiment called `name`.
pub fn find(name: &str) -> Option<&'static Entry> {
    EXPERIMENTS.iter().find(|e| e.name == name)
}
