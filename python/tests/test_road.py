"""load_road() and Road against `sttrack alignment stakeout` and closed-form checks."""

import numpy as np
import pytest

import sttrack
from compare import read_csv
from conftest import FIXTURES, cli_error

JD = FIXTURES / "cn_alignment_srbpy" / "M1K-0312.JD"


def _fixed(v: float, decimals: int) -> str:
    """The CLI's fixed-decimal rendering (round half away from zero of v·10^d)."""
    scaled = v * 10**decimals
    n = int(np.sign(scaled) * np.floor(abs(scaled) + 0.5))
    sign = "-" if n < 0 else ""
    m = abs(n)
    whole, frac = divmod(m, 10**decimals)
    return f"{sign}{whole}.{frac:0{decimals}d}" if decimals else f"{sign}{whole}"


def test_stakeout_equals_sttrack_alignment_stakeout(cli, tmp_path):
    road = sttrack.load_road(JD)
    df = road.stakeout(20.0)
    cli("alignment", "stakeout", JD, "--step", "20", "--out", tmp_path / "s.csv")
    header, rows = read_csv(tmp_path / "s.csv")
    assert list(df.columns) == header and len(df) == len(rows)
    for (name, d) in zip(header, [4, 6, 6, 10, 10]):
        j = header.index(name)
        got = [_fixed(v, d) for v in df[name]]
        assert got == [r[j] for r in rows], name
    assert df["station"].iloc[0] == road.start_station and df["station"].iloc[-1] == road.end_station
    assert road.end_station - road.start_station == pytest.approx(road.length, abs=1e-9)


def test_pose_at_and_project_are_inverse():
    road = sttrack.load_road(JD, from_station="1km", to_station=2500.0)
    assert road.start_station == 1000.0 and road.end_station == pytest.approx(2500.0)
    s = np.linspace(road.start_station + 1, road.end_station - 1, 2001)
    x, y, h, k = road.pose_at(s)
    assert x.shape == s.shape
    # a point 3 m to the left of the road projects back onto its station with offset +3 m
    st, off = road.project(x - 3.0 * np.sin(h), y + 3.0 * np.cos(h))
    np.testing.assert_allclose(off, 3.0, atol=1e-6)
    np.testing.assert_allclose(st, s, atol=1e-6)
    # scalars in, scalars out, equal to the vectorised values
    assert road.pose_at(float(s[7])) == (x[7], y[7], h[7], k[7])


def test_missing_file_and_bad_option_messages(cli, tmp_path):
    missing = tmp_path / "missing.jd"
    with pytest.raises(sttrack.SttrackError) as e:
        sttrack.load_road(missing)
    proc = cli("plan", "--road", missing, "--speed", "10", "--out", tmp_path / "t.csv", check=False)
    assert str(e.value) == cli_error(proc)
    with pytest.raises(sttrack.ScenarioError):
        sttrack.load_road(JD, no_such_option=1)
    with pytest.raises(sttrack.RoadError, match="--step must be positive"):
        sttrack.load_road(JD).stakeout(0.0)
