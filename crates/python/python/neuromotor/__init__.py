"""neuromotor: neural-network learning control of robot arms (Rust, via PyO3).

Dynamics of any arm on numpy arrays, batched (one call, many states, no Python loop);
``fit`` / ``predict`` of inverse-dynamics models on arrays or CSV logs; the feedback-error
learning controller and simulated plants stepped from Python; Kohonen maps and path planning
on the motion map of a two-link arm. Errors are :class:`NeuromotorError` with the messages of
the ``neuromotor`` command line; a wrong shape or a non-finite input is a ``ValueError``.

>>> import numpy as np, neuromotor as nm
>>> arm = nm.Arm.builtin("tsuji-ito")
>>> q = np.zeros((1000, arm.dof))
>>> arm.rnea(q, q, np.ones((1000, arm.dof))).shape
(1000, 2)
"""

from __future__ import annotations

import os

import numpy as np

from ._neuromotor import (
    Arm,
    Fel,
    Model,
    MotionMap,
    NeuromotorError,
    Plant,
    Som,
    fit_arrays as _fit_arrays,
    models_list,
    run,
    sweep_cells,
)

__all__ = [
    "Arm",
    "Fel",
    "Model",
    "MotionMap",
    "NeuromotorError",
    "Plant",
    "Som",
    "fit",
    "fit_arrays",
    "models",
    "run",
    "sweep",
    "sweep_cells",
]
__version__ = "0.1.0"


def models() -> list[str]:
    """The names of the built-in arms."""
    return list(models_list())


def _flags(options: dict) -> list[str]:
    args: list[str] = []
    for key, value in options.items():
        flag = "--" + key.replace("_", "-")
        if value is True:
            args.append(flag)
        elif value is False or value is None:
            continue
        elif isinstance(value, (list, tuple)):
            args += [flag, ",".join(str(v) for v in value)]
        else:
            args += [flag, str(value)]
    return args


def fit(data: str | os.PathLike, out: str | os.PathLike, **options) -> Model:
    """Fits inverse-dynamics models to a log, as ``neuromotor fit --data DATA --out OUT``
    with every keyword an option (``method="rigid-body,linear"``, ``urdf="arm.urdf"``,
    ``split="blocks:0.7"``, ``tying="physical"``; ``True`` for a bare flag). Prints the
    comparison table, writes the model of least validation error to ``out`` and returns it."""
    run(["fit", "--data", str(data), "--out", str(out), *_flags(options)])
    return Model.load(str(out))


def fit_arrays(q, qd, qdd, tau, out: str | os.PathLike, **options) -> Model:
    """Fits inverse-dynamics models to arrays, in this process and without a file in between:
    ``q``, ``qd``, ``qdd``, ``tau`` of shape (N, n), rows in time order (the held-out part is
    the last block). Writes the model of least validation error to ``out`` (and its comparison
    and parameters beside it, as ``fit`` does) and returns it. Options: ``method`` (a name, a
    comma-separated list or a list), ``urdf``, ``tip``, ``split``, ``validation``, ``seed``,
    ``tying``, ``iterations``, ``hidden``, ``gravity``; :func:`fit` on a CSV log takes every
    option of ``neuromotor fit``."""
    arrays = [np.ascontiguousarray(a, dtype=float) for a in (q, qd, qdd, tau)]
    if any(a.ndim != 2 for a in arrays) or len({a.shape for a in arrays}) != 1:
        raise ValueError(
            "q, qd, qdd and tau must be 2-D arrays of one shape (N, n), got "
            + ", ".join(str(a.shape) for a in arrays)
        )
    if "urdf" in options:
        options["urdf"] = str(options["urdf"])
    return _fit_arrays(*arrays, str(out), **options)


def sweep(config: str | os.PathLike, engine: str = "local", jobs: int = 1, **ray_init) -> list[dict]:
    """Runs a sweep file (as ``neuromotor sweep``) and gathers its tables; returns its cells.

    ``engine="local"`` runs the cells here (``jobs`` at a time); ``engine="ray"`` runs each
    cell not yet done as a Ray task (``ray.init(**ray_init)`` unless Ray is already
    initialised; a local cluster by default) — each task runs ``sweep CONFIG --cell K`` — then
    gathers here. The same file gathers the same tables either way."""
    config = str(config)
    if engine == "local":
        run(["sweep", config, "--jobs", str(jobs)])
    elif engine == "ray":
        import ray

        if not ray.is_initialized():
            ray.init(**ray_init)

        @ray.remote
        def cell(k: int, path: str) -> int:
            import neuromotor

            neuromotor.run(["sweep", path, "--cell", str(k)])
            return k

        todo = [c["index"] for c in sweep_cells(config) if not c["done"]]
        ray.get([cell.remote(k, config) for k in todo])
        run(["sweep", config, "--gather"])
    else:
        raise ValueError(f"engine: '{engine}' is not one of 'local', 'ray'")
    return sweep_cells(config)
