//! Typed option values: every fixed choice a [`clap::ValueEnum`] (so `--help` lists the
//! choices and clap refuses a bad one, naming the valid ones), and every small language of an
//! option (`--obstacle circle:x,y,r`, `--coulomb tanh:0.01`, vectors, sizes) a value parser
//! into a typed value. What the libraries parse themselves (`--split`, `--filter`,
//! `--columns`) they parse through `FromStr`, with their own typed errors.

use clap::ValueEnum;
use neuromotor_experiments::{find, Entry, EXPERIMENTS};
use neuromotor_invdyn::compare::Method;
use neuromotor_invdyn::{Coulomb, GenericBasis, OptimizerKind, Tying};
use neuromotor_nn::Activation;
use neuromotor_robot::models::{self, Model};
use neuromotor_robot::RobotError;
use neuromotor_som::plan::Search;

/// Why an option's value was refused.
#[derive(Debug, thiserror::Error)]
pub(crate) enum ValueError {
    /// A part of the value is not a number.
    #[error("'{0}' is not a number")]
    NotANumber(String),
    /// A number is infinite or NaN.
    #[error("'{0}' is not finite")]
    NotFinite(String),
    /// The value does not have the form the option takes.
    #[error("expected {expected}, got '{got}'")]
    Form {
        /// The form.
        expected: &'static str,
        /// What was given.
        got: String,
    },
    /// No experiment of this name.
    #[error("no experiment named '{name}' (known: {known})")]
    UnknownExperiment {
        /// The name given.
        name: String,
        /// The names that exist.
        known: String,
    },
    /// A number is outside the option's range.
    #[error("{what}, got {got}")]
    Range {
        /// The range, as a phrase.
        what: &'static str,
        /// What was given.
        got: String,
    },
}

fn number(s: &str) -> Result<f64, ValueError> {
    let v: f64 = s.trim().parse().map_err(|_| ValueError::NotANumber(s.to_string()))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ValueError::NotFinite(s.to_string()))
    }
}

/// `N` comma-separated finite numbers.
fn numbers<const N: usize>(s: &str, expected: &'static str) -> Result<[f64; N], ValueError> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != N {
        return Err(ValueError::Form { expected, got: s.to_string() });
    }
    let mut v = [0.0; N];
    for (o, p) in v.iter_mut().zip(parts) {
        *o = number(p)?;
    }
    Ok(v)
}

/// `X,Y,Z`.
pub(crate) fn vec3(s: &str) -> Result<[f64; 3], ValueError> {
    numbers::<3>(s, "X,Y,Z")
}

/// `A,B`.
pub(crate) fn pair(s: &str) -> Result<[f64; 2], ValueError> {
    numbers::<2>(s, "two comma-separated numbers")
}

/// A finite number > 0.
pub(crate) fn positive(s: &str) -> Result<f64, ValueError> {
    let v = number(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(ValueError::Range { what: "must be > 0", got: s.to_string() })
    }
}

/// A finite number ≥ 0.
pub(crate) fn non_negative(s: &str) -> Result<f64, ValueError> {
    let v = number(s)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(ValueError::Range { what: "must be ≥ 0", got: s.to_string() })
    }
}

/// `N` comma-separated lattice extents, each 1 to 1000.
fn extents<const N: usize>(s: &str, expected: &'static str) -> Result<[usize; N], ValueError> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != N {
        return Err(ValueError::Form { expected, got: s.to_string() });
    }
    let mut v = [0; N];
    for (o, p) in v.iter_mut().zip(parts) {
        *o = p.trim().parse().map_err(|_| ValueError::NotANumber(p.to_string()))?;
        if !(1..=1000).contains(o) {
            return Err(ValueError::Range {
                what: "every lattice extent must be 1 to 1000",
                got: s.to_string(),
            });
        }
    }
    Ok(v)
}

/// A 3-D lattice `A,B,C`.
pub(crate) fn dims3(s: &str) -> Result<[usize; 3], ValueError> {
    extents::<3>(s, "three comma-separated lattice extents A,B,C")
}

/// A 2-D lattice `A,B`.
pub(crate) fn dims2(s: &str) -> Result<[usize; 2], ValueError> {
    extents::<2>(s, "two comma-separated lattice extents A,B")
}

/// A fraction strictly between 0 and 1.
pub(crate) fn fraction(s: &str) -> Result<f64, ValueError> {
    let v = number(s)?;
    if v > 0.0 && v < 1.0 {
        Ok(v)
    } else {
        Err(ValueError::Range { what: "must be a fraction in (0, 1)", got: s.to_string() })
    }
}

/// A whole number ≥ 1.
pub(crate) fn count(s: &str) -> Result<usize, ValueError> {
    match s.trim().parse::<usize>() {
        Ok(n) if n > 0 => Ok(n),
        _ => Err(ValueError::Range { what: "must be a whole number ≥ 1", got: s.to_string() }),
    }
}

/// `JOINT=VALUE`.
pub(crate) fn lock(s: &str) -> Result<(String, f64), ValueError> {
    match s.split_once('=') {
        Some((j, v)) if !j.trim().is_empty() => Ok((j.trim().to_string(), number(v)?)),
        _ => Err(ValueError::Form { expected: "JOINT=VALUE", got: s.to_string() }),
    }
}

/// `ROWSxCOLS`.
pub(crate) fn size(s: &str) -> Result<(usize, usize), ValueError> {
    let (a, b) = s
        .split_once(['x', 'X', '×'])
        .ok_or_else(|| ValueError::Form { expected: "ROWSxCOLS", got: s.to_string() })?;
    Ok((count(a)?, count(b)?))
}

/// A built-in arm by name (`neuromotor models` lists them).
pub(crate) fn arm(s: &str) -> Result<Model, RobotError> {
    models::by_name(s)
}

/// An experiment of the registry, or all of them.
#[derive(Debug, Clone, Copy)]
pub(crate) enum ExperimentArg {
    /// Every experiment.
    All,
    /// This one.
    One(&'static Entry),
}

/// `all` or an experiment's name.
pub(crate) fn experiment(s: &str) -> Result<ExperimentArg, ValueError> {
    if s == "all" {
        return Ok(ExperimentArg::All);
    }
    find(s).map(ExperimentArg::One).ok_or_else(|| ValueError::UnknownExperiment {
        name: s.to_string(),
        known: EXPERIMENTS.iter().map(|e| e.name).collect::<Vec<_>>().join(", "),
    })
}

/// An obstacle given on the command line, in the plane of the arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum ObstacleArg {
    /// `circle:x,y,r`.
    Circle([f64; 3]),
    /// `box:x0,y0,x1,y1`.
    Box([f64; 4]),
}

/// `circle:x,y,r` (r > 0) or `box:x0,y0,x1,y1` (x0 < x1, y0 < y1).
pub(crate) fn obstacle(s: &str) -> Result<ObstacleArg, ValueError> {
    let form = || ValueError::Form { expected: "circle:x,y,r or box:x0,y0,x1,y1", got: s.into() };
    let (kind, rest) = s.split_once(':').ok_or_else(form)?;
    match kind {
        "circle" => {
            let [x, y, r] = numbers::<3>(rest, "circle:x,y,r (3 numbers)")?;
            if r > 0.0 {
                Ok(ObstacleArg::Circle([x, y, r]))
            } else {
                Err(ValueError::Range { what: "a circle needs a positive radius", got: s.into() })
            }
        }
        "box" => {
            let [x0, y0, x1, y1] = numbers::<4>(rest, "box:x0,y0,x1,y1 (4 numbers)")?;
            if x0 < x1 && y0 < y1 {
                Ok(ObstacleArg::Box([x0, y0, x1, y1]))
            } else {
                Err(ValueError::Range { what: "a box needs x0 < x1 and y0 < y1", got: s.into() })
            }
        }
        _ => Err(form()),
    }
}

/// `sign` or `tanh:EPSILON` (EPSILON > 0, rad/s).
pub(crate) fn coulomb(s: &str) -> Result<Coulomb, ValueError> {
    if s == "sign" {
        return Ok(Coulomb::Sign);
    }
    let eps = s
        .strip_prefix("tanh:")
        .ok_or_else(|| ValueError::Form { expected: "sign or tanh:EPSILON", got: s.into() })?;
    Ok(Coulomb::Tanh { smoothing: positive(eps)? })
}

/// A kernel length scale: chosen on the validation rows, or given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum LengthScale {
    /// Chosen on the validation rows.
    Auto,
    /// This length, in standardised units.
    Fixed(f64),
}

impl LengthScale {
    /// As `FeatureSpec::length_scale` takes it (0 is "choose").
    pub(crate) fn value(self) -> f64 {
        match self {
            LengthScale::Auto => 0.0,
            LengthScale::Fixed(v) => v,
        }
    }
}

/// `auto` or a positive number.
pub(crate) fn length_scale(s: &str) -> Result<LengthScale, ValueError> {
    if s == "auto" {
        Ok(LengthScale::Auto)
    } else {
        positive(s).map(LengthScale::Fixed)
    }
}

/// A method of `fit`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum MethodArg {
    /// The training targets' mean (always in the table).
    Mean,
    /// Linear regression on [q, qd, qdd, 1], ridge chosen on validation (always in the table).
    Linear,
    /// The known layer alone (the URDF arm's regressor, else the generic terms), ridge or
    /// truncated SVD chosen on validation.
    #[value(name = "rigid-body", aliases = ["known-functions", "known"])]
    Known,
    /// A network alone.
    Mlp,
    /// The known layer and a residual network on what it leaves.
    Preorganized,
    /// Random Fourier features, batch ridge regression.
    Features,
    /// Random Fourier features learning on-line over the held-out stream.
    FeaturesOnline,
    /// A Gaussian process (ARD squared-exponential kernel, marginal likelihood).
    Gp,
    /// A Gaussian process on what linear regression leaves.
    LinearGp,
    /// A Gaussian process on the known layer's residual.
    #[value(name = "known-gp", aliases = ["rigid-body-gp"])]
    KnownGp,
    /// Locally weighted projection regression (receptive fields with partial least squares).
    Lwpr,
    /// A deep Lagrangian network: mass matrix and potential learned, τ from Euler–Lagrange.
    #[value(aliases = ["delan"])]
    Lagrangian,
    /// Every method but features-online.
    All,
}

impl MethodArg {
    /// The methods a list of choices names, `all` expanded, each once: the baselines (mean,
    /// linear) first and always, then the others in the order given.
    pub(crate) fn methods(args: &[MethodArg]) -> Vec<Method> {
        let names: Vec<String> = args
            .iter()
            .map(|a| a.to_possible_value().expect("no skipped value").get_name().to_string())
            .collect();
        Method::list(names.iter().map(String::as_str)).expect("every value names a method")
    }

    /// The one method this choice names (`None` for `all`).
    pub(crate) fn method(self) -> Option<Method> {
        Method::from_name(self.to_possible_value().expect("no skipped value").get_name())
    }
}

/// The generic layer's basis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum BasisArg {
    /// Compact or full, whichever validates better.
    Auto,
    /// O(n²) terms per output.
    Compact,
    /// O(n³) terms: velocity products times sin/cos of every angle too.
    Full,
}

impl BasisArg {
    pub(crate) fn basis(self) -> Option<GenericBasis> {
        match self {
            BasisArg::Auto => None,
            BasisArg::Compact => Some(GenericBasis::Compact),
            BasisArg::Full => Some(GenericBasis::Full),
        }
    }
}

/// How the known layer's weights are tied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum TyingArg {
    /// One weight per unit and joint, as Tsuji & Ito's Fig. 4.
    Free,
    /// The base parameters.
    Base,
    /// The links' standard parameters.
    Physical,
    /// Standard parameters kept physically consistent.
    Consistent,
}

impl From<TyingArg> for Tying {
    fn from(t: TyingArg) -> Tying {
        match t {
            TyingArg::Free => Tying::Free,
            TyingArg::Base => Tying::Base,
            TyingArg::Physical => Tying::Physical,
            TyingArg::Consistent => Tying::Consistent,
        }
    }
}

/// An optimizer, with the library's default settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum OptimizerArg {
    /// Adam.
    Adam,
    /// Gradient descent.
    Sgd,
    /// Gradient descent with momentum.
    Momentum,
    /// Delta-bar-delta (Tsuji & Ito's choice).
    #[value(alias = "delta-bar-delta")]
    Dbd,
    /// Levenberg–Marquardt, for small problems.
    #[value(alias = "levenberg-marquardt")]
    Lm,
}

impl OptimizerArg {
    /// The optimizer, its rate (or for lm the initial damping) set to `lr` when given.
    pub(crate) fn kind(self, lr: Option<f64>) -> OptimizerKind {
        let mut k = match self {
            OptimizerArg::Adam => OptimizerKind::ADAM,
            OptimizerArg::Sgd => OptimizerKind::SGD,
            OptimizerArg::Momentum => OptimizerKind::MOMENTUM,
            OptimizerArg::Dbd => OptimizerKind::DELTA_BAR_DELTA,
            OptimizerArg::Lm => OptimizerKind::LEVENBERG_MARQUARDT,
        };
        if let Some(v) = lr {
            match &mut k {
                OptimizerKind::Sgd { lr }
                | OptimizerKind::Momentum { lr, .. }
                | OptimizerKind::Adam { lr } => *lr = v,
                OptimizerKind::DeltaBarDelta { rate, .. } => *rate = v,
                OptimizerKind::LevenbergMarquardt { lambda } => *lambda = v,
            }
        }
        k
    }
}

/// When joint training stops.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum StopArg {
    /// At the minimum of Tsuji & Ito's generalization index on the validation rows.
    GIndex,
    /// At the minimum of the validation rows' nMSE.
    HeldOut,
    /// After every iteration.
    None,
}

/// A hidden activation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum ActivationArg {
    /// tanh, in [−1, 1].
    Tanh,
    /// The logistic sigmoid, in [0, 1].
    Sigmoid,
}

impl From<ActivationArg> for Activation {
    fn from(a: ActivationArg) -> Activation {
        match a {
            ActivationArg::Tanh => Activation::Tanh,
            ActivationArg::Sigmoid => Activation::Sigmoid,
        }
    }
}

/// A per-joint friction column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum FrictionArg {
    /// No friction columns.
    None,
    /// Viscous, q̇.
    Viscous,
    /// Coulomb, as --coulomb says.
    Coulomb,
}

/// A built-in arm (`neuromotor models` lists them with their joints).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum ArmArg {
    /// Tsuji & Ito's 2-link direct-drive arm (horizontal plane).
    TsujiIto,
    /// An SM²-like flexible, high-friction 3-DOF arm (Newton & Xu).
    Sm2,
    /// Sayers' 2-link arm with unit links.
    Sayers,
    /// A 5-DOF reaching arm (Martinez & Schulten's set-up).
    Reach5,
    /// A 7-DOF arm.
    SevenDof,
}

impl ArmArg {
    /// The model's name in `neuromotor_robot::models`.
    pub(crate) fn name(self) -> &'static str {
        match self {
            ArmArg::TsujiIto => "tsuji-ito",
            ArmArg::Sm2 => "sm2",
            ArmArg::Sayers => "sayers",
            ArmArg::Reach5 => "reach5",
            ArmArg::SevenDof => "seven-dof",
        }
    }
}

/// What a URDF's inertia that no real body has becomes (`--inertia`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum InertiaArg {
    /// Refuse the file, naming the link.
    Refuse,
    /// Keep the numbers as Pinocchio does.
    AsIs,
    /// Even the principal moments as MuJoCo's balanceinertia does, saying by how much.
    Balance,
}

impl From<InertiaArg> for neuromotor_robot::InertiaPolicy {
    fn from(a: InertiaArg) -> Self {
        match a {
            InertiaArg::Refuse => Self::Refuse,
            InertiaArg::AsIs => Self::AsIs,
            InertiaArg::Balance => Self::Balance,
        }
    }
}

/// A simulator of `learn`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum PlantArg {
    /// Ours (RK4 of the rigid-body dynamics, friction, armature).
    Ours,
    /// MuJoCo (a build with `--features mujoco`).
    Mujoco,
}

impl From<PlantArg> for neuromotor_experiments::learn::PlantKind {
    fn from(p: PlantArg) -> Self {
        match p {
            PlantArg::Ours => Self::Ours,
            PlantArg::Mujoco => Self::Mujoco,
        }
    }
}

/// A path search over the map's lattice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum SearchArg {
    /// The wavefront of Sayers' Fig. 5.2.
    Wavefront,
    /// The shortest path on the lattice.
    #[value(alias = "shortest")]
    ShortestPath,
}

impl From<SearchArg> for Search {
    fn from(s: SearchArg) -> Search {
        match s {
            SearchArg::Wavefront => Search::Wavefront,
            SearchArg::ShortestPath => Search::ShortestPath,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obstacles_parse_and_bad_ones_say_why() {
        assert_eq!(obstacle("circle:1,2,0.5").unwrap(), ObstacleArg::Circle([1.0, 2.0, 0.5]));
        assert_eq!(obstacle("box:0,0,1,2").unwrap(), ObstacleArg::Box([0.0, 0.0, 1.0, 2.0]));
        for (bad, why) in [
            ("circle:1,2,-1", "positive radius"),
            ("box:1,0,0,2", "x0 < x1"),
            ("circle:1,2", "3 numbers"),
            ("ring:1,2,3", "circle:x,y,r or box"),
            ("circle:1,x,2", "'x' is not a number"),
            ("circle:1,inf,2", "not finite"),
        ] {
            let e = obstacle(bad).unwrap_err().to_string();
            assert!(e.contains(why), "{bad}: {e}");
        }
    }

    #[test]
    fn the_arm_choices_are_the_built_in_models() {
        let ours: Vec<&str> = ArmArg::value_variants().iter().map(|a| a.name()).collect();
        assert_eq!(ours, neuromotor_robot::models::NAMES);
        for a in ArmArg::value_variants() {
            assert_eq!(a.to_possible_value().unwrap().get_name(), a.name());
        }
    }

    #[test]
    fn all_expands_and_each_method_appears_once() {
        let m = MethodArg::methods(&[MethodArg::Mlp, MethodArg::All, MethodArg::Linear]);
        assert_eq!(
            m,
            vec![
                Method::Mean,
                Method::Linear,
                Method::Mlp,
                Method::Known,
                Method::Preorganized,
                Method::Features,
                Method::Gp,
                Method::LinearGp,
                Method::KnownGp
            ]
        );
    }

    #[test]
    fn coulomb_and_length_scale_parse() {
        assert_eq!(coulomb("tanh:0.02").unwrap(), Coulomb::Tanh { smoothing: 0.02 });
        assert!(coulomb("tanh:0").is_err() && coulomb("cosh:1").is_err());
        assert_eq!(length_scale("auto").unwrap(), LengthScale::Auto);
        assert!(length_scale("-1").is_err());
        assert_eq!(size("20x30").unwrap(), (20, 30));
        assert!(size("0x3").is_err());
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 512, ..Default::default() })]

        /// Every option mini-language of the CLI answers any text with a value or an error,
        /// never a panic: arbitrary strings, and strings made of the languages' own pieces.
        #[test]
        fn option_values_never_panic(
            text in ".{0,40}",
            pieces in proptest::collection::vec(
                proptest::sample::select(vec![
                    "0", "1.5", "-2", "1e308", "nan", "inf", ",", ":", "x", "circle", "box",
                    "tanh", "sign", "auto", "=", " ", "20", "0x", "all", "rigid-body", "", "1e-400",
                ]),
                0..8,
            ),
        ) {
            for s in [text.as_str(), pieces.concat().as_str()] {
                let _ = (vec3(s), pair(s), positive(s), fraction(s), count(s), lock(s), size(s));
                let _ = (experiment(s), obstacle(s), coulomb(s), length_scale(s), arm(s));
            }
        }
    }
}

/// `neuromotor ros2 control --controller`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Ros2Controller {
    /// PID alone (the generic 2 Hz gains of `learn`).
    Pid,
    /// PID + feedback-error learning (Newton & Xu's networks on the arm's regressor inputs).
    Fel,
    /// Computed torque from the URDF's model, at the PID's bandwidth (needs the model the
    /// learners do without).
    ComputedTorque,
}

/// `neuromotor ros2 control --reference`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum Ros2Reference {
    /// Cycloidal random moves within the URDF's limits (as `learn` trains on).
    Random,
    /// Newton & Xu's stochastic rule in joint space.
    Stochastic,
    /// Trajectories on the reference topic.
    Topic,
}
