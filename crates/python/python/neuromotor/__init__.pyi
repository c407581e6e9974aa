"""Type stubs of the neuromotor package."""

import os
from typing import Any, Sequence

import numpy as np
import numpy.typing as npt

__version__: str

Array = npt.NDArray[np.float64]
ArrayLike = npt.ArrayLike

class NeuromotorError(Exception):
    """An error of neuromotor, with the CLI's message."""

class Arm:
    """An arm: a built-in model or a URDF, and the gravity its dynamics use."""
    @staticmethod
    def builtin(name: str) -> Arm: ...
    @staticmethod
    def from_urdf(path: str | os.PathLike[str]) -> Arm: ...
    @property
    def dof(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def joint_names(self) -> list[str]: ...
    gravity: tuple[float, float, float] | list[float]
    def rnea(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        """τ for each row: (N, n) in, (N, n) out; or (n,) for one state."""
    def mass_matrix(self, q: ArrayLike) -> Array:
        """(N, n, n)."""
    def aba(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> Array:
        """q̈ for each row: (N, n)."""
    def regressor(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        """(N, n, 10 · links), τ = Y π."""
    def standard_parameters(self) -> list[float]: ...
    def standard_parameter_names(self) -> list[str]: ...
    def tool_position(self, q: ArrayLike) -> Array:
        """(N, 3)."""
    def to_urdf(self) -> str: ...

class Plant:
    """A simulated arm (flexible-joint where the model has flexible joints), 1 ms steps."""
    def __init__(self, arm: Arm, q0: Sequence[float] | None = None) -> None: ...
    def step(self, tau: Sequence[float], dt: float) -> None: ...
    def reset(self, q: Sequence[float], qd: Sequence[float]) -> None: ...
    @property
    def q(self) -> list[float]: ...
    @property
    def qd(self) -> list[float]: ...
    @property
    def time(self) -> float: ...

class Fel:
    """Feedback-error learning: a PID plus per-joint networks learning on-line."""
    def __init__(
        self,
        arm: Arm,
        kp: Sequence[float],
        kd: Sequence[float],
        ki: Sequence[float] | None = None,
        torque_limit: Sequence[float] | None = None,
        window: int = 25,
        features: str = "regressor",
        hidden: tuple[int, int] = (13, 20),
        learning_rate: float = 0.01,
        seed: int = 1,
    ) -> None: ...
    def calibrate(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> None: ...
    def control(
        self,
        q: Sequence[float],
        qd: Sequence[float],
        q_ref: Sequence[float],
        qd_ref: Sequence[float],
        qdd_ref: Sequence[float],
        dt: float,
    ) -> list[float]: ...
    learning_rate: float
    @property
    def network_torque(self) -> list[float]: ...
    @property
    def feedback_torque(self) -> list[float]: ...
    @property
    def updates(self) -> int: ...
    @property
    def diverged(self) -> bool: ...
    def weights(self) -> list[list[float]]: ...
    def reset_weights(self) -> None: ...
    def freeze(self, frozen: bool) -> None: ...

class Som:
    """A Kohonen map on a rows × cols square lattice."""
    def __init__(self, rows: int, cols: int, dim: int, seed: int = 1) -> None: ...
    def train(
        self,
        data: ArrayLike,
        trials: int,
        gain: tuple[float, float] = (0.5, 0.001),
        radius: tuple[int, int] = (3, 1),
        seed: int = 7,
    ) -> None: ...
    @property
    def weights(self) -> Array: ...
    def winner(self, x: Sequence[float]) -> int: ...
    def quantization_error(self, data: ArrayLike) -> float: ...
    def topographic_error(self, data: ArrayLike) -> float: ...
    def to_json(self) -> str: ...

class MotionMap:
    """The motion map of a two-link arm and path planning on it."""
    @staticmethod
    def train(
        arm: Arm | None = None,
        size: tuple[int, int] = (20, 20),
        trials: int = 60000,
        seed: int = 1,
    ) -> MotionMap: ...
    def plan(
        self,
        start: tuple[float, float],
        goal: tuple[float, float],
        obstacles: Sequence[Sequence[Any]] = ...,
    ) -> dict[str, Any]: ...
    @property
    def weights(self) -> Array: ...

class Model:
    """A model written by ``fit``."""
    @staticmethod
    def load(path: str | os.PathLike[str]) -> Model: ...
    @property
    def dof(self) -> int: ...
    @property
    def outputs(self) -> int: ...
    @property
    def method(self) -> str: ...
    def predict(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array: ...

def models() -> list[str]: ...
def run(args: list[str]) -> None: ...
def fit(data: str | os.PathLike[str], out: str | os.PathLike[str], **options: Any) -> Model: ...
def fit_arrays(
    q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, tau: ArrayLike, out: str | os.PathLike[str], **options: Any
) -> Model: ...
def sweep_cells(config: str | os.PathLike[str]) -> list[dict[str, Any]]: ...
def sweep(
    config: str | os.PathLike[str], engine: str = "local", jobs: int = 1, **ray_init: Any
) -> list[dict[str, Any]]: ...
