# SPDX-License-Identifier: MIT
"""The batched kernels: one C++ call for B rows, any thread count gives the same bits as one
thread and as the one-state calls, and the GIL is released while they run."""

import os
import threading

import numpy as np
import pytest

import ipend
from conftest import MODELS


def states(model, rows, seed):
    rng = np.random.default_rng(seed)
    nv = model.nv
    return rng.uniform(-1, 1, (rows, nv)), rng.uniform(-2, 2, (rows, nv)), rng.uniform(-5, 5, rows)


@pytest.mark.parametrize("name", ["single.json", "double.json", "triple_ilmenau.json", "chain10.json"])
def test_threads_give_the_same_bits(name):
    model = ipend.Model.from_file(os.path.join(MODELS, name))
    Q, V, U = states(model, 1001, 7)  # an odd count: unequal chunks
    one = model.forward_dynamics_batch(Q, V, U, threads=1)
    for threads in (2, 3, 0):
        assert np.array_equal(model.forward_dynamics_batch(Q, V, U, threads=threads), one)
    for i in (0, 500, 1000):
        assert np.array_equal(one[i], model.forward_dynamics(Q[i], V[i], U[i]))
    Z = np.concatenate([Q, V], axis=1)
    for method in ("rk4", "euler"):
        s1 = model.step_batch(Z, U, 0.01, method=method, threads=1)
        assert np.array_equal(model.step_batch(Z, U, 0.01, method=method, threads=2), s1)
        for i in (0, 999):
            assert np.array_equal(s1[i], model.step(Z[i], U[i], 0.01, method=method))
    assert np.array_equal(Z, np.concatenate([Q, V], axis=1)), "the input is not modified"


def test_empty_batch():
    model = ipend.Model.from_file(os.path.join(MODELS, "double.json"))
    out = model.forward_dynamics_batch(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))
    assert out.shape == (0, 3)


def test_the_gil_is_released():
    """A Python thread counts while one long batch call runs: with the GIL held for the whole
    call it could not count at all (it would wait for the call to return)."""
    model = ipend.Model.from_file(os.path.join(MODELS, "chain10.json"))
    Q, V, U = states(model, 20000, 3)
    Z = np.concatenate([Q, V], axis=1)
    counts = []
    started = threading.Event()
    stop = threading.Event()
    counter = [0]

    def count():
        started.set()
        while not stop.is_set():
            counter[0] += 1

    worker = threading.Thread(target=count)
    worker.start()
    started.wait()
    try:
        for call in (lambda: model.step_batch(Z, U, 0.01, threads=1),
                     lambda: model.forward_dynamics_batch(Q, V, U, threads=1)):
            for _ in range(3):
                before = counter[0]
                call()
                counts.append(counter[0] - before)
    finally:
        stop.set()
        worker.join()
    # The step batch (20 000 RK4 steps of 10 links) takes tens of milliseconds; a counting
    # thread that holds the GIL does 10^5 increments per 10 ms. Demand a clear majority of calls
    # with progress (a switch at the call's start or end can give a few counts when it is held).
    assert sum(c > 1000 for c in counts) >= 4, counts
