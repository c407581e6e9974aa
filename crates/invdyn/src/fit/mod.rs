//! The front door of `neuromotor fit`, as a library: a log and a [`FitConfig`] in, every
//! method fitted and scored on one split, the model of least validation error chosen, and the
//! files of a result set ([`ModelFile`], the comparison, the known layer's parameters) out.
//!
//! The protocol: the log is split into training and held-out rows ([`Split`]); the last
//! `validation` fraction of the training rows (or of its trajectories) validates every
//! choice — hyper-parameters, early stops, regularisation, and the saved method
//! ([`compare::choose`](crate::compare::choose)). The held-out rows are only scored.
//!
//! The command line parses its options into a [`FitConfig`] and prints; the Python package
//! builds one from keyword arguments and fits numpy arrays without a file in between.

mod file;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub use file::{companion, ModelFile, FORMAT, VERSION};

use crate::compare::{
    choose, chosen_heldout, chosen_model, evaluate_folds, Choice, Fold, Method, Scored, Settings,
};
use crate::error::{InvdynError, Result};
use crate::log::{forward_folds, Log, ReadOptions, Split};
use crate::{
    Coulomb, Extrapolation, FeatureSpec, GenericBasis, GpSpec, LayerSource, LayerSpec, Model,
    ResidualSpec, Samples, Terms, TrainSpec, TrainingRange, Tying,
};

/// The arm whose rigid-body model gives the known layer, and the name of its file (for
/// errors).
#[derive(Debug, Clone)]
pub struct FitArm {
    /// The arm.
    pub chain: neuromotor_robot::Chain,
    /// Its file, as errors name it.
    pub file: String,
}

/// What `fit` does: the methods, the split, and every method's settings. [`Default`] is what
/// `neuromotor fit` does without options.
#[derive(Debug, Clone)]
pub struct FitConfig {
    /// The arm (with a URDF); `None` fits the generic known layer.
    pub arm: Option<FitArm>,
    /// Gravity in the arm's base frame, m/s².
    pub gravity: [f64; 3],
    /// The methods, baselines first ([`Method::list`]).
    pub methods: Vec<Method>,
    /// How the held-out rows are split off.
    pub split: Split,
    /// The fraction of the training rows (or trajectories) that validates, in (0, 1): the
    /// last part of them, split into `folds` blocks.
    pub validation: f64,
    /// Forward-chaining folds: each validates on one block of the validation part and fits
    /// on every training row before it (less `gap`).
    pub folds: usize,
    /// Rows left out between a fold's fitting rows and its block (neighbouring rows of a log
    /// are near-copies, and derivative filters reach across them); `None` is 1 % of the
    /// training rows.
    pub gap: Option<usize>,
    /// The known layer's tying; `None` is base with an arm, free without.
    pub tying: Option<Tying>,
    /// Per-joint friction and armature columns.
    pub terms: Terms,
    /// Drop regressor columns that are zero on the data.
    pub prune_zero: bool,
    /// The generic layer's basis; `None` chooses on validation.
    pub generic_basis: Option<GenericBasis>,
    /// The residual network (and the MLP).
    pub residual: ResidualSpec,
    /// Network training.
    pub train: TrainSpec,
    /// Random features.
    pub features: FeatureSpec,
    /// Gaussian processes.
    pub gp: GpSpec,
    /// LWPR.
    pub lwpr: crate::LwprSpec,
    /// The Lagrangian network.
    pub lagrangian: crate::LagrangianSpec,
    /// The seed of every random choice.
    pub seed: u64,
}

impl Default for FitConfig {
    fn default() -> Self {
        let seed = 1;
        FitConfig {
            arm: None,
            gravity: [0.0, 0.0, -9.81],
            methods: Method::list(["all"]).expect("`all` is a method list"),
            split: Split::Blocks { train: 0.7 },
            validation: 0.3,
            folds: 3,
            gap: None,
            tying: None,
            terms: Terms {
                viscous: true,
                coulomb: Coulomb::Tanh { smoothing: 0.01 },
                armature: true,
            },
            prune_zero: false,
            generic_basis: None,
            residual: ResidualSpec::default(),
            train: TrainSpec {
                optimizer: crate::OptimizerKind::ADAM,
                train_known: false,
                seed,
                ..TrainSpec::default()
            },
            features: FeatureSpec { length_scale: 0.0, seed, ..FeatureSpec::default() },
            gp: GpSpec { seed, ..GpSpec::default() },
            lwpr: crate::LwprSpec { seed, ..Default::default() },
            lagrangian: crate::LagrangianSpec { seed, ..Default::default() },
            seed,
        }
    }
}

impl FitConfig {
    /// Seeds every random choice (the layer's states, the networks, the features, the GP's
    /// subsets) with `seed`.
    pub fn set_seed(&mut self, seed: u64) {
        (self.seed, self.train.seed, self.features.seed, self.gp.seed) = (seed, seed, seed, seed);
        (self.lwpr.seed, self.lagrangian.seed) = (seed, seed);
    }

    /// The methods' shared settings: the known layer of the arm (tied as asked), or none for
    /// the generic layer.
    ///
    /// # Errors
    /// A tying other than free without an arm.
    pub fn settings(&self) -> Result<Settings> {
        let tying = match (self.tying, &self.arm) {
            (Some(t), _) => t,
            (None, Some(_)) => Tying::Base,
            (None, None) => Tying::Free,
        };
        if self.arm.is_none() && tying != Tying::Free {
            return Err(crate::error::config(
                "tying",
                format!(
                    "{} ties weights to an arm's parameters and needs --urdf (an arm)",
                    tying.name()
                ),
            ));
        }
        let layer = self.arm.as_ref().map(|a| LayerSpec {
            source: LayerSource::RigidBody {
                chain: Box::new(a.chain.clone()),
                gravity: self.gravity,
            },
            terms: self.terms,
            tying,
            seed: self.seed,
            prune_zero: self.prune_zero,
        });
        Ok(Settings {
            layer,
            terms: self.terms,
            generic_basis: self.generic_basis,
            residual: self.residual.clone(),
            train: self.train.clone(),
            features: self.features,
            gp: self.gp,
            lwpr: self.lwpr,
            lagrangian: self.lagrangian,
        })
    }
}

/// The log, split: the rows that fit, validate (every choice) and score.
#[derive(Debug, Clone)]
pub struct Parts {
    /// Every row.
    pub all: Samples,
    /// Every training row (what the final closed-form models are solved on).
    pub train: Samples,
    /// The forward-chaining folds, earliest first: the rows fitted on, and the later block
    /// validated on.
    pub folds: Vec<(Samples, Samples)>,
    /// The last fold's fitting rows (the iterative models' final training rows).
    pub fit: Samples,
    /// The last fold's validation block.
    pub validation: Samples,
    /// The held-out rows, only scored.
    pub test: Samples,
    /// Where the held-out inputs leave the training inputs.
    pub extrapolation: Extrapolation,
    /// The training inputs' range (fit and validation rows).
    pub range: TrainingRange,
}

impl Parts {
    /// Checks `log` against the arm of `config` and splits it; `data` names the log in
    /// errors.
    ///
    /// # Errors
    /// The arm's joints are not the log's, targets that are not joint torques with an arm, a
    /// split that leaves a part empty, no validation rows.
    pub fn of(config: &FitConfig, log: &Log, data: &Path) -> Result<Parts> {
        let s = &log.samples;
        let mismatch = |message: String| InvdynError::Mismatch { what: "data", message };
        if let Some(a) = &config.arm {
            if a.chain.dof() != s.dof {
                return Err(mismatch(format!(
                    "{}: the arm has {} joints but {} has {} position columns",
                    a.file,
                    a.chain.dof(),
                    data.display(),
                    s.dof
                )));
            }
            if s.outputs != s.dof {
                return Err(mismatch(format!(
                    "{}: {} target columns for {} joints; the rigid-body layer predicts joint \
                     torques (leave out the arm for other outputs)",
                    data.display(),
                    s.outputs,
                    s.dof
                )));
            }
        }
        let (train_rows, test_rows) = config.split.rows(log)?;
        if !(config.validation > 0.0 && config.validation < 1.0) || config.folds == 0 {
            return Err(crate::error::config(
                "validation",
                format!(
                    "the validation fraction must be in (0, 1) and folds ≥ 1 (got {} and {})",
                    config.validation, config.folds
                ),
            ));
        }
        let gap = config.gap.unwrap_or(train_rows.len() / 100);
        let folds =
            forward_folds(&train_rows, log.groups.as_deref(), config.validation, config.folds, gap);
        if folds.is_empty() {
            return Err(InvdynError::TooFewRows {
                rows: train_rows.len(),
                needed: format!(
                    "{}: the training part leaves no validation rows; every choice of fit is \
                     made on them (more rows, or a larger validation fraction)",
                    data.display()
                ),
            });
        }
        let train = s.select(&train_rows);
        let test = s.select(&test_rows);
        let range = TrainingRange::of(&train)?;
        let folds: Vec<(Samples, Samples)> =
            folds.iter().map(|(f, v)| (s.select(f), s.select(v))).collect();
        let (fit, validation) = folds.last().cloned().expect("a fold");
        Ok(Parts {
            fit,
            validation,
            folds,
            train,
            extrapolation: range.check(&test.x),
            test,
            range,
            all: log.samples.clone(),
        })
    }
}

/// Every method of `config` fitted on `parts` and scored, in order; `each` sees each as it
/// finishes (to print its row).
///
/// # Errors
/// The first method that fails, named ([`InvdynError::Method`]).
pub fn fit_methods(
    config: &FitConfig,
    parts: &Parts,
    mut each: impl FnMut(&Scored),
) -> Result<Vec<Scored>> {
    let settings = config.settings()?;
    let rigid = config.arm.is_some();
    config
        .methods
        .iter()
        .map(|&m| {
            let name = m.name(rigid);
            let folds: Vec<Fold<'_>> =
                parts.folds.iter().map(|(f, v)| Fold { fit: f, validation: v }).collect();
            let outcome = evaluate_folds(m, &settings, &folds, &parts.train, &parts.test)
                .map_err(|e| InvdynError::Method { method: name, source: Box::new(e) })?;
            let s = Scored { name, outcome };
            each(&s);
            Ok(s)
        })
        .collect()
}

/// A finished fit: the split, every method's score, and the choice.
#[derive(Debug, Clone)]
pub struct Fitted {
    /// The split.
    pub parts: Parts,
    /// Every method, in the order run.
    pub scored: Vec<Scored>,
    /// The saved method and the methods that lose to linear regression.
    pub choice: Choice,
    /// The joints of the inputs, by name, if known (the arm's).
    pub joints: Option<Vec<String>>,
}

impl Fitted {
    /// Chooses among `scored` (on validation only).
    ///
    /// # Errors
    /// No method scored.
    pub fn new(parts: Parts, scored: Vec<Scored>) -> Result<Self> {
        let choice = choose(&scored)?;
        Ok(Fitted { parts, scored, choice, joints: None })
    }

    /// Saves `method`'s model for every output instead of the choice on validation (the
    /// choice of the best method stays as it is, for the report).
    ///
    /// # Errors
    /// A method that was not fitted.
    pub fn saving(mut self, method: Option<Method>) -> Result<Self> {
        if let Some(m) = method {
            let k = self.scored.iter().position(|s| s.outcome.method == m).ok_or_else(|| {
                crate::error::config(
                    "save",
                    format!("{} was not among the methods fitted", m.name(false)),
                )
            })?;
            self.choice.per_output.fill(k);
        }
        Ok(self)
    }

    /// Names the joints of the inputs (the arm's joint names).
    pub fn with_joints(mut self, joints: Option<Vec<String>>) -> Self {
        self.joints = joints;
        self
    }

    /// The saved model and its name: each output's method of least validation error (one
    /// method's model when every output chose it, else a per-output model).
    ///
    /// # Errors
    /// None in practice (the methods' models share inputs and outputs).
    pub fn chosen(&self) -> Result<(String, Model)> {
        chosen_model(&self.scored, &self.choice.per_output)
    }

    /// The saved model's held-out nMSE per output.
    pub fn chosen_heldout(&self) -> Vec<f64> {
        chosen_heldout(&self.scored, &self.choice.per_output)
    }

    /// The model file of the chosen model; `read` is how the log was read, `joints` the
    /// joints its input columns are of (the arm's, or the log's column names), if known.
    ///
    /// # Errors
    /// As [`Fitted::chosen`]; joint names not one per joint.
    pub fn model_file(&self, read: &ReadOptions) -> Result<ModelFile> {
        let (name, model) = self.chosen()?;
        let joints = self.joints.clone();
        ModelFile::new(&name, model, read, self.parts.range.clone())?.with_joints(joints)
    }

    /// The comparison as CSV, one row per method.
    pub fn comparison_csv(&self) -> String {
        let outputs = self.parts.all.outputs;
        let per = |p: &str| (1..=outputs).map(|k| format!("{p}_{k}")).collect::<Vec<_>>().join(",");
        let list = |v: &[f64]| v.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(",");
        let mut table = format!(
            "method,saved_outputs,loses_to_linear_on_validation,fit_s,predict_us_per_sample,mse,\
             {},{},heldout_outside_range_share,heldout_beyond_distance_share,choices,\
             fold_validation_nmse\n",
            per("validation_nmse"),
            per("nmse")
        );
        let e = &self.parts.extrapolation;
        for (i, Scored { name, outcome: o }) in self.scored.iter().enumerate() {
            let val = match &o.validation {
                Some(v) => list(v),
                None => vec![""; outputs].join(","),
            };
            let saved: Vec<String> = (0..outputs)
                .filter(|&o| self.choice.per_output[o] == i)
                .map(|o| (o + 1).to_string())
                .collect();
            let folds: Vec<String> = o
                .folds
                .iter()
                .map(|f| f.iter().map(|v| format!("{v:.5}")).collect::<Vec<_>>().join(" "))
                .collect();
            let _ = writeln!(
                table,
                "{name},{},{},{:?},{:?},{:?},{val},{},{:?},{:?},\"{}\",\"{}\"",
                saved.join(" "),
                self.choice.losers.contains(name),
                o.fit_seconds,
                o.predict_micros,
                o.mse,
                list(&o.nmse),
                e.outside_share(),
                e.beyond_share(),
                o.choices.replace('"', "'"),
                folds.join(" | ")
            );
        }
        table
    }

    /// The files of the result set at `out`: the model file, the comparison
    /// (`OUT.comparison.csv`) and, when the chosen model has a known layer, its parameters
    /// (`OUT.parameters.csv`).
    ///
    /// # Errors
    /// As [`Fitted::model_file`].
    pub fn files(&self, out: &Path, read: &ReadOptions) -> Result<Vec<(PathBuf, String)>> {
        let mut set = vec![
            (out.to_path_buf(), self.model_file(read)?.to_json()),
            (companion(out, "comparison.csv"), self.comparison_csv()),
        ];
        if let Some(t) = parameter_table(&self.chosen()?.1) {
            set.push((companion(out, "parameters.csv"), t));
        }
        Ok(set)
    }
    /// Writes the result set of [`Fitted::files`] as one: every file staged first, then all
    /// renamed.
    ///
    /// # Errors
    /// As [`Fitted::files`], and the write.
    pub fn save(&self, out: &Path, read: &ReadOptions) -> Result<()> {
        Ok(neuromotor_files::write_set(&self.files(out, read)?)?)
    }
}

/// `name,value,model` rows of a model's known layer's parameters (with the arm's own values),
/// `None` without a known layer.
pub fn parameter_table(model: &Model) -> Option<String> {
    let m = model.known()?;
    let layer = m.layer()?;
    let theta = m.parameters()?;
    let (values, nominal) = match m.standard_parameters() {
        Some(phi) => (phi, layer.nominal_standard().map(<[f64]>::to_vec)),
        None => (theta.to_vec(), layer.nominal_weights()),
    };
    let names = layer.parameter_names();
    let mut t = String::from("name,value,model\n");
    for (k, (n, v)) in names.iter().zip(&values).enumerate() {
        let nom = nominal.as_ref().map_or(String::new(), |x| format!("{:?}", x[k]));
        let _ = writeln!(t, "\"{}\",{v:?},{nom}", n.replace('"', "'"));
    }
    Some(t)
}

/// Builds a log of samples in time order (no trajectory column), as `fit` on arrays takes.
pub fn log_of(samples: Samples) -> Log {
    Log { samples, groups: None, derived: Vec::new(), joints: None, roles: None }
}
