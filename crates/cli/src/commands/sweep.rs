//! `neuromotor sweep CONFIG.toml`: seeds × settings of an experiment or of `fit`.
//!
//! A sweep file names the command (`reproduce` with an `experiment`, or `fit`), the seeds, an
//! output folder and `[options]`: each option a value or a list of values (a list is swept,
//! the cells are the cross product with the seeds). Each cell runs the command in this
//! process, as the CLI would, into `OUT/cells/K/`, and is marked done (`done.json`, written
//! atomically, holding the cell's settings) only when the command succeeded; a rerun skips
//! the done cells, so a sweep interrupted anywhere resumes. The cells' tables are then gathered
//! into `OUT/tables/NAME.csv`, one row per cell row, the cell's seed and settings in front.
//! `--cell K` runs one cell (a cluster task), `--gather` only gathers, `--emit slurm` prints an
//! array job whose task K runs `--cell K`.
//!
//! ```toml
//! command = "reproduce"
//! experiment = "tsuji-table1"
//! seeds = [1, 2, 3]
//! out = "sweep-out"              # relative to this file
//! ```

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::args::{EmitArg, SweepArgs};
use crate::output::write_atomic;

/// What a sweep runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
enum SweepCommand {
    Reproduce,
    Fit,
}

/// The `[slurm]` table: the array job's resources.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct Slurm {
    #[serde(default)]
    partition: Option<String>,
    #[serde(default = "default_time")]
    time: String,
    #[serde(default = "default_cpus")]
    cpus: u32,
    #[serde(default = "default_mem")]
    mem: String,
}

fn default_time() -> String {
    "01:00:00".into()
}
fn default_cpus() -> u32 {
    2
}
fn default_mem() -> String {
    "4G".into()
}

impl Default for Slurm {
    fn default() -> Self {
        Slurm { partition: None, time: default_time(), cpus: default_cpus(), mem: default_mem() }
    }
}

impl Slurm {
    /// Every value that goes into the job script, checked against what Slurm takes: whatever
    /// else a value holds (a newline, a quote, a `;`) would reach bash as part of the script.
    fn validate(&self, path: &Path) -> anyhow::Result<()> {
        let field = |name: &str, why: &str, v: &str| {
            anyhow::anyhow!("{}: slurm.{name}: {why}, got {v:?}", path.display())
        };
        if let Some(p) = &self.partition {
            let ok =
                !p.is_empty() && p.chars().all(|c| c.is_ascii_alphanumeric() || "_.,-".contains(c));
            if !ok {
                return Err(field(
                    "partition",
                    "partition names: letters, digits, _ . - and commas",
                    p,
                ));
            }
        }
        if !slurm_time(&self.time) {
            return Err(field(
                "time",
                "a Slurm time: M, M:S, H:M:S, D-H, D-H:M or D-H:M:S",
                &self.time,
            ));
        }
        let digits = self.mem.trim_end_matches(['K', 'M', 'G', 'T']);
        if digits.is_empty()
            || !digits.chars().all(|c| c.is_ascii_digit())
            || self.mem.len() - digits.len() > 1
        {
            return Err(field("mem", "a size: digits and an optional K, M, G or T", &self.mem));
        }
        if self.cpus == 0 {
            return Err(field("cpus", "at least 1", "0"));
        }
        Ok(())
    }
}

/// Whether `t` is one of Slurm's time formats (`--time`).
fn slurm_time(t: &str) -> bool {
    let num = |s: &str| !s.is_empty() && s.len() <= 6 && s.chars().all(|c| c.is_ascii_digit());
    let (days, rest) = match t.split_once('-') {
        Some((d, r)) => (Some(d), r),
        None => (None, t),
    };
    let parts: Vec<&str> = rest.split(':').collect();
    if !parts.iter().all(|p| num(p)) {
        return false;
    }
    match days {
        Some(d) => num(d) && (1..=3).contains(&parts.len()),
        None => (1..=3).contains(&parts.len()),
    }
}

/// `s` quoted for bash: in single quotes, each `'` closed, escaped and reopened.
fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    command: SweepCommand,
    #[serde(default)]
    experiment: Option<String>,
    seeds: Vec<u64>,
    out: PathBuf,
    #[serde(default)]
    options: BTreeMap<String, toml::Value>,
    #[serde(default)]
    slurm: Slurm,
}

/// One cell: its seed and the value of every option.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Cell {
    index: usize,
    seed: u64,
    settings: Vec<(String, String)>,
}

struct Sweep {
    file: SweepFile,
    config: PathBuf,
    out: PathBuf,
    cells: Vec<Cell>,
}

fn scalar(v: &toml::Value, key: &str, path: &Path) -> anyhow::Result<String> {
    Ok(match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(f) => f.to_string(),
        toml::Value::Boolean(b) => b.to_string(),
        _ => bail!(
            "{}: options.{key}: a value must be a string, number or boolean, or a list of them",
            path.display()
        ),
    })
}

impl Sweep {
    fn load(path: &Path) -> anyhow::Result<Sweep> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        let file: SweepFile =
            toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        match (file.command, &file.experiment) {
            (SweepCommand::Reproduce, None) => {
                bail!("{}: command = \"reproduce\" needs `experiment`", path.display())
            }
            (SweepCommand::Reproduce, Some(e)) if neuromotor_experiments::find(e).is_none() => {
                bail!(
                    "{}: experiment: no experiment named '{e}' (`neuromotor reproduce --list`)",
                    path.display()
                )
            }
            (SweepCommand::Fit, Some(_)) => {
                bail!("{}: `experiment` is for command = \"reproduce\"", path.display())
            }
            _ => {}
        }
        if file.seeds.is_empty() {
            bail!("{}: seeds: at least one seed", path.display());
        }
        file.slurm.validate(path)?;
        if file.command == SweepCommand::Fit && !file.options.contains_key("data") {
            bail!("{}: options.data: `fit` needs the log to fit", path.display());
        }
        for reserved in ["out", "seed"] {
            if file.options.contains_key(reserved) {
                bail!(
                    "{}: options.{reserved}: set by the sweep (`out`, `seeds`), not an option",
                    path.display()
                );
            }
        }
        // The options' value lists, their cross product, then the seeds.
        let mut axes: Vec<(String, Vec<String>)> = Vec::new();
        for (k, v) in &file.options {
            let values = match v {
                toml::Value::Array(a) if a.is_empty() => {
                    bail!("{}: options.{k}: an empty list sweeps nothing", path.display())
                }
                toml::Value::Array(a) => {
                    a.iter().map(|x| scalar(x, k, path)).collect::<anyhow::Result<Vec<_>>>()?
                }
                other => vec![scalar(other, k, path)?],
            };
            axes.push((k.clone(), values));
        }
        let mut combos: Vec<Vec<(String, String)>> = vec![vec![]];
        for (k, values) in &axes {
            combos = combos
                .iter()
                .flat_map(|c| {
                    values.iter().map(move |v| {
                        let mut c = c.clone();
                        c.push((k.clone(), v.clone()));
                        c
                    })
                })
                .collect();
        }
        let mut cells = Vec::new();
        for settings in &combos {
            for &seed in &file.seeds {
                cells.push(Cell { index: cells.len(), seed, settings: settings.clone() });
            }
        }
        let base = path.parent().unwrap_or(Path::new("."));
        let out = if file.out.is_absolute() { file.out.clone() } else { base.join(&file.out) };
        let config = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        Ok(Sweep { file, config, out, cells })
    }

    fn cell_dir(&self, c: &Cell) -> PathBuf {
        self.out.join("cells").join(c.index.to_string())
    }

    fn done(&self, c: &Cell) -> bool {
        std::fs::read_to_string(self.cell_dir(c).join("done.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<Cell>(&t).ok())
            .is_some_and(|d| d == *c)
    }

    /// The command line of a cell (without the program name).
    fn args(&self, c: &Cell) -> Vec<String> {
        let dir = self.cell_dir(c);
        let mut a: Vec<String> = match self.file.command {
            SweepCommand::Reproduce => vec![
                "reproduce".into(),
                self.file.experiment.clone().unwrap_or_default(),
                "--out".into(),
                dir.display().to_string(),
                "--quiet".into(),
            ],
            SweepCommand::Fit => {
                vec!["fit".into(), "--out".into(), dir.join("model.json").display().to_string()]
            }
        };
        a.extend(["--seed".into(), c.seed.to_string()]);
        for (k, v) in &c.settings {
            match v.as_str() {
                "true" => a.push(format!("--{k}")),
                "false" => {}
                _ => a.extend([format!("--{k}"), v.clone()]),
            }
        }
        a
    }

    fn run_cell(&self, c: &Cell) -> anyhow::Result<()> {
        let dir = self.cell_dir(c);
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("{}: cannot create", dir.display()))?;
        crate::run_args(self.args(c)).with_context(|| format!("sweep cell {}", c.index))?;
        write_atomic(&dir.join("done.json"), serde_json::to_string(c)?.as_bytes())
    }

    /// The CSV tables a finished cell left, by name.
    fn tables(&self, c: &Cell) -> Vec<(String, PathBuf)> {
        let dir = match self.file.command {
            SweepCommand::Reproduce => {
                self.cell_dir(c).join(self.file.experiment.as_deref().unwrap_or(""))
            }
            SweepCommand::Fit => self.cell_dir(c),
        };
        let mut found: Vec<(String, PathBuf)> = std::fs::read_dir(&dir)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .map(|e| e.path())
                    .filter(|p| p.extension().is_some_and(|x| x == "csv"))
                    .filter_map(|p| {
                        let name =
                            p.file_stem()?.to_str()?.trim_start_matches("model.").to_string();
                        Some((name, p))
                    })
                    .collect()
            })
            .unwrap_or_default();
        found.sort();
        found
    }

    /// Gathers every finished cell's tables into `OUT/tables/NAME.csv`; returns the names.
    fn gather(&self) -> anyhow::Result<Vec<String>> {
        let keys: Vec<String> = self.file.options.keys().cloned().collect();
        let mut by_name: BTreeMap<String, (Option<String>, String)> = BTreeMap::new();
        for c in self.cells.iter().filter(|c| self.done(c)) {
            for (name, path) in self.tables(c) {
                let mut r = csv::ReaderBuilder::new()
                    .has_headers(true)
                    .from_path(&path)
                    .with_context(|| format!("{}: cannot read", path.display()))?;
                let header: Vec<String> = r.headers()?.iter().map(String::from).collect();
                let head = ["cell".to_string(), "seed".to_string()]
                    .into_iter()
                    .chain(keys.iter().cloned())
                    .chain(header.iter().cloned())
                    .collect::<Vec<_>>();
                let entry = by_name.entry(name.clone()).or_insert((None, String::new()));
                let line = |fields: &[String]| -> String {
                    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(vec![]);
                    let _ = w.write_record(fields);
                    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
                };
                match &entry.0 {
                    None => {
                        entry.0 = Some(header.join(","));
                        entry.1.push_str(&line(&head));
                    }
                    Some(h) if *h != header.join(",") => bail!(
                        "{}: its columns differ from the other cells' '{name}' table",
                        path.display()
                    ),
                    _ => {}
                }
                for rec in r.records() {
                    let rec = rec.with_context(|| format!("{}: a bad row", path.display()))?;
                    let setting = |k: &String| {
                        c.settings
                            .iter()
                            .find(|(n, _)| n == k)
                            .map_or(String::new(), |(_, v)| v.clone())
                    };
                    let fields: Vec<String> = [c.index.to_string(), c.seed.to_string()]
                        .into_iter()
                        .chain(keys.iter().map(setting))
                        .chain(rec.iter().map(String::from))
                        .collect();
                    entry.1.push_str(&line(&fields));
                }
            }
        }
        let dir = self.out.join("tables");
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("{}: cannot create", dir.display()))?;
        for (name, (_, text)) in &by_name {
            write_atomic(&dir.join(format!("{name}.csv")), text.as_bytes())?;
        }
        let mut cells = String::from("cell,seed,");
        cells.push_str(&keys.join(","));
        cells.push_str(if keys.is_empty() { "done\n" } else { ",done\n" });
        for c in &self.cells {
            let _ = write!(cells, "{},{}", c.index, c.seed);
            for (_, v) in &c.settings {
                let _ = write!(cells, ",{v}");
            }
            let _ = writeln!(cells, ",{}", self.done(c));
        }
        write_atomic(&self.out.join("cells.csv"), cells.as_bytes())?;
        Ok(by_name.into_keys().collect())
    }

    fn slurm(&self) -> anyhow::Result<String> {
        let s = &self.file.slurm;
        let shown = self.config.display().to_string();
        if shown.chars().any(char::is_control) {
            bail!("{shown:?}: a sweep file whose path holds a control character cannot go into a job script");
        }
        let mut t = String::from("#!/bin/bash\n");
        let _ = writeln!(t, "#SBATCH --job-name=neuromotor-sweep");
        let _ = writeln!(t, "#SBATCH --array=0-{}", self.cells.len() - 1);
        let _ = writeln!(t, "#SBATCH --cpus-per-task={}", s.cpus);
        let _ = writeln!(t, "#SBATCH --time={}", s.time);
        let _ = writeln!(t, "#SBATCH --mem={}", s.mem);
        let _ = writeln!(t, "#SBATCH --output=neuromotor-sweep-%A_%a.out");
        if let Some(p) = &s.partition {
            let _ = writeln!(t, "#SBATCH --partition={p}");
        }
        // The path goes into comments and a command: quoted for bash, and with no control
        // character (a newline would end the comment) — refused above.
        let config = shell_quote(&self.config.display().to_string());
        let _ = writeln!(
            t,
            "# {} cells of {config}: task K runs cell K (done cells are skipped). When the array has",
            self.cells.len(),
        );
        let _ = writeln!(
            t,
            "# finished: neuromotor sweep {config} --gather (or submit that with --dependency=afterok:JOBID).",
        );
        t.push_str("set -euo pipefail\n");
        t.push_str("export RAYON_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-1}\"\n");
        let _ = writeln!(
            t,
            "\"${{NEUROMOTOR:-neuromotor}}\" sweep {config} --cell \"$SLURM_ARRAY_TASK_ID\""
        );
        Ok(t)
    }
}

/// The cells of a sweep file: index, seed, settings, and whether each is done.
pub(crate) fn cells(path: &Path) -> anyhow::Result<Vec<crate::SweepCell>> {
    let s = Sweep::load(path)?;
    Ok(s.cells
        .iter()
        .map(|c| crate::SweepCell {
            index: c.index,
            seed: c.seed,
            settings: c.settings.clone(),
            done: s.done(c),
        })
        .collect())
}

pub(crate) fn run(a: SweepArgs) -> anyhow::Result<()> {
    let s = Sweep::load(&a.config)?;
    if a.list {
        println!("cell,seed,settings,done");
        for c in &s.cells {
            let set: Vec<String> = c.settings.iter().map(|(k, v)| format!("{k}={v}")).collect();
            println!("{},{},\"{}\",{}", c.index, c.seed, set.join(" "), s.done(c));
        }
        return Ok(());
    }
    if let Some(EmitArg::Slurm) = a.emit {
        print!("{}", s.slurm()?);
        return Ok(());
    }
    if let Some(k) = a.cell {
        let Some(c) = s.cells.get(k) else {
            bail!(
                "{}: cell {k}: the sweep has cells 0 to {}",
                a.config.display(),
                s.cells.len() - 1
            )
        };
        if s.done(c) {
            eprintln!("cell {k} is done; skipped");
        } else {
            s.run_cell(c)?;
            eprintln!("cell {k} done");
        }
        return Ok(());
    }
    if !a.gather {
        let todo: Vec<&Cell> = s.cells.iter().filter(|c| !s.done(c)).collect();
        eprintln!(
            "{} cells, {} done, {} to run ({} at a time)",
            s.cells.len(),
            s.cells.len() - todo.len(),
            todo.len(),
            a.jobs
        );
        let pool = rayon::ThreadPoolBuilder::new().num_threads(a.jobs as usize).build()?;
        let results: Vec<anyhow::Result<()>> =
            pool.install(|| todo.par_iter().map(|c| s.run_cell(c)).collect());
        // Every cell that could run has run (and is marked); the first failure is reported.
        if let Some(e) = results.into_iter().find_map(|r| r.err()) {
            let _ = s.gather();
            return Err(e);
        }
    }
    let names = s.gather()?;
    eprintln!(
        "gathered {} table(s) into {}: {}",
        names.len(),
        s.out.join("tables").display(),
        names.join(", ")
    );
    Ok(())
}
