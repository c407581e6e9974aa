//! Writes every fuzz target's seed inputs to `DIR/TARGET/seed-N` (the corpora of `fuzz/run.sh`).
//!
//!     cargo run --release -p neuromotor-fuzzkit --example write_seeds -- DIR
fn main() -> std::io::Result<()> {
    let dir = std::env::args().nth(1).unwrap_or_else(|| "fuzz/corpus".into());
    for (t, inputs) in neuromotor_fuzzkit::seeds() {
        let d = std::path::Path::new(&dir).join(t.name);
        std::fs::create_dir_all(&d)?;
        for (k, input) in inputs.iter().enumerate() {
            std::fs::write(d.join(format!("seed-{k}")), input)?;
        }
        println!("{}: {} seeds", t.name, inputs.len());
    }
    Ok(())
}
