//! Specs and model files: round trips, and errors that name the field.

use neuromotor_nn::*;

fn sample_net() -> Network {
    let mut b = NetworkBuilder::new(3);
    let k = b.known(
        &[Source::AllInputs],
        vec![Function::Sin, Function::Cos, Function::Square, Function::Custom("cube".into())],
    );
    let h = b.dense(&[Source::AllInputs], 4, Activation::Tanh);
    b.with_bias(h);
    let p = b.product(vec![vec![Source::Input(0), Source::Unit(h, 1)]]);
    let f = b.filter(Source::Node(h), FilterKind::DiffMovingAverage { b: 3, scale: 4.0 });
    let o = b.dense(
        &[Source::Node(k), Source::Node(h), Source::Node(p), Source::Node(f)],
        2,
        Activation::Linear,
    );
    b.output(Source::Node(o));
    Network::with_functions(&b.build(), &[CUBE], Init::Xavier, 42).unwrap()
}

const CUBE: UserFunction = UserFunction { name: "cube", f: |z| z * z * z, df: |z| 3.0 * z * z };

#[test]
fn save_and_load_are_bit_identical() {
    let mut net = sample_net();
    net.set_trainable(0..2, false).unwrap();
    let text = net.to_json().unwrap();
    let back = Network::from_json(&text, "net.json", &[CUBE]).unwrap();
    assert_eq!(
        net.params().iter().map(|p| p.to_bits()).collect::<Vec<_>>(),
        back.params().iter().map(|p| p.to_bits()).collect::<Vec<_>>()
    );
    assert_eq!(net.trainable(), back.trainable());
    assert_eq!(text, back.to_json().unwrap());
    let dir = std::env::temp_dir().join(format!("nn-save-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("net.json");
    net.save(&path).unwrap();
    let loaded = Network::load(&path, &[CUBE]).unwrap();
    let (mut wa, mut wb) = (net.workspace(), loaded.workspace());
    let (mut ya, mut yb) = ([0.0; 2], [0.0; 2]);
    for x in [[0.1, -0.4, 0.9], [0.5, 0.5, -0.2]] {
        net.forward(&mut wa, &x, &mut ya).unwrap();
        loaded.forward(&mut wb, &x, &mut yb).unwrap();
        assert_eq!(ya.map(f64::to_bits), yb.map(f64::to_bits));
    }
}

#[test]
fn same_seed_same_weights() {
    assert_eq!(sample_net().params(), sample_net().params());
}

fn err(text: &str) -> String {
    Network::from_json(text, "m.json", &[CUBE]).unwrap_err().to_string()
}

#[test]
fn malformed_files_name_the_problem() {
    let good = sample_net().to_json().unwrap();
    let e = err("{ \"format\": ");
    assert!(e.starts_with("m.json:") && e.contains("line"), "{e}");
    let e = err(&good.replace("\"kind\": \"product\"", "\"kind\": \"convolution\""));
    assert!(e.contains("unknown variant `convolution`"), "{e}");
    let e = err(&good.replacen("\"version\": 1", "\"version\": 7", 1));
    assert!(e.contains("version 7 is newer than the supported 1"), "{e}");
    let e = err(&good.replace("\"units\": 4", "\"units\": 5"));
    assert!(e.contains("params") && e.contains("parameters"), "{e}");
    let e = Network::from_json(&good, "m.json", &[]).unwrap_err().to_string();
    assert!(
        e.contains("spec.nodes[0].functions[3]") && e.contains("'cube' is not registered"),
        "{e}"
    );
    let e = err(&good.replace("\"units\": 4", "\"units\": 4, \"colour\": 1"));
    assert!(e.contains("unknown field `colour`"), "{e}");
}

#[test]
fn bad_specs_name_the_field() {
    let mut b = NetworkBuilder::new(2);
    let h = b.dense(&[Source::Node(3)], 2, Activation::Tanh);
    b.output(Source::Node(h));
    let e = Network::new(&b.build(), Init::Xavier, 0).unwrap_err().to_string();
    assert!(e.contains("nodes[0].inputs[0]") && e.contains("not an earlier node"), "{e}");
    let mut b = NetworkBuilder::new(2);
    let h = b.dense(&[Source::Input(5)], 2, Activation::Tanh);
    b.output(Source::Node(h));
    assert!(Network::new(&b.build(), Init::Xavier, 0)
        .unwrap_err()
        .to_string()
        .contains("input 5 does not exist"));
    let mut b = NetworkBuilder::new(2);
    let h = b.dense(&[Source::AllInputs], 2, Activation::Tanh);
    b.fixed_weights(h, vec![1.0; 3]);
    b.output(Source::Node(h));
    let e = Network::new(&b.build(), Init::Xavier, 0).unwrap_err().to_string();
    assert!(
        e.contains("nodes[0].weights")
            && e.contains("expected units × (inputs + bias) = 2 × 2 = 4"),
        "{e}"
    );
    let mut b = NetworkBuilder::new(2);
    let h = b.dense(&[Source::AllInputs], 2, Activation::Tanh);
    b.output(Source::Unit(h, 9));
    assert!(Network::new(&b.build(), Init::Xavier, 0)
        .unwrap_err()
        .to_string()
        .contains("outputs[0]"));
    let mut spec = NetworkBuilder::new(1).build();
    spec.version = 2;
    assert!(Network::new(&spec, Init::Xavier, 0).unwrap_err().to_string().contains("version"));
    let mut b = NetworkBuilder::new(1);
    let f = b.filter(Source::Input(0), FilterKind::DiffMovingAverage { b: 0, scale: 1.0 });
    b.output(Source::Node(f));
    assert!(Network::new(&b.build(), Init::Xavier, 0)
        .unwrap_err()
        .to_string()
        .contains("nodes[0].filter.b"));
}

#[test]
fn spec_json_round_trips() {
    let spec = sample_net().spec().clone();
    let text = serde_json::to_string(&spec).unwrap();
    let back: NetworkSpec = serde_json::from_str(&text).unwrap();
    assert_eq!(spec, back);
}

#[test]
fn a_nan_model_is_never_saved() {
    let mut net = sample_net();
    net.params_mut()[0] = f64::NAN;
    assert!(net.to_json().unwrap_err().to_string().contains("params[0]"));
}
