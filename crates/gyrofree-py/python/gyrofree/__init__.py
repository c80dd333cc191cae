"""gyrofree: rigid-body motion from accelerometer arrays alone, with numpy in and out.

Four or more triaxial accelerometers fixed to a body give its acceleration field; from it come
the angular acceleration, the angular velocity, the orientation and the specific force anywhere
on the body, without a gyroscope (or with one: an array file's ``rate_sensors``). Every function
runs the command line's code path: the numbers are those of ``gyrofree reconstruct`` /
``gyrofree metrics`` bit for bit.

Units are SI (s, m, rad/s, rad/s², m/s²) except the readings ``m``, which are in the array's
units (those of its data files): the accelerometer channels in its acceleration unit (m/s² by
default, or g), then its angular-rate channels, if any, in its ``rate_unit`` (rad/s or deg/s),
in the array file's order. Frames: body frame of the
array file; BrIC and DAMAGE in the SAE J211 head frame given by ``anatomical_from_body``.

    >>> import gyrofree as gf
    >>> array = gf.Array.from_json("fixtures/arrays/mouthguard-tetra.json")   # doctest: +SKIP
    >>> t, m = gf.read_data(array, "data.csv")                                # doctest: +SKIP
    >>> kin = gf.reconstruct(array, t, m)                                     # doctest: +SKIP
    >>> gf.metrics(kin)["hic15"]                                              # doctest: +SKIP

Errors are :class:`InputError` (a ``ValueError``) with the command line's one-line messages.
"""

from __future__ import annotations

import json as _json
import os as _os

import numpy as _np

from . import _gyrofree
from ._gyrofree import Array, InputError

__all__ = [
    "Array",
    "InputError",
    "Kinematics",
    "read_data",
    "reconstruct",
    "metrics",
    "cfc_filter",
    "field",
    "simulate",
    "calibrate",
    "check",
    "export",
    "design",
]

__version__ = "0.1.0"


def _vector(x, name: str, ndim: int, width: int | None = None) -> _np.ndarray:
    """``x`` as C-contiguous float64 of ``ndim`` dimensions (a copy only when needed)."""
    try:
        a = _np.ascontiguousarray(x, dtype=_np.float64)
    except (TypeError, ValueError) as e:
        raise InputError(f"{name}: not an array of numbers ({e})") from None
    if a.ndim != ndim:
        raise InputError(f"{name} has {a.ndim} dimension(s), expected {ndim}")
    if width is not None and a.shape[1] != width:
        raise InputError(f"{name} has shape {a.shape}, expected (N, {width})")
    return a


class Kinematics:
    """The reconstructed motion (the kinematics file of FORMATS.md), numpy arrays:

    - ``t`` (N,) s; ``omega`` (N, 3) rad/s and ``alpha`` (N, 3) rad/s², body frame;
    - ``orientation`` (N, 4) unit quaternion w, x, y, z (body → space), identity at t[0];
    - ``acc`` (N, 3) specific force at the reference point, body frame, m/s²;
    - ``quality`` (N,) rigid-consistency figure over its limit (above 1 where the record does
      not fit a rigid motion beyond its noise), or None;
    - ``omega_sd``, ``alpha_sd``, ``acc_sd`` (N, 3): one standard deviation of each value, from
      the record's own noise and the uncertainty of every fitted constant
      (``reconstruct(..., uncertainty=True)``), or None;
    - ``diagnostics``: dict with the method, the fused method's ``sign_margin`` and
      ``sign_evidence`` (``"alpha"``, ``"gravity"``, ``"omega0"`` or ``"undetermined"``; None for
      the other methods), ``gravity_margin``, the rigid-consistency figures (``rigid``,
      ``figure``, ``figure_limit``, ``parity_dim``, ``worst_time``, ``worst_index``,
      ``worst_span`` (first and last time of the window that departs most), ``channel_noise``
      m/s², ``sym_noise`` 1/s²,
      ``samples_examined``, ``input_filter``: the class in Hz of the low-pass filter the
      channels' noise shows or ``input_cfc`` declares, None for white noise), the array's condition number and noise gains, and the warnings the
      command line would print.
    """

    def __init__(self, d: dict):
        self.t = d["t"]
        self.omega = d["omega"]
        self.alpha = d["alpha"]
        self.acc = d["acc"]
        self.orientation = d["orientation"]
        self.quality = d.get("quality")
        self.omega_sd = d.get("omega_sd")
        self.alpha_sd = d.get("alpha_sd")
        self.acc_sd = d.get("acc_sd")
        # The estimate's error distribution, for the measures' figures (gf.metrics).
        self._posterior = d.get("_posterior")
        self.diagnostics = d.get("diagnostics", {})

    def __len__(self) -> int:
        return len(self.t)

    def __repr__(self) -> str:
        return f"gyrofree.Kinematics({len(self)} samples)"

    def to_pandas(self):
        """A pandas DataFrame with the kinematics CSV's columns (needs pandas)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Kinematics.to_pandas needs pandas (pip install pandas)") from e
        cols = {"t": self.t}
        for name, arr, axes in (
            ("omega", self.omega, "xyz"),
            ("alpha", self.alpha, "xyz"),
            ("q", self.orientation, "wxyz"),
            ("acc", self.acc, "xyz"),
        ):
            for i, a in enumerate(axes):
                cols[f"{name}_{a}"] = arr[:, i]
        cols["acc_mag"] = _np.linalg.norm(self.acc, axis=1)
        if self.quality is not None:
            cols["quality"] = self.quality
        if self.omega_sd is not None:
            for name, arr in (("omega", self.omega_sd), ("alpha", self.alpha_sd), ("acc", self.acc_sd)):
                for i, a in enumerate("xyz"):
                    cols[f"{name}_{a}_sd"] = arr[:, i]
        return pd.DataFrame(cols)

    def to_csv(self, path) -> None:
        """Writes the kinematics CSV as ``gyrofree reconstruct`` does (atomic, full precision;
        with the ``_sd`` columns when the kinematics has them)."""
        sd = None
        if self.omega_sd is not None:
            sd = (
                _vector(self.omega_sd, "omega_sd", 2, 3),
                _vector(self.alpha_sd, "alpha_sd", 2, 3),
                _vector(self.acc_sd, "acc_sd", 2, 3),
            )
        _gyrofree._write_kinematics(
            _os.fspath(path), self.t, self.omega, self.alpha, self.acc, self.orientation, sd
        )


def read_data(array: Array, path) -> tuple[_np.ndarray, _np.ndarray]:
    """Reads a data file (CSV or ISO-MME) for ``array``: ``t`` (N,) in s and ``m`` (N, K), the
    channels in the order of ``array.channels`` — the accelerometer channels in the array's
    acceleration unit (m/s² unless the array file says g), then its angular-rate channels in its
    ``rate_unit``, as the file holds them (an array's ``gain`` and ``offset`` are applied by
    ``reconstruct``, ``check`` and ``field``, not here). Raises InputError naming the file, line
    and column."""
    return _gyrofree.read_data(array, _os.fspath(path))


def reconstruct(
    array: Array,
    t,
    m,
    method: str = "fused",
    omega0=None,
    cfc: int | None = None,
    output_cfc: int | None = None,
    padding: str = "odd",
    quality: bool = True,
    input_cfc: int | None = None,
    uncertainty: bool = False,
    exclude=None,
) -> Kinematics:
    """Reconstructs the motion from readings ``m`` (N, K) at times ``t`` (N,) in s.

    ``m`` holds the readings as the sensors gave them, in the array's units (the accelerometer
    channels, then the angular-rate channels after them, as ``array.channels`` lists them), as
    ``gf.read_data`` and ``gf.simulate`` give them: an array file's per-axis ``gain`` and
    ``offset`` are applied here (the reading used is ``(raw − offset) / gain``), once, as for a
    data file.

    - ``method``: ``"fused"`` (default; needs no ω(0)), ``"integrate"`` (∫α from ``omega0``,
      default rest) or ``"sqrt"`` (square root of sym P, sign from ``omega0``; refused for
      arrays such as the 3-2-2-2 package that observe only part of sym P);
    - ``omega0``: body-frame ω at t[0], rad/s (3 numbers); for ``"fused"`` it picks the sign of ω
      only when the record fixes none (a steady spin about the vertical);
    - ``cfc`` / ``output_cfc``: SAE J211 class (60, 180, 600, 1000) to filter the readings before
      / ω, α and the specific force after, zero phase with ``padding`` (``"odd"``, ``"mirror"``,
      ``"none"``);
    - ``quality``: compute the per-sample quality column;
    - ``input_cfc``: SAE J211 class the readings were already filtered with before they reached
      gyrofree: it is undone before the reconstruction and ω, α and the specific force are
      filtered with it after (no false "not a rigid motion" warnings, little accuracy lost);
    - ``uncertainty``: also give ``kin.omega_sd``, ``kin.alpha_sd``, ``kin.acc_sd`` (N, 3), one
      standard deviation per value, and keep the estimate's error distribution so that
      ``gf.metrics(kin)`` adds ``<key>_sd`` for each measure;
    - ``exclude``: names of sensors, or of single channels such as ``"s1_y"``, to leave out
      (``m`` keeps every channel of ``array``; refused when the rest no longer determines the
      motion).

    Any array layout numpy can give is accepted (C or Fortran order, float32 or float64,
    non-contiguous); a copy is made only when needed. The GIL is released while the record is
    processed, so threads run records in parallel. Raises InputError (a ValueError)."""
    t = _vector(t, "t", 1)
    m = _vector(m, "m", 2)
    if omega0 is not None:
        omega0 = [float(x) for x in _vector(omega0, "omega0", 1)]
        if len(omega0) != 3:
            raise InputError(f"omega0 has {len(omega0)} components, expected 3")
    d = _gyrofree.reconstruct(
        array,
        t,
        m,
        method,
        omega0,
        cfc,
        output_cfc,
        padding,
        bool(quality),
        input_cfc,
        bool(uncertainty),
        _names(exclude),
    )
    return Kinematics(d)


def _names(exclude) -> list[str]:
    """``exclude`` as a list of names (one name, a comma-separated string, or a list)."""
    if exclude is None:
        return []
    if isinstance(exclude, str):
        return [x for x in exclude.split(",") if x]
    return [str(x) for x in exclude]


def check(array: Array, t, m, input_cfc: int | None = None, exclude=None) -> dict:
    """The health of a record, sensor by sensor, as ``gyrofree check --json`` gives it:
    ``{"record": {"figure", "threshold", "verdict", "input_filter", "array"}, "sensors":
    [{"name", "channels", "noise", "step", "saturated", "figure_without", "fault"}]}`` (FORMATS.md
    "Checking a record"). ``t`` (N,) and ``m`` (N, K) as for ``reconstruct``; ``input_cfc`` the
    class the readings were filtered with before; ``exclude`` sensors or channels to leave out.
    Raises InputError."""
    t = _vector(t, "t", 1)
    m = _vector(m, "m", 2)
    return _json.loads(_gyrofree._check(array, t, m, input_cfc, _names(exclude)))


def metrics(
    kin: Kinematics,
    bric: str = "mps",
    bric_critical=None,
    hic_interpolate: bool = False,
    hic_windows=(),
    damage_convention: str = "reference",
    damage_window=None,
    array: Array | None = None,
) -> dict:
    """The head-impact measures of ``kin``: a dict with the keys and values of
    ``gyrofree metrics --json`` (PLA in g, PRV rad/s, PRA rad/s², HIC15/36 with windows in s,
    3 ms clips in g, BrIC, DAMAGE; see docs/METRICS.md for every convention). ``array`` supplies
    the rotation to the SAE J211 head frame (BrIC, DAMAGE).

    On a result of ``reconstruct(..., uncertainty=True)`` the dict adds ``pla_g_sd``, ``prv_sd``,
    ``pra_sd``, ``hic15_sd``, ``hic36_sd``, ``bric_sd`` and ``damage_sd`` (one standard
    deviation, from draws of the whole trajectory), and those measures are bias-corrected (a
    peak of a noisy estimate is biased upward): what ``batch --uncertainty`` reports."""
    frame = None if array is None else array.anatomical_from_body
    crit = None if bric_critical is None else [float(x) for x in bric_critical]
    window = None if damage_window is None else (float(damage_window[0]), float(damage_window[1]))
    text = _gyrofree.metrics_json(
        _vector(kin.t, "t", 1),
        _vector(kin.omega, "omega", 2, 3),
        _vector(kin.alpha, "alpha", 2, 3),
        _vector(kin.acc, "acc", 2, 3),
        bric,
        crit,
        bool(hic_interpolate),
        [int(w) for w in hic_windows],
        damage_convention,
        window,
        frame,
        getattr(kin, "_posterior", None),
    )
    return _json.loads(text)


def cfc_filter(x, fs: float, cfc: int, padding: str = "odd") -> _np.ndarray:
    """SAE J211/1 filter of class ``cfc`` (60, 180, 600, 1000), zero phase (forward then
    backward), for a signal sampled at ``fs`` Hz: ``x`` 1-D or (N, C) (each column filtered);
    the result has ``x``'s shape."""
    a = _np.ascontiguousarray(x, dtype=_np.float64)
    if a.ndim == 1:
        return _gyrofree.cfc_filter(a.reshape(-1, 1), float(fs), int(cfc), padding).reshape(-1)
    if a.ndim != 2:
        raise InputError(f"x has {a.ndim} dimensions, expected 1 or 2")
    return _gyrofree.cfc_filter(a, float(fs), int(cfc), padding)


def field(array: Array, t, m, points, gravity_removed: bool = False):
    """The peak |P X + q| (m/s², specific force; with ``gravity_removed`` the acceleration) over
    the record at each of ``points`` (M, 3), body coordinates in metres: ``(peak, t_peak)``."""
    return _gyrofree.field(
        array,
        _vector(t, "t", 1),
        _vector(m, "m", 2),
        _vector(points, "points", 2, 3),
        bool(gravity_removed),
    )


def simulate(scenario, array: Array):
    """Simulates a scenario (a dict with the scenario file's fields, or a path to one) read by
    ``array``: ``(t, m, truth)`` with ``m`` in the array's acceleration unit and ``truth`` the
    exact :class:`Kinematics` of the simulated body."""
    if isinstance(scenario, dict):
        text, name = _json.dumps(scenario), "scenario dict"
    else:
        path = _os.fspath(scenario)
        try:
            with open(path, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            raise InputError(f"{path}: {e.strerror}") from None
        name = path
    t, m, truth = _gyrofree.simulate(text, array, name)
    return t, m, Kinematics(truth)


def calibrate(array: Array, static=(), dynamic=(), exclude=None) -> tuple[Array, dict]:
    """Calibrates ``array`` from its own records, as ``gyrofree calibrate`` does: ``static``
    are paths of records at rest in three or more orientations (gains, offsets, sensor turns),
    ``dynamic`` paths of records with rotation (sensor positions); data CSVs or ISO-MME tests,
    raw (any gains and offsets of ``array`` are fitted anew). Returns the calibrated array
    (``array.to_json(path)`` writes it) and the report that ``calibrate --json`` prints as a
    dict; a standard deviation the records did not determine is ``None``. Raises InputError
    naming the file. ``exclude`` leaves sensors or channels out."""
    if isinstance(static, (str, bytes, _os.PathLike)) or isinstance(dynamic, (str, bytes, _os.PathLike)):
        raise InputError("calibrate: static and dynamic take lists of paths")
    calibrated, report = _gyrofree._calibrate(
        array,
        [_os.fspath(p) for p in static],
        [_os.fspath(p) for p in dynamic],
        _names(exclude),
    )
    return calibrated, _json.loads(report)


def export(
    kin_or_list,
    path,
    to: str = "lsdyna",
    units: str = "m-s-kg",
    axes: str | None = None,
    array=None,
    rotation: str = "velocity",
    translation: bool = True,
    part: int = 1,
    first_curve: int = 1001,
    node: str = "HEAD_REF",
    fixed_axes: bool = False,
) -> None:
    """Writes kinematics as the input of a brain model, as ``gyrofree export`` does:
    ``to="lsdyna"`` (``*DEFINE_CURVE`` per degree of freedom and
    ``*BOUNDARY_PRESCRIBED_MOTION_RIGID_LOCAL`` for rigid part ``part``, LCIDs from
    ``first_curve``), ``"abaqus"`` (``*AMPLITUDE`` and ``*BOUNDARY`` on node or set ``node``) or
    ``"mat"`` (MAT-file with the struct array ``impact``: ``t``, ``ang_vel``, ``ang_acc``,
    ``lin_acc_CG`` in s, rad/s, rad/s², g; one element per record).

    ``kin_or_list`` is a :class:`Kinematics`, the path of a kinematics file, or a list of them
    (several for ``"mat"``). ``units`` is ``"m-s-kg"``, ``"mm-ms-kg"`` or ``"mm-s-t"``;
    ``array`` (a :class:`Array` or an array file's path) gives the SAE J211 head frame by its
    ``anatomical_from_body``; ``axes`` maps the output axes to signed input axes (``"-y,x,z"``);
    ``rotation`` is ``"velocity"`` or ``"acceleration"``. Translations are the reference
    point's acceleration without gravity (the record must begin at rest) unless
    ``translation=False``. ``fixed_axes=True`` writes the components along axes fixed in space
    (the frame at the first sample; exact for Abaqus nodal boundary conditions, LS-DYNA's
    ``*BOUNDARY_PRESCRIBED_MOTION_RIGID``) instead of axes turning with the head. Raises InputError (nothing written) for a bad option, an output that
    names an input, or a record not at rest at its start."""
    if isinstance(kin_or_list, (Kinematics, str, bytes, _os.PathLike)):
        items = [kin_or_list]
    else:
        try:
            items = list(kin_or_list)
        except TypeError:
            raise InputError(
                "export: a Kinematics, a kinematics file's path, or a list of them"
            ) from None
    records = []
    for k in items:
        if isinstance(k, Kinematics):
            records.append(
                (
                    _vector(k.t, "t", 1),
                    _vector(k.omega, "omega", 2, 3),
                    _vector(k.alpha, "alpha", 2, 3),
                    _vector(k.acc, "acc", 2, 3),
                    _vector(k.orientation, "orientation", 2, 4),
                )
            )
        elif isinstance(k, (str, bytes, _os.PathLike)):
            records.append(_os.fsdecode(k))
        else:
            raise InputError(
                f"export: a Kinematics or a kinematics file's path, got {type(k).__name__}"
            )
    anatomical, array_name, array_path = None, None, None
    if array is not None:
        if isinstance(array, (str, bytes, _os.PathLike)):
            array_path = _os.fsdecode(array)
            array = Array.from_json(array_path)
            array_name = array_path
        elif isinstance(array, Array):
            array_name = f"array {array.name}"
        else:
            raise InputError(f"export: array is a gyrofree.Array or a path, got {type(array).__name__}")
        anatomical = array.anatomical_from_body
    for name, value in (("part", part), ("first_curve", first_curve)):
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{name}: an integer, got {value!r}")
    _gyrofree._export(
        _os.fsdecode(_os.fspath(path)),
        records,
        str(to),
        str(units),
        None if axes is None else str(axes),
        anatomical,
        array_name,
        array_path,
        str(rotation),
        bool(translation),
        int(part),
        int(first_curve),
        str(node),
        bool(fixed_axes),
    )


def design(
    surface,
    triads: int | None = None,
    single: int | None = None,
    rate_sensor: bool = False,
    motion=None,
    noise: float = 0.5,
    rate: float | None = None,
    unit: str = "m",
    start: Array | None = None,
    min_spacing: float = 5.0,
    reference_point=None,
    seed: int = 1,
) -> tuple[Array, dict]:
    """Places ``triads=N`` triaxial or ``single=N`` single-axis accelerometers (and a gyroscope
    with ``rate_sensor``) on ``surface`` — a mesh or point file (.stl, .obj, .vtk, .csv) or an
    (M, 3) array of points — for the least information limit of ω over ``motion`` (``"demo"``,
    the built-in impact about each body axis, or scenario paths), as ``gyrofree design`` does.
    ``unit`` ("m" or "mm") is the surface's and ``reference_point``'s; ``min_spacing`` in mm.
    Returns the array (``array.to_json(path)`` writes it) and the figures of
    ``gyrofree design --json`` as a dict (``bound_omega``, ``bound_alpha``,
    ``start_bound_omega``, ``start_bound_alpha``, ``condition``, ``min_spacing_mm``). Raises
    InputError with the reason."""
    scale = {"m": 1.0, "mm": 1e-3}.get(unit)
    if scale is None:
        raise InputError(f"design: unit {unit!r} is not 'm' or 'mm'")
    if isinstance(surface, (str, bytes, _os.PathLike)):
        path, points = _os.fspath(surface), []
    else:
        path, points = None, _vector(surface, "surface", 2, 3).ravel().tolist()
    if isinstance(motion, (str, bytes, _os.PathLike)):
        motion = [motion]
    motions = [_os.fspath(x) for x in (motion or [])]
    ref = None if reference_point is None else [float(x) for x in reference_point]
    if ref is not None and len(ref) != 3:
        raise InputError("design: reference_point takes three coordinates")
    array, figures = _gyrofree._design(
        path,
        points,
        triads,
        single,
        bool(rate_sensor),
        motions,
        float(noise),
        rate,
        scale,
        start,
        float(min_spacing),
        ref,
        int(seed),
    )
    return array, _json.loads(figures)
