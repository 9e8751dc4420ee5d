# SPDX-License-Identifier: MIT
"""The Python bindings under hostile arguments: every binding gives the float64 answer for every
accepted array form (other byte order, float32/16, integers, strided, Fortran order, unaligned,
lists) or a one-line InvalidArgument naming the argument; results that overflow are refused with
the CLI's message; memory errors are MemoryError; non-array arguments get one-line errors; a
model dict of any depth reads as the same JSON file does; the vector environment takes turns
between threads."""

import math
import os
import pathlib
import threading
import warnings

import numpy as np
import pytest

import ipend
from conftest import MODELS, SOURCE_DIR
from ipend import _ipend, envs


def model_of(name):
    return ipend.Model.from_file(os.path.join(MODELS, name))


# ---------------------------------------------------------------------------------------------
# Array forms. Each makes a new array (or list) holding the values of a float64 array a, or
# None when it cannot hold them exactly (float32/16 and integers hold only some values).

def _exact(a, dtype):
    b = a.astype(dtype)
    return b if np.array_equal(b.astype(np.float64), a) else None


def _strided(a):
    wide = np.zeros(a.shape[:-1] + (2 * a.shape[-1],), dtype=a.dtype)
    wide[..., ::2] = a
    view = wide[..., ::2]
    assert a.shape[-1] < 2 or not view.flags.c_contiguous
    return view


def _reversed(a):
    view = np.ascontiguousarray(a[..., ::-1])[..., ::-1]
    assert a.shape[-1] < 2 or not view.flags.c_contiguous
    return view


def _fortran(a):
    f = np.asfortranarray(a)
    assert a.ndim < 2 or min(a.shape) < 2 or not f.flags.c_contiguous
    return f


def _unaligned(a):
    buf = np.zeros(a.size * 8 + 1, dtype=np.uint8)
    view = buf[1:].view(np.float64).reshape(a.shape)
    view[...] = a
    assert not view.flags.aligned
    return view


ACCEPTED = {
    "float64": lambda a: a.copy(),
    ">f8": lambda a: a.astype(">f8"),
    "<f8": lambda a: a.astype("<f8"),
    "float32": lambda a: _exact(a, np.float32),
    ">f4": lambda a: _exact(a, ">f4"),
    "float16": lambda a: _exact(a, np.float16),
    "int64": lambda a: _exact(a, np.int64),
    ">i8": lambda a: _exact(a, ">i8"),
    "int32": lambda a: _exact(a, np.int32),
    "uint8": lambda a: _exact(a, np.uint8) if np.all(a >= 0) else None,
    "non-contiguous": _strided,
    "negative strides": _reversed,
    "Fortran order": _fortran,
    "unaligned": _unaligned,
    "list": lambda a: a.tolist(),
}

REFUSED = {
    "complex128": (lambda a: a.astype(complex), "expected real numbers"),
    "bool": (lambda a: a != 0, "expected real numbers"),
    "object": (lambda a: a.astype(object), "expected real numbers"),
    "str": (lambda a: a.astype(str), "expected real numbers"),
    "datetime64": (lambda a: a.astype(np.int64).astype("datetime64[s]"), "expected real numbers"),
    "longdouble": (lambda a: a.astype(np.longdouble), "expected float64"),
}

SCALARS = {
    "float": float,
    "np.float64": np.float64,
    "np.float32": lambda x: np.float32(x) if float(np.float32(x)) == x else None,
    "int": lambda x: int(x) if x == int(x) else None,
    "np.int64": lambda x: np.int64(x) if x == int(x) else None,
    "0-d >f8": lambda x: np.array(x, dtype=">f8"),
}


def same(a, b):
    """Equal structure and bits (NaN where the other has NaN)."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    x, y = np.asarray(a), np.asarray(b)
    if x.dtype != y.dtype or x.shape != y.shape:
        return False
    return bool(np.array_equal(x, y, equal_nan=x.dtype.kind in "fc"))


def one_line_error(call, argument, text):
    """call() raises InvalidArgument with one line: "argument: ...text...". Returns it."""
    with pytest.raises(ipend.InvalidArgument) as e:
        call()
    message = str(e.value)
    assert "\n" not in message, message
    assert message.startswith(f"{argument}: ") and text in message, message
    return message


def refused(call, message):
    """call() raises InvalidArgument with exactly this message."""
    with pytest.raises(ipend.InvalidArgument) as e:
        call()
    assert str(e.value) == message


class Case:
    """A binding and its arguments: (name, value) pairs, arrays as float64 arrays, scalars as
    floats; call(*values) calls the binding."""

    def __init__(self, label, call, *args):
        self.label, self.call, self.args = label, call, list(args)

    def arrays(self):
        return [i for i, (_, v) in enumerate(self.args) if isinstance(v, np.ndarray)]

    def scalars(self):
        return [i for i, (_, v) in enumerate(self.args) if not isinstance(v, np.ndarray)]

    def run(self, replace):
        values = [v for _, v in self.args]
        for i, v in replace.items():
            values[i] = v
        return self.call(*values)


def cases(model):
    """Every binding with an array or real argument, at states whose values are small integers
    and halves (exact in every accepted form) and at general ones (exact in the float64 forms)."""
    nv, nz = model.nv, 2 * model.nv
    rng = np.random.default_rng(nv)
    q_int = np.array([1.0, -2.0, 3.0, -1.0, 2.0][:nv] + [1.0] * max(0, nv - 5))
    v_int = np.array([2.0, -1.0, 1.0, 0.0, -1.0][:nv] + [-1.0] * max(0, nv - 5))
    a_int = np.array([3.0, 1.0, -2.0, 0.0, 1.0][:nv] + [2.0] * max(0, nv - 5))
    q_gen, v_gen, a_gen = rng.uniform(-2, 2, nv), rng.uniform(-3, 3, nv), rng.uniform(-4, 4, nv)
    out = []
    for tag, q, v, a, u in (("integer", q_int, v_int, a_int, -3.0), ("general", q_gen, v_gen, a_gen, 1.3),
                            ("non-negative", abs(q_int), abs(v_int), abs(a_int), 2.0)):
        z = np.concatenate([q, v])
        rows = 7  # a lane group of 4 and a remainder of 3
        Q = np.array([np.roll(q, k) for k in range(rows)])
        V = np.array([np.roll(v, -k) for k in range(rows)])
        U = np.array([u + (k % 2) for k in range(rows)], dtype=float)
        Z = np.concatenate([Q, V], axis=1)
        out += [
            Case(f"mass_matrix {tag}", model.mass_matrix, ("q", q)),
            Case(f"bias_forces {tag}", model.bias_forces, ("q", q), ("v", v)),
            Case(f"gravity_forces {tag}", model.gravity_forces, ("q", q)),
            Case(f"forward_dynamics {tag}", model.forward_dynamics, ("q", q), ("v", v), ("u", u)),
            Case(f"inverse_dynamics {tag}", model.inverse_dynamics, ("q", q), ("v", v), ("qdd", a)),
            Case(f"energies {tag}", model.energies, ("q", q), ("v", v)),
            Case(f"positions {tag}", model.positions, ("q", q)),
            Case(f"forward_dynamics_derivatives {tag}", model.forward_dynamics_derivatives,
                 ("q", q), ("v", v), ("u", u)),
            Case(f"inverse_dynamics_derivatives {tag}", model.inverse_dynamics_derivatives,
                 ("q", q), ("v", v), ("qdd", a)),
            Case(f"step rk4 {tag}", lambda z, u, dt: model.step(z, u, dt), ("z", z), ("u", u), ("dt", 0.015625)),
            Case(f"step euler jacobians {tag}", lambda z, u, dt: model.step(z, u, dt, method="euler", jacobians=True),
                 ("z", z), ("u", u), ("dt", 0.015625)),
            Case(f"step rk4 jacobians {tag}", lambda z, u, dt: model.step(z, u, dt, jacobians=True),
                 ("z", z), ("u", u), ("dt", 0.015625)),
            Case(f"linearize {tag}", model.linearize, ("q", q), ("v", v), ("u", u)),
            Case(f"forward_dynamics_batch {tag}", lambda Q, V, U: model.forward_dynamics_batch(Q, V, U, threads=1),
                 ("q", Q), ("v", V), ("u", U)),
            Case(f"step_batch rk4 {tag}", lambda Z, U, dt: model.step_batch(Z, U, dt, threads=1),
                 ("z", Z), ("u", U), ("dt", 0.015625)),
            Case(f"step_batch euler {tag}", lambda Z, U, dt: model.step_batch(Z, U, dt, method="euler", threads=2),
                 ("z", Z), ("u", U), ("dt", 0.015625)),
            Case(f"simulate table {tag}",
                 lambda t_end, q0, v0, times, values: ipend.simulate(model, t_end, q0, v0, dt=0.05,
                                                                     table=(times, values)),
                 ("t_end", 0.25), ("q0", q), ("v0", v), ("table.times", np.array([0.0, 1.0, 2.0])),
                 ("table.values", np.array([1.0, 2.0, 0.0]))),
            Case(f"simulate held pulse {tag}",
                 lambda q0, times, values: ipend.simulate(model, 0.25, q0, dt=0.05, stepper="rk4",
                                                          held=(times, values)),
                 ("q0", q), ("held.times", np.array([0.0, 1.0])), ("held.values", np.array([2.0, 1.0]))),
            Case(f"simulate pulse {tag}",
                 lambda pulse: ipend.simulate(model, 0.25, dt=0.05, pulse=pulse), ("pulse", np.array([2.0, 0.0, 1.0]))),
            Case(f"simulate sine {tag}",
                 lambda sine: ipend.simulate(model, 0.25, dt=0.05, sine=sine), ("sine", np.array([2.0, 1.0, 0.0]))),
        ]
    # Control design on small systems: integer matrices (every form) and a linearization.
    A = np.array([[0.0, 1.0], [2.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    Ad = np.array([[1.0, 1.0], [0.0, 1.0]])
    up = model.linearize(model.equilibrium("upright")["q"])
    for tag, a, b, ad in (("integer", A, B, Ad), ("linearized", up["A"], up["B"], None)):
        n = a.shape[0]
        out += [
            Case(f"lqr {tag}", ipend.lqr, ("A", a), ("B", b), ("Q", np.eye(n)), ("R", np.eye(1))),
            Case(f"c2d {tag}", ipend.c2d, ("A", a), ("B", b), ("dt", 0.0625)),
        ]
        if ad is not None:
            out.append(Case(f"dlqr {tag}", ipend.dlqr, ("A", ad), ("B", b), ("Q", np.eye(n)), ("R", np.eye(1))))
    if model.links <= 2:
        d = ipend.c2d(up["A"], up["B"], 0.01)
        out.append(Case("dlqr linearized", ipend.dlqr, ("A", d[0]), ("B", d[1]), ("Q", np.eye(nz)), ("R", np.eye(1))))
    return out


PROPERTY_MODELS = ["single.json", "double.json", "triple_ilmenau.json"]


@pytest.mark.parametrize("name", PROPERTY_MODELS)
def test_every_binding_gives_the_float64_answer_for_every_array_form(name):
    """Each accepted form of each array argument, alone and for all arrays of the call at once,
    gives the bits of the float64 C-contiguous call; every form runs for every binding."""
    model = model_of(name)
    used = {}
    for case in cases(model):
        expected = case.run({})
        for form, make in ACCEPTED.items():
            made = [make(case.args[i][1]) for i in case.arrays()]
            for k, i in enumerate(case.arrays()):
                if made[k] is None:
                    continue
                used.setdefault(case.label.rsplit(" ", 1)[0], set()).add(form)
                got = case.run({i: made[k]})
                assert same(got, expected), f"{name}: {case.label}: {case.args[i][0]} as {form}"
            if all(m is not None for m in made):
                got = case.run(dict(zip(case.arrays(), made)))
                assert same(got, expected), f"{name}: {case.label}: every array as {form}"
        for form, make in SCALARS.items():
            for i in case.scalars():
                x = make(case.args[i][1])
                if x is not None:
                    assert same(case.run({i: x}), expected), f"{name}: {case.label}: {case.args[i][0]} as {form}"
    for binding, forms in used.items():
        assert forms == set(ACCEPTED), f"{binding}: never ran as {set(ACCEPTED) - forms}"


@pytest.mark.parametrize("name", ["double.json", "triple_ilmenau.json"])
def test_every_binding_refuses_other_data_with_one_line_naming_the_argument(name):
    model = model_of(name)
    for case in cases(model):
        for i in case.arrays():
            arg, value = case.args[i]
            for form, (make, text) in REFUSED.items():
                one_line_error(lambda: case.run({i: make(value)}), arg, text)
            wrong = np.zeros(value.shape + (1,))
            one_line_error(lambda: case.run({i: wrong}), arg, "expected")
        for i in case.scalars():
            arg = case.args[i][0]
            for bad in ("1", None, True, 1j, np.array([1.0]), [1.0]):
                one_line_error(lambda: case.run({i: bad}), arg, "expected a real number")


def test_vector_env_actions_in_every_form():
    """The actions of CartPendulumVector (converted in C++) in every integer form (discrete) and
    every real form (continuous) step the copies as the int64 / float64 actions do."""
    discrete = np.array([1, 0, 1, 1, 0, 0, 1])
    integer_forms = {"int64": discrete, ">i8": discrete.astype(">i8"), "int32": discrete.astype(np.int32),
                     "uint8": discrete.astype(np.uint8), ">u2": discrete.astype(">u2"),
                     "non-contiguous": _strided(discrete), "negative strides": _reversed(discrete),
                     "list": discrete.tolist()}
    continuous = np.array([2.5, -1.0, 0.5, 30.0, -4.0, 0.0, 1.0])
    real_forms = {form: make(continuous) for form, make in ACCEPTED.items()}
    assert all(a is not None for a in real_forms.values() if a is not real_forms["uint8"])
    for action, forms in (("discrete", integer_forms), ("continuous", real_forms)):
        runs = {}
        for form, actions in forms.items():
            if actions is None:
                continue
            vec = envs.CartPendulumVector(7, model=os.path.join(MODELS, "double.json"), action=action,
                                          max_episode_steps=2, threads=1)
            vec.reset(seed=3)
            runs[form] = [vec.step(actions)[:4] for _ in range(3)]
        reference = next(iter(runs.values()))
        for form, steps in runs.items():
            assert same(steps, reference), f"{action} actions as {form}"


# ---------------------------------------------------------------------------------------------
# Results that overflow although every argument is finite: refused as the CLI refuses them.

STATE = "the state or force is too large for double precision"
POINT = "the operating point is too large for double precision"


MODEL = ("the model's masses, lengths or inertias are too large for double precision (M(q) or "
         "the gravity forces overflow)")


def test_the_messages_are_the_clis():
    """The CLI's own text (ipend eval, linearize/lqr; the model's overflow: src/commands.hpp),
    read from its sources."""
    with open(os.path.join(SOURCE_DIR, "src", "cmd_eval.cpp")) as f:
        assert '"the state or force is too large for double precision"' in f.read()
    with open(os.path.join(SOURCE_DIR, "src", "cmd_control.cpp")) as f:
        assert '"the operating point is too large for double precision"' in f.read()
    with open(os.path.join(SOURCE_DIR, "src", "commands.hpp")) as f:
        assert MODEL in " ".join(f.read().replace('"', "").split())


def test_a_model_whose_numbers_overflow_is_blamed_not_the_state():
    """Masses and lengths of 1e300: m L² = 1e900 overflows at every state, whatever q and v."""
    big = ipend.Model.from_dict({"cart": {"mass": 1e300}, "links": [{"mass": 1e300, "length": 1e300}]})
    q, v = np.array([0.0, 0.1]), np.zeros(2)
    refused(lambda: big.mass_matrix(q), f"the result M is not finite: {MODEL}")
    refused(lambda: big.gravity_forces(q), f"the result g is not finite: {MODEL}")
    refused(lambda: big.bias_forces(q, v), f"the result h is not finite: {MODEL}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # M(q) is singular in double precision
        refused(lambda: big.forward_dynamics(q, v, 0.0), f"the result qdd is not finite: {MODEL}")
        refused(lambda: big.linearize(q), f"the result A is not finite: {MODEL}")
    refused(lambda: big.energies(q, v), f"the result energy is not finite: {MODEL}")


@pytest.mark.parametrize("name", ["double.json", "triple_ilmenau.json", "single.json"])
def test_overflowing_results_are_refused(name):
    model = model_of(name)
    nv = model.nv
    q = np.linspace(0.0, 0.3, nv)
    big = np.zeros(nv)
    big[1] = 1e200  # θ̇1²: 1e400, beyond double
    assert np.all(np.isfinite(big))
    with np.errstate(over="ignore"):
        assert not np.isfinite(big[1] * big[1])
    refused(lambda: model.forward_dynamics(q, big, 0.0), f"the result qdd is not finite: {STATE}")
    refused(lambda: model.forward_dynamics(q, np.zeros(nv), 1.7e308), f"the result qdd is not finite: {STATE}")
    refused(lambda: model.bias_forces(q, big), f"the result h is not finite: {STATE}")
    refused(lambda: model.energies(q, big), f"the result energy is not finite: {STATE}")
    refused(lambda: model.forward_dynamics_derivatives(q, big, 0.0), f"the result qdd is not finite: {STATE}")
    refused(lambda: model.inverse_dynamics(q, big, np.zeros(nv)),
            "the result Q is not finite: the state or qdd is too large for double precision")
    refused(lambda: model.inverse_dynamics_derivatives(q, big, np.zeros(nv)),
            "the result dtau_dq is not finite: the state or qdd is too large for double precision")
    z = np.concatenate([q, big])
    step = "the result z+ is not finite: the state, force or dt is too large for double precision"
    for method in ("rk4", "euler"):
        for jacobians in (False, True):
            refused(lambda: model.step(z, 0.0, 0.01, method=method, jacobians=jacobians), step)
    refused(lambda: model.step(np.concatenate([q, np.ones(nv)]), 0.0, 1e308), step)
    refused(lambda: model.step(np.concatenate([q, [0.0] + [1e150] * (nv - 1)]), 0.0, 0.01, jacobians=True), step)
    refused(lambda: model.linearize(q, big), f"the result A is not finite: {POINT}")
    up = model.linearize(model.equilibrium("upright")["q"])
    refused(lambda: ipend.c2d(up["A"], up["B"], 1e308),
            "dt: e^(A dt) overflows the range of a double: the sample time is too long for this system, got 1e+308")
    # The same calls at finite results still answer.
    assert np.all(np.isfinite(model.forward_dynamics(q, np.ones(nv), 1.0)))
    assert np.all(np.isfinite(model.step(np.concatenate([q, np.ones(nv)]), 0.0, 0.01)))


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_batches_refuse_the_first_overflowing_row(threads):
    """The first bad row of the whole batch, whatever the split: an overflow before an input
    error names the overflow's row, an input error before an overflow names the input's."""
    for name in ("double.json", "single.json", "triple_ilmenau.json"):
        model = model_of(name)
        nv = model.nv
        rows = 300
        rng = np.random.default_rng(1)
        Q, V, U = rng.uniform(-1, 1, (rows, nv)), rng.uniform(-1, 1, (rows, nv)), rng.uniform(-1, 1, rows)
        Vb = V.copy()
        Vb[201, 1] = 1e200
        refused(lambda: model.forward_dynamics_batch(Q, Vb, U, threads=threads),
                f"row 201: the result qdd is not finite: {STATE}")
        Qb = Q.copy()
        Qb[250, 0] = np.nan
        refused(lambda: model.forward_dynamics_batch(Qb, Vb, U, threads=threads),
                f"row 201: the result qdd is not finite: {STATE}")
        Qb[150, 0] = np.inf
        refused(lambda: model.forward_dynamics_batch(Qb, Vb, U, threads=threads),
                "row 150: q[0]: must be finite, got inf")
        step = "the result z+ is not finite: the state, force or dt is too large for double precision"
        Z = np.concatenate([Q, Vb], axis=1)
        for method in ("rk4", "euler"):
            refused(lambda: model.step_batch(Z, U, 0.01, method=method, threads=threads), f"row 201: {step}")
            Zb = Z.copy()
            Zb[202, 0] = np.nan  # after the overflow, in its lane group
            refused(lambda: model.step_batch(Zb, U, 0.01, method=method, threads=threads), f"row 201: {step}")
            Zb[203, 0] = 0.0
            Ub = U.copy()
            Ub[199] = np.nan  # before it
            refused(lambda: model.step_batch(Zb, Ub, 0.01, method=method, threads=threads),
                    "row 199: u: must be finite, got nan")
            assert np.all(np.isfinite(model.step_batch(np.concatenate([Q, V], axis=1), U, 0.01, method=method,
                                                       threads=threads)))


def test_environments_still_terminate_on_a_non_finite_state():
    """The environments' step is not an error on overflow: the copy terminates (docs)."""
    env = envs.CartPendulum(model=os.path.join(MODELS, "double.json"), theta_threshold=None, x_threshold=None)
    env.reset(options={"state": [0.0, 0.1, 0.0, 0.0, 1e200, 0.0]})
    _, _, terminated, _, _ = env.step(1)
    assert terminated
    vec = envs.CartPendulumVector(5, model=os.path.join(MODELS, "double.json"), theta_threshold=None,
                                  x_threshold=None, threads=1)
    vec.reset(options={"low": np.array([0, 0, 0, 0, 1e200, 0]), "high": np.array([0, 0, 0, 0, 1e200, 0])})
    _, _, terminated, _, _ = vec.step(np.ones(5, dtype=int))
    assert terminated.all()


# ---------------------------------------------------------------------------------------------
# Memory errors, non-array arguments, model dicts and files, threads.

HUGE = 2**45  # rows: a float64 copy of (HUGE, 3) is 768 TiB, beyond any address space


def test_conversions_that_run_out_of_memory_raise_memory_error():
    model = model_of("double.json")
    big = np.broadcast_to(np.float32(0.0), (HUGE, 3))  # no memory of its own
    with pytest.raises(MemoryError):
        model.forward_dynamics_batch(big, big, np.broadcast_to(np.float32(0.0), (HUGE,)))
    with pytest.raises(MemoryError):
        model.step_batch(np.broadcast_to(np.float32(0.0), (HUGE, 6)), np.broadcast_to(np.float32(0.0), (HUGE,)),
                         0.01)
    with pytest.raises(MemoryError):
        ipend.lqr(np.broadcast_to(np.int8(0), (2**24, 2**24)), np.ones((2, 1)), np.eye(2), np.eye(1))
    # A wrong shape is refused before anything is converted.
    refused(lambda: model.mass_matrix(np.broadcast_to(np.int8(0), (HUGE, 3))),
            f"q: expected shape (3,), got ({HUGE}, 3)")
    # A vector environment whose state array cannot exist (num_envs · 2(n+1) · 8 bytes beyond
    # the address space; the count times 6 wraps around to 2 in 64 bits).
    count = 2**64 // 6 + 1
    with pytest.raises(MemoryError):
        _ipend._VectorEnvCore(model, count, 0.02, 1, "rk4", True, 10.0, 2.4, 0.2, np.zeros(3), 500, 1)


def test_non_array_arguments_get_one_line_errors():
    model = model_of("double.json")
    z, Z, U = np.zeros(6), np.zeros((2, 6)), np.zeros(2)
    Q = np.zeros((2, 3))
    integer = "must be an integer >= "
    anything = (None, 1j, [1, 2], np.zeros((3, 30)), object())
    calls = {
        "max_steps": (lambda x: ipend.simulate(model, 0.1, max_steps=x), integer + "1, got ",
                      anything + (1.5, "x", -1, 0, True)),
        "threads": (lambda x: model.step_batch(Z, U, 0.01, threads=x), integer + "0 (0: every core), got ",
                    anything + (1.5, "x", -1, False)),
        "method": (lambda x: model.step(z, 0.0, 0.01, method=x), "expected a string, got ", anything + (1.5, -1)),
        "jacobians": (lambda x: model.step(z, 0.0, 0.01, jacobians=x), "expected True or False, got ",
                      anything + (1.5, "x")),
        "max_links": (lambda x: model.equilibria(x), integer + "0, got ", anything + (1.5, "x", -1)),
        "name": (lambda x: model.equilibrium(x), "expected a string, got ", anything + (1.5, -1)),
        "stepper": (lambda x: ipend.simulate(model, 0.1, stepper=x), "expected a string, got ", anything + (1.5,)),
        "t_end": (lambda x: ipend.simulate(model, x), "expected a real number, got ", anything + ("x", True)),
    }
    for argument, (call, text, bads) in calls.items():
        for bad in bads:
            message = one_line_error(lambda: call(bad), argument, text)
            assert len(message) < 160, message
    one_line_error(lambda: model.forward_dynamics_batch(Q, Q, U, threads=1.5), "threads", integer + "0")
    one_line_error(lambda: model.step_batch(Z, U, 0.01, method=None), "method", "expected a string, got NoneType")
    one_line_error(lambda: model.step(z, 0.0, 0.01, method="rk5"), "method", "unknown value 'rk5'")
    one_line_error(lambda: ipend.simulate(model, 0.1, stepper="rk5"), "stepper", "rk5")
    one_line_error(lambda: model.equilibrium("sideways"), "equilibrium", "unknown equilibrium 'sideways'")
    one_line_error(lambda: ipend.simulate("double.json", 0.1), "model", "expected an ipend.Model, got str")
    one_line_error(lambda: ipend.simulate(model, 0.1, table=np.zeros((2, 3))), "table", "expected (times, values)")
    refused(lambda: ipend.simulate(model, 0.1, max_steps=-1), "max_steps: must be an integer >= 1, got -1")
    refused(lambda: ipend.simulate(model, 0.1, max_steps=1.5), "max_steps: must be an integer >= 1, got 1.5")
    refused(lambda: model.step(z, 0.0, 0.01, method=None), "method: expected a string, got NoneType")
    refused(lambda: model.step_batch(Z, U, 0.01, threads=1.5),
            "threads: must be an integer >= 0 (0: every core), got 1.5")
    refused(lambda: model.step_batch(Z, U, 0.01, threads=True),
            "threads: must be an integer >= 0 (0: every core), got True")
    # Integers of any size and numpy integers are integers; counts beyond the cap are capped.
    one = model.step_batch(Z, U, 0.01, threads=1)
    for threads in (2**31, 2**70, np.int64(2), np.uint8(3)):
        assert same(model.step_batch(Z, U, 0.01, threads=threads), one)
        assert same(model.forward_dynamics_batch(Q, Q, U, threads=threads),
                    model.forward_dynamics_batch(Q, Q, U, threads=1))
    run = ipend.simulate(model, 0.1, dt=0.05)
    for max_steps in (np.int64(10**6), 2**70, 10**6):
        assert same(ipend.simulate(model, 0.1, dt=0.05, max_steps=max_steps), run)
    assert same(ipend.simulate(model, 0.1, dt=0.05, table=[[0.0, 1.0], [0.0, 0.0]]), run)
    assert same(model.equilibria(np.int64(12)), model.equilibria())
    assert same(model.step(z, 0.0, 0.01, jacobians=np.bool_(True)), model.step(z, 0.0, 0.01, jacobians=True))
    vec = envs.CartPendulumVector(3, model=os.path.join(MODELS, "double.json"), threads=2**31)
    vec.reset(seed=0)
    vec.step(np.ones(3, dtype=int))


def test_environment_errors_are_one_line():
    """The environments' messages show a value on one line (a numpy array's repr spans lines)."""
    double = os.path.join(MODELS, "double.json")
    vec = envs.CartPendulumVector(408, model=double, threads=1)
    vec.reset(seed=0)
    for bad in (np.full(408, 2), np.full(408, 0.5), np.zeros((408, 2), dtype=int)):
        one_line_error(lambda: vec.step(bad), "action", "expected 408 integer(s) in {0, 1}, got array(")
    cont = envs.CartPendulumVector(408, model=double, action="continuous", threads=1)
    cont.reset(seed=0)
    one_line_error(lambda: cont.step(np.full(408, np.nan)), "action", "must be finite, got array(")
    env = envs.CartPendulum(model=double)
    env.reset(seed=0)
    one_line_error(lambda: env.step(np.full(40, 0.5)), "action", "expected 1 integer(s) in {0, 1}, got array(")
    for kwargs, argument in (({"dt": np.full((3, 40), 0.01)}, "dt"), ({"substeps": 2**31}, "substeps"),
                             ({"substeps": 1.5}, "substeps"), ({"x_threshold": "a"}, "x_threshold"),
                             ({"theta_threshold": np.ones(40)}, "theta_threshold"),
                             ({"reset_noise": "a"}, "reset_noise"), ({"integrator": np.zeros(30)}, "integrator"),
                             ({"action": None}, "action"), ({"start": 3}, "start"),
                             ({"max_episode_steps": 2**63}, "max_episode_steps")):
        for make in (lambda: envs.CartPendulum(model=double, **kwargs),
                     lambda: envs.CartPendulumVector(2, model=double, **kwargs)):
            message = one_line_error(make, argument, "")
            assert len(message) < 160, message


def test_model_files_are_paths():
    path = os.path.join(MODELS, "double.json")
    M = model_of("double.json").mass_matrix([0.0, 0.1, 0.2])
    for p in (pathlib.Path(path), path.encode()):
        assert same(ipend.Model.from_file(p).mass_matrix([0.0, 0.1, 0.2]), M)
    refused(lambda: ipend.Model.from_file(None), "path: expected a str or os.PathLike, got NoneType")
    refused(lambda: ipend.Model.from_file(3), "path: expected a str or os.PathLike, got int")
    with pytest.raises(ipend.InvalidArgument, match="^path: contains a NUL character"):
        ipend.Model.from_file(path + "\0.txt")
    assert envs.CartPendulum(model=pathlib.Path(path)).model.links == 2


def nested_text(depth, inner="1"):
    return '{"a": ' * depth + inner + "}" * depth


def nested_dict(depth, inner=1):
    d = inner
    for _ in range(depth):
        d = {"a": d}
    return d


def nested_list(depth):
    d = 1.5
    for _ in range(depth):
        d = [d]
    return d


@pytest.mark.parametrize("depth", [10, 2000, 10**5])
def test_model_dicts_of_any_depth_read_as_their_json_file(tmp_path, depth):
    """The C++ reader takes JSON of any depth; from_dict gives the same model or error as the
    file written out by hand, where json.dumps would stop at Python's recursion limit."""
    link = '{"mass": 0.5, "length": 1}'
    texts_and_dicts = [
        ('{"cart": {"mass": 1}, "links": [' + link + '], "x": ' + nested_text(depth) + "}",
         {"cart": {"mass": 1}, "links": [{"mass": 0.5, "length": 1}], "x": nested_dict(depth)}, "x: unknown field"),
        ('{"cart": {"mass": ' + nested_text(depth) + '}, "links": [' + link + "]}",
         {"cart": {"mass": nested_dict(depth)}, "links": [{"mass": 0.5, "length": 1}]}, "cart.mass: expected a number"),
        ('{"cart": {"mass": 1}, "links": ' + "[" * depth + "1.5" + "]" * depth + "}",
         {"cart": {"mass": 1}, "links": nested_list(depth)}, "links[0]: expected"),
    ]
    for k, (text, d, start) in enumerate(texts_and_dicts):
        path = tmp_path / f"deep{k}.json"
        path.write_text(text)
        with pytest.raises(ipend.InvalidArgument) as from_file:
            ipend.Model.from_file(str(path))
        with pytest.raises(ipend.InvalidArgument) as from_dict:
            ipend.Model.from_dict(d)
        assert str(from_file.value) == f"{path}: {from_dict.value}"
        assert str(from_dict.value).startswith(start), str(from_dict.value)
    # Deep and valid where the schema allows anything: nowhere. A NaN or a bad key deep down is
    # json.dumps' error at any depth.
    nan_deep = {"cart": {"mass": 1}, "links": [], "x": nested_dict(depth, float("nan"))}
    with pytest.raises(ipend.InvalidArgument, match="^model: every number must be finite"):
        ipend.Model.from_dict(nan_deep)
    key_deep = {"cart": {"mass": 1}, "links": [], "x": nested_dict(depth, {(1, 2): 0})}
    with pytest.raises(ipend.InvalidArgument, match="^model: keys must be str, int, float, bool or None"):
        ipend.Model.from_dict(key_deep)


def test_a_model_dict_that_contains_itself():
    d = {"cart": {"mass": 1}, "links": []}
    d["cart"]["self"] = d
    refused(lambda: ipend.Model.from_dict(d), "model: a dict or list contains itself")
    deep = nested_dict(5000)
    inner = deep
    while isinstance(inner["a"], dict):
        inner = inner["a"]
    inner["a"] = [deep]
    refused(lambda: ipend.Model.from_dict({"cart": {"mass": 1}, "links": [], "x": deep}),
            "model: a dict or list contains itself")


def test_vector_env_from_several_threads_takes_turns():
    """Several threads step one CartPendulumVector at once (each copy resets every other step,
    so half the steps draw start states): no error, and the copies end where the same number
    of steps from one thread leaves them (the actions are the same: the order of the turns
    does not matter)."""
    kwargs = dict(model=os.path.join(MODELS, "double.json"), max_episode_steps=1, threads=2)
    num_envs, per_thread, workers = 408, 40, 4
    actions = np.ones(num_envs, dtype=int)
    vec = envs.CartPendulumVector(num_envs, **kwargs)
    vec.reset(seed=5)
    errors = []
    start = threading.Barrier(workers)

    def run():
        start.wait()
        try:
            for _ in range(per_thread):
                vec.step(actions)
        except Exception as e:  # noqa: BLE001 (reported below)
            errors.append(repr(e))

    threads = [threading.Thread(target=run) for _ in range(workers)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    one = envs.CartPendulumVector(num_envs, **kwargs)
    one.reset(seed=5)
    for _ in range(per_thread * workers):
        one.step(actions)
    assert same(vec._z, one._z)
    assert vec._core.pending == one._core.pending
    assert math.isfinite(float(vec._z.sum()))
