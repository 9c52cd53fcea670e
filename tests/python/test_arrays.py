# numpy in, numpy out: views without copies, float32/float64 and strided inputs, bad input.
import numpy as np
import pytest

import fluidray
from fluidray._core import _frame_views

SIZE = dict(width=96, height=54)


def address(a):
    return a.__array_interface__["data"][0]


def test_non_contiguous_inputs_are_read_in_place(frame):
    pos, vel, hs, speed = frame
    # One array of structs, as a solver holds its particles: every field a strided view.
    # (aligned like a C struct: a misaligned double is copied, see the next test)
    soa = np.zeros(len(pos), dtype=np.dtype([("p", "f8", 3), ("v", "f4", 3), ("h", "f8"),
                                             ("s", "f4"), ("kind", "i4")], align=True))
    soa["p"], soa["v"], soa["h"], soa["s"] = pos, vel, hs, speed
    views = _frame_views(soa["p"], h=soa["h"], velocities=soa["v"], kinds=soa["kind"],
                         attributes={"speed": soa["s"]})
    row = soa.dtype.itemsize
    for name, array, kind in (("positions", soa["p"], "float64"), ("h", soa["h"], "float64"),
                              ("velocities", soa["v"], "float32"), ("kinds", soa["kind"], "int32"),
                              ("attribute 'speed'", soa["s"], "float32")):
        assert views[name] == dict(data=address(array), stride=row, type=kind, copied=False), name
    # Every other particle of a plain array: a stride of two rows, still no copy.
    half = pos[::2]
    assert not half.flags.c_contiguous
    v = _frame_views(half, h=0.05)["positions"]
    assert v["data"] == address(half) and v["stride"] == 48 and not v["copied"]


def test_what_cannot_be_read_in_place_is_copied_once(frame):
    pos = frame[0]
    for layout in (np.asfortranarray(pos), pos[::-1], pos.astype(">f8"), pos.astype(np.float16),
                   np.broadcast_to(pos[0], pos.shape),
                   np.zeros(len(pos), dtype=[("pad", "i4"), ("p", "f8", 3)])["p"]):
        assert _frame_views(layout, h=0.05)["positions"]["copied"], layout.strides


def test_strided_and_float32_give_the_same_image(frame):
    pos, vel, hs, speed = frame
    pos32 = pos.astype(np.float32)
    h = float(np.float32(0.05))  # the same value in float32 and float64
    reference = fluidray.render(pos32.astype(np.float64), h=h, velocities=vel, **SIZE)
    soa = np.zeros(len(pos), dtype=[("junk", "f4"), ("p", "f4", 3), ("more", "f8")])
    soa["p"] = pos32
    # h as a number, a numpy scalar, a 0-d array and a float32 array.
    for layout, hs in ((pos32, h), (soa["p"], np.float32(h)), (np.asfortranarray(pos32),
                       np.array(h)), (pos32[::-1][::-1], np.full(len(pos), h, np.float32))):
        image = fluidray.render(layout, h=hs, velocities=vel, **SIZE)
        assert np.array_equal(image.rgba, reference.rgba)
        assert np.array_equal(image.depth, reference.depth)


def test_images_are_views_of_the_library_buffer(frame):
    pos = frame[0]
    image = fluidray.render(pos, h=0.05, **SIZE)
    for a, shape, dtype in ((image.rgba, (54, 96, 4), np.uint8), (image.depth, (54, 96), np.float32)):
        assert a.shape == shape and a.dtype == dtype
        assert not a.flags.owndata and a.base is not None  # the capsule holding the C++ image
    assert image.rgba is image.rgba  # one array, not a new copy per access
    rgba = image.rgba
    del image  # the array keeps the buffer alive
    assert rgba.sum() > 0 and rgba[..., 3].min() == 255


def test_model_rerenders_with_another_view(frame):
    pos, vel, hs, speed = frame
    model = fluidray.preprocess(pos, h=hs, velocities=vel, attributes={"speed": speed})
    assert model.attributes == ["speed"]
    assert model.stats["particles"] == len(pos)
    assert set(model.stats["preprocess_s"]) >= {"grid", "smoothing", "kernels", "total"}
    first = model.render(**SIZE)
    coloured = model.render(color_by="SPEED", mode="ao", **SIZE)
    again = model.render(**SIZE)
    assert first.stats["scene_s"] > 0 and again.stats["scene_s"] > 0  # attribute changed twice
    assert model.render(**SIZE).stats["scene_s"] == 0  # same attribute: the scene is reused
    assert np.array_equal(first.rgba, again.rgba)
    assert not np.array_equal(first.rgba, coloured.rgba)
    assert coloured.stats["color_by"] == "speed" and coloured.stats["mode"] == "ao"
    lo, hi = model.bounds
    camera = fluidray.Camera.auto(model, aspect=96 / 54)
    assert np.array_equal(model.render(camera=camera, **SIZE).rgba, first.rgba)
    assert np.array_equal(fluidray.Camera.auto((lo, hi), 96 / 54).eye, camera.eye)


@pytest.mark.parametrize("call, message", [
    (lambda p: fluidray.preprocess(p[:, :2], h=0.05), r"positions must have shape \(N, 3\), got \(\d+, 2\)"),
    (lambda p: fluidray.preprocess(p[0], h=0.05), r"positions must have shape \(N, 3\), got \(3,\)"),
    (lambda p: fluidray.preprocess(p.astype(str), h=0.05), "positions must hold real numbers"),
    (lambda p: fluidray.preprocess(p, h=np.full(len(p) - 1, 0.05)), r"h has \d+ rows, positions has \d+"),
    (lambda p: fluidray.preprocess(p, h=0.05, velocities=p[:10]), "velocities has 10 rows"),
    (lambda p: fluidray.preprocess(p[:0], h=0.05), "empty frame"),
    (lambda p: fluidray.preprocess(np.where(np.arange(len(p))[:, None] == 7, np.nan, p), h=0.05),
     r"array 'position' has a non-finite value at index 7"),
    (lambda p: fluidray.preprocess(p, h=0.0), r"constant h = 0 is not a positive finite number"),
    (lambda p: fluidray.preprocess(p, h=-np.ones(len(p))), r"array 'smoothing_length' has h = -1 at index 0"),
    (lambda p: fluidray.preprocess(p, h=0.05, kinds=np.full(len(p), 7)), "kind"),
    (lambda p: fluidray.preprocess(p, h=0.05, attributes={"s": np.full(len(p), np.inf)}), "'s'"),
    (lambda p: fluidray.render(p, h=0.05, mode="glossy", **SIZE),
     "mode must be opaque, shadows, ao or transparent, got 'glossy'"),
    (lambda p: fluidray.render(p, h=0.05, color_by="speed", **SIZE),
     "unknown color_by 'speed': the model has no attributes"),
    (lambda p: fluidray.render(p, h=0.05, width=0, height=10), "width and height must be 1 to 16384"),
    (lambda p: fluidray.render(p, h=0.05, range=(1, 0), **SIZE), "range"),
    (lambda p: fluidray.Camera((0, 0, 0), (0, 0, 0)), "eye and target must differ"),
])
def test_bad_input_raises_value_error(frame, call, message):
    with pytest.raises(ValueError, match=message):
        call(frame[0])
