# SPDX-License-Identifier: MIT
"""ipend: exact, fast equations of motion of a cart carrying n pendulum links.

numpy in, numpy out (float64). See docs/PYTHON.md for the whole API.

>>> import ipend, numpy as np
>>> model = ipend.models.load("double")   # or ipend.Model.from_file("examples/models/double.json")
>>> model.forward_dynamics(np.array([0.0, 0.1, -0.05]), np.zeros(3), 1.0)  # q̈ for F = 1 N

help(ipend.Model.<name>) and help(ipend.<name>) say what each function takes and returns, in
which units and shapes, with an example.
"""

import json as _json
import os as _os

import numpy as _np

from ._ipend import (  # noqa: F401  (the package's public names)
    InvalidArgument,
    Model,
    SimulationError,
    TrajectoryError,
    c2d,
    controllability,
    dlqr,
    lqr,
    observability,
)
from ._ipend import _simulate

__all__ = [
    "InvalidArgument",
    "Model",
    "SimulationError",
    "TrajectoryError",
    "c2d",
    "controllability",
    "dlqr",
    "lqr",
    "observability",
    "simulate",
    "read_plan",
    "envs",
    "models",
]
__version__ = "0.1.0"

InvalidArgument.__doc__ = """A bad argument or model field (a ValueError): the message names it and
the value, e.g. "q: expected shape (3,), got (1, 3)", "links[1].mass: must be > 0, got -0.2"."""
SimulationError.__doc__ = """A run that cannot go on (a RuntimeError): the state became non-finite
or the stepper stalled; the message gives the time and the state entry."""
TrajectoryError.__doc__ = """No motion found by Model.plan_trajectory (a RuntimeError): the message
gives the best final-state error and the track violation reached, and what to relax."""


_END = object()


def _dumps_deep(root):
    """json.dumps(root, allow_nan=False) without recursion: the same values (and errors) for a
    nesting of any depth, which the C++ model reader takes (json.dumps stops at Python's
    recursion limit, about 1000 levels)."""
    out, stack, path = [], [], set()

    def value(o):
        if isinstance(o, (dict, list, tuple)):
            if id(o) in path:
                raise ValueError("Circular reference detected")
            path.add(id(o))
            is_dict = isinstance(o, dict)
            out.append("{" if is_dict else "[")
            stack.append((iter(o.items()) if is_dict else iter(o), is_dict, id(o), [True]))
        else:
            out.append(_json.dumps(o, allow_nan=False))

    value(root)
    while stack:
        items, is_dict, ident, first = stack[-1]
        item = next(items, _END)
        if item is _END:
            stack.pop()
            path.discard(ident)
            out.append("}" if is_dict else "]")
            continue
        if not first[0]:
            out.append(", ")
        first[0] = False
        if is_dict:
            key, item = item
            out.append(_json.dumps({key: None}, allow_nan=False)[1:-len(": null}")] + ": ")
        value(item)
    return "".join(out)


def _from_dict(d):
    """The model a dict in the model-file schema says (docs/MODEL_FILES.md), validated.

    Example: ipend.Model.from_dict({"cart": {"mass": 1.0}, "links": [{"mass": 0.1, "length": 1.0}]})"""
    if not isinstance(d, dict):
        raise InvalidArgument(f"model: expected a dict, got {type(d).__name__}")
    try:
        try:
            text = _json.dumps(d, allow_nan=False)
        except RecursionError:
            text = _dumps_deep(d)
    except ValueError as e:
        if "Circular reference" in str(e):
            raise InvalidArgument("model: a dict or list contains itself") from None
        raise InvalidArgument(f"model: every number must be finite ({e})") from None
    except TypeError as e:
        raise InvalidArgument(f"model: {e}") from None
    return Model._from_json(text)


def _from_file(path):
    """The model a model file says (docs/MODEL_FILES.md), validated; path: a str, bytes or
    os.PathLike. Errors name the file: "x.json: cannot open: No such file or directory",
    "x.json: links[1].mass: must be > 0, got -0.2". The example models ship with the package:
    ipend.models.load("double") or Model.from_file(ipend.models.path("double")).

    Example: ipend.Model.from_file("examples/models/double.json")"""
    try:
        p = _os.fspath(path)
    except TypeError:
        raise InvalidArgument(f"path: expected a str or os.PathLike, got {type(path).__name__}") from None
    if isinstance(p, bytes):
        p = _os.fsdecode(p)
    if "\0" in p:
        raise InvalidArgument(f"path: contains a NUL character: {p!r}")
    # Read here, so that a file that cannot be read says why, as the CLI does ("x.json: cannot
    # open: No such file or directory"); the C++ reader then names the file in its own errors.
    try:
        with open(p, "rb") as f:
            text = f.read()
    except OSError as e:
        raise InvalidArgument(f"{p}: cannot open: {e.strerror or e}") from None
    try:
        return Model._from_json(text)
    except InvalidArgument as e:
        raise InvalidArgument(f"{p}: {e}") from None


def _to_dict(self):
    """Every field of the model as a dict in the model-file schema (from_dict reads it back).

    Example: ipend.Model.from_dict(model.to_dict())  # the same model"""
    return _json.loads(self._to_json())


def _repr(self):
    ref, direction = self.frame
    return f"ipend.Model(links={self.links}, frame={ref}/{direction}, angles={self.angles})"


def _run_columns(model, a, name):
    """A 2-D array of samples as identify's dict of columns: n + 3 columns t, x, theta1..thetaN,
    u, or 2n + 4 columns t, x, theta1..thetaN, x_dot, theta1_dot..thetaN_dot, u (u the force, or
    the cart acceleration of an `input: acceleration` model)."""
    a = _np.asarray(a)
    n = model.links
    if a.ndim != 2 or a.shape[1] not in (n + 3, 2 * n + 4) or a.dtype.kind not in "fiu":
        raise InvalidArgument(
            f"{name}: expected a 2-D array of samples by {n + 3} columns (t, x, theta1..theta{n}, u) "
            f"or {2 * n + 4} (t, x, theta1..theta{n}, x_dot, theta1_dot..theta{n}_dot, u), "
            f"got shape {a.shape} of dtype {a.dtype}")
    names = ["t", "x"] + [f"theta{i}" for i in range(1, n + 1)]
    if a.shape[1] == 2 * n + 4:
        names += ["x_dot"] + [f"theta{i}_dot" for i in range(1, n + 1)]
    names.append("force" if model.input == "force" else "u")
    return {c: _np.ascontiguousarray(a[:, k], dtype=_np.float64) for k, c in enumerate(names)}


def _identify(self, runs, fit, validate=None, rate_window=0.02, segment=0.5, output_error=True, input_held=False):
    """Fits the model-file fields `fit` (e.g. ["cart.damping", "links.*.inertia"]) of this model
    to recorded runs, each a CSV path (str or os.PathLike), a dict of numpy columns t, x,
    theta1..., optional x_dot, theta1_dot..., and force (or u) — ipend.simulate's result is one —
    or a 2-D array of samples with the columns t, x, theta1..thetaN, u or t, x, theta1..thetaN,
    x_dot, theta1_dot..thetaN_dot, u (u the force, or the cart acceleration). Returns (fitted model, report dict); the report is ipend identify --report's
    (docs/IDENTIFY.md). validate: runs to report the fitted model's error on; output_error=False
    skips the output-error refinement; input_held=True holds the recorded input between samples
    (a digital controller's zero-order hold) instead of interpolating it.

    Example: fitted, report = model.identify(["run.csv"], fit=["cart.damping"])"""

    def paths(items, what):
        if items is None or isinstance(items, (str, bytes, dict, _np.ndarray)):
            return items
        return [_os.fspath(r) if isinstance(r, _os.PathLike)
                else _run_columns(self, r, f"{what}[{k}]") if isinstance(r, _np.ndarray) else r
                for k, r in enumerate(items)]

    fitted, report = self._identify(paths(runs, "runs"), fit, paths(validate, "validate"), rate_window, segment,
                                    output_error, input_held)
    return fitted, _json.loads(report)


Model.identify = _identify
Model.from_dict = staticmethod(_from_dict)
Model.from_file = staticmethod(_from_file)
Model.to_dict = _to_dict
Model.__repr__ = _repr


def simulate(model, t_end, q0=None, v0=None, **options):
    """Integrates the model from (q0, v0) (default: zeros) to t_end with Boost.Odeint.

    Options: t0, dt (sample interval, 0.01), stepper ("dopri5", "rk4", "bulirsch_stoer"),
    rtol, atol, step_size (rk4), initial_step, max_steps, and at most one input: pulse=(A, t0,
    t1), step=(A, t0), sine=(A, f_hz[, phase]), table=(times, values) (piecewise linear),
    held=(times, values) (zero-order hold), controller=f(t, z) -> u (state feedback, called
    with the GIL). Returns a dict of numpy columns t, x, theta1..., x_dot, theta1_dot...,
    force, kinetic, potential, the states z (samples × 2(n+1)), and stopped/steps/evaluations.
    Units: t [s], x [m], angles [rad], force [N] (the input u), energies [J]. Options that do
    not apply are errors: rtol, atol or initial_step with stepper="rk4", step_size with the
    adaptive steppers.

    Example: ipend.simulate(ipend.models.load("double"), 5.0, pulse=(0.2, 0.0, 0.1))["theta1"]
    """
    return _simulate(model, t_end, q0, v0, **options)


from . import envs  # noqa: E402,F401  (after Model is complete)
from . import models  # noqa: E402,F401


def read_plan(path, model, u_max):
    """The plan file `ipend swingup` writes, for `model` with the input bound u_max [N or
    m/s^2], as the dict Model.plan_trajectory gives (without the optimizer's report): t0, dt,
    u_max, maneuver_rows, z (rows, 2n+2), u (rows,), K (rows, 2n+2). It is ipend.sweep.read_plan
    (imported when called: `python3 -m ipend.sweep` must find ipend.sweep not yet imported).

    Example: plan = ipend.read_plan("plan.csv", ipend.models.load("quanser_ip02"), 8.6)"""
    from .sweep import read_plan as read

    return read(path, model, u_max)
