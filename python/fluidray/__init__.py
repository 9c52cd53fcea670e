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
from ._core import Camera, Error, Image, InSitu, Model, preprocess, read_particles

__all__ = ["Camera", "Error", "Image", "InSitu", "Model", "preprocess", "read_particles", "render"]
__version__ = "0.5.0"


def render(positions, *, h, velocities=None, kinds=None, attributes=None, iso=0.2, camera=None,
           width=1920, height=1080, mode="opaque", color_by=None, colormap="viridis",
           range=None, tolerance=0.0, reference=False, threads=0):
    """preprocess() then Model.render() in one call: what `fluidray-render` does with a file."""
    model = preprocess(positions, h=h, velocities=velocities, kinds=kinds,
                       attributes=attributes, iso=iso, threads=threads)
    return model.render(camera=camera, width=width, height=height, mode=mode,
                        color_by=color_by, colormap=colormap, range=range,
                        tolerance=tolerance, reference=reference, threads=threads)
