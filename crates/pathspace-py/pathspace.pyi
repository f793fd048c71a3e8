"""Type stubs of the pathspace Python bindings (docs/python.md)."""

from os import PathLike
from typing import Any, Literal, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, PathLike[str]]
_Image = npt.NDArray[np.float32]

class Error(ValueError):
    """Bad input: a scene, edit document, expression or argument pathspace cannot use."""

class Scene:
    """A loaded scene (immutable; sessions and inspections share it)."""

    @property
    def path(self) -> str: ...
    @property
    def size(self) -> tuple[int, int]: ...
    @property
    def spp(self) -> int: ...
    @property
    def objects(self) -> list[str]: ...
    @property
    def files(self) -> list[str]: ...

def load(
    path: _Path,
    *,
    confine: bool = False,
    camera: Optional[str] = None,
    time: float = 0.0,
    **defaults: Any,
) -> Scene:
    """Load a Mitsuba 3 XML or glTF 2.0 scene; keywords set XML `$name` parameters (like `-D`);
    `camera` picks a glTF camera, `time` poses an animated glTF scene (seconds)."""

class EditDocument:
    """An edit document (`*.edits.json`, docs/edits.md) for one scene."""

    def __init__(self, scene: Scene, json: Union[str, Mapping[str, Any], None] = None) -> None: ...
    @staticmethod
    def load(scene: Scene, path: _Path) -> EditDocument: ...
    def save(self, path: _Path) -> None: ...
    def to_json(self) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...
    def update(self, json: Union[str, Mapping[str, Any]]) -> None: ...
    @property
    def edits(self) -> list[str]: ...
    @property
    def regions(self) -> list[str]: ...
    def is_enabled(self, edit: Union[int, str]) -> bool: ...
    def set_enabled(self, edit: Union[int, str], enabled: bool) -> None: ...
    def remove(self, edit: Union[int, str]) -> None: ...
    def __len__(self) -> int: ...

class Session:
    """A progressive render: `iterate()` until satisfied, then read `image()` and `layers()`."""

    def __init__(
        self,
        scene: Scene,
        *,
        integrator: Literal["pt", "lt", "sppm", "bdpt"] = "pt",
        edits: Union[EditDocument, _Path, None] = None,
        time: float = 0.0,
        layers: Optional[Mapping[str, str]] = None,
        width: Optional[int] = None,
        height: Optional[int] = None,
        seed: int = 0,
        max_depth: Optional[int] = None,
        photons: Optional[int] = None,
        radius: Optional[float] = None,
        nee: bool = False,
        records_mib: int = 256,
        proxy_shadows: Literal["owned", "random"] = "owned",
        threads: Optional[int] = None,
    ) -> None: ...
    def iterate(self, n: int = 1) -> int: ...
    def image(self) -> _Image: ...
    def layers(self) -> dict[str, _Image]: ...
    def set_time(self, time: float) -> None: ...
    def set_edits(self, edits: Union[EditDocument, _Path, None]) -> None: ...
    @property
    def iterations(self) -> int: ...
    @property
    def per_pixel(self) -> float: ...
    @property
    def samples(self) -> int: ...
    @property
    def seconds(self) -> float: ...
    @property
    def size(self) -> tuple[int, int]: ...
    @property
    def time(self) -> float: ...

class Entry:
    """One ranked path class (the fields of `pathspace inspect --json`'s entries)."""

    rank: int
    expression: str
    description: str
    flux: float
    flux_rgb: tuple[float, float, float]
    std_error: float
    share: float
    photons: int
    reliable: bool
    discrimination: Optional[float]
    discrimination_score: float
    centroid: tuple[float, float, float]

def inspect(
    scene: Scene,
    region: Optional[str] = None,
    *,
    objects: Optional[Sequence[str]] = None,
    side: Literal["light", "eye"] = "light",
    rank: Literal["contribution", "discrimination"] = "contribution",
    group: Literal["exact", "runs", "objects", "kinds"] = "exact",
    top: Optional[int] = None,
    iterations: int = 16,
    photons: Optional[int] = None,
    width: Optional[int] = None,
    height: Optional[int] = None,
    seed: int = 0,
    enlarge: float = 1.5,
    min_photons: int = 16,
    threads: Optional[int] = None,
) -> list[Entry]: ...
def read_exr(path: _Path, layer: Optional[str] = None) -> _Image: ...
def write_image(path: _Path, image: _Image, layers: Optional[Mapping[str, _Image]] = None) -> None: ...
