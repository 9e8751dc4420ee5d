# SPDX-License-Identifier: MIT
"""Every binding returns the C++ library's result bit for bit (tests/python/reference.cpp calls
the library directly), for nine model variants at random states (one with Coulomb friction)."""

import numpy as np
import pytest

import ipend
from conftest import FILES, VARIANTS, assert_bits, random_cases, reference

NAMES = FILES + list(VARIANTS)


@pytest.fixture(scope="module", params=NAMES)
def case(request, models):
    path = models[request.param]
    model = ipend.Model.from_file(path)
    cases = random_cases(model.nv, 4, seed=len(request.param))
    return request.param, model, cases, reference(path, cases)


def test_dynamics_bit_equal(case):
    name, model, cases, ref = case
    for c, r in zip(cases, ref["cases"]):
        q, v, u, qdd = c["q"], c["v"], c["u"], c["qdd"]
        assert_bits(model.mass_matrix(q), r["M"], f"{name} M")
        assert_bits(model.bias_forces(q, v), r["h"], f"{name} h")
        assert_bits(model.gravity_forces(q), r["g"], f"{name} g")
        assert_bits(model.forward_dynamics(q, v, u), r["qdd"], f"{name} qdd")
        assert_bits(model.inverse_dynamics(q, v, qdd), r["Q"], f"{name} Q")
        T, V = model.energies(q, v)
        assert T == r["kinetic"] and V == r["potential"], name
        p = model.positions(q)
        for k in ("pivots", "cogs", "weights"):
            assert_bits(p[k], r[k], f"{name} {k}")


def test_derivatives_and_steps_bit_equal(case):
    name, model, cases, ref = case
    for c, r in zip(cases, ref["cases"]):
        q, v, u, qdd, dt = c["q"], c["v"], c["u"], c["qdd"], c["dt"]
        a, dq, dv, du = model.forward_dynamics_derivatives(q, v, u)
        assert_bits(a, r["qdd"], f"{name} qdd")
        assert_bits(dq, r["dqdd_dq"], f"{name} dqdd_dq")
        assert_bits(dv, r["dqdd_dv"], f"{name} dqdd_dv")
        assert_bits(du, r["dqdd_du"], f"{name} dqdd_du")
        tq, tv, M = model.inverse_dynamics_derivatives(q, v, qdd)
        assert_bits(tq, r["dtau_dq"], f"{name} dtau_dq")
        assert_bits(tv, r["dtau_dv"], f"{name} dtau_dv")
        assert_bits(M, r["M"], f"{name} M of rnea_derivatives")
        z = np.concatenate([q, v])
        assert_bits(model.step(z, u, dt), r["rk4"], f"{name} rk4")
        assert_bits(model.step(z, u, dt, method="euler"), r["euler"], f"{name} euler")
        zn, A, B = model.step(z, u, dt, jacobians=True)
        assert_bits(zn, r["rk4"], name)
        assert_bits(A, r["rk4_A"], f"{name} rk4 A")
        assert_bits(B, r["rk4_B"], f"{name} rk4 B")
        zn, A, B = model.step(z, u, dt, method="euler", jacobians=True)
        assert_bits(A, r["euler_A"], f"{name} euler A")
        assert_bits(B, r["euler_B"], f"{name} euler B")
        lin = model.linearize(q, v, u)
        assert_bits(lin["A"], r["lin_A"], f"{name} linearize A")
        assert_bits(lin["B"], r["lin_B"], f"{name} linearize B")
        assert_bits(lin["f"], r["lin_f"], f"{name} linearize f")


def test_batches_bit_equal(case):
    """The batched kernels (fixed-size models for n <= 2) against the one-state C++ calls, at
    threads = 1 and 2."""
    name, model, cases, ref = case
    Q = np.array([c["q"] for c in cases])
    V = np.array([c["v"] for c in cases])
    U = np.array([c["u"] for c in cases])
    for threads in (1, 2):
        qdd = model.forward_dynamics_batch(Q, V, U, threads=threads)
        for i, r in enumerate(ref["cases"]):
            assert_bits(qdd[i], r["qdd"], f"{name} batch qdd row {i}")
            if "fixed_qdd" in r:
                assert_bits(qdd[i], r["fixed_qdd"], f"{name} fixed-size qdd row {i}")
        z = np.concatenate([Q, V], axis=1)
        for dt in sorted({c["dt"] for c in cases}):
            rows = [i for i, c in enumerate(cases) if c["dt"] == dt]
            for method, key in (("rk4", "rk4"), ("euler", "euler")):
                out = model.step_batch(z[rows], U[rows], dt, method=method, threads=threads)
                for j, i in enumerate(rows):
                    assert_bits(out[j], ref["cases"][i][key], f"{name} step_batch {method} row {i}")


def test_model_wide_bit_equal(case):
    name, model, cases, ref = case
    r = ref["model"]
    eqs = model.equilibria()
    assert [e["name"] for e in eqs] == [e["name"] for e in r["equilibria"]]
    for e, re in zip(eqs, r["equilibria"]):
        assert_bits(e["q"], re["q"], f"{name} equilibrium q")
        assert_bits(e["eigenvalues"].real, re["eig_re"], f"{name} eigenvalues")
        assert_bits(e["eigenvalues"].imag, re["eig_im"], f"{name} eigenvalues")
        assert (e["unstable_modes"], e["marginal_modes"], e["stable"]) == (
            re["unstable_modes"], re["marginal_modes"], re["stable"])
    for e in (eqs[0], eqs[-1]):  # by name: the same as in the list
        assert_bits(model.equilibrium(e["name"])["q"], e["q"].tolist(), f"{name} equilibrium by name")
    nz = 2 * model.nv
    up = model.linearize(model.equilibrium("upright")["q"])
    if "lqr_error" in r:  # the same error, word for word
        with pytest.raises(ipend.InvalidArgument) as e:
            ipend.lqr(up["A"], up["B"], np.eye(nz), np.eye(1))
        assert str(e.value) == r["lqr_error"]
    else:
        k = ipend.lqr(up["A"], up["B"], np.eye(nz), np.eye(1))
        assert_bits(k["K"], r["lqr_K"], f"{name} lqr K")
        assert_bits(k["X"], r["lqr_X"], f"{name} lqr X")
    Ad, Bd = ipend.c2d(up["A"], up["B"], 0.01)
    assert_bits(Ad, r["c2d_A"], f"{name} c2d A")
    assert_bits(Bd, r["c2d_B"], f"{name} c2d B")
    if "dlqr_error" in r:
        with pytest.raises(ipend.InvalidArgument) as e:
            ipend.dlqr(Ad, Bd, np.eye(nz), np.eye(1))
        assert str(e.value) == r["dlqr_error"]
    else:
        assert_bits(ipend.dlqr(Ad, Bd, np.eye(nz), np.eye(1))["K"], r["dlqr_K"], f"{name} dlqr K")
    sim = ipend.simulate(model, 1.0, dt=0.05, pulse=(0.2, 0.0, 0.1))
    assert_bits(sim["t"], r["sim_t"], f"{name} simulate t")
    assert_bits(sim["z"], r["sim_z"], f"{name} simulate z")
    assert_bits(sim["force"], r["sim_force"], f"{name} simulate force")
    assert_bits(sim["kinetic"], r["sim_kinetic"], f"{name} simulate kinetic")
    assert_bits(sim["x"], [z[0] for z in r["sim_z"]], f"{name} simulate column x")
    assert_bits(sim[f"theta{model.links}_dot"], [z[-1] for z in r["sim_z"]], f"{name} simulate last column")


def test_to_dict_round_trip(models):
    for name in NAMES:
        m = ipend.Model.from_file(models[name])
        d = m.to_dict()
        again = ipend.Model.from_dict(d)
        assert again.to_dict() == d
        assert (m.links, m.nv) == (len(d["links"]), len(d["links"]) + 1)
        assert m.gravity == d["gravity"] and m.frame == (d["frame"]["reference"], d["frame"]["direction"])
        assert (m.angles, m.friction, m.simplified, m.input) == (d["angles"], d["friction"], d["simplified"], d["input"])
        assert m.lengths.tolist() == [link["length"] for link in d["links"]]
        weights = sum(link["weight"].get("mass", 0.0) for link in d["links"])
        assert m.total_mass == pytest.approx(d["cart"]["mass"] + sum(link["mass"] for link in d["links"]) + weights,
                                             rel=1e-15)
        q = np.linspace(-1, 1, m.nv)
        assert_bits(again.mass_matrix(q), m.mass_matrix(q).tolist(), name)
    m = ipend.Model.from_dict(VARIANTS["bottom_ccw_relative"])
    assert m.frame == ("bottom", "ccw") and m.angles == "relative" and m.friction == "absolute"
    assert ipend.Model.from_dict(VARIANTS["acceleration_simplified"]).input == "acceleration"
    # Coulomb friction's fields survive the round trip; a viscous model's dict has none.
    d = ipend.Model.from_dict(VARIANTS["coulomb_double"]).to_dict()
    assert (d["coulomb_velocity"], d["cart"]["coulomb"], d["links"][0]["coulomb"]) == (0.2, 0.9, 0.05)
    assert "coulomb" not in str(ipend.Model.from_dict(VARIANTS["bottom_ccw_relative"]).to_dict())


def test_simulate_controller_and_inputs(models):
    """A Python state feedback runs (called with the GIL, given t and z) and gives the run of the
    same input as a built-in signal."""
    m = ipend.Model.from_file(models["single.json"])
    calls = []

    def controller(t, z):
        assert z.shape == (4,) and z.dtype == np.float64
        calls.append(t)
        return 0.5

    a = ipend.simulate(m, 0.5, dt=0.05, controller=controller)
    b = ipend.simulate(m, 0.5, dt=0.05, step=(0.5, 0.0))
    assert len(calls) >= a["evaluations"] > 0  # and once per sample, for its force column
    assert_bits(a["z"], b["z"].tolist(), "controller vs step")
    with pytest.raises(ipend.InvalidArgument, match="controller"):
        ipend.simulate(m, 0.5, controller=lambda t, z: "x")
    with pytest.raises(ipend.InvalidArgument, match="at most one"):
        ipend.simulate(m, 1.0, pulse=(1, 0, 0.1), step=(1, 0))
    with pytest.raises(ipend.InvalidArgument, match="^t_end: must be > t0"):
        ipend.simulate(m, -1.0)
    with pytest.raises(ipend.InvalidArgument, match="^bogus: unknown keyword"):
        ipend.simulate(m, 1.0, bogus=1)
