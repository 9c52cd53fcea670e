# The binding against the C++ CLI on the same frame: identical pixels and depths.
import json
import subprocess

import numpy as np
import pytest

import fluidray
from conftest import read_png, write_csv

CASES = {
    # name: (CLI options, binding keywords)
    "opaque_auto": ([], {}),
    "shadows_color_range_camera": (
        ["--mode", "shadows", "--color-by", "speed", "--colormap", "coolwarm", "--range", "0.1,1.2",
         "--eye", "1.2,0.9,1.5", "--target", "0.25,0.1,0.25", "--up", "0,1,0", "--fov", "40"],
        dict(mode="shadows", color_by="speed", colormap="coolwarm", range=(0.1, 1.2),
             camera=fluidray.Camera((1.2, 0.9, 1.5), (0.25, 0.1, 0.25), (0, 1, 0), 40.0))),
    "transparent_auto_range": (["--mode", "transparent", "--color-by", "speed"],
                               dict(mode="transparent", color_by="speed")),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_same_pixels_as_cli(tmp_path, frame, cli, name):
    pos, vel, hs, speed = frame
    csv = tmp_path / "frame.csv"
    write_csv(csv, pos, vel, hs, speed)
    options, keywords = CASES[name]
    subprocess.run([cli, str(csv), "--width", "160", "--height", "90", "--quiet",
                    "--out", str(tmp_path / "cli.png"), "--depth-out", str(tmp_path / "cli.exr"),
                    "--stats", str(tmp_path / "cli.json")] + options, check=True)
    image = fluidray.render(pos, h=hs, velocities=vel, attributes={"speed": speed}, width=160,
                            height=90, **keywords)
    # The library's reader gives back the very arrays the CLI renders.
    arrays = fluidray.read_particles(str(csv))
    assert np.array_equal(arrays["positions"], pos) and np.array_equal(arrays["h"], hs)
    assert np.array_equal(arrays["velocities"], vel) and arrays["kinds"] is None
    assert np.array_equal(arrays["attributes"]["speed"], speed)
    image.save(str(tmp_path / "py.png"))
    image.save_depth(str(tmp_path / "py.exr"))

    cli_rgba = read_png(tmp_path / "cli.png")
    assert cli_rgba.shape == image.rgba.shape
    differ = np.count_nonzero(np.any(cli_rgba != image.rgba, axis=2))
    assert differ == 0, f"{differ} of {160 * 90} pixels differ from the CLI's"
    assert (tmp_path / "cli.png").read_bytes() == (tmp_path / "py.png").read_bytes()
    # EXR headers carry the time of writing: compare the depths with the CLI's own tool.
    compare = subprocess.run([cli, "compare", str(tmp_path / "cli.exr"), str(tmp_path / "py.exr"),
                              "--h-avg", "0.05"], check=True, capture_output=True, text=True)
    error = json.loads(compare.stdout)
    assert error["max"] == 0.0 and error["mismatch_fraction"] == 0.0, error
    assert error["both_hit"] > 0
    assert np.isfinite(image.depth).any()  # the fluid is in the picture

    stats = json.loads((tmp_path / "cli.json").read_text())
    for key in ("particles", "thick_particles", "rays", "kernels_gathered", "samples", "mode",
                "color_by", "camera", "scaling_fit"):
        assert image.stats[key] == stats[key], key
