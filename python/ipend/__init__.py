# SPDX-License-Identifier: MIT
"""ipend: exact, fast equations of motion of a cart carrying n pendulum links.

numpy in, numpy out (float64). See docs/PYTHON.md for the whole API.

>>> import ipend, numpy as np
>>> model = ipend.Model.from_file("examples/models/double.json")
>>> model.forward_dynamics(np.array([0.0, 0.1, -0.05]), np.zeros(3), 1.0)  # q̈ for F = 1 N
"""

import json as _json
import os as _os

import numpy as _np

from ._ipend import (  # noqa: F401  (the package's public names)
    InvalidArgument,
    Model,
    SimulationError,
    c2d,
    dlqr,
    lqr,
)
from ._ipend import _simulate

__all__ = [
    "InvalidArgument",
    "Model",
    "SimulationError",
    "c2d",
    "dlqr",
    "lqr",
    "simulate",
    "envs",
]
__version__ = "0.1.0"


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
    """The model a dict in the model-file schema says (docs/MODEL_FILES.md), validated."""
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
    """The model a model file says (docs/MODEL_FILES.md), validated; path: a str or os.PathLike."""
    try:
        p = _os.fspath(path)
    except TypeError:
        raise InvalidArgument(f"path: expected a str or os.PathLike, got {type(path).__name__}") from None
    if isinstance(p, bytes):
        p = _os.fsdecode(p)
    if "\0" in p:
        raise InvalidArgument(f"path: contains a NUL character: {p!r}")
    return Model._from_file(p)


def _to_dict(self):
    """Every field of the model as a dict in the model-file schema (from_dict reads it back)."""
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
    (a digital controller's zero-order hold) instead of interpolating it."""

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
    """
    return _simulate(model, t_end, q0, v0, **options)


from . import envs  # noqa: E402,F401  (after Model is complete)
