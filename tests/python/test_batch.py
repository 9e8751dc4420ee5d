# SPDX-License-Identifier: MIT
"""The batched kernels: one C++ call for B rows, any thread count gives the same bits as one
thread and as the one-state calls, and the GIL is released while they run."""

import os
import sys
import threading
import time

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
    """A Python thread runs while one long batch call runs. It notes the time every 100 counts;
    with the GIL held from the call's start to its end, no note could fall in the middle half
    of the call (the counter only runs before the call takes the GIL or after it returns; a
    short switch interval keeps that slice well under a quarter of the call)."""
    model = ipend.Model.from_file(os.path.join(MODELS, "chain10.json"))
    Q, V, U = states(model, 60000, 3)
    Z = np.concatenate([Q, V], axis=1)
    Q4, V4, U4 = np.tile(Q, (4, 1)), np.tile(V, (4, 1)), np.tile(U, 4)  # as long as the steps
    notes = []
    stop = threading.Event()

    def count():
        k = 0
        while not stop.is_set():
            k += 1
            if k % 100 == 0:
                notes.append(time.perf_counter())

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-4)
    worker = threading.Thread(target=count)
    worker.start()
    inside = []
    try:
        for call in (lambda: model.step_batch(Z, U, 0.01, threads=1),
                     lambda: model.forward_dynamics_batch(Q4, V4, U4, threads=1)) * 2:
            t0 = time.perf_counter()
            call()
            t1 = time.perf_counter()
            lo, hi = t0 + 0.25 * (t1 - t0), t0 + 0.75 * (t1 - t0)
            inside.append(sum(lo < t < hi for t in list(notes)))
    finally:
        stop.set()
        worker.join()
        sys.setswitchinterval(interval)
    # Most calls: on a loaded machine the counter may wait the whole half for a core.
    assert sum(n > 0 for n in inside) >= 3, inside


def test_lane_kernel_rows_equal_the_one_state_step():
    """step_batch runs one- and two-link models four rows at a time in SIMD lanes
    (ipend::step_rows): every row of every remainder of 4 still has model.step's bits, and a
    row far beyond the lane kernel's sin/cos range (1e6 rad) too."""
    for name in ("single.json", "double.json"):
        model = ipend.Model.from_file(os.path.join(MODELS, name))
        Q, V, U = states(model, 11, 5)
        Q[6, 1] = 1.0e6
        Z = np.concatenate([Q, V], axis=1)
        for rows in range(1, 12):
            for method in ("rk4", "euler"):
                out = model.step_batch(Z[:rows], U[:rows], 0.01, method=method, threads=1)
                for i in range(rows):
                    assert np.array_equal(out[i], model.step(Z[i], U[i], 0.01, method=method)), (name, rows, i)


def test_threads_work_in_a_forked_child():
    """The thread pool survives fork (multiprocessing's default start method on Linux): a child
    forked after threaded calls gets a pool of its own and finishes a threaded call."""
    if not hasattr(os, "fork"):
        pytest.skip("no fork here")
    model = ipend.Model.from_file(os.path.join(MODELS, "double.json"))
    Q, V, U = states(model, 4096, 9)
    Z = np.concatenate([Q, V], axis=1)
    expected = model.step_batch(Z, U, 0.01, threads=2)
    pid = os.fork()
    if pid == 0:  # the child: exit code 0 only if the threaded call finishes with the same bits
        ok = np.array_equal(model.step_batch(Z, U, 0.01, threads=2), expected)
        os._exit(0 if ok else 3)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0, status
            return
        time.sleep(0.05)
    os.kill(pid, 9)
    os.waitpid(pid, 0)
    pytest.fail("the forked child hung in a threaded call")
