"""sweep() against `sttrack sweep`'s results.csv, in process and as Ray tasks on a local
cluster."""

import pandas as pd
import pytest

import sttrack
from compare import assert_frame_equals_csv
from conftest import as_python, cli_error

GRID = "controller=paper,stanley; seed=1..3"


@pytest.fixture(scope="module")
def cli_results(cli, tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep") / "all"
    cli("sweep", "--scenario", "highway100", "--grid", GRID, "--set", "dt=0.02", "--out", d)
    return d / "results.csv"


@pytest.fixture(scope="module")
def in_process():
    return sttrack.sweep("highway100", GRID, set={"dt": 0.02})


def test_rows_equal_results_csv(in_process, cli_results):
    assert len(in_process) == 6
    assert_frame_equals_csv(in_process, cli_results)
    assert (in_process["status"] == "ok").all()


def test_shard_equals_the_cli_shard(cli, tmp_path):
    df = sttrack.sweep("highway100", GRID, shard="1/2", set=["dt=0.02"], threads=1)
    cli("sweep", "--scenario", "highway100", "--grid", GRID, "--set", "dt=0.02", "--shard", "1/2", "--out", tmp_path)
    assert list(df["case"]) == [1, 3, 5]
    assert_frame_equals_csv(df, tmp_path / "results.csv")


def test_synthetic_offsets(cli, tmp_path):
    grid = "lead_m=0,0.5,1; noise_m=0,0.1; speed_mps=5,10"
    df = sttrack.sweep("synthetic-offsets", grid)
    cli("sweep", "--scenario", "synthetic-offsets", "--grid", grid, "--out", tmp_path)
    assert_frame_equals_csv(df, tmp_path / "results.csv")


def test_ray_on_a_local_cluster(in_process, cli_results):
    import ray  # a missing Ray fails here: pip install -r scripts/requirements-test.txt
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        df = sttrack.sweep("highway100", GRID, executor="ray", set={"dt": 0.02}, chunks=3)
    finally:
        ray.shutdown()
    pd.testing.assert_frame_equal(df, in_process)
    assert_frame_equals_csv(df, cli_results)


@pytest.mark.parametrize(
    "grid,shard",
    [("controller=paper,nope", None), ("seed=1..3; seed=4", None), ("seed=1..3", "3/2")],
)
def test_errors_carry_the_cli_message(cli, tmp_path, grid, shard):
    with pytest.raises(sttrack.SweepError) as e:
        sttrack.sweep("highway100", grid, shard=shard)
    args = ["sweep", "--scenario", "highway100", "--grid", grid, "--out", tmp_path / "x"]
    if shard:
        args += ["--shard", shard]
    assert str(e.value) == as_python(cli_error(cli(*args, check=False)), "sweep")
    assert "--" not in str(e.value), str(e.value)


def test_unknown_executor():
    with pytest.raises(ValueError, match="executor"):
        sttrack.sweep("synthetic-offsets", "lead_m=0", executor="dask")
