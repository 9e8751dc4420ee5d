# SPDX-License-Identifier: MIT
"""What the CLI has and Python now has too (docs/PYTHON.md): the swing-up planner, the equations
export, controllability and observability, docstrings, the example models as package data, file
errors with the OS's reason, and options that do not apply refused."""

import math
import os
import pydoc

import numpy as np
import pytest

import ipend
from conftest import MODELS


def test_plan_trajectory_swings_the_quanser_pendulum_up():
    model = ipend.models.load("quanser_ip02")
    dt, u_max, x_max, margin = 0.02, 8.6, 0.35, 0.1
    plan = model.plan_trajectory(3.0, dt, u_max, x_max=x_max, hold=1.0, margin=margin)
    # The keys read_plan's dict has, and the optimizer's report.
    for key in ("t0", "dt", "u_max", "maneuver_rows", "z", "u", "K", "cost", "iterations",
                "outer_iterations", "converged", "final_state_error", "constraint_violation"):
        assert key in plan, key
    n_rows = plan["maneuver_rows"] + 50                  # 3 s / 0.02 s, then 1 s / 0.02 s of hold
    assert plan["maneuver_rows"] == 150
    assert plan["z"].shape == (n_rows, 4) and plan["u"].shape == (n_rows,) and plan["K"].shape == (n_rows, 4)
    assert plan["t0"] == 0.0 and plan["dt"] == dt and plan["u_max"] == u_max and plan["converged"]
    # From the hanging rest (top/ccw frame: downward is theta = pi) to the upright at rest.
    assert np.array_equal(plan["z"][0], [0.0, math.pi, 0.0, 0.0])
    assert plan["final_state_error"] <= 1e-6 and plan["constraint_violation"] <= 1e-6
    end = plan["z"][plan["maneuver_rows"]]
    assert np.max(np.abs(end)) < 1e-5, end
    # The limits with their margin, and the nominal is the RK4 step of the model itself.
    m = plan["maneuver_rows"]
    assert np.max(np.abs(plan["u"][:m])) <= (1 - margin) * u_max + 1e-9
    assert np.max(np.abs(plan["z"][:m + 1, 0])) <= (1 - margin) * x_max + 1e-6
    for k in range(0, m, 7):
        assert np.allclose(model.step(plan["z"][k], plan["u"][k], dt), plan["z"][k + 1], rtol=0, atol=1e-9)
    # The multi-start's report: every start, the plan's the least-effort converged one.
    starts = plan["starts"]
    assert [s["name"] for s in starts][:2] == ["zero input", "smooth path"]
    best = starts[plan["winning_start"]]
    assert best["converged"] and best["cost"] == plan["cost"]
    assert all(s["cost"] >= plan["cost"] for s in starts if s["converged"])


def test_a_plan_has_the_form_read_plan_gives(tmp_path):
    """The planner's dict and read_plan's dict of the same plan written as `ipend swingup`
    writes it (docs/SWINGUP.md: t, the state, u, k0..k{2n+1}) hold the same arrays."""
    model = ipend.models.load("single")
    plan = model.plan_trajectory(2.0, 0.05, 20.0, x_max=1.0, hold=0.2)
    names = ["t", "x", "theta1", "x_dot", "theta1_dot", "u"] + [f"k{j}" for j in range(4)]
    rows = [",".join(names)]
    for k in range(len(plan["u"])):
        t = plan["t0"] + k * plan["dt"]
        rows.append(",".join(repr(float(x)) for x in [t, *plan["z"][k], plan["u"][k], *plan["K"][k]]))
    path = tmp_path / "plan.csv"
    path.write_text("\n".join(rows) + "\n")
    read = ipend.read_plan(path, model, 20.0)
    for key in ("t0", "dt", "u_max", "maneuver_rows", "z", "u", "K"):
        assert key in read and key in plan, key
    for key in ("z", "u", "K"):
        assert read[key].shape == plan[key].shape and np.array_equal(read[key], plan[key]), key
    assert read["dt"] == plan["dt"] and read["t0"] == plan["t0"] and read["u_max"] == plan["u_max"]


def test_plan_trajectory_errors_name_the_argument():
    model = ipend.models.load("single")
    with pytest.raises(ipend.InvalidArgument, match="^t_final: "):
        model.plan_trajectory(-1.0, 0.05, 20.0)
    with pytest.raises(ipend.InvalidArgument, match="^start: "):
        model.plan_trajectory(2.0, 0.05, 20.0, start="sideways")
    with pytest.raises(ipend.InvalidArgument, match="^hold: must be >= 0"):
        model.plan_trajectory(2.0, 0.05, 20.0, hold=-1.0)
    with pytest.raises(ipend.TrajectoryError, match="no trajectory found"):
        model.plan_trajectory(0.2, 0.05, 0.01, x_max=0.01, max_iterations=5)
    assert issubclass(ipend.TrajectoryError, RuntimeError)


def test_equations_python_code_runs_and_agrees_with_the_library():
    model = ipend.models.load("double_sphere")
    for symbolic in (False, True):
        code = model.equations(format="python", symbolic=symbolic)
        scope = {}
        exec(compile(code, "ipend_equations.py", "exec"), scope)
        q, v, u = np.array([0.2, 0.4, -0.3]), np.array([0.5, -0.7, 0.9]), 1.3
        M, h, qdd = scope["dynamics"](list(q), list(v), u)
        assert np.allclose(M, model.mass_matrix(q), rtol=1e-12, atol=1e-14)
        assert np.allclose(h, model.bias_forces(q, v), rtol=1e-12, atol=1e-14)
        assert np.allclose(qdd, model.forward_dynamics(q, v, u), rtol=1e-12, atol=1e-14)
    text = model.equations()
    assert text.startswith("Equations of motion (n = 2")
    assert "\\documentclass" in model.equations(format="latex", standalone=True)
    assert "function [M, h, qdd] = eqf(q, qdot, u)" in model.equations(format="octave", name="eqf")


def test_equations_options_that_do_not_apply_are_errors():
    model = ipend.models.load("single")
    for fmt in ("text", "octave", "c", "python"):
        with pytest.raises(ipend.InvalidArgument,
                           match=f"^standalone: applies to the latex format only \\(a complete document\\), got format {fmt}$"):
            model.equations(format=fmt, standalone=True)
    with pytest.raises(ipend.InvalidArgument, match="^name: must be an identifier"):
        model.equations(format="c", name="1bad")
    with pytest.raises(ipend.InvalidArgument, match="^format: "):
        model.equations(format="pdf")


def test_controllability_and_observability_of_pairs_worked_by_hand():
    # A double integrator driven at its rate: [B, AB] = [[0, 1], [1, 0]], singular values 1, 1.
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    c = ipend.controllability(A, np.array([[0.0], [1.0]]))
    assert c["full"] and c["rank"] == 2 and c["size"] == 2
    assert np.allclose(c["singular_values"], [1.0, 1.0], rtol=0, atol=1e-15)
    # Two decoupled modes, the input reaching only the first: rank 1, the mode 2 has margin 0.
    D = np.diag([1.0, 2.0])
    u = ipend.controllability(D, np.array([[1.0], [0.0]]))
    assert not u["full"] and u["rank"] == 1
    margins = dict(zip(np.real(u["eigenvalues"]).round(12), u["mode_margins"]))
    assert margins[2.0] == pytest.approx(0.0, abs=1e-15) and margins[1.0] > 0.1
    # Measuring the position of the double integrator observes both states, the rate alone not.
    assert ipend.observability(A, np.array([[1.0, 0.0]]))["full"]
    assert ipend.observability(A, np.array([[0.0, 1.0]]))["rank"] == 1
    # The cart-pole at the upright is controllable (as `ipend linearize` reports).
    lin = ipend.models.load("single").linearize(np.zeros(2))
    assert ipend.controllability(lin["A"], lin["B"])["full"]
    with pytest.raises(ipend.InvalidArgument, match="^B: expected 2 rows"):
        ipend.controllability(A, np.ones((3, 1)))
    with pytest.raises(ipend.InvalidArgument, match="^tol: must be in \\(0, 1\\)"):
        ipend.controllability(A, np.ones((2, 1)), tol=2.0)


def test_simulate_refuses_options_of_the_other_steppers():
    model = ipend.models.load("single")
    for key in ("rtol", "atol", "initial_step"):
        with pytest.raises(ipend.InvalidArgument, match=f"^{key}: applies to the adaptive steppers"):
            ipend.simulate(model, 0.1, stepper="rk4", **{key: 1e-6})
    for stepper in ("dopri5", "bulirsch_stoer"):
        with pytest.raises(ipend.InvalidArgument, match=f'^step_size: is rk4\'s fixed step; stepper "{stepper}"'):
            ipend.simulate(model, 0.1, stepper=stepper, step_size=1e-3)
    # The options that apply still work.
    assert ipend.simulate(model, 0.1, stepper="rk4", step_size=1e-3)["t"][-1] == pytest.approx(0.1)
    assert ipend.simulate(model, 0.1, rtol=1e-9)["t"][-1] == pytest.approx(0.1)


def test_example_models_ship_with_the_package(tmp_path, monkeypatch):
    files = sorted(f[:-5] for f in os.listdir(MODELS) if f.endswith(".json"))
    assert ipend.models.names() == files and "triple_ilmenau" in files
    monkeypatch.chdir(tmp_path)  # another folder: the repository's relative paths do not exist
    for name in files:
        p = ipend.models.path(name)
        assert os.path.isabs(p) and p == ipend.models.path(name + ".json")
        with open(p, "rb") as a, open(os.path.join(MODELS, name + ".json"), "rb") as b:
            assert a.read() == b.read()
    assert ipend.models.load("double").links == 2
    assert ipend.Model.from_file(ipend.models.path("chain10")).links == 10
    with pytest.raises(ipend.InvalidArgument, match="^name: no example model 'duble'; the example models are bogdanov, "):
        ipend.models.path("duble")


def test_file_errors_give_the_reason(tmp_path, monkeypatch):
    missing = tmp_path / "nosuch.json"
    with pytest.raises(ipend.InvalidArgument, match=f"^{missing}: cannot open: No such file or directory$"):
        ipend.Model.from_file(missing)
    with pytest.raises(ipend.InvalidArgument, match=f"^{tmp_path}: cannot open: Is a directory$"):
        ipend.Model.from_file(tmp_path)
    bad = tmp_path / "bad.json"
    bad.write_text('{"cart": {"mass": 1}, "links": [{"mass": -0.2, "length": 1}]}')
    with pytest.raises(ipend.InvalidArgument, match=f"^{bad}: links\\[0\\].mass: must be > 0, got -0.2$"):
        ipend.Model.from_file(bad)
    model = ipend.models.load("single")
    monkeypatch.chdir(tmp_path)  # short names: a message shows at most 60 characters of a path
    (tmp_path / "runs").mkdir()
    with pytest.raises(ipend.InvalidArgument, match="^runs\\[0\\]: cannot open 'nosuch.csv': No such file or directory$"):
        model.identify(["nosuch.csv"], fit=["cart.damping"])
    with pytest.raises(ipend.InvalidArgument, match="^runs\\[0\\]: cannot open 'runs': Is a directory$"):
        model.identify(["runs"], fit=["cart.damping"])


# The public functions, each with a description beyond its signature and an example.
WITH_EXAMPLES = [
    "lqr", "dlqr", "c2d", "controllability", "observability", "simulate",
    "Model.from_file", "Model.from_dict", "Model.to_dict", "Model.identify", "Model.mass_matrix",
    "Model.bias_forces", "Model.gravity_forces", "Model.forward_dynamics", "Model.inverse_dynamics",
    "Model.energies", "Model.positions", "Model.forward_dynamics_derivatives",
    "Model.inverse_dynamics_derivatives", "Model.step", "Model.linearize", "Model.equilibrium",
    "Model.equilibria", "Model.equations", "Model.plan_trajectory", "models.path", "models.load",
    "read_plan",
]


def described(obj):
    """The docstring without pybind11's signature line(s)."""
    doc = obj.__doc__ or ""
    lines = [line for line in doc.strip().split("\n")]
    while lines and "(" in lines[0] and ") ->" in lines[0] and ":" in lines[0].split(") ->")[0]:
        lines.pop(0)  # "name(self: ipend._ipend.Model, q: object) -> object"
    return "\n".join(lines).strip()


@pytest.mark.parametrize("name", WITH_EXAMPLES)
def test_every_function_says_what_it_does_with_an_example(name):
    obj = ipend
    for part in name.split("."):
        obj = getattr(obj, part)
    text = described(obj)
    assert len(text) > 40, (name, obj.__doc__)
    assert "Example" in text, (name, text)
    assert pydoc.render_doc(obj).count("\n") > 3


def test_every_public_name_has_a_docstring():
    names = [n for n in dir(ipend.Model) if not n.startswith("_")]
    for n in names:
        assert described(getattr(ipend.Model, n)), n
    for n in ipend.__all__:
        assert getattr(ipend, n).__doc__, n
