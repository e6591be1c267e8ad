"""Figures a reader can use at a glance: every axis named with its unit (a sweep's parameter by its
name, not its key path; the DCARC estimates in the input's units), and a sweep's median and
10-90 % band only over the bins that hold enough runs."""

from __future__ import annotations

import types

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from linmotor import scenarios, sweeps  # noqa: E402
from linmotor.scenarios.keys import label  # noqa: E402
from linmotor.sweeps import report  # noqa: E402


@pytest.mark.parametrize("scenario, path, want", [
    ("dcarc-case1-set1", "plant.motor.payload", "payload [kg]"),
    ("dcarc-case1-set1", "plant.motor.mass", "mass [V/(m/s²)]"),       # the DCARC paper's volts
    ("dcarc-case1-set1", "plant.forces[1].fc", "friction fc [V]"),
    ("dcarc-case1-set1", "plant.external.bias", "external bias [V]"),
    ("padob-case1", "plant.motor.viscous", "viscous [N/(m/s)]"),
    ("padob-case1", "sim.Ts", "sim Ts [s]"),
    ("padob-case1", "encoder.resolution", "encoder resolution [m]"),
    ("padob-case1", "reference.omega", "reference omega [rad/s]"),
    ("padob-case1", "actuator.u_max", "actuator u_max [V]"),
    ("padob-case1", "duration", "duration [s]"),
    ("padob-case1", "controllers[PADOB].params.K1", "PADOB K1"),  # a controller's parameter declares no unit
])
def test_a_key_path_is_labelled_by_its_name_and_unit(scenario, path, want):
    assert label(scenarios.load_config(scenario)[0], path) == want


def test_a_sweep_labels_its_axes_by_name_and_unit(tmp_path):
    sw = sweeps.Sweep(base="dcarc-case1-set1", vary=[{"path": "plant.motor.payload", "values": [0.0, 2.0]},
                                                     {"path": "plant.forces[1].fc", "values": [0.05, 0.1]}],
                      controllers=["PID"])
    assert sw.labels == {"plant.motor.payload": "payload [kg]", "plant.forces[1].fc": "friction fc [V]"}
    recs = [{"controller": "PID", "status": "ok", "e_max_um": 1.0 + i, "u_unit": "V", **c.params}
            for i, c in enumerate(sw.cases)]
    fig = report.metric_figure(sw, recs, "e_max_um")
    assert [a.get_xlabel() for a in fig.axes] == ["payload [kg]", "friction fc [V]"]
    assert fig.axes[0].get_ylabel() == "e_M [µm]"
    import matplotlib.pyplot as plt

    plt.close("all")


def _mc(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    x = rng.uniform(0.0, 10.0, n)
    recs = [{"controller": "PID", "status": "ok", "payload": float(v), "e_max_um": float(5 + v + rng.normal())}
            for v in x]
    sweep = types.SimpleNamespace(name="mc", paths=("payload",), labels={"payload": "payload [kg]"})
    return sweep, recs


@pytest.mark.parametrize("n, bands", [(30, 0), (100, 1)])
def test_median_and_band_only_over_bins_of_twenty_runs(n, bands):
    import matplotlib.pyplot as plt

    sweep, recs = _mc(n)
    fig = report.metric_figure(sweep, recs, "e_max_um")
    ax = fig.axes[0]
    assert len(ax.collections) == bands  # the 10-90 % band: a filled polygon
    lines = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-"]
    assert len(lines) == bands  # the median
    title = fig._suptitle.get_text()
    assert ("no bin holds 20 runs" in title) == (bands == 0)
    if bands:
        centers, groups = report.bins(np.array([r["payload"] for r in recs]), np.zeros(n))
        assert len(groups) == 5 and all(g.size >= report.BAND_RUNS for g in groups)
    plt.close("all")


def test_the_dcarc_estimates_figure_names_every_estimate_with_its_unit(builtin_run):
    import matplotlib.pyplot as plt

    from linmotor.papers.dcarc import _theta_figure
    from linmotor.papers.dcarc_truth import true_theta

    sc = scenarios.load("dcarc-case1-set1")
    res = [builtin_run("dcarc-case1-set1", "DCARC1", 0.05)]  # the run test_result_frame reads too
    fig = _theta_figure(res, true_theta(sc), "estimates")
    assert [a.get_ylabel() for a in fig.axes] == ["mass M\n[V/(m/s²)]", "viscous B\n[V/(m/s)]", "Coulomb A_f\n[V]",
                                                  "disturbance d_n\n[V]", "cogging A_r\n[V]"]
    assert fig.axes[-1].get_xlabel() == "time t [s]"
    plt.close("all")
