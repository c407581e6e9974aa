//! `neuromotor som motion-map`: train the motion map of a 2-link arm.

use neuromotor_robot::load_urdf;
use neuromotor_som::motion::{self, MotionSampler};
use neuromotor_som::{metrics, Connectivity};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::args::{SomAction, SomArgs};

pub(crate) fn run(a: SomArgs) -> anyhow::Result<()> {
    let SomAction::MotionMap { model, urdf, size, trials, seed, out } = a.action;
    let chain = match urdf {
        Some(p) => load_urdf(&p)?,
        None => model.chain,
    };
    let mut sampler = MotionSampler::new(&chain)?;
    let som = motion::train(&mut sampler, size, trials, motion::Start::Random, seed, |_, _| {})?;
    let mut trng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(3));
    let test: Vec<f64> = (0..4000).flat_map(|_| sampler.sample(&mut trng)).collect();
    // The CLI's one atomic writer (staging, flush, rename, directory flush), as for every
    // other file it writes.
    crate::output::write_atomic(&out, som.to_json()?.as_bytes())?;
    println!(
        "trained a {}×{} motion map of '{}' over {trials} trials: quantization error {:.4}, topographic error {:.4}; wrote {}",
        size.0,
        size.1,
        chain.name(),
        metrics::quantization_error(&som, &test),
        metrics::topographic_error(&som, &test, Connectivity::Eight),
        out.display()
    );
    Ok(())
}
