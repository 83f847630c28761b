"""Shared fixtures: the `sttrack` binary whose outputs the package is compared with, the repo's
fixture files, and runs of the binary into temporary directories."""

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
FIXTURES = REPO / "crates" / "sttrack_io" / "tests" / "fixtures"


def _binary() -> pathlib.Path:
    env = os.environ.get("STTRACK_BIN")
    if env:
        return pathlib.Path(env)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for profile in ("release", "debug"):
        p = target / profile / "sttrack"
        if p.exists():
            return p
    return target / "debug" / "sttrack"


@pytest.fixture(scope="session")
def cli():
    """Runs `sttrack ARGS...`; returns the CompletedProcess (check=False)."""
    exe = _binary()
    if not exe.exists():
        pytest.fail(
            f"the sttrack binary is missing at {exe}: build it with `cargo build -p sttrack_cli` "
            "(or set STTRACK_BIN)"
        )

    def run(*args, check=True):
        p = subprocess.run([str(exe), "--quiet", *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"sttrack {' '.join(map(str, args))} failed: {p.stderr}")
        return p

    return run


def cli_error(proc) -> str:
    """The one-line message of a failed `sttrack` run (after `error: `)."""
    assert proc.returncode != 0, proc.stdout
    line = proc.stderr.strip().splitlines()[-1]
    assert line.startswith("error: "), proc.stderr
    return line[len("error: "):]


def as_python(message: str, function: str) -> str:
    """A CLI message with the options named as the Python function's arguments, as the package
    words it: `--set `k=v`` as `FUNCTION(set=...): `k=v``, `--grid: ` as
    `FUNCTION(grid=...): `, `--shard: ` as `FUNCTION(shard=...): `."""
    for option in ("grid", "shard"):
        message = message.replace(f"--{option}: ", f"{function}({option}=...): ")
    return message.replace("--set `", f"{function}(set=...): `")
