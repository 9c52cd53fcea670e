# The binding under the numpy it runs with: numpy 1.x in .venv (python.*), numpy 2.x in the
# numpy 2 environment (python.numpy2, FLUIDRAY_EXPECT_NUMPY=2). An extension built with
# pybind11 < 2.12 read numpy 2's dtypes with numpy 1's struct layout: the first render of the
# call below segfaulted. pybind11 >= 2.12 (python/pyproject.toml) reads both.
import os
import subprocess
import tomllib
from pathlib import Path

import numpy as np

import fluidray
from fluidray._core import _frame_views
from conftest import read_png, write_csv

SIZE = dict(width=160, height=90)
CAMERA = dict(eye=(1.2, 0.9, 1.5), target=(0.25, 0.1, 0.25), up=(0, 1, 0), fov=40.0)


def interleaved(frame):
    """One (N, 6) float32 array, x y z vx vy vz per particle, as a solver may hold it."""
    pos, vel = frame[0], frame[1]
    a = np.empty((len(pos), 6), np.float32)
    a[:, :3], a[:, 3:] = pos, vel
    return a


def test_runs_under_the_expected_numpy():
    expected = os.environ.get("FLUIDRAY_EXPECT_NUMPY")
    if expected:  # set by the python.numpy2 test: a numpy 1 here would test nothing new
        assert np.__version__.split(".")[0] == expected, np.__version__


def test_strided_halves_are_read_in_place(frame):
    a = interleaved(frame)
    views = _frame_views(a[:, :3], h=0.05, velocities=a[:, 3:])
    for name, half in (("positions", a[:, :3]), ("velocities", a[:, 3:])):
        assert not half.flags.c_contiguous
        assert views[name] == dict(data=half.__array_interface__["data"][0], stride=24,
                                   type="float32", copied=False), name


def test_strided_halves_with_a_camera_give_the_cli_image(tmp_path, frame, cli):
    a = interleaved(frame)
    hs = np.full(len(a), 0.05, np.float32)
    image = fluidray.render(a[:, :3], h=hs, velocities=a[:, 3:],
                            camera=fluidray.Camera(**CAMERA), mode="shadows", **SIZE)
    assert image.rgba.shape == (90, 160, 4) and image.rgba.dtype == np.uint8
    assert np.isfinite(image.depth).any()  # the fluid is in the picture
    # The CLI reads the same float32 values as doubles (a float32 widens exactly).
    pos, vel = a[:, :3].astype(np.float64), a[:, 3:].astype(np.float64)
    write_csv(tmp_path / "frame.csv", pos, vel, hs.astype(np.float64), np.linalg.norm(vel, axis=1))
    eye, target, up = (",".join(repr(float(c)) for c in CAMERA[k]) for k in ("eye", "target", "up"))
    subprocess.run([cli, str(tmp_path / "frame.csv"), "--width", "160", "--height", "90",
                    "--quiet", "--mode", "shadows", "--eye", eye, "--target", target, "--up", up,
                    "--fov", "40", "--out", str(tmp_path / "cli.png")], check=True)
    cli_rgba = read_png(tmp_path / "cli.png")
    differ = np.count_nonzero(np.any(cli_rgba != image.rgba, axis=2))
    assert differ == 0, f"{differ} of {160 * 90} pixels differ from the CLI's"


def test_the_import_check_and_the_metadata_state_one_range():
    # pip enforces pyproject.toml's range; fluidray/__init__.py the same one at import
    # (an install with --no-deps bypasses pip).
    project = tomllib.loads((Path(__file__).parents[2] / "python" / "pyproject.toml").read_text())
    (lo, hi) = fluidray.NUMPY_SUPPORTED
    assert project["project"]["dependencies"] == [f"numpy>={lo[0]}.{lo[1]},<{hi[0]}"]
    assert hi[1] == 0
    assert lo <= fluidray._numpy_version(np.__version__) < hi
    assert fluidray._numpy_version("2.0.0rc1") == (2, 0)
    assert not fluidray._numpy_version("1.23.5") >= lo and fluidray._numpy_version("3.0.0") >= hi
