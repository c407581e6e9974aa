//! `neuromotor models [export NAME | codegen NAME | codegen --urdf FILE]`.

use std::io::Write;

use neuromotor_robot::{codegen, models, to_urdf, UrdfOptions};

use crate::args::{ModelsAction, ModelsArgs};
use crate::output::write_atomic;

pub(crate) fn run(a: ModelsArgs) -> anyhow::Result<()> {
    match a.action {
        None => {
            let mut out = std::io::stdout().lock();
            writeln!(out, "{:<10} {:>3}  description", "name", "DOF")?;
            for m in models::all() {
                writeln!(out, "{:<10} {:>3}  {}", m.name, m.chain.dof(), m.description)?;
            }
            Ok(())
        }
        Some(ModelsAction::Export { model, out }) => emit(&to_urdf(&model.chain), out.as_deref()),
        Some(ModelsAction::Codegen { model, urdf, tip, lock, built_in, out }) => {
            let chain = match (model, urdf) {
                (Some(m), _) => m.chain,
                (None, Some(path)) => {
                    super::load_arm(&path, &UrdfOptions { tip, lock, ..UrdfOptions::default() })?
                }
                (None, None) => anyhow::bail!("give a model name or --urdf"),
            };
            let text = if built_in {
                codegen::generate_built_in(&chain)?
            } else {
                codegen::generate(&chain)?
            };
            match chain.generated() {
                Some(g) => {
                    eprintln!("'{}' already runs generated code ('{}')", chain.name(), g.name)
                }
                None => eprintln!("'{}' runs no generated code yet", chain.name()),
            }
            emit(&text, out.as_deref())
        }
    }
}

/// `text` to `out` (atomically), or to stdout.
fn emit(text: &str, out: Option<&std::path::Path>) -> anyhow::Result<()> {
    match out {
        Some(path) => {
            write_atomic(path, text.as_bytes())?;
            eprintln!("wrote {}", path.display());
        }
        None => std::io::stdout().lock().write_all(text.as_bytes())?,
    }
    Ok(())
}
