//! Seed inputs for every target, made from real files and real writers: the makers' URDFs of
//! the robot crate's tests and every built-in arm exported, small logs in the shapes `fit`
//! reads, models written by every method of `fit`, a network file and a map file as the
//! library saves them, and the documented option strings.

use neuromotor_invdyn::compare::{evaluate, Method, Settings};
use neuromotor_invdyn::{
    Coulomb, FeatureSpec, GpSpec, LagrangianSpec, LwprSpec, OptimizerKind, ResidualSpec, Samples,
    Stopping, Terms, TrainSpec,
};
use neuromotor_nn::{Activation, Init, Network, NetworkBuilder, Source};
use neuromotor_som::{Lattice, Som};

use crate::{Target, TARGETS};

macro_rules! urdf_file {
    ($f:literal) => {
        include_str!(concat!("../../robot/tests/data/urdf/", $f))
    };
}

const URDFS: [&str; 6] = [
    urdf_file!("panda.urdf"),
    urdf_file!("ur5_gripper.urdf"),
    urdf_file!("kinova.urdf"),
    urdf_file!("xarm7.urdf"),
    urdf_file!("z1.urdf"),
    urdf_file!("ur5e_robotiq_2f85.urdf"),
];

/// A 2-joint log of `rows` rows: q, q̇, q̈ and τ of a smooth motion, `with` naming which
/// column groups are present, and an optional trajectory column.
fn log(rows: usize, with_velocities: bool, trajectory: bool) -> String {
    let mut head = vec!["q1", "q2"];
    if with_velocities {
        head.extend(["qd1", "qd2", "qdd1", "qdd2"]);
    }
    head.extend(["tau1", "tau2"]);
    if trajectory {
        head.push("trajectory");
    }
    let mut s = head.join(",") + "\n";
    for r in 0..rows {
        let t = r as f64 * 0.01;
        let (q1, q2) = ((1.3 * t).sin(), 0.5 * (0.7 * t).cos());
        let mut row = vec![q1, q2];
        if with_velocities {
            row.extend([1.3 * (1.3 * t).cos(), -0.35 * (0.7 * t).sin()]);
            row.extend([-1.69 * q1, -0.49 * q2]);
        }
        row.extend([2.0 * q1 + 0.3 * q2.sin(), 0.5 * q2 - 0.1 * q1]);
        let mut line = row.iter().map(|v| format!("{v}")).collect::<Vec<_>>().join(",");
        if trajectory {
            line.push_str(&format!(",{}", r / (rows / 3).max(1)));
        }
        s.push_str(&line);
        s.push('\n');
    }
    s
}

/// Samples of a smooth 2-joint function for fitting the seed models.
fn samples(rows: usize, phase: f64) -> Samples {
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for r in 0..rows {
        let t = r as f64 * 0.05 + phase;
        let v = [
            t.sin(),
            (0.7 * t).cos(),
            t.cos(),
            -0.7 * (0.7 * t).sin(),
            -t.sin(),
            -0.49 * (0.7 * t).cos(),
        ];
        x.extend(v);
        y.extend([2.0 * v[0] + v[4] * v[1].cos(), 0.5 * v[5] + 0.3 * v[2]]);
    }
    Samples { dof: 2, outputs: 2, x, y }
}

fn settings() -> Settings {
    Settings {
        layer: None,
        terms: Terms { coulomb: Coulomb::Tanh { smoothing: 0.01 }, ..Terms::default() },
        generic_basis: None,
        residual: ResidualSpec { hidden: vec![4], activation: Activation::Tanh },
        train: TrainSpec {
            optimizer: OptimizerKind::Adam { lr: 3e-3 },
            iterations: 5,
            stopping: Stopping::HeldOut { patience: 5 },
            train_known: false,
            seed: 1,
        },
        features: FeatureSpec { features: 8, length_scale: 0.0, ridge: 1e-3, seed: 1 },
        gp: GpSpec { iterations: 3, seed: 1, ..GpSpec::default() },
        lwpr: LwprSpec { init_d: 4.0, passes: 1, max_fields: 20, ..LwprSpec::default() },
        lagrangian: LagrangianSpec { hidden: 4, epochs: 3, every: 1, ..LagrangianSpec::default() },
    }
}

/// Every model kind `fit` writes, as JSON.
fn models() -> Vec<String> {
    let (fit, val, test) = (samples(40, 0.0), samples(10, 2.0), samples(10, 3.0));
    let s = settings();
    [
        Method::Mean,
        Method::Linear,
        Method::Known,
        Method::Mlp,
        Method::Preorganized,
        Method::Features,
        Method::Gp,
        Method::Lwpr,
        Method::Lagrangian,
    ]
    .iter()
    .filter_map(|&m| evaluate(m, &s, &fit, Some(&val), &test).ok())
    .filter_map(|o| serde_json::to_string(&o.model).ok())
    .collect()
}

fn network() -> Option<String> {
    let mut b = NetworkBuilder::new(3);
    let h = b.dense(&[Source::AllInputs], 4, Activation::Tanh);
    b.with_bias(h);
    let o = b.dense(&[Source::Node(h)], 1, Activation::Linear);
    b.output(Source::Node(o));
    Network::new(&b.build(), Init::Xavier, 1).ok()?.to_json().ok()
}

fn map() -> Option<String> {
    let lattice = Lattice::grid(3, 3).ok()?;
    let init = neuromotor_som::Init::Random { low: 0.0, high: 1.0 };
    Som::new(lattice, 2, &init, None, 1).ok()?.to_json().ok()
}

/// A short recorded session (targets, pressure, reset, a timed run) and the page's messages.
fn teleop() -> Vec<String> {
    use neuromotor_teleop::{Arm, Input, Mode, Recorder, Session, SessionConfig};
    let Ok(arm) = Arm::builtin("sm2") else { return vec![] };
    let Ok(mut s) = Session::new(arm, SessionConfig::default()) else { return vec![] };
    let mut rec = Recorder::new(&s.arm().source, *s.config(), 20);
    let m = s.beam().marks;
    let script = [
        (0, Input::Pressure { value: 1.0 }),
        (0, Input::Target { x: m[1][0], y: m[1][1], z: m[1][2] }),
        (10, Input::StartTask { mode: Mode::PidNn }),
        (20, Input::Target { x: m[0][0], y: m[0][1], z: m[0][2] }),
        (30, Input::Reset),
        (35, Input::Network { on: false }),
        (40, Input::Pressure { value: 0.0 }),
    ];
    for k in 0..60u64 {
        for (at, i) in &script {
            if *at == k && s.apply(i).is_ok() {
                rec.input(&s, k as f64 * 40.0, i);
            }
        }
        if s.tick().is_err() {
            return vec![];
        }
        let f = s.take_finished();
        rec.ticked(&s, f.as_ref());
    }
    let mut out: Vec<String> = rec.snapshot(&s).to_json().into_iter().collect();
    out.push(
        [
            r#"{"type":"target","x":0.9,"y":0.1,"z":0.2}"#,
            r#"{"type":"pressure","value":0.5}"#,
            r#"{"type":"start_task","mode":"pid"}"#,
            r#"{"type":"save","name":"w-1"}"#,
            r#"{"type":"drive"}"#,
        ]
        .join("\n"),
    );
    out
}

fn reacher() -> Option<String> {
    use neuromotor_visuomotor::{Reacher, ReacherConfig, Scene, Sensor};
    let scene = Scene::standard(Sensor::IDEAL);
    let cfg = ReacherConfig {
        outer: [2, 2, 2],
        inner: [2, 2],
        forward: [2, 2, 2],
        views: 300,
        ..ReacherConfig::default()
    };
    let mut r = Reacher::new(&scene, cfg).ok()?;
    r.train(&scene, 10, 1, |_, _| {});
    r.to_json().ok()
}

/// Each seed model in the model file `fit` would write for it.
fn model_files() -> Vec<String> {
    models()
        .iter()
        .filter_map(|m| serde_json::from_str(m).ok())
        .filter_map(neuromotor_invdyn::fit::ModelFile::example)
        .map(|f| f.to_json())
        .collect()
}

/// Joint states as a bag holds them: one message (first byte even), an MCAP file of a few
/// (odd), with shuffled, extra and missing efforts.
fn bag() -> Vec<Vec<u8>> {
    use neuromotor_ros2::bag::{encode, to_mcap};
    use neuromotor_ros2::msgs::{Header, JointState, Time};
    let states: Vec<JointState> = (0..6)
        .map(|k| JointState {
            header: Header { stamp: Time::from_secs_f64(0.004 * k as f64), frame_id: "".into() },
            name: vec!["b".into(), "a".into()],
            position: vec![0.1 * k as f64, -0.2],
            velocity: vec![0.0, 1.0],
            effort: if k == 3 { vec![] } else { vec![2.0, -1.0] },
        })
        .collect();
    let mut one = vec![0];
    one.extend(encode(&states[1]).expect("encodes"));
    let mut file = vec![1];
    file.extend(to_mcap(&states, "/joint_states").expect("writes"));
    vec![one, file]
}

/// Each target with its seed inputs.
pub fn seeds() -> Vec<(Target, Vec<Vec<u8>>)> {
    let bytes = |v: Vec<String>| v.into_iter().map(String::into_bytes).collect::<Vec<_>>();
    TARGETS
        .iter()
        .map(|&t| {
            let inputs = match t.name {
                "urdf" => bytes(
                    URDFS
                        .iter()
                        .map(|s| s.to_string())
                        .chain(
                            neuromotor_robot::models::all()
                                .iter()
                                .map(|m| neuromotor_robot::to_urdf(&m.chain)),
                        )
                        .collect(),
                ),
                "log_csv" => {
                    bytes(vec![log(30, true, false), log(30, false, false), log(30, true, true)])
                }
                "model" => bytes(models()),
                "model_file" => bytes(model_files()),
                "network" => bytes(network().into_iter().collect()),
                "som_map" => bytes(map().into_iter().collect()),
                "reacher" => bytes(reacher().into_iter().collect()),
                "teleop" => bytes(teleop()),
                "ros2_bag" => bag(),
                _ => bytes(vec![
                    "blocks:0.7\ntrajectory-column:trajectory\ncentral\nsavgol:9:3\n".into(),
                    "q=pos*;qd=vel*;qdd=acc*;tau=effort*\nq=q1,q2;tau=tau1,tau2\n".into(),
                ]),
            };
            (t, inputs)
        })
        .collect()
}
