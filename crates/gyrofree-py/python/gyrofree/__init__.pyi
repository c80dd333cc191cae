"""Type stubs of gyrofree (numpy in and out; SI units, readings in the array's unit)."""

from os import PathLike
from typing import Any, Sequence

import numpy as np
import numpy.typing as npt

_Path = str | PathLike[str]

class InputError(ValueError): ...

class Array:
    @staticmethod
    def from_json(path: _Path) -> Array: ...
    @staticmethod
    def from_dict(d: dict[str, Any]) -> Array: ...
    @staticmethod
    def from_json_text(text: str, name: str = ...) -> Array: ...
    def to_json(self, path: _Path) -> None: ...
    def to_json_text(self) -> str: ...
    @property
    def channels(self) -> list[str]: ...
    @property
    def reference_point(self) -> tuple[float, float, float]: ...
    @property
    def name(self) -> str: ...
    @property
    def acceleration_scale(self) -> float: ...
    @property
    def anatomical_from_body(self) -> list[list[float]]: ...
    def __len__(self) -> int: ...

class Kinematics:
    t: npt.NDArray[np.float64]
    omega: npt.NDArray[np.float64]
    alpha: npt.NDArray[np.float64]
    acc: npt.NDArray[np.float64]
    orientation: npt.NDArray[np.float64]
    quality: npt.NDArray[np.float64] | None
    omega_sd: npt.NDArray[np.float64] | None
    alpha_sd: npt.NDArray[np.float64] | None
    acc_sd: npt.NDArray[np.float64] | None
    diagnostics: dict[str, Any]
    def __len__(self) -> int: ...
    def to_pandas(self) -> Any: ...
    def to_csv(self, path: _Path) -> None: ...

def read_data(array: Array, path: _Path) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
def reconstruct(
    array: Array,
    t: npt.ArrayLike,
    m: npt.ArrayLike,
    method: str = ...,
    omega0: npt.ArrayLike | None = ...,
    cfc: int | None = ...,
    output_cfc: int | None = ...,
    padding: str = ...,
    quality: bool = ...,
    input_cfc: int | None = ...,
    uncertainty: bool = ...,
    exclude: str | Sequence[str] | None = ...,
) -> Kinematics: ...
def check(
    array: Array,
    t: npt.ArrayLike,
    m: npt.ArrayLike,
    input_cfc: int | None = ...,
    exclude: str | Sequence[str] | None = ...,
) -> dict[str, Any]: ...
def metrics(
    kin: Kinematics,
    bric: str = ...,
    bric_critical: Sequence[float] | None = ...,
    hic_interpolate: bool = ...,
    hic_windows: Sequence[int] = ...,
    damage_convention: str = ...,
    damage_window: tuple[float, float] | None = ...,
    array: Array | None = ...,
) -> dict[str, Any]: ...
def cfc_filter(x: npt.ArrayLike, fs: float, cfc: int, padding: str = ...) -> npt.NDArray[np.float64]: ...
def field(
    array: Array, t: npt.ArrayLike, m: npt.ArrayLike, points: npt.ArrayLike, gravity_removed: bool = ...
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
def simulate(
    scenario: dict[str, Any] | _Path, array: Array
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], Kinematics]: ...
def calibrate(
    array: Array,
    static: Sequence[_Path] = ...,
    dynamic: Sequence[_Path] = ...,
    exclude: str | Sequence[str] | None = ...,
) -> tuple[Array, dict[str, Any]]: ...
def export(
    kin_or_list: Kinematics | _Path | Sequence[Kinematics | _Path],
    path: _Path,
    to: str = ...,
    units: str = ...,
    axes: str | None = ...,
    array: Array | _Path | None = ...,
    rotation: str = ...,
    translation: bool = ...,
    part: int = ...,
    first_curve: int = ...,
    node: str = ...,
    fixed_axes: bool = ...,
) -> None: ...
def design(
    surface: _Path | npt.ArrayLike,
    triads: int | None = ...,
    single: int | None = ...,
    rate_sensor: bool = ...,
    motion: _Path | Sequence[_Path] | None = ...,
    noise: float = ...,
    rate: float | None = ...,
    unit: str = ...,
    start: Array | None = ...,
    min_spacing: float = ...,
    reference_point: Sequence[float] | None = ...,
    seed: int = ...,
) -> tuple[Array, dict[str, Any]]: ...
