# SPDX-License-Identifier: MIT
"""Model.identify: runs as ipend.simulate's dicts and as CSV paths give back the friction of the
model that made them; the report is the CLI's; bad runs and fields raise InvalidArgument naming
them."""

import numpy as np
import pytest

import ipend

TRUTH = {
    "cart": {"mass": 1.5, "damping": 0.7, "coulomb": 0.4},
    "coulomb_velocity": 0.05,
    "links": [{"mass": 0.5, "length": 0.5, "damping": 0.02}, {"mass": 0.75, "length": 0.75, "damping": 0.03}],
}
FIELDS = ["cart.damping", "cart.coulomb", "links.*.damping"]


def start_model():
    d = {**TRUTH, "cart": {"mass": 1.5, "damping": 1.0, "coulomb": 0.2}}
    d["links"] = [{**TRUTH["links"][0], "damping": 0.01}, {**TRUTH["links"][1], "damping": 0.05}]
    return ipend.Model.from_dict(d)


@pytest.fixture(scope="module")
def runs():
    truth = ipend.Model.from_dict(TRUTH)
    return [
        ipend.simulate(truth, 8.0, dt=0.002, sine=(4.0, 0.3)),
        ipend.simulate(truth, 8.0, q0=[0.0, 0.4, 0.0], dt=0.002, sine=(3.0, 0.5)),
    ]


def check_truth(fitted):
    d = fitted.to_dict()
    assert d["cart"]["mass"] == 1.5
    assert d["cart"]["damping"] == pytest.approx(0.7, rel=0.02)
    assert d["cart"]["coulomb"] == pytest.approx(0.4, rel=0.03)
    assert d["links"][0]["damping"] == pytest.approx(0.02, rel=0.05)
    assert d["links"][1]["damping"] == pytest.approx(0.03, rel=0.05)


def test_simulated_dicts_give_back_the_truth(runs):
    fitted, report = start_model().identify(runs, fit=FIELDS, validate=[runs[1]])
    check_truth(fitted)
    assert [f["field"] for f in report["fields"]] == ["cart.damping", "cart.coulomb", "links.1.damping", "links.2.damping"]
    assert all(f["identifiable"] and f["standard_error"] > 0 for f in report["fields"])
    assert report["unidentifiable"] == []
    assert report["rates"]["estimated"] is False
    assert len(report["validation_runs"]) == 1
    assert set(report["validation_runs"][0]["output_rms"]) == {"x", "theta1", "theta2"}


def test_csv_paths_and_no_rates(runs, tmp_path):
    """A CSV with only t, x, the angles and the force: the rates are estimated."""
    paths = []
    for k, r in enumerate(runs):
        p = tmp_path / f"run{k}.csv"
        cols = ["t", "x", "theta1", "theta2", "force"]
        np.savetxt(p, np.column_stack([r[c] for c in cols]), delimiter=",", header=",".join(cols), comments="")
        paths.append(p)
    fitted, report = start_model().identify(paths, fit=FIELDS)
    # Estimated rates smooth the cart's Coulomb reversals (the 0.02 s window): the estimates
    # move off the truth, within their standard errors (docs/IDENTIFY.md).
    truth = {"cart.damping": 0.7, "cart.coulomb": 0.4, "links.1.damping": 0.02, "links.2.damping": 0.03}
    for f in report["fields"]:
        assert abs(f["value"] - truth[f["field"]]) <= 3 * f["standard_error"], f
        assert f["value"] == pytest.approx(truth[f["field"]], rel=0.25), f
    assert report["rates"]["estimated"] is True
    assert [r["run"] for r in report["fitted_runs"]] == [str(p) for p in paths]


def test_arrays_are_the_dicts(runs):
    """A 2-D array of samples with the columns t, x, theta1, theta2, (x_dot, theta1_dot,
    theta2_dot,) force is the dict of those columns: the same fit, bit for bit."""
    fields = ["cart.damping", "links.*.damping"]
    for cols in (["t", "x", "theta1", "theta2", "x_dot", "theta1_dot", "theta2_dot", "force"],
                 ["t", "x", "theta1", "theta2", "force"]):
        dicts = [{c: r[c] for c in cols} for r in runs]
        arrays = [np.column_stack([r[c] for c in cols]) for r in runs]
        by_dict, report_dict = start_model().identify(dicts, fit=fields, output_error=False)
        by_array, report_array = start_model().identify(arrays, fit=fields, output_error=False)
        assert by_array.to_dict() == by_dict.to_dict()
        assert [f["value"] for f in report_array["fields"]] == [f["value"] for f in report_dict["fields"]]
        assert report_array["rates"]["estimated"] is (len(cols) == 5)
    with pytest.raises(ipend.InvalidArgument, match=r"^runs\[1\]: expected a 2-D array of samples by 5 columns"):
        start_model().identify([arrays[0], arrays[1][:, :4]], fit=fields)
    with pytest.raises(ipend.InvalidArgument, match=r"^validate\[0\]: expected a 2-D array .* got shape \(10,\)"):
        start_model().identify(arrays, fit=fields, validate=[np.zeros(10)])


def test_bad_input_names_the_argument(runs):
    m = start_model()
    with pytest.raises(ipend.InvalidArgument, match=r"^fit: 'cart\.masss' is not a fittable field"):
        m.identify(runs, fit=["cart.masss"])
    with pytest.raises(ipend.InvalidArgument, match=r"^fit: expected a list of field names, got a str"):
        m.identify(runs, fit="cart.mass")
    with pytest.raises(ipend.InvalidArgument, match=r"^runs\[0\]: has no column theta2"):
        m.identify([{"t": runs[0]["t"], "x": runs[0]["x"], "theta1": runs[0]["theta1"]}], fit=FIELDS)
    short = dict(runs[0])
    short["x"] = short["x"][:-1]
    with pytest.raises(ipend.InvalidArgument, match=r'^runs\[0\]\["x"\]: expected 4001 samples'):
        m.identify([short], fit=FIELDS)
    with pytest.raises(ipend.InvalidArgument, match=r"^runs\[0\]: cannot open"):
        m.identify(["/nonexistent/run.csv"], fit=FIELDS)
    with pytest.raises(ipend.InvalidArgument, match=r"^runs\[0\]: expected a CSV path"):
        m.identify([3], fit=FIELDS)
    with pytest.raises(ipend.InvalidArgument, match=r"^rate_window: must be > 0"):
        m.identify(runs, fit=FIELDS, rate_window=0)
