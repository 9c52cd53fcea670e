# The GIL is released while the library works, and a thousand calls leak nothing.
import threading

import numpy as np

import fluidray
from conftest import make_frame


def count_during(work):
    """How often another Python thread ran its loop while work() ran in this one."""
    counter = [0]
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            counter[0] += 1

    thread = threading.Thread(target=spin)
    thread.start()
    try:
        start = counter[0]
        work()
        during = counter[0] - start
    finally:
        stop.set()
        thread.join(10)
    return during


def test_gil_is_released_while_preprocessing_and_rendering(frame):
    pos, vel, hs, speed = frame
    # Holding the GIL, the spinning thread would run only in the switch intervals (5 ms) around
    # the call; released, it runs the whole time: measured 0.46 million iterations during the
    # preprocessing (1 764 particles) and 1.5 million during the render.
    model = None

    def prep():
        nonlocal model
        model = fluidray.preprocess(pos, h=hs, velocities=vel, threads=1)

    assert count_during(prep) > 50000
    assert count_during(lambda: model.render(width=480, height=270, mode="shadows", threads=1)) > 50000


def rss_kb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4


def test_a_thousand_calls_do_not_leak():
    pos, vel, hs, speed = make_frame(n_side=6)
    def once():
        image = fluidray.render(pos, h=hs, velocities=vel, attributes={"speed": speed},
                                color_by="speed", width=32, height=18, threads=1)
        return int(image.rgba[9, 16, 0]) + int(np.isfinite(image.depth).sum())
    for _ in range(200):  # the allocator's arenas reach their steady size (+19 MB)
        once()
    before = rss_kb()
    for _ in range(1000):
        once()
    grown = rss_kb() - before
    # A model, scene and image of this frame are ~200 kB: a leak of one per call would be
    # ~200 MB. Measured after the warm-up: -4 to +4 MB per 200 calls, 0 over 1000 (arena
    # pages come and go); 13 ms a call, mostly the hash grid's set-up.
    assert grown < 8 * 1024, f"resident memory grew by {grown} kB over 1000 calls"
