"""simulate() and plan() against `sttrack simulate` / `sttrack plan`: the same tables to the last
bit, the same files, the same messages."""

import filecmp
import json

import pytest

import sttrack
from compare import assert_frame_equals_csv
from conftest import as_python, cli_error

FILES = ["target.csv", "actual.csv", "errors.csv", "summary.json", "control.csv", "run.json"]


@pytest.fixture(scope="module")
def cli_run(cli, tmp_path_factory):
    d = tmp_path_factory.mktemp("cli") / "run"
    cli("simulate", "--scenario", "highway100", "--controller", "paper", "--out", d, "--no-plots")
    return d


@pytest.fixture(scope="module")
def run():
    return sttrack.simulate("highway100")


def test_tables_equal_the_cli_files(run, cli_run):
    assert run.completed and run.status == "completed"
    assert_frame_equals_csv(run.target, cli_run / "target.csv")
    assert_frame_equals_csv(run.actual, cli_run / "actual.csv")
    assert_frame_equals_csv(run.errors, cli_run / "errors.csv")
    assert_frame_equals_csv(run.control, cli_run / "control.csv")
    assert run.summary == json.loads((cli_run / "summary.json").read_text())
    assert run.settings == json.loads((cli_run / "run.json").read_text())


def test_write_gives_the_cli_run_directory(run, cli_run, tmp_path):
    run.write(tmp_path / "py")
    for name in FILES:
        assert filecmp.cmp(tmp_path / "py" / name, cli_run / name, shallow=False), name


def test_overrides_and_another_controller(cli, tmp_path):
    sets = {"seed": 7, "dt": 0.02, "vehicle": "bmw320i"}
    run = sttrack.simulate("highway100", controller="stanley", set=sets)
    d = tmp_path / "cli"
    args = ["simulate", "--scenario", "highway100", "--controller", "stanley", "--no-plots", "--out", d]
    for k, v in [("seed", "7"), ("dt", "0.02"), ("vehicle", "bmw320i")]:
        args += ["--set", f"{k}={v}"]
    cli(*args)
    assert_frame_equals_csv(run.errors, d / "errors.csv")
    assert run.summary == json.loads((d / "summary.json").read_text())
    assert run.settings["simulation"]["seed"] == 7
    # the same overrides as a list of key=value texts
    again = sttrack.simulate("highway100", "stanley", ["seed=7", "dt=0.02", "vehicle=bmw320i"])
    assert again.summary == run.summary


def test_plan_equals_sttrack_plan(cli, tmp_path):
    df = sttrack.plan("mix2010", set={"profile.desired_speed": "15m/s", "sampling.spacing": 2.0})
    cli("plan", "--scenario", "mix2010", "--set", "profile.desired_speed=15m/s", "--set", "sampling.spacing=2.0", "--out", tmp_path / "t.csv")
    assert_frame_equals_csv(df, tmp_path / "t.csv")


@pytest.mark.parametrize(
    "kwargs,args",
    [
        (dict(scenario="no-such-scenario"), ["--scenario", "no-such-scenario"]),
        (dict(scenario="highway100", set={"lqr.rr": 1}), ["--scenario", "highway100", "--set", "lqr.rr=1"]),
        (dict(scenario="highway100", set={"dt": "fast"}), ["--scenario", "highway100", "--set", "dt=fast"]),
        (dict(scenario="highway100", controller="no-such-controller"), ["--scenario", "highway100", "--controller", "no-such-controller"]),
    ],
)
def test_errors_carry_the_cli_message(cli, tmp_path, kwargs, args):
    with pytest.raises(sttrack.ScenarioError) as e:
        sttrack.simulate(**kwargs)
    assert isinstance(e.value, sttrack.SttrackError)
    proc = cli("simulate", *args, "--no-plots", "--out", tmp_path / "x", check=False)
    assert str(e.value) == as_python(cli_error(proc), "simulate")
    assert "--" not in str(e.value) and "command line" not in str(e.value)
    assert not (tmp_path / "x").exists()


def test_plan_error_carries_the_cli_message(cli, tmp_path):
    with pytest.raises(sttrack.ScenarioError) as e:
        sttrack.plan("highway100", set=["profile.nope=1"])
    proc = cli("plan", "--scenario", "highway100", "--set", "profile.nope=1", "--out", tmp_path / "t.csv", check=False)
    assert str(e.value) == as_python(cli_error(proc), "plan")
    assert str(e.value).startswith("built-in scenario highway100: plan(set=...): `profile.nope`: unknown key"), str(e.value)
