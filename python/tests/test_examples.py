"""The examples under python/examples run and produce what they say."""

import pathlib
import subprocess
import sys

import pandas as pd

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


def _run(*args):
    p = subprocess.run([sys.executable, *map(str, args)], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_notebook_example_writes_the_png(tmp_path):
    out = tmp_path / "errors.png"
    text = _run(EXAMPLES / "notebook_drive.py", out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "target 1200 samples, actual 579 samples" in text


def test_ray_example_sweeps_on_a_local_cluster(tmp_path):
    out = tmp_path / "results.csv"
    text = _run(EXAMPLES / "ray_sweep.py", "--num-cpus", "2", out)
    df = pd.read_csv(out)
    assert len(df) == 24 and set(df.controller) == {"paper", "stanley", "pure-pursuit"}
    assert "24 cases" in text
