# fluidray.InSitu: the C ABI's context for a Python solver (every N steps, out_dir, the server).
import json

import numpy as np
import pytest

import fluidray


def test_every_n_steps_writes_frames_and_stats(tmp_path, frame):
    pos, vel, hs, speed = frame
    with fluidray.InSitu(out_dir=str(tmp_path), every=2, width=64, height=36, mode="shadows",
                         color_by="speed", keep_image=True) as viz:
        for step in range(5):
            moved = pos + step * 0.001 * vel  # the solver's new arrays each step
            viz.execute(step, moved, h=hs, velocities=vel, attributes={"speed": speed},
                        time=step * 0.01, solver_step_s=0.5)
        info = viz.info
        image = viz.image
    assert sorted(p.name for p in tmp_path.glob("*.png")) == [
        "frame_000000.png", "frame_000002.png", "frame_000004.png"]
    lines = [json.loads(l) for l in (tmp_path / "stats.jsonl").read_text().splitlines()]
    assert [l["step"] for l in lines] == [0, 2, 4]
    assert all(l["solver_step_s"] == 0.5 and l["color_by"] == "speed" and l["mode"] == "shadows"
               and l["particles"] == len(pos) for l in lines)
    assert info["execute_calls"] == 5 and info["frames_rendered"] == 3 and info["last_step"] == 4
    assert image.shape == (36, 64, 4) and image.dtype == np.uint8


def test_the_frame_server_is_served_on_loopback(frame):
    pos, vel, hs, speed = frame
    with fluidray.InSitu(serve="tcp://127.0.0.1:*", width=32, height=18) as viz:
        assert viz.endpoint.startswith("tcp://127.0.0.1:")
        viz.declare_parameter("gravity", -20.0, 0.0, -9.81, "g")
        viz.execute(0, pos, h=hs)  # nobody watches, nothing is written: not rendered
        assert viz.next_command() is None
        assert viz.info["frames_rendered"] == 0


def test_errors_are_python_exceptions_with_the_library_message(frame, tmp_path):
    pos = frame[0].copy()
    with pytest.raises(ValueError, match="mode must be opaque, shadows, ao or transparent"):
        fluidray.InSitu(mode="glossy")
    with pytest.raises(ValueError, match="every"):
        fluidray.InSitu(every=0)
    with fluidray.InSitu(out_dir=str(tmp_path), width=32, height=18) as viz:
        pos[3, 2] = np.nan
        with pytest.raises(ValueError, match=r"fluidray_execute: .*position.* index 3"):
            viz.execute(0, pos, h=0.05)
        with pytest.raises(ValueError, match="positions must have shape"):
            viz.execute(1, pos[:, :2], h=0.05)
        pos[3, 2] = 0.0
        viz.execute(2, pos, h=0.05)  # the solver goes on after a failed frame
        assert viz.info["frames_failed"] == 1 and viz.info["last_step"] == 2
    with pytest.raises(ValueError, match="closed"):
        viz.execute(3, pos, h=0.05)


def test_in_situ_frames_are_the_offline_images(frame):
    # The C ABI's engine and Model.render give the same pixels for the same arrays and view,
    # with an explicit camera and with the automatic one; a strided float32 array of structs
    # gives the same frame as packed arrays of the same values.
    pos, vel, hs, speed = frame
    pos32 = pos.astype(np.float32)
    soa = np.zeros(len(pos), dtype=np.dtype([("p", "f4", 3), ("v", "f8", 3), ("s", "f8")],
                                            align=True))
    soa["p"], soa["v"], soa["s"] = pos32, vel, speed
    camera = fluidray.Camera((1.2, 0.9, 1.5), (0.25, 0.1, 0.25))
    for view in (dict(camera=camera, color_by="speed", mode="shadows"), dict()):
        offline = fluidray.render(pos32, h=hs, velocities=vel, attributes={"speed": speed},
                                  width=96, height=54, **view)
        for p, v, s in ((pos32, vel, speed), (soa["p"], soa["v"], soa["s"])):
            with fluidray.InSitu(width=96, height=54, keep_image=True, **view) as viz:
                viz.execute(0, p, h=hs, velocities=v, attributes={"speed": s})
                assert np.array_equal(viz.image, offline.rgba), view
