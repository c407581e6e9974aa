//! Writes the seed inputs of the CLI's fuzz targets to `DIR/TARGET/seed-N` (`fuzz/run.sh`):
//! the option and states seeds, and a model file of every model `neuromotor-fuzzkit` seeds.
//!
//!     cargo run --release -p neuromotor --example write_seeds -- DIR
fn main() -> std::io::Result<()> {
    let dir = std::env::args().nth(1).unwrap_or_else(|| "fuzz/corpus".into());
    let models: Vec<Vec<u8>> = neuromotor_fuzzkit::seeds()
        .into_iter()
        .filter(|(t, _)| t.name == "model")
        .flat_map(|(_, m)| m)
        .filter_map(|m| neuromotor_cli::inputs::model_file_of(&m).map(String::into_bytes))
        .collect();
    let mut all = neuromotor_cli::inputs::seeds();
    all.push(("cli_model", models));
    for (name, inputs) in all {
        let d = std::path::Path::new(&dir).join(name);
        std::fs::create_dir_all(&d)?;
        for (k, input) in inputs.iter().enumerate() {
            std::fs::write(d.join(format!("seed-{k}")), input)?;
        }
        println!("{name}: {} seeds", inputs.len());
    }
    Ok(())
}
