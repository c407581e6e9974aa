//! # neuromotor (Python)
//!
//! The Python package's extension module (`neuromotor._neuromotor`, re-exported by the
//! `neuromotor` package): an arm's dynamics on numpy arrays, batched — one call, many states,
//! the rows shared out over threads with the GIL released — `fit` / `predict`, the
//! feedback-error-learning controller and the plants stepped from Python, Kohonen maps and the
//! motion map's path planning. Errors arrive as `neuromotor.NeuromotorError` with the CLI's
//! messages; a wrong shape or a non-finite input is a `ValueError` naming the argument.
//!
//! ```text
//! import numpy as np, neuromotor as nm
//! arm = nm.Arm.builtin("sm2")
//! q = np.zeros((100_000, arm.dof))
//! tau = arm.rnea(q, q, q)          # (100000, 3), one call
//! ```

use std::borrow::Cow;
use std::path::PathBuf;

use nalgebra::{DMatrix, Vector3};
use neuromotor_control::{
    newton_xu_features, regressor_features, Controller, FeatureEvaluator, Fel as RsFel, FelConfig,
    Pid, PidGains, Reference, State,
};
use neuromotor_invdyn::compare::Method;
use neuromotor_invdyn::fit::{fit_methods, FitArm, FitConfig, Fitted, ModelFile, Parts};
use neuromotor_invdyn::log::ReadOptions;
use neuromotor_invdyn::{Samples, Tying};
use neuromotor_robot::{
    aba, load_urdf, load_urdf_with, mass_matrix, models, regressor, rnea_batch, tool_position,
    Chain, FlexibleArm, Plant as RsPlant, PlantConfig, RigidArm, UrdfOptions, Workspace,
};
use neuromotor_som::motion::{self, MotionSampler};
use neuromotor_som::plan::{plan, Obstacle, PlanConfig};
use neuromotor_som::{
    metrics, Connectivity, Init, Lattice, Neighbourhood, Order, Schedule, Som as RsSom,
    TrainSchedule,
};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyReadonlyArrayDyn};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use rayon::prelude::*;

create_exception!(
    _neuromotor,
    NeuromotorError,
    PyException,
    "An error of neuromotor (a bad file, setting or model), with the CLI's message."
);

fn err(e: impl std::fmt::Display) -> PyErr {
    NeuromotorError::new_err(e.to_string())
}

fn anyhow_err(e: anyhow::Error) -> PyErr {
    NeuromotorError::new_err(format!("{e:#}"))
}

/// Rows of `n` values from a `(N, n)` or `(n,)` array: the values (borrowed from a
/// C-contiguous array, copied from any other layout), N, and whether it was batched (2-D).
/// Non-finite values and wrong shapes are `ValueError`s naming the argument.
fn rows<'a>(
    name: &str,
    a: &'a PyReadonlyArrayDyn<'_, f64>,
    n: usize,
) -> PyResult<(Cow<'a, [f64]>, usize, bool)> {
    let (data, count, batched) = shaped(name, a, n)?;
    finite(name, &data, n)?;
    Ok((data, count, batched))
}

/// [`rows`] without the finiteness check (for callers that check inside their parallel
/// blocks and call [`finite`] for the message).
fn shaped<'a>(
    name: &str,
    a: &'a PyReadonlyArrayDyn<'_, f64>,
    n: usize,
) -> PyResult<(Cow<'a, [f64]>, usize, bool)> {
    let v = a.as_array();
    let shape = v.shape().to_vec();
    let (count, batched) = match shape.as_slice() {
        [k] if *k == n => (1, false),
        [r, k] if *k == n => (*r, true),
        _ => {
            return Err(PyValueError::new_err(format!(
                "{name}: expected shape (N, {n}) or ({n},), got {shape:?}"
            )))
        }
    };
    let data: Cow<'a, [f64]> = match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(v.iter().copied().collect()),
    };
    Ok((data, count, batched))
}

/// Whether every value is finite, in one vectorisable pass.
fn all_finite(data: &[f64]) -> bool {
    data.iter().fold(true, |ok, x| ok & x.is_finite())
}

/// A `ValueError` naming the row and column of the first non-finite value of `name`.
fn finite(name: &str, data: &[f64], n: usize) -> PyResult<()> {
    if all_finite(data) {
        return Ok(());
    }
    let i = data.iter().position(|x| !x.is_finite()).unwrap_or(0);
    Err(PyValueError::new_err(format!(
        "{name}: row {}, column {} is not finite ({})",
        i / n.max(1),
        i % n.max(1),
        data[i]
    )))
}

/// Three arrays of rows of `n` (q, q̇ and q̈ or τ), checked as [`rows`] does and for equal
/// row counts: the three, the count and whether batched.
type Three<'a> = ([Cow<'a, [f64]>; 3], usize, bool);

fn rows3<'a>(
    names: [&str; 3],
    arrays: [&'a PyReadonlyArrayDyn<'_, f64>; 3],
    n: usize,
) -> PyResult<Three<'a>> {
    let three = shaped3(names, arrays, n)?;
    for (name, data) in names.iter().zip(&three.0) {
        finite(name, data, n)?;
    }
    Ok(three)
}

/// [`rows3`] without the finiteness check (see [`shaped`]).
fn shaped3<'a>(
    names: [&str; 3],
    arrays: [&'a PyReadonlyArrayDyn<'_, f64>; 3],
    n: usize,
) -> PyResult<Three<'a>> {
    let (a, c, b) = shaped(names[0], arrays[0], n)?;
    let (x, c1, _) = shaped(names[1], arrays[1], n)?;
    let (y, c2, _) = shaped(names[2], arrays[2], n)?;
    if c1 != c || c2 != c {
        return Err(PyValueError::new_err(format!(
            "{}, {} and {} have {c}, {c1} and {c2} rows",
            names[0], names[1], names[2]
        )));
    }
    Ok(([a, x, y], c, b))
}

/// `data` as an array of shape `(N, rest…)` when batched, `(rest…)` otherwise.
fn array<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    count: usize,
    batched: bool,
    rest: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let mut shape = if batched { vec![count] } else { vec![] };
    shape.extend_from_slice(rest);
    let a = ArrayD::from_shape_vec(IxDyn(&shape), data).map_err(err)?;
    Ok(a.into_pyarray(py))
}

/// Runs `f` on every row, rows shared out over threads (each with its own workspace), with
/// the GIL released; deterministic, every row computed alone.
fn per_row<F>(py: Python<'_>, chain: &Chain, count: usize, width: usize, f: F) -> PyResult<Vec<f64>>
where
    F: Fn(&mut Workspace, usize, &mut [f64]) -> neuromotor_robot::Result<()> + Sync,
{
    let mut out = vec![0.0; count * width];
    py.detach(|| {
        // Blocks of rows per task, so each task sizes one workspace for many rows.
        out.par_chunks_mut(width.max(1))
            .enumerate()
            .with_min_len(512)
            .try_for_each_init(|| Workspace::new(chain), |ws, (r, o)| f(ws, r, o))
    })
    .map_err(err)?;
    Ok(out)
}

/// Rows per task of [`per_block`]: enough to size one workspace for many rows and to keep
/// both the SIMD lane groups and the threads busy.
const BLOCK: usize = 256;

/// Why a block of [`per_block`] stopped.
enum BlockError {
    Robot(neuromotor_robot::RobotError),
    /// An input of the block is not finite (the caller names the first one).
    NonFinite,
}

impl From<neuromotor_robot::RobotError> for BlockError {
    fn from(e: neuromotor_robot::RobotError) -> Self {
        BlockError::Robot(e)
    }
}

/// As [`per_row`], for functions of a block of rows: `f(ws, first row, out)` fills `out`'s
/// rows (`out.len() / width` of them) from row `first` on; `on_non_finite` gives the error
/// when a block finds a non-finite input.
fn per_block<F>(
    py: Python<'_>,
    chain: &Chain,
    count: usize,
    width: usize,
    f: F,
    on_non_finite: impl FnOnce() -> PyResult<()>,
) -> PyResult<Vec<f64>>
where
    F: Fn(&mut Workspace, usize, &mut [f64]) -> Result<(), BlockError> + Sync,
{
    let mut out = vec![0.0; count * width];
    let done = py.detach(|| {
        out.par_chunks_mut((width * BLOCK).max(1))
            .enumerate()
            .try_for_each_init(|| Workspace::new(chain), |ws, (b, o)| f(ws, b * BLOCK, o))
    });
    match done {
        Ok(()) => Ok(out),
        Err(BlockError::Robot(e)) => Err(err(e)),
        Err(BlockError::NonFinite) => {
            on_non_finite()?;
            Err(err("a non-finite input (not found again)"))
        }
    }
}

/// An arm: a built-in model or a URDF, and the gravity its dynamics use.
#[pyclass(module = "neuromotor", name = "Arm")]
#[derive(Clone)]
struct Arm {
    chain: Chain,
    gravity: Vector3<f64>,
}

#[pymethods]
impl Arm {
    /// A built-in arm by name (`neuromotor.models()`), with its own gravity.
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Arm> {
        let m = models::by_name(name).map_err(err)?;
        Ok(Arm { chain: m.chain, gravity: m.gravity })
    }

    /// A URDF arm (every movable joint), gravity −9.81 m/s² along z.
    #[staticmethod]
    fn from_urdf(path: PathBuf) -> PyResult<Arm> {
        let chain = load_urdf(&path).map_err(err)?;
        Ok(Arm { chain, gravity: Vector3::new(0.0, 0.0, -9.81) })
    }

    /// Degrees of freedom.
    #[getter]
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// The arm's name.
    #[getter]
    fn name(&self) -> String {
        self.chain.name().to_string()
    }

    /// The joints' names, in order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.chain.joints().iter().map(|j| j.name.clone()).collect()
    }

    /// Gravity, m/s².
    #[getter]
    fn get_gravity(&self) -> [f64; 3] {
        self.gravity.into()
    }

    #[setter]
    fn set_gravity(&mut self, g: [f64; 3]) -> PyResult<()> {
        if g.iter().any(|v| !v.is_finite()) {
            return Err(PyValueError::new_err("gravity: must be three finite numbers"));
        }
        self.gravity = Vector3::from(g);
        Ok(())
    }

    /// Inverse dynamics (RNEA): τ for each row of q, q̇, q̈ — `(N, n)` in, `(N, n)` out (or one
    /// state of shape `(n,)`).
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArrayDyn<'py, f64>,
        qd: PyReadonlyArrayDyn<'py, f64>,
        qdd: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.chain.dof();
        let ([q, qd, qdd], c, b) = shaped3(["q", "qd", "qdd"], [&q, &qd, &qdd], n)?;
        let g = self.gravity;
        // Four states per SIMD lane group in each block (`rnea_batch`): each row as `rnea`
        // gives it alone. Each block checks its own inputs are finite (one pass over the
        // arrays, shared out over the threads, while they are in cache).
        let out = per_block(
            py,
            &self.chain,
            c,
            n,
            |ws, r, o| {
                let s = r * n..r * n + o.len();
                let (a, v, w) = (&q[s.clone()], &qd[s.clone()], &qdd[s]);
                if !(all_finite(a) && all_finite(v) && all_finite(w)) {
                    return Err(BlockError::NonFinite);
                }
                Ok(rnea_batch(&self.chain, ws, a, v, w, &g, o)?)
            },
            || {
                finite("q", &q, n)?;
                finite("qd", &qd, n)?;
                finite("qdd", &qdd, n)
            },
        )?;
        array(py, out, c, b, &[n])
    }

    /// The joint-space mass matrix (CRBA) at each row of q: `(N, n, n)`.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.chain.dof();
        let (q, c, b) = rows("q", &q, n)?;
        let out = per_row(py, &self.chain, c, n * n, |ws, r, o| {
            let mut m = DMatrix::zeros(n, n);
            mass_matrix(&self.chain, ws, &q[r * n..(r + 1) * n], &mut m)?;
            for i in 0..n {
                for j in 0..n {
                    o[i * n + j] = m[(i, j)];
                }
            }
            Ok(())
        })?;
        array(py, out, c, b, &[n, n])
    }

    /// Forward dynamics (ABA): q̈ for each row of q, q̇, τ.
    fn aba<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArrayDyn<'py, f64>,
        qd: PyReadonlyArrayDyn<'py, f64>,
        tau: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.chain.dof();
        let ([q, qd, tau], c, b) = rows3(["q", "qd", "tau"], [&q, &qd, &tau], n)?;
        let g = self.gravity;
        let out = per_row(py, &self.chain, c, n, |ws, r, o| {
            let s = r * n..(r + 1) * n;
            aba(&self.chain, ws, &q[s.clone()], &qd[s.clone()], &tau[s], &g, o)
        })?;
        array(py, out, c, b, &[n])
    }

    /// The identification regressor `Y(q, q̇, q̈)` with `τ = Y π` (π: 10 standard parameters a
    /// link, `standard_parameter_names`): `(N, n, 10 · links)`.
    fn regressor<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArrayDyn<'py, f64>,
        qd: PyReadonlyArrayDyn<'py, f64>,
        qdd: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.chain.dof();
        let p = self.chain.standard_parameters().len();
        let ([q, qd, qdd], c, b) = rows3(["q", "qd", "qdd"], [&q, &qd, &qdd], n)?;
        let g = self.gravity;
        let out = per_row(py, &self.chain, c, n * p, |ws, r, o| {
            let s = r * n..(r + 1) * n;
            let mut y = DMatrix::zeros(n, p);
            regressor(&self.chain, ws, &q[s.clone()], &qd[s.clone()], &qdd[s], &g, &mut y)?;
            for i in 0..n {
                for j in 0..p {
                    o[i * p + j] = y[(i, j)];
                }
            }
            Ok(())
        })?;
        array(py, out, c, b, &[n, p])
    }

    /// The links' standard parameters π (mass, first moments, inertia; 10 a link).
    fn standard_parameters(&self) -> Vec<f64> {
        self.chain.standard_parameters()
    }

    /// Their names, as `link.param`.
    fn standard_parameter_names(&self) -> Vec<String> {
        self.chain.standard_parameter_names()
    }

    /// The tool point's position at each row of q: `(N, 3)`.
    fn tool_position<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.chain.dof();
        let (q, c, b) = rows("q", &q, n)?;
        let out = per_row(py, &self.chain, c, 3, |ws, r, o| {
            let p = tool_position(&self.chain, ws, &q[r * n..(r + 1) * n])?;
            o.copy_from_slice(p.as_slice());
            Ok(())
        })?;
        array(py, out, c, b, &[3])
    }

    /// The arm as URDF text.
    fn to_urdf(&self) -> String {
        neuromotor_robot::to_urdf(&self.chain)
    }

    fn __repr__(&self) -> String {
        format!("Arm('{}', {} joints)", self.chain.name(), self.chain.dof())
    }
}

/// The names of the built-in arms.
#[pyfunction]
fn models_list() -> Vec<&'static str> {
    models::NAMES.to_vec()
}

/// A simulated arm: rigid, or flexible-joint where the model has flexible joints; integrated
/// at 1 ms steps under the control period.
#[pyclass(module = "neuromotor", name = "Plant", unsendable)]
struct Plant {
    plant: Box<dyn RsPlant>,
}

#[pymethods]
impl Plant {
    #[new]
    #[pyo3(signature = (arm, q0 = None))]
    fn new(arm: &Arm, q0: Option<Vec<f64>>) -> PyResult<Plant> {
        let cfg = PlantConfig { gravity: arm.gravity, max_step: 1e-3, ..PlantConfig::default() };
        let mut plant: Box<dyn RsPlant> =
            if arm.chain.joints().iter().any(|j| j.flexibility.is_some()) {
                Box::new(FlexibleArm::new(arm.chain.clone(), cfg).map_err(err)?)
            } else {
                Box::new(RigidArm::new(arm.chain.clone(), cfg).map_err(err)?)
            };
        let n = arm.chain.dof();
        let q0 = q0.unwrap_or_else(|| vec![0.0; n]);
        plant.reset(&q0, &vec![0.0; n]).map_err(err)?;
        Ok(Plant { plant })
    }

    /// Moves the plant by `dt` seconds under `tau`.
    fn step(&mut self, tau: Vec<f64>, dt: f64) -> PyResult<()> {
        self.plant.step(&tau, dt).map_err(err)
    }

    /// Sets the state.
    fn reset(&mut self, q: Vec<f64>, qd: Vec<f64>) -> PyResult<()> {
        self.plant.reset(&q, &qd).map_err(err)
    }

    /// Link positions, rad.
    #[getter]
    fn q(&self) -> Vec<f64> {
        self.plant.q().to_vec()
    }

    /// Link velocities, rad/s.
    #[getter]
    fn qd(&self) -> Vec<f64> {
        self.plant.qd().to_vec()
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.plant.time()
    }
}

/// Feedback-error learning (Newton & Xu): a PID plus one network per joint learning the
/// feedforward torque on-line from the feedback torque.
#[pyclass(module = "neuromotor", name = "Fel")]
struct Fel {
    fel: RsFel,
    tau: Vec<f64>,
}

#[pymethods]
impl Fel {
    #[new]
    #[pyo3(signature = (arm, kp, kd, ki = None, torque_limit = None, window = 25, features = "regressor", hidden = (13, 20), learning_rate = 0.01, seed = 1))]
    #[expect(
        clippy::too_many_arguments,
        reason = "Python's keyword arguments, each a controller setting"
    )]
    fn new(
        arm: &Arm,
        kp: Vec<f64>,
        kd: Vec<f64>,
        ki: Option<Vec<f64>>,
        torque_limit: Option<Vec<f64>>,
        window: usize,
        features: &str,
        hidden: (usize, usize),
        learning_rate: f64,
        seed: u64,
    ) -> PyResult<Fel> {
        let n = arm.chain.dof();
        let limit = torque_limit.unwrap_or_else(|| vec![100.0; n]);
        let gains = PidGains {
            ki: ki.unwrap_or_else(|| vec![0.0; n]),
            kp,
            kd,
            window,
            integral_limit: limit.iter().map(|l| 0.25 * l).collect(),
            torque_limit: limit.clone(),
        };
        let feats = match features {
            "regressor" => regressor_features(&arm.chain, &arm.gravity),
            "newton-xu" => newton_xu_features(),
            other => {
                return Err(PyValueError::new_err(format!(
                    "features: '{other}' is not one of 'regressor', 'newton-xu'"
                )))
            }
        };
        let eval = FeatureEvaluator::new(feats, Some((&arm.chain, arm.gravity))).map_err(err)?;
        let cfg = FelConfig {
            hidden: [hidden.0, hidden.1],
            ..FelConfig::newton_xu(limit, learning_rate, seed)
        };
        let fel = RsFel::new(Pid::new(gains).map_err(err)?, eval, cfg).map_err(err)?;
        Ok(Fel { fel, tau: vec![0.0; n] })
    }

    /// Scales the networks' inputs from an exploratory motion (rows of q, q̇, q̈).
    fn calibrate(
        &mut self,
        q: PyReadonlyArrayDyn<'_, f64>,
        qd: PyReadonlyArrayDyn<'_, f64>,
        qdd: PyReadonlyArrayDyn<'_, f64>,
    ) -> PyResult<()> {
        let n = self.fel.dof();
        let ([q, qd, qdd], c, _) = rows3(["q", "qd", "qdd"], [&q, &qd, &qdd], n)?;
        self.fel.calibrate(
            (0..c).map(|r| {
                (&q[r * n..(r + 1) * n], &qd[r * n..(r + 1) * n], &qdd[r * n..(r + 1) * n])
            }),
        );
        Ok(())
    }

    /// One control tick: the torques for the measured state and the reference; learns at the
    /// present learning rate.
    fn control(
        &mut self,
        q: Vec<f64>,
        qd: Vec<f64>,
        q_ref: Vec<f64>,
        qd_ref: Vec<f64>,
        qdd_ref: Vec<f64>,
        dt: f64,
    ) -> PyResult<Vec<f64>> {
        self.fel
            .control(
                &State { q: &q, qd: &qd },
                &Reference { q: &q_ref, qd: &qd_ref, qdd: &qdd_ref },
                dt,
                &mut self.tau,
            )
            .map_err(err)?;
        Ok(self.tau.clone())
    }

    /// The learning rate (0 learns nothing).
    #[getter]
    fn get_learning_rate(&self) -> f64 {
        self.fel.learning_rate()
    }

    #[setter]
    fn set_learning_rate(&mut self, lr: f64) -> PyResult<()> {
        self.fel.set_learning_rate(lr).map_err(err)
    }

    /// The networks' torques of the last tick.
    #[getter]
    fn network_torque(&self) -> Vec<f64> {
        self.fel.terms().network.to_vec()
    }

    /// The feedback (PID) torques of the last tick.
    #[getter]
    fn feedback_torque(&self) -> Vec<f64> {
        self.fel.terms().feedback.to_vec()
    }

    /// Network updates made.
    #[getter]
    fn updates(&self) -> u64 {
        self.fel.status().updates
    }

    /// Whether the divergence guard has tripped (the networks are then off).
    #[getter]
    fn diverged(&self) -> bool {
        self.fel.status().diverged.is_some()
    }

    /// Every joint's network weights.
    fn weights(&self) -> Vec<Vec<f64>> {
        self.fel.weights()
    }

    /// The initial weights again.
    fn reset_weights(&mut self) {
        self.fel.reset_weights();
    }

    /// Stops (True) or resumes (False) learning.
    fn freeze(&mut self, frozen: bool) {
        self.fel.freeze(frozen);
    }
}

/// A Kohonen map on a rows × cols square lattice.
#[pyclass(module = "neuromotor", name = "Som")]
struct Som {
    som: RsSom,
}

#[pymethods]
impl Som {
    #[new]
    #[pyo3(signature = (rows, cols, dim, seed = 1))]
    fn new(rows: usize, cols: usize, dim: usize, seed: u64) -> PyResult<Som> {
        let lattice = Lattice::grid(rows, cols).map_err(err)?;
        let som = RsSom::new(lattice, dim, &Init::Random { low: 0.0, high: 0.05 }, None, seed)
            .map_err(err)?;
        Ok(Som { som })
    }

    /// On-line training on the rows of `data` (N, dim): gain exponential from `gain[0]` to
    /// `gain[1]`, square neighbourhood shrinking linearly from `radius[0]` to `radius[1]`,
    /// samples in a seeded random order.
    #[pyo3(signature = (data, trials, gain = (0.5, 0.001), radius = (3, 1), seed = 7))]
    fn train(
        &mut self,
        py: Python<'_>,
        data: PyReadonlyArrayDyn<'_, f64>,
        trials: usize,
        gain: (f64, f64),
        radius: (usize, usize),
        seed: u64,
    ) -> PyResult<()> {
        let (d, _, _) = rows("data", &data, self.som.dim())?;
        let sched = TrainSchedule {
            gain: Schedule::Exponential { from: gain.0, to: gain.1 },
            neighbourhood: Neighbourhood::square(radius.0, radius.1),
        };
        let som = &mut self.som;
        py.detach(|| som.train(&d, trials, &sched, Order::Random(seed))).map_err(err)
    }

    /// The weights, (units, dim).
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, self.som.weights().to_vec(), self.som.len(), true, &[self.som.dim()])
    }

    /// The best-matching unit of `x`.
    fn winner(&self, x: Vec<f64>) -> PyResult<usize> {
        if x.len() != self.som.dim() {
            return Err(PyValueError::new_err(format!("x: expected {} values", self.som.dim())));
        }
        Ok(self.som.winner(&x))
    }

    /// Mean distance of each row to its winner.
    fn quantization_error(&self, data: PyReadonlyArrayDyn<'_, f64>) -> PyResult<f64> {
        let (d, _, _) = rows("data", &data, self.som.dim())?;
        Ok(metrics::quantization_error(&self.som, &d))
    }

    /// Share of rows whose two best units are not neighbours (8-connected).
    fn topographic_error(&self, data: PyReadonlyArrayDyn<'_, f64>) -> PyResult<f64> {
        let (d, _, _) = rows("data", &data, self.som.dim())?;
        Ok(metrics::topographic_error(&self.som, &d, Connectivity::Eight))
    }

    /// The map as the versioned JSON of `neuromotor som`.
    fn to_json(&self) -> PyResult<String> {
        self.som.to_json().map_err(err)
    }
}

/// The motion map of a two-link arm (Sayers, Figs. 5.3–5.6) and planning around obstacles on
/// it (Saxon & Mukerjee).
#[pyclass(module = "neuromotor", name = "MotionMap")]
struct MotionMap {
    som: RsSom,
    chain: Chain,
}

#[pymethods]
impl MotionMap {
    /// Trains a rows × cols motion map of `arm` (a planar two-link arm; Sayers' unit arm by
    /// default) over `trials` random postures.
    #[staticmethod]
    #[pyo3(signature = (arm = None, size = (20, 20), trials = 60_000, seed = 1))]
    fn train(
        py: Python<'_>,
        arm: Option<&Arm>,
        size: (usize, usize),
        trials: usize,
        seed: u64,
    ) -> PyResult<MotionMap> {
        let chain = match arm {
            Some(a) => a.chain.clone(),
            None => models::sayers().chain,
        };
        let mut sampler = MotionSampler::new(&chain).map_err(err)?;
        let som = py
            .detach(|| {
                motion::train(&mut sampler, size, trials, motion::Start::Random, seed, |_, _| {})
            })
            .map_err(err)?;
        Ok(MotionMap { som, chain })
    }

    /// A path from joint posture `start` to the tool point `goal` (x, y) around `obstacles`:
    /// each `("circle", x, y, r)` or `("box", x0, y0, x1, y1)`. Returns a dict of the
    /// waypoints (postures), their times, the length, the least clearance and whether the
    /// exact check found the path collision-free.
    #[pyo3(signature = (start, goal, obstacles = Vec::new()))]
    fn plan<'py>(
        &self,
        py: Python<'py>,
        start: (f64, f64),
        goal: (f64, f64),
        obstacles: Vec<Vec<Bound<'py, PyAny>>>,
    ) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let mut obs = Vec::new();
        for (k, o) in obstacles.iter().enumerate() {
            let kind: String = o.first().map(|v| v.extract()).transpose()?.unwrap_or_default();
            let nums: Vec<f64> = o.iter().skip(1).map(|v| v.extract()).collect::<PyResult<_>>()?;
            obs.push(match (kind.as_str(), nums.as_slice()) {
                ("circle", [x, y, r]) => Obstacle::Circle { center: [*x, *y], radius: *r },
                ("box", [x0, y0, x1, y1]) => Obstacle::Box { min: [*x0, *y0], max: [*x1, *y1] },
                _ => {
                    return Err(PyValueError::new_err(format!(
                        "obstacles[{k}]: expected ('circle', x, y, r) or ('box', x0, y0, x1, y1)"
                    )))
                }
            });
            if !obs.last().is_some_and(|o: &Obstacle| o.is_valid()) {
                return Err(PyValueError::new_err(format!("obstacles[{k}]: not a valid obstacle")));
            }
        }
        let p = plan(
            &self.som,
            &self.chain,
            [start.0, start.1],
            [goal.0, goal.1],
            &obs,
            &PlanConfig::default(),
        )
        .map_err(err)?;
        let d = pyo3::types::PyDict::new(py);
        let w: Vec<f64> = p.waypoints.iter().flatten().copied().collect();
        d.set_item("waypoints", array(py, w, p.waypoints.len(), true, &[2])?)?;
        d.set_item("times", p.times.clone())?;
        d.set_item("length", p.length)?;
        d.set_item("min_clearance", p.min_clearance)?;
        d.set_item("collision_free", p.collision_free)?;
        Ok(d)
    }

    /// The map's weights (units, 4): two joint angles, then the tool's x, y.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, self.som.weights().to_vec(), self.som.len(), true, &[self.som.dim()])
    }
}

/// A model written by `fit`, loaded: predicts torques from numpy arrays.
#[pyclass(module = "neuromotor", name = "Model")]
struct Model {
    model: ModelFile,
    path: PathBuf,
}

#[pymethods]
impl Model {
    /// Reads a model file of `neuromotor fit` (checked as `neuromotor predict` checks it).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Model> {
        let model = ModelFile::read(&path).map_err(err)?;
        Ok(Model { model, path })
    }

    /// Joints.
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Torques per row.
    #[getter]
    fn outputs(&self) -> usize {
        self.model.outputs()
    }

    /// The method that made it.
    #[getter]
    fn method(&self) -> String {
        self.model.method().to_string()
    }

    /// Torques for each row of q, q̇, q̈; warns (Python `UserWarning`) when the rows leave
    /// the training range.
    fn predict<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArrayDyn<'py, f64>,
        qd: PyReadonlyArrayDyn<'py, f64>,
        qdd: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = self.model.dof();
        let ([q, qd, qdd], c, b) = rows3(["q", "qd", "qdd"], [&q, &qd, &qdd], n)?;
        let x = interleave(&q, &qd, &qdd, c, n);
        if let Some(w) = self.model.extrapolation(&x) {
            let warnings = py.import("warnings")?;
            warnings.call_method1(
                "warn",
                (format!("the inputs leave the model's training range: {w}"),),
            )?;
        }
        let out =
            self.model.predict(&x).map_err(|e| err(format!("{}: {e}", self.path.display())))?;
        array(py, out, c, b, &[self.model.outputs()])
    }

    fn __repr__(&self) -> String {
        format!(
            "Model('{}', method '{}', {} joints)",
            self.path.display(),
            self.model.method(),
            self.model.dof()
        )
    }
}

/// Rows of `[q, q̇, q̈]` from three `(count, n)` blocks.
fn interleave(q: &[f64], qd: &[f64], qdd: &[f64], count: usize, n: usize) -> Vec<f64> {
    let mut x = Vec::with_capacity(count * 3 * n);
    for r in 0..count {
        let s = r * n..(r + 1) * n;
        x.extend_from_slice(&q[s.clone()]);
        x.extend_from_slice(&qd[s.clone()]);
        x.extend_from_slice(&qdd[s]);
    }
    x
}

/// The keyword options `fit_arrays` takes, as the library's configuration (each checked
/// here, where it enters).
const FIT_OPTIONS: [&str; 10] = [
    "method",
    "urdf",
    "tip",
    "split",
    "validation",
    "seed",
    "tying",
    "iterations",
    "hidden",
    "gravity",
];

fn fit_config(options: Option<&Bound<'_, pyo3::types::PyDict>>) -> PyResult<FitConfig> {
    let mut c = FitConfig::default();
    let Some(options) = options else { return Ok(c) };
    let mut tip = None;
    let mut urdf = None;
    for (key, value) in options.iter() {
        let key: String = key.extract()?;
        let bad = |what: &str| PyValueError::new_err(format!("{key}: {what}"));
        match key.as_str() {
            "method" => {
                let names: Vec<String> = match value.extract::<String>() {
                    Ok(s) => s.split(',').map(str::to_string).collect(),
                    Err(_) => value.extract().map_err(|_| bad("a name or a list of names"))?,
                };
                c.methods = Method::list(names.iter().map(String::as_str)).map_err(err)?;
            }
            "urdf" => urdf = Some(value.extract::<PathBuf>()?),
            "tip" => tip = Some(value.extract::<String>()?),
            "split" => {
                let s: String = value.extract()?;
                c.split = s.parse().map_err(err)?;
            }
            "validation" => {
                let v: f64 = value.extract()?;
                if !(v > 0.0 && v < 1.0) {
                    return Err(bad("a fraction in (0, 1)"));
                }
                c.validation = v;
            }
            "seed" => {
                c.set_seed(value.extract()?);
            }
            "tying" => {
                let s: String = value.extract()?;
                let all = [Tying::Free, Tying::Base, Tying::Physical, Tying::Consistent];
                c.tying = Some(
                    all.into_iter()
                        .find(|t| t.name() == s)
                        .ok_or_else(|| bad("one of free, base, physical, consistent"))?,
                );
            }
            "iterations" => c.train.iterations = value.extract()?,
            "hidden" => {
                let h: Vec<usize> = value.extract()?;
                if h.contains(&0) {
                    return Err(bad("layer sizes ≥ 1"));
                }
                c.residual.hidden = h;
            }
            "gravity" => {
                let g: [f64; 3] = value.extract()?;
                if g.iter().any(|v| !v.is_finite()) {
                    return Err(bad("three finite numbers"));
                }
                c.gravity = g;
            }
            _ => {
                return Err(PyValueError::new_err(format!(
                    "fit_arrays takes no option '{key}' (it takes {}; fit() on a CSV log takes \
                     every option of `neuromotor fit`)",
                    FIT_OPTIONS.join(", ")
                )))
            }
        }
    }
    if let Some(path) = urdf {
        let opt = UrdfOptions { tip, ..UrdfOptions::default() };
        let chain = load_urdf_with(&path, &opt).map_err(err)?;
        c.arm = Some(FitArm { chain, file: path.display().to_string() });
    } else if tip.is_some() {
        return Err(PyValueError::new_err("tip: needs urdf"));
    }
    Ok(c)
}

/// `fit` on arrays, straight to the library: `q`, `qd`, `qdd`, `tau` of shape (N, n), rows in
/// time order (the held-out part is the last block); writes the model file, its comparison
/// and parameters beside it, and returns the model.
#[pyfunction]
#[pyo3(signature = (q, qd, qdd, tau, out, **options))]
fn fit_arrays(
    py: Python<'_>,
    q: PyReadonlyArrayDyn<'_, f64>,
    qd: PyReadonlyArrayDyn<'_, f64>,
    qdd: PyReadonlyArrayDyn<'_, f64>,
    tau: PyReadonlyArrayDyn<'_, f64>,
    out: PathBuf,
    options: Option<&Bound<'_, pyo3::types::PyDict>>,
) -> PyResult<Model> {
    let config = fit_config(options)?;
    let n = match q.as_array().shape() {
        [_, n] => *n,
        s => return Err(PyValueError::new_err(format!("q: expected shape (N, n), got {s:?}"))),
    };
    let ([q, qd, qdd], c, _) = rows3(["q", "qd", "qdd"], [&q, &qd, &qdd], n)?;
    let (tau, ct, _) = rows("tau", &tau, n)?;
    if ct != c {
        return Err(PyValueError::new_err(format!("tau: {ct} rows, q has {c}")));
    }
    let samples =
        Samples { dof: n, outputs: n, x: interleave(&q, &qd, &qdd, c, n), y: tau.to_vec() };
    let read = ReadOptions::default();
    py.detach(|| -> neuromotor_invdyn::Result<()> {
        let log = neuromotor_invdyn::fit::log_of(samples);
        let parts = Parts::of(&config, &log, std::path::Path::new("arrays"))?;
        let scored = fit_methods(&config, &parts, |_| {})?;
        let fitted = Fitted::new(parts, scored)?;
        fitted.save(&out, &read)
    })
    .map_err(err)?;
    Model::load(out)
}

/// Runs a `neuromotor` command in this process, as the CLI would (its output printed): e.g.
/// `run(["fit", "--data", "log.csv", "--out", "m.json"])`.
#[pyfunction]
fn run(py: Python<'_>, args: Vec<String>) -> PyResult<()> {
    py.detach(|| neuromotor_cli::run_args(args)).map_err(anyhow_err)
}

/// The cells of a sweep file: a list of dicts (index, seed, settings, done).
#[pyfunction]
fn sweep_cells<'py>(
    py: Python<'py>,
    config: PathBuf,
) -> PyResult<Vec<Bound<'py, pyo3::types::PyDict>>> {
    let cells = neuromotor_cli::sweep_cells(&config).map_err(anyhow_err)?;
    cells
        .into_iter()
        .map(|c| {
            let d = pyo3::types::PyDict::new(py);
            d.set_item("index", c.index)?;
            d.set_item("seed", c.seed)?;
            d.set_item(
                "settings",
                c.settings.into_iter().collect::<std::collections::BTreeMap<_, _>>(),
            )?;
            d.set_item("done", c.done)?;
            Ok(d)
        })
        .collect()
}

/// The extension module.
#[pymodule]
fn _neuromotor(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("NeuromotorError", m.py().get_type::<NeuromotorError>())?;
    m.add_class::<Arm>()?;
    m.add_class::<Plant>()?;
    m.add_class::<Fel>()?;
    m.add_class::<Som>()?;
    m.add_class::<MotionMap>()?;
    m.add_class::<Model>()?;
    m.add_function(wrap_pyfunction!(models_list, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(fit_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_cells, m)?)?;
    Ok(())
}
