"""fluidray: direct ray tracing of particle fluid surfaces (anisotropic kernels), from numpy.

    import fluidray
    model = fluidray.preprocess(positions, h=0.025, velocities=v, attributes={"speed": s})
    image = model.render(width=960, height=540, mode="shadows", color_by="speed")
    image.rgba   # (540, 960, 4) uint8, a view of the C++ buffer
    image.depth  # (540, 960) float32, inf for misses

Arrays are read in place (no copy) when the library can take them as they are: float32 or
float64 (kinds int32 or int64) in native byte order, the components of one particle adjacent,
any positive row stride of at least one particle. docs/PYTHON.md has the rules and the rest.
"""
import re
from importlib import metadata as _metadata

import numpy as _np

# The numpy versions this package supports, as pyproject.toml's dependencies state them: checked
# here too, since an install with --no-deps (or a numpy upgraded later) bypasses pip's check.
NUMPY_SUPPORTED = ((1, 24), (3, 0))  # from, up to (not including)


def _numpy_version(text):
    """(major, minor) of a numpy version string such as '2.0.0rc1'."""
    return tuple(int(re.match(r"\d*", part).group() or 0) for part in text.split(".")[:2])


if not NUMPY_SUPPORTED[0] <= _numpy_version(_np.__version__) < NUMPY_SUPPORTED[1]:
    _range = ">={}.{},<{}.{}".format(*NUMPY_SUPPORTED[0], *NUMPY_SUPPORTED[1])
    raise ImportError(f"fluidray needs numpy {_range}, this is numpy {_np.__version__} "
                      f"(pip install 'numpy{_range}')")

from ._core import Camera, Error, Image, InSitu, Model, preprocess, read_particles  # noqa: E402

__all__ = ["Camera", "Error", "Image", "InSitu", "Model", "preprocess", "read_particles", "render"]
__version__ = _metadata.version("fluidray")  # fluidray's, pyproject.toml


def render(positions, *, h, velocities=None, kinds=None, attributes=None, iso=0.2, camera=None,
           width=1920, height=1080, mode="opaque", color_by=None, colormap="viridis",
           range=None, tolerance=0.0, reference=False, threads=0):
    """preprocess() then Model.render() in one call: what `fluidray-render` does with a file."""
    model = preprocess(positions, h=h, velocities=velocities, kinds=kinds,
                       attributes=attributes, iso=iso, threads=threads)
    return model.render(camera=camera, width=width, height=height, mode=mode,
                        color_by=color_by, colormap=colormap, range=range,
                        tolerance=tolerance, reference=reference, threads=threads)
