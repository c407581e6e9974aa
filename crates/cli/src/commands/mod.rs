//! One module per subcommand.

pub(crate) mod dynamics;
pub(crate) mod fit;
pub(crate) mod learn;
pub(crate) mod logs;
pub(crate) mod models;
pub(crate) mod plan;
pub(crate) mod reach;
pub(crate) mod readme;
pub(crate) mod reproduce;
pub(crate) mod ros2;
pub(crate) mod serve;
pub(crate) mod som;
pub(crate) mod sweep;

use std::path::Path;

use neuromotor_robot::{load_urdf_with_notes, Chain, UrdfOptions};

/// Loads a URDF arm as `opt` says and tells the user, on standard error, what the loader
/// lumped, left out or ignored.
pub(crate) fn load_arm(path: &Path, opt: &UrdfOptions) -> anyhow::Result<Chain> {
    let (chain, notes) = load_urdf_with_notes(path, opt)?;
    for n in &notes {
        eprintln!("{}: {n}", path.display());
    }
    Ok(chain)
}
