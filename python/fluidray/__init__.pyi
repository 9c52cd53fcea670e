# Type hints of the fluidray package (the extension fluidray._core and fluidray.render).
from typing import Any, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Vec3 = Union[Sequence[float], npt.NDArray[np.floating]]
_Array = npt.ArrayLike
_Range = Optional[Tuple[float, float]]

__version__: str
# numpy versions supported: (from (major, minor), up to (not including)), as pyproject.toml says.
NUMPY_SUPPORTED: Tuple[Tuple[int, int], Tuple[int, int]]

class Error(RuntimeError):
    """A failure of the library other than bad input (which raises ValueError)."""

class Camera:
    """Pinhole camera: world units, vertical field of view in degrees, row 0 at the top."""
    eye: npt.NDArray[np.float64]
    target: npt.NDArray[np.float64]
    up: npt.NDArray[np.float64]
    fov: float
    def __init__(self, eye: _Vec3, target: _Vec3, up: _Vec3 = ..., fov: float = 45.0) -> None: ...
    @staticmethod
    def auto(model_or_bounds: Union["Model", Tuple[_Vec3, _Vec3]], aspect: float = 16 / 9,
             fov: float = 45.0) -> "Camera":
        """The CLI's --camera auto: frames the box from (0.8, 0.55, 1), y up, plus 5 %."""

class Image:
    """A rendered image; rgba and depth are views of the C++ buffers (no copy)."""
    rgba: npt.NDArray[np.uint8]      # (H, W, 4)
    depth: npt.NDArray[np.float32]   # (H, W), distance along the ray, inf for misses
    stats: dict[str, Any]            # the stats.json object of the frame
    width: int
    height: int
    def save(self, path: str) -> None: ...
    def save_depth(self, path: str) -> None: ...

class Model:
    """A preprocessed frame: the anisotropic-kernel surface model."""
    stats: dict[str, Any]            # particles, thick_particles, preprocess_s per stage, ...
    attributes: list[str]
    bounds: Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]
    h_avg: float
    def render(self, camera: Optional[Camera] = None, width: int = 1920, height: int = 1080,
               mode: str = "opaque", color_by: Optional[str] = None, colormap: str = "viridis",
               range: _Range = None, tolerance: float = 0.0, reference: bool = False,
               threads: int = 0) -> Image:
        """Ray traces the model with the GIL released; camera None = Camera.auto for this aspect."""

def preprocess(positions: _Array, *, h: Union[float, _Array], velocities: Optional[_Array] = None,
               kinds: Optional[_Array] = None, attributes: Optional[Mapping[str, _Array]] = None,
               iso: float = 0.2, threads: int = 0, seed: int = 1) -> Model:
    """Builds the surface model from (N, 3) positions and h (GIL released; arrays read in place)."""

def read_particles(path: str) -> dict[str, Any]:
    """A particle file (.vtk, .ply, .csv) as fluidray-render reads it: positions, velocities, h,
    kinds (None when absent) and attributes, numpy views of the reader's float64 arrays."""

def render(positions: _Array, *, h: Union[float, _Array], velocities: Optional[_Array] = None,
           kinds: Optional[_Array] = None, attributes: Optional[Mapping[str, _Array]] = None,
           iso: float = 0.2, camera: Optional[Camera] = None, width: int = 1920,
           height: int = 1080, mode: str = "opaque", color_by: Optional[str] = None,
           colormap: str = "viridis", range: _Range = None, tolerance: float = 0.0,
           reference: bool = False, threads: int = 0) -> Image:
    """preprocess() then Model.render() in one call."""

class InSitu:
    """The C ABI's in-situ context for a Python solver (docs/ABI.md semantics)."""
    def __init__(self, *, out_dir: Optional[str] = None, every: int = 1, width: int = 1920,
                 height: int = 1080, mode: str = "opaque", color_by: Optional[str] = None,
                 colormap: str = "viridis", range: _Range = None, camera: Optional[Camera] = None,
                 threads: int = 0, write_images: bool = True, write_stats: bool = True,
                 keep_image: bool = False, serve: Optional[str] = None,
                 asynchronous: bool = False, tolerance: float = 0.0, comm: int = -1) -> None: ...
    def execute(self, step: int, positions: _Array, *, h: Union[float, _Array],
                velocities: Optional[_Array] = None, kinds: Optional[_Array] = None,
                attributes: Optional[Mapping[str, _Array]] = None, time: float = 0.0,
                solver_step_s: float = -1.0) -> None: ...
    def wait(self) -> None: ...
    def render_again(self) -> None: ...
    @property
    def image(self) -> Optional[npt.NDArray[np.uint8]]: ...
    @property
    def info(self) -> dict[str, Any]: ...
    @property
    def endpoint(self) -> str: ...
    def next_command(self) -> Optional[dict[str, Any]]: ...
    def declare_parameter(self, name: str, min: float, max: float, value: float,
                          description: str = "") -> None: ...
    def set_camera(self, camera: Optional[Camera]) -> None: ...
    def set_mode(self, mode: str) -> None: ...
    def set_image_size(self, width: int, height: int) -> None: ...
    def set_color_map(self, color_by: Optional[str], colormap: str = "viridis",
                      range: _Range = None) -> None: ...
    def set_output(self, out_dir: Optional[str], write_images: bool = True,
                   write_stats: bool = True) -> None: ...
    def close(self) -> None: ...
    def __enter__(self) -> "InSitu": ...
    def __exit__(self, *args: Any) -> None: ...
