//! # neuromotor-fuzzkit
//!
//! Every parser that reads a user's file or option, as one entry point taking arbitrary
//! bytes: the URDF loader, the log CSV reader, every model file kind of `fit`, a network's
//! spec and weights, a map file, a reacher file, a teleoperation recording and the page's WebSocket messages, a rosbag2 log's joint states, and the option mini-languages of `--split`, `--columns` and
//! `--filter`. Each entry point must return — an error is fine, a panic, a hang or a
//! non-finite result from accepted input is a finding. The cargo-fuzz targets of `fuzz/` call
//! them, and so does this crate's stable proptest (`tests/smoke.rs`, part of the test suite),
//! with arbitrary bytes and with mutations of the seeds of [`seeds`].
//!
//! ```
//! // A torn URDF is rejected with an error, not a panic.
//! neuromotor_fuzzkit::urdf(b"<robot name=\"r\"><link name=\"a\"/><joint name=\"j\" type=\"revolute\">");
//! for (target, inputs) in neuromotor_fuzzkit::seeds() {
//!     for input in &inputs {
//!         (target.run)(input);
//!     }
//! }
//! ```

use std::path::Path;

use neuromotor_invdyn::log::{read_csv_from, ColumnMap, Derivative, ReadOptions, Split};

/// The largest input an entry point looks at (larger inputs are cut, as libFuzzer's
/// `-max_len` would).
pub const MAX_LEN: usize = 64 * 1024;

fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(&data[..data.len().min(MAX_LEN)]).ok()
}

/// Panics when a value an accepted input produced is not finite (a finding).
fn finite(what: &str, v: &[f64]) {
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        panic!("{what}: accepted input gave a non-finite value at {i}: {}", v[i]);
    }
}

/// The URDF loader: parse with the default options; for an accepted arm of at most 16
/// joints, RNEA, the mass matrix and ABA at q = 0 must succeed with finite values or fail with
/// an error.
pub fn urdf(data: &[u8]) {
    use neuromotor_robot::{aba, mass_matrix, parse_urdf, rnea, UrdfOptions, Workspace};
    let Some(t) = text(data) else { return };
    let Ok(chain) = parse_urdf(t, "fuzz.urdf", &UrdfOptions::default()) else { return };
    let n = chain.dof();
    if n == 0 || n > 16 {
        return;
    }
    let mut ws = Workspace::new(&chain);
    let g = neuromotor_robot::nalgebra::Vector3::new(0.0, 0.0, -9.81);
    let z = vec![0.0; n];
    let (mut tau, mut acc) = (vec![0.0; n], vec![0.0; n]);
    let mut m = neuromotor_robot::nalgebra::DMatrix::zeros(n, n);
    if rnea(&chain, &mut ws, &z, &z, &z, &g, &mut tau).is_ok() {
        finite("rnea", &tau);
    }
    if mass_matrix(&chain, &mut ws, &z, &mut m).is_ok() {
        finite("mass matrix", m.as_slice());
    }
    if aba(&chain, &mut ws, &z, &z, &tau, &g, &mut acc).is_ok() {
        finite("aba", &acc);
    }
}

/// The log CSV reader of `fit` and `predict`, with the default columns, and again with a
/// sample period so that missing velocities and accelerations are derived.
pub fn log_csv(data: &[u8]) {
    let data = &data[..data.len().min(MAX_LEN)];
    for opts in [ReadOptions::default(), ReadOptions { dt: Some(0.01), ..ReadOptions::default() }] {
        if let Ok(log) = read_csv_from(data, Path::new("fuzz.csv"), &opts) {
            finite("log inputs", &log.samples.x);
            finite("log targets", &log.samples.y);
        }
    }
}

/// A model of `fit` (every kind: preorganized, features, linear and mean, GP) from JSON; an
/// accepted model must predict a row of zeros with finite values or fail with an error.
pub fn model(data: &[u8]) {
    let Some(t) = text(data) else { return };
    let Ok(m) = serde_json::from_str::<neuromotor_invdyn::Model>(t) else { return };
    let n = m.dof();
    if n == 0 || n > 64 {
        return;
    }
    if let Ok(y) = m.predict(&vec![0.0; 3 * n]) {
        finite("model prediction", &y);
    }
}

/// A model file of `fit` as `predict` and the Python package read it
/// ([`neuromotor_invdyn::fit::ModelFile::parse`]): its kind, version and sizes checked; an
/// accepted file must predict a row of zeros with finite values or fail with an error.
pub fn model_file(data: &[u8]) {
    let Some(t) = text(data) else { return };
    let Ok(f) = neuromotor_invdyn::fit::ModelFile::parse(t, Path::new("fuzz.json")) else {
        return;
    };
    let n = f.dof();
    if n == 0 || n > 64 {
        return;
    }
    if let Ok(y) = f.predict(&vec![0.0; 3 * n]) {
        finite("model file prediction", &y);
    }
}

/// A network file (spec and weights) as `Network::from_json` reads it, then one forward pass.
pub fn network(data: &[u8]) {
    let Some(t) = text(data) else { return };
    let Ok(net) = neuromotor_nn::Network::from_json(t, "fuzz.json", &[]) else { return };
    if net.n_inputs() > 4096 || net.n_outputs() > 4096 {
        return;
    }
    let mut ws = net.workspace();
    let mut y = vec![0.0; net.n_outputs()];
    if net.forward(&mut ws, &vec![0.0; net.n_inputs()], &mut y).is_ok() {
        finite("network output", &y);
    }
}

/// A map file as `Som::from_json` reads it, then a winner search.
pub fn som_map(data: &[u8]) {
    let Some(t) = text(data) else { return };
    let Ok(som) = neuromotor_som::Som::from_json(t, "fuzz.json") else { return };
    if !som.is_empty() && som.dim() <= 4096 {
        let w = som.winner(&vec![0.0; som.dim()]);
        assert!(w < som.len(), "winner {w} of {} neurons", som.len());
    }
}

/// A reacher file (`neuromotor reach`): when accepted, a reach for a fixed target must end
/// with finite errors and the file must write back to the same reacher.
pub fn reacher(data: &[u8]) {
    use neuromotor_visuomotor::{Cylinder, ReachOptions, Reacher, Scene, Sensor};
    let Some(t) = text(data) else { return };
    let Ok(r) = Reacher::from_json(t, "fuzz.json") else { return };
    let neurons = r.hierarchy().neurons() + r.forward().len();
    if neurons > 20_000 {
        return;
    }
    let again = Reacher::from_json(&r.to_json().expect("an accepted reacher writes"), "again.json")
        .expect("reads back");
    assert!(again == r, "the reacher does not round-trip");
    let scene = Scene::standard(Sensor::IDEAL);
    let mut ws = neuromotor_robot::Workspace::new(&scene.arm.chain);
    let cyl = Cylinder {
        centre: neuromotor_robot::nalgebra::Vector3::new(0.6, 0.0, 0.3),
        axis: neuromotor_robot::nalgebra::Vector3::z(),
    };
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(1);
    if let Some(rec) = r.reach(
        &scene,
        &mut ws,
        &cyl,
        &ReachOptions { moves: 2, ..ReachOptions::default() },
        &mut rng,
    ) {
        finite("reach position errors", &rec.position);
        finite("reach orientation errors", &rec.orientation);
    }
}

/// A teleoperation recording (`neuromotor replay`) and the page's WebSocket messages: every
/// line is parsed and checked as a client message; an accepted recording of at most 200 ticks
/// and 500 events is replayed, which must end in a report or an error (a replay that diverges
/// from its own checkpoints is an error, not a finding), and must write back to itself.
pub fn teleop(data: &[u8]) {
    use neuromotor_teleop::{replay, server::parse_message, Recording};
    let Some(t) = text(data) else { return };
    for line in t.lines().take(64) {
        let _ = parse_message(line, 1.5);
    }
    let Ok(r) = Recording::from_json(t, "fuzz.json") else { return };
    let again =
        Recording::from_json(&r.to_json().expect("an accepted recording writes"), "again.json")
            .expect("reads back");
    assert!(again == r, "the recording does not round-trip");
    if r.ticks <= 200 && r.events.len() <= 500 {
        let _ = replay(&r);
    }
}

/// The option mini-languages of `fit`: `--split`, `--columns`, `--filter`, each given every
/// line of the input.
pub fn options(data: &[u8]) {
    let Some(t) = text(data) else { return };
    for line in t.lines().take(64) {
        let _ = line.parse::<Split>();
        let _ = line.parse::<ColumnMap>();
        let _ = line.parse::<Derivative>();
    }
}

/// rosbag2 joint states (`fit --data BAG`): the first byte chooses one serialized
/// `JointState` (CDR with its encapsulation header) or an MCAP file; accepted states are made
/// into the log `fit` reads for the first message's joints (an error is fine).
pub fn ros2_bag(data: &[u8]) {
    use neuromotor_ros2::bag;
    let data = &data[..data.len().min(MAX_LEN)];
    let Some((&kind, rest)) = data.split_first() else { return };
    let states = if kind % 2 == 0 {
        match bag::decode(rest) {
            Ok(state) => vec![bag::Stamped { stamp: state.header.stamp.as_secs_f64(), state }],
            Err(_) => return,
        }
    } else {
        let mut out = Vec::new();
        if bag::mcap_states(rest, Path::new("fuzz.mcap"), "/joint_states", &mut out).is_err() {
            return;
        }
        out
    };
    if let Some(first) = states.first() {
        let names = first.state.name.clone();
        let _ = bag::to_log_csv(&states, &names, 5.0);
    }
    let _ = bag::segments(&states.iter().map(|s| s.stamp).collect::<Vec<_>>(), 5.0);
}

/// One fuzz target: its name (as in `fuzz/fuzz_targets/`) and entry point.
#[derive(Clone, Copy)]
pub struct Target {
    /// Name of the cargo-fuzz target.
    pub name: &'static str,
    /// The entry point.
    pub run: fn(&[u8]),
}

impl std::fmt::Debug for Target {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name)
    }
}

/// Every target.
pub const TARGETS: [Target; 10] = [
    Target { name: "urdf", run: urdf },
    Target { name: "log_csv", run: log_csv },
    Target { name: "model", run: model },
    Target { name: "model_file", run: model_file },
    Target { name: "network", run: network },
    Target { name: "som_map", run: som_map },
    Target { name: "reacher", run: reacher },
    Target { name: "teleop", run: teleop },
    Target { name: "options", run: options },
    Target { name: "ros2_bag", run: ros2_bag },
];

mod seeds;
pub use seeds::seeds;
