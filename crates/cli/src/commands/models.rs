//! `neuromotor models [export NAME | codegen NAME | codegen --urdf FILE [--crate DIR]]`.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use neuromotor_robot::{codegen, models, to_urdf, Chain, UrdfOptions};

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
        Some(ModelsAction::Codegen {
            model,
            urdf,
            tip,
            lock,
            inertia,
            krate,
            name,
            robot,
            built_in,
            out,
        }) => {
            let opt = UrdfOptions { tip, lock, inertia: inertia.into(), ..UrdfOptions::default() };
            let chain = match (model, &urdf) {
                (Some(m), _) => m.chain,
                (None, Some(path)) => super::load_arm(path, &opt)?,
                (None, None) => anyhow::bail!("give a model name or --urdf"),
            };
            match chain.generated() {
                Some(g) => {
                    eprintln!("'{}' already runs generated code ('{}')", chain.name(), g.name)
                }
                None => eprintln!("'{}' runs no generated code yet", chain.name()),
            }
            if let Some(dir) = krate {
                return write_crate(&chain, &dir, name, robot);
            }
            let text = if built_in {
                codegen::generate_built_in(&chain)?
            } else {
                codegen::generate(&chain)?
            };
            emit(&text, out.as_deref())
        }
    }
}

/// `--crate DIR`: the crate's files, each written atomically.
fn write_crate(
    chain: &Chain,
    dir: &Path,
    name: Option<String>,
    robot: Option<PathBuf>,
) -> anyhow::Result<()> {
    let name = name.unwrap_or_else(|| codegen::crate_name(chain.name()));
    // The neuromotor-robot this program was built from, while its source is still there.
    let built_from = Path::new(env!("CARGO_MANIFEST_DIR")).join("../robot");
    let robot = match robot {
        Some(p) => Some(p),
        None => built_from.join("Cargo.toml").is_file().then_some(built_from),
    };
    let dependency = match robot {
        Some(p) => {
            let p = p.canonicalize().with_context(|| format!("--robot {}", p.display()))?;
            anyhow::ensure!(
                p.join("Cargo.toml").is_file(),
                "--robot {}: no Cargo.toml there (give neuromotor's crates/robot)",
                p.display()
            );
            let path = p.to_str().with_context(|| format!("--robot {}: not UTF-8", p.display()))?;
            format!("{{ path = {} }}", toml::Value::String(path.to_string()))
        }
        None => format!("\"{}\"", env!("CARGO_PKG_VERSION")),
    };
    // What the user ran, as the generated files' provenance.
    let args: Vec<String> = std::env::args().skip(1).collect();
    let command = format!("neuromotor {}", args.join(" "));
    let json = serde_json::to_string(chain)?;
    let files = codegen::crate_files(chain, &name, &dependency, &command, &json)?;
    for (rel, text) in &files {
        let path = dir.join(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .with_context(|| format!("creating {}", parent.display()))?;
        }
        write_atomic(&path, text.as_bytes())?;
    }
    eprintln!(
        "wrote the crate '{name}' in {} ({} joints{}): `cargo test --manifest-path {}` checks \
         its code against the kernels",
        dir.display(),
        chain.dof(),
        if chain.is_serial() { "" } else { ", a tree" },
        dir.join("Cargo.toml").display()
    );
    Ok(())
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
