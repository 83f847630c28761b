"""evaluate() against `sttrack evaluate`, and its speed on numpy arrays."""

import json

import numpy as np
import pytest

import sttrack
from compare import assert_frame_equals_csv
from conftest import FIXTURES, cli_error



def cli_summary_of_arrays(path):
    """The CLI's summary.json less what only reading files gives: the heading unit it took
    from each CSV's heading column (sttrack.evaluate is handed arrays, already in radians)."""
    summary = json.loads(path.read_text())
    for key in ("target_heading", "actual_heading"):
        summary.pop(key, None)
    return summary

def test_simulated_drive_equals_sttrack_evaluate(cli, tmp_path):
    run = sttrack.simulate("highway100", set={"seed": 3})
    run.write(tmp_path / "run")
    t, a = tmp_path / "run" / "target.csv", tmp_path / "run" / "actual.csv"
    cli("evaluate", "--target", t, "--actual", a, "--out", tmp_path / "ev", "--no-plots")
    ev = sttrack.evaluate(run.target, run.actual, target_name=str(t), actual_name=str(a))
    assert_frame_equals_csv(ev.errors, tmp_path / "ev" / "errors.csv")
    assert ev.summary == cli_summary_of_arrays(tmp_path / "ev" / "summary.json")
    # dicts of numpy arrays work the same as DataFrames
    as_dicts = sttrack.evaluate(
        {c: run.target[c].to_numpy() for c in run.target},
        {c: run.actual[c].to_numpy() for c in ["t", "x", "y", "v", "heading"]},
    )
    assert as_dicts.summary["summary"] == ev.summary["summary"]


def test_recorded_drive_equals_sttrack_evaluate(cli, tmp_path):
    """comma2k19: u-blox GNSS fixes against the fused pose, both latitude/longitude, read into
    the target's ENU frame (as the CLI does by default)."""
    tp, ap = FIXTURES / "comma2k19" / "global_pose.csv", FIXTURES / "comma2k19" / "gnss_ublox.csv"
    target = sttrack.read_trajectory(tp, positions="latlon")
    actual = sttrack.read_trajectory(ap, positions="latlon", origin=target.attrs["origin"])
    ev = sttrack.evaluate(target, actual, threshold="50cm", target_name=str(tp), actual_name=str(ap))
    cli("evaluate", "--target", tp, "--actual", ap, "--threshold", "0.5", "--out", tmp_path / "ev", "--no-plots")
    assert_frame_equals_csv(ev.errors, tmp_path / "ev" / "errors.csv")
    assert ev.summary == cli_summary_of_arrays(tmp_path / "ev" / "summary.json")


def test_threshold_error_carries_the_cli_message(cli, tmp_path):
    tp = FIXTURES / "comma2k19" / "global_pose.csv"
    df = sttrack.read_trajectory(tp)
    with pytest.raises(sttrack.EvaluationError) as e:
        sttrack.evaluate(df, df, threshold=-1.0)
    proc = cli("evaluate", "--target", tp, "--actual", tp, "--threshold=-1", "--out", tmp_path / "x", check=False)
    assert str(e.value) == cli_error(proc)


def test_no_overlap_and_bad_columns():
    t = {"t": np.arange(10.0), "x": np.arange(10.0), "y": np.zeros(10)}
    late = {"t": np.arange(10.0) + 100.0, "x": np.arange(10.0), "y": np.zeros(10)}
    with pytest.raises(sttrack.EvaluationError, match="no time overlap"):
        sttrack.evaluate(t, late)
    with pytest.raises(sttrack.EvaluationError, match="no `y` column"):
        sttrack.evaluate(t, {"t": t["t"], "x": t["x"]})
    with pytest.raises(sttrack.EvaluationError, match="give both `v` and `heading`"):
        sttrack.evaluate(t, dict(t, v=np.ones(10)))


def test_million_samples():
    """A straight drive at 20 m/s, the actual 0.25 m left of the target and 0.4 m ahead: every
    sample's errors are known in closed form (lateral +0.25 m, lead–lag +0.4 m)."""
    n = 1_000_000
    t = np.arange(n) * 0.01
    x = 20.0 * t
    target = {"t": t, "x": x, "y": np.zeros(n), "v": np.full(n, 20.0), "heading": np.zeros(n)}
    actual = dict(target, x=x + 0.4, y=np.full(n, 0.25))
    ev = sttrack.evaluate(target, actual)
    errors = ev.errors
    inner = errors.iloc[100:-100]
    assert len(errors) > n - 100
    np.testing.assert_allclose(inner["lateral"], 0.25, atol=1e-9)
    np.testing.assert_allclose(inner["lead_lag"], 0.4, atol=1e-9)
    assert (inner["longitudinal_class"] == "on_time").all()
