//! The logs `fit` and `predict` read: a CSV, or rosbag2 recordings of a robot's joint states
//! (an `.mcap` file, an `.db3` file, or a bag folder with its `metadata.yaml`; several bags in
//! one fit). A bag's joint states become the rows of a log `t, segment, q_<joint>…,
//! qd_<joint>…, tau_<joint>…` (the arm's joints by name, other joints left out), read on the
//! real time axis of the message stamps, so that accelerations are derived on it and a gap in
//! the stream ends a run instead of being differentiated across.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _};
use neuromotor_invdyn::log::{read_csv, read_csv_from, Log, ReadOptions, GAP_FACTOR};

/// The time column of a bag's log.
pub(crate) const BAG_TIME: &str = "t";

/// Whether `p` is a rosbag2 recording (a folder, an `.mcap` or a `.db3` file).
pub(crate) fn is_bag(p: &Path) -> bool {
    p.is_dir() || matches!(p.extension().and_then(|e| e.to_str()), Some("mcap" | "db3"))
}

/// The name of the data in messages: the path, or the paths joined.
pub(crate) fn shown(paths: &[PathBuf]) -> PathBuf {
    PathBuf::from(paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(" + "))
}

/// Reads the log at `paths` (one CSV, or one or more bags). For bags, `topic` names the joint
/// states, `joints` the arm's joints (default: the first message's, in its order), and `read`
/// is set to the bag log's time column (what a model file then records).
///
/// # Errors
/// Several CSVs, CSVs mixed with bags, a fixed `--dt` with bags; the bags' and the log's own
/// errors, each naming its file.
pub(crate) fn read_log(
    paths: &[PathBuf],
    topic: &str,
    joints: Option<&[String]>,
    read: &mut ReadOptions,
) -> anyhow::Result<Log> {
    let bags = paths.iter().filter(|p| is_bag(p)).count();
    if bags == 0 {
        if paths.len() != 1 {
            bail!(
                "--data: one CSV log, or one or more rosbag2 recordings (got {} CSVs)",
                paths.len()
            );
        }
        return Ok(read_csv(&paths[0], read)?);
    }
    if bags != paths.len() {
        bail!("--data: rosbag2 recordings and CSV logs cannot be mixed");
    }
    if read.dt.is_some() {
        bail!("--dt: a bag's message stamps are its time axis (irregular on a real robot)");
    }
    read.time = Some(read.time.clone().unwrap_or_else(|| BAG_TIME.into()));
    let mut text = String::new();
    let mut names: Option<Vec<String>> = joints.map(<[String]>::to_vec);
    for (k, p) in paths.iter().enumerate() {
        let states = neuromotor_ros2::bag::joint_states(p, topic)?;
        let names = names.get_or_insert_with(|| states[0].state.name.clone());
        let csv = neuromotor_ros2::bag::to_log_csv(&states, names, GAP_FACTOR)
            .map_err(anyhow::Error::msg)
            .with_context(|| format!("{}: {topic}", p.display()))?;
        let body = if k == 0 { &csv[..] } else { csv.split_once('\n').map_or("", |(_, b)| b) };
        text.push_str(body);
        eprintln!("{}: {} joint states on {topic}", p.display(), states.len());
    }
    Ok(read_csv_from(text.as_bytes(), &paths[0], read)?)
}
