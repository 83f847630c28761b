"""load_road() and Road against `sttrack alignment stakeout` and closed-form checks."""

import numpy as np
import pytest

import sttrack
from compare import read_csv
from conftest import FIXTURES, REPO, cli_error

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
    # the same message, naming the Python function where the CLI names its command line
    python_origin, python_rest = str(e.value).split(": ", 1)
    cli_origin, cli_rest = cli_error(proc).split(": ", 1)
    assert (python_origin, cli_origin) == ("sttrack.load_road", "command line")
    assert python_rest == cli_rest
    with pytest.raises(sttrack.ScenarioError):
        sttrack.load_road(JD, no_such_option=1)
    with pytest.raises(sttrack.RoadError, match="--step must be positive"):
        sttrack.load_road(JD).stakeout(0.0)


HIGHWAY_MERGE = REPO / "scenarios" / "merge" / "highway_merge_100" / "highway_merge.xodr"
TOWN06 = FIXTURES / "carla" / "Town06.xodr"


def test_pose_at_on_a_straight_is_the_hand_computed_pose():
    # road 0 of highway_merge.xodr: a line from (0, 0) heading east, 100 m; lane -1 is 3 m wide,
    # so its centre line runs 1.5 m to the right (y = -1.5)
    ref = sttrack.load_road(HIGHWAY_MERGE, road=0)
    assert (ref.start_station, ref.end_station) == (0.0, 100.0)
    assert ref.pose_at(37.5) == (37.5, 0.0, 0.0, 0.0)
    assert ref.pose_at(0.0) == (0.0, 0.0, 0.0, 0.0) and ref.pose_at(100.0) == (100.0, 0.0, 0.0, 0.0)
    lane = sttrack.load_road(HIGHWAY_MERGE, road="0", lane=-1)
    assert lane.pose_at(37.5) == (37.5, -1.5, 0.0, 0.0)
    x, y, h, k = lane.pose_at(np.array([10.0, 20.0]))
    assert x.tolist() == [10.0, 20.0] and y.tolist() == [-1.5, -1.5]


def test_pose_at_outside_the_road_or_nan_raises_naming_the_station():
    road = sttrack.load_road(HIGHWAY_MERGE, road=0)
    with pytest.raises(ValueError) as e:
        road.pose_at(100.5)
    assert str(e.value) == "station 100.5 m is outside the road's stations 0..100 m"
    with pytest.raises(ValueError) as e:
        road.pose_at(-1e-9)
    assert str(e.value) == "station -0.000000001 m is outside the road's stations 0..100 m"
    with pytest.raises(ValueError) as e:
        road.pose_at(float("nan"))
    assert str(e.value) == "station NaN is not a number; the road's stations are 0..100 m"
    with pytest.raises(ValueError) as e:
        road.pose_at([1.0, 50.0, 1e7])
    assert str(e.value) == "s[2]: station 10000000 m is outside the road's stations 0..100 m"
    # the M1K stretch of the issue: its end is a valid station, 1e7 m is not
    m1k = sttrack.load_road(JD)
    m1k.pose_at(m1k.end_station)
    with pytest.raises(ValueError, match=r"^station 10000000 m is outside the road's stations 0\.\."):
        m1k.pose_at(1e7)


def test_opendrive_ids_as_numbers_or_strings_and_routes_as_lists():
    by_text = sttrack.load_road(TOWN06, road="40", lane=-5)
    by_int = sttrack.load_road(TOWN06, road=40, lane=-5)
    # quotes are part of a Python string: the id `"40"` (with its quotes) is no road of the file
    with pytest.raises(sttrack.RoadError, match=r'no road with id "\\"40\\""'):
        sttrack.load_road(TOWN06, road='"40"', lane=-5)
    for r in (by_int,):
        assert (r.start_station, r.end_station) == (by_text.start_station, by_text.end_station)
        assert r.pose_at(100.0) == by_text.pose_at(100.0)
    # road 40 is 470.58000954686560 m long (its <road length=...>)
    assert by_text.length == pytest.approx(470.5800095468656, abs=1e-6)
    route = sttrack.load_road(TOWN06, route=["39", "1190", "40"], lane=-5)
    assert sttrack.load_road(TOWN06, route=[39, 1190, 40], lane=-5).length == route.length
    # roads 39, 1190 and 40: 50.49 + 55.65 + 470.58 m along the route
    assert route.length == pytest.approx(50.49 + 55.65 + 470.5800095468656, abs=0.05)


def test_bad_options_name_the_python_argument():
    with pytest.raises(sttrack.ScenarioError) as e:
        sttrack.load_road(HIGHWAY_MERGE, lane="left")
    assert str(e.value).startswith("load_road(lane='left'): "), str(e.value)
    with pytest.raises(sttrack.ScenarioError) as e:
        sttrack.load_road(HIGHWAY_MERGE, road=4.5)
    assert str(e.value).startswith("load_road(road=4.5): invalid type: floating point `4.5`, expected an id"), str(
        e.value
    )
    with pytest.raises(sttrack.ScenarioError) as e:
        sttrack.load_road(HIGHWAY_MERGE, no_such_option=1)
    assert str(e.value).startswith("load_road(no_such_option=1): unknown field `no_such_option`"), str(e.value)
    with pytest.raises(TypeError, match=r"^load_road\(road=\.\.\.\): expected a number, a string or a list, got dict$"):
        sttrack.load_road(HIGHWAY_MERGE, road={"a": 1})
    for message in (str(e.value),):
        assert "command line" not in message and "--" not in message
