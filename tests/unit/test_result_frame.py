"""A run's table, units, figure and files as a user of python-control expects them:
Result.to_pandas() with every column's unit in attrs, Result.plot() returning its figure,
lm.load_result() reading a saved run back; the documented column table is the code's."""

from __future__ import annotations

import re

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import linmotor as lm  # noqa: E402
from linmotor.plant import FlexibleMode, Motor, Plant  # noqa: E402
from linmotor.plant.sensors import Encoder  # noqa: E402
from linmotor.plant.stage import Stage  # noqa: E402
from linmotor.reference import Sinusoid  # noqa: E402
from linmotor.sim import result as R  # noqa: E402

from helpers import ROOT  # noqa: E402


@pytest.fixture(scope="module")
def dcarc_run(builtin_run):
    return builtin_run("dcarc-case1-set1", "DCARC1", 0.05)


def test_every_column_has_its_unit_in_attrs(dcarc_run):
    df = dcarc_run.to_pandas()
    units = df.attrs["units"]
    assert set(units) == {"t", *df.columns}
    for name, (unit, _) in R.COLUMNS.items():
        assert units[name] == unit.replace("{u}", "V"), name
    assert units["ctrl.M"] == "V/(m/s^2)" and units["ctrl.B"] == "V/(m/s)" and units["ctrl.Ar1s"] == "V"
    assert all(units[c] is not None for c in df.columns)  # every built-in signal declares its unit
    assert df.attrs["info"]["controller"] == "DCARC1" and df.attrs["info"]["kf"] == 69.0
    np.testing.assert_array_equal(df["e_meas"].to_numpy(), dcarc_run.y - dcarc_run.ref[:, 0])


def test_a_force_input_is_in_newtons_and_a_flexible_mode_shows_both_sides():
    sc = lm.load_scenario("padob-case1")
    df = sc.run("PADOB", duration=0.02).to_pandas()
    assert df.attrs["units"]["u"] == "N" and df.attrs["units"]["ctrl.tau_hat"] == "N"
    assert df.attrs["units"]["ctrl.phase"] == "1"
    for sensor, extra in (("motor", ("x_load", "v_load")), ("load", ("x_motor", "v_motor", "x_load", "v_load"))):
        plant = Plant(Motor(1.0), flexible=FlexibleMode(frequency=300.0, damping=0.05, sensor=sensor))
        res = lm.simulate(Stage(plant, Encoder(0.0)), lm.PIDFF(kp=2e4, kd=100.0), Sinusoid(0.001, 5.0), 0.01)
        df = res.to_pandas()
        assert [c for c in df.columns if c.endswith(("_motor", "_load"))] == list(extra), sensor
        for name in extra:
            assert df.attrs["units"][name] == ("m" if name[0] == "x" else "m/s"), name
        np.testing.assert_array_equal(df[f"x_{sensor}"].to_numpy() if sensor == "load" else res.state[:, 0],
                                      df["x"].to_numpy())  # x: the side the encoder reads


def test_the_documented_column_table_is_the_code_table():
    text = (ROOT / "docs" / "results.md").read_text(encoding="utf-8")
    section = text.split("## The columns of `Result.to_pandas()`")[1].split("\n## ")[0]
    rows = re.findall(r"^\| `([a-z_]+)` \| ([^|]+) \| ([^|]+) \|$", section, flags=re.M)
    assert {name: (unit.strip(), meaning.strip()) for name, unit, meaning in rows} == R.COLUMNS


def test_plot_returns_the_error_figure(dcarc_run):
    import matplotlib.pyplot as plt

    fig = dcarc_run.plot(signals=("M",))
    assert isinstance(fig, matplotlib.figure.Figure)
    assert [a.get_ylabel() for a in fig.axes] == ["tracking error [µm]", "input u [V]", "M [V/(m/s²)]"]
    _, axes = plt.subplots(3, 1)
    assert dcarc_run.plot(signals=("M",), ax=axes) is axes[0].figure
    with pytest.raises(ValueError, match="ax has 3 axes: accepted are 2"):
        dcarc_run.plot(ax=axes)
    plt.close("all")


def test_load_result_reads_a_saved_run_back(dcarc_run, tmp_path):
    path = dcarc_run.save(tmp_path / "run.npz")
    back = lm.load_result(path)
    assert back.info == dcarc_run.info and back.info.signal_units["M"] == "V/(m/s^2)"
    np.testing.assert_array_equal(back.e_meas, dcarc_run.e_meas)
    assert back.to_pandas().attrs["units"] == dcarc_run.to_pandas().attrs["units"]


@pytest.mark.parametrize("content, says", [
    (None, "no such file"),
    (b"not an archive", "is not an .npz archive"),
    ("other", "lacks the entries 't', 'ref', 'state', 'y', 'v_meas', 'u_cmd', 'u', 'meta'"),
])
def test_load_result_errors_name_the_file(tmp_path, content, says):
    path = tmp_path / "x.npz"
    if content == "other":
        np.savez(path, a=np.zeros(3))
    elif content is not None:
        path.write_bytes(content)
    with pytest.raises(ValueError) as exc:
        lm.load_result(path)
    msg = str(exc.value)
    assert msg.startswith(str(path)) and says in msg and "\n" not in msg
