//! `neuromotor models [export NAME]`.

use std::io::Write;

use neuromotor_robot::{models, to_urdf};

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
        Some(ModelsAction::Export { model, out }) => {
            let text = to_urdf(&model.chain);
            match out {
                Some(path) => {
                    write_atomic(&path, text.as_bytes())?;
                    eprintln!("wrote {}", path.display());
                }
                None => std::io::stdout().lock().write_all(text.as_bytes())?,
            }
            Ok(())
        }
    }
}
