//! Writes the seed inputs of the CLI's fuzz targets to `DIR/TARGET/seed-N` (`fuzz/run.sh`):
//! the option and states seeds (the model file's are `neuromotor-fuzzkit`'s).
//!
//!     cargo run --release -p neuromotor --example write_seeds -- DIR
fn main() -> std::io::Result<()> {
    let dir = std::env::args().nth(1).unwrap_or_else(|| "fuzz/corpus".into());
    for (name, inputs) in neuromotor_cli::inputs::seeds() {
        let d = std::path::Path::new(&dir).join(name);
        std::fs::create_dir_all(&d)?;
        for (k, input) in inputs.iter().enumerate() {
            std::fs::write(d.join(format!("seed-{k}")), input)?;
        }
        println!("{name}: {} seeds", inputs.len());
    }
    Ok(())
}
