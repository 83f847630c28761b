"""Notebook-style example: load a recorded drive from the bundled fixtures, judge it, plot the
errors from the DataFrame with matplotlib.

The drive is the comma2k19 example segment (a Toyota RAV4 in California, 60 s): the u-blox GNSS
fixes (10 Hz) are judged against the fused pose (20 Hz) as the target, both read from
latitude/longitude into one ENU frame about the target's first row.

    python python/examples/notebook_drive.py [OUT.png]
"""

import pathlib
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import sttrack  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[2]
DRIVE = REPO / "crates" / "sttrack_io" / "tests" / "fixtures" / "comma2k19"

start = time.perf_counter()
# %% load the drive: the fused pose is the target, the GNSS fixes the actual trajectory
target = sttrack.read_trajectory(DRIVE / "global_pose.csv", positions="latlon")
actual = sttrack.read_trajectory(DRIVE / "gnss_ublox.csv", positions="latlon", origin=target.attrs["origin"])
print(f"target {len(target)} samples, actual {len(actual)} samples, origin {target.attrs['origin']}")

# %% judge: lead–lag (along the target), lateral (left positive), speed and heading errors
ev = sttrack.evaluate(target, actual, threshold=0.5)
s = ev.summary["summary"]
print(f"lead-lag max |dp| {s['lead_lag']['max_abs']:.3f} m, lateral rms {s['lateral']['rms']:.3f} m")
errors = ev.errors
print(errors[["t", "lead_lag", "lateral", "speed_error", "longitudinal_class"]].describe(include="all").T[["count", "mean", "top"]])

# %% plot from the DataFrame
fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
t = errors["t"] - errors["t"].iloc[0]
ax1.plot(t, errors["lead_lag"], label="lead–lag Δp")
ax1.axhspan(-0.5, 0.5, color="0.9", label="on time (±0.5 m)")
ax1.set_ylabel("m")
ax1.legend(loc="upper right")
ax2.plot(t, errors["lateral"], color="C1", label="lateral Δn")
ax2.set_ylabel("m")
ax2.set_xlabel("time since the first judged fix, s")
ax2.legend(loc="upper right")
fig.suptitle("comma2k19 u-blox GNSS against the fused pose")
out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path("drive_errors.png")
fig.savefig(out, dpi=100)
print(f"wrote {out} in {time.perf_counter() - start:.2f} s")
