"""pumpgrind from Python: control design for the pneumatic constant-force grinding
end-effector (Su et al., Appl. Sci. 2022, 12(19), 9708), in-process, with numpy arrays back.

Units are the CLI's: cylinder dimensions (bore, rod, stroke) in mm, everything else SI
(time in s, force in N, valve voltage in V), overshoot in %, phase margin in degrees, gain
margin in dB, settling band as a fraction (0.02 = 2 %). Polynomials are numpy float64 arrays
of coefficients in descending powers of s, as python-control and MATLAB write them.

The dicts returned by the study functions (``tune``, ``table3``, ``fig19``, ``compare``,
``step_info``, ``margins``, ``hurwitz``) are JSON-compatible and carry the same keys and
numbers as the CLI's ``--json`` (docs/json.md): an infinite value is the string ``"inf"``,
a missing one ``None``.

Errors: bad input raises :class:`PumpgrindInputError` (a ``ValueError``) with the CLI's
one-line message, the refused parameter named by its keyword argument here (``bore_mm``
where the CLI says ``--bore``); a computation that cannot be completed raises
:class:`PumpgrindNumericalError` (a ``RuntimeError``). See docs/python.md.
"""

from __future__ import annotations

import json as _json
import os as _os
from typing import Any, Callable, Dict, Iterator, Mapping, Optional, Sequence, Tuple

import numpy as _np

from . import _pumpgrind as _core
from ._pumpgrind import PumpgrindInputError, PumpgrindNumericalError

__all__ = [
    "PumpgrindInputError",
    "PumpgrindNumericalError",
    "Params",
    "params",
    "TransferFunction",
    "Plant",
    "plant",
    "hurwitz",
    "routh",
    "step_info",
    "step",
    "margins",
    "closed_loop",
    "tune",
    "table3",
    "fig19",
    "compare",
    "to_control",
    "from_control",
]

# The defaults of the CLI's `tune` target (`--target-settle 2s --overshoot 2% ...`).
_TARGET = dict(overshoot=2.0, phase_margin=45.0, gain_margin_db=6.0, band=0.02)


class Params(Mapping[str, Optional[float]]):
    """A validated parameter set: a read-only mapping of each key (Table 1, the keys of
    ``pumpgrind params``, units in the key's name) to its value (``None`` for a value derived
    from others). ``entries`` has each key's unit, symbol, source and origin, ``derived`` the
    derived values, ``cylinders`` the cylinder table (mm).

    Build it with :func:`params`; pass it as ``params=`` to the other functions.
    """

    def __init__(self, file: Optional[str], overrides: Optional[Dict[str, Optional[float]]]):
        self._file = None if file is None else _os.fspath(file)
        self._overrides = None if overrides is None else _json.dumps(dict(overrides))
        doc = _json.loads(_core.params_json(self._file, self._overrides))
        self.entries: Dict[str, Dict[str, Any]] = doc["parameters"]
        self.derived: Dict[str, float] = doc["derived"]
        self.cylinders: Dict[str, Any] = doc["cylinders"]

    def __getitem__(self, key: str) -> Optional[float]:
        return self.entries[key]["value"]

    def __iter__(self) -> Iterator[str]:
        return iter(self.entries)

    def __len__(self) -> int:
        return len(self.entries)

    def __repr__(self) -> str:
        changed = {k: e["value"] for k, e in self.entries.items() if e["origin"] != "default"}
        return f"pumpgrind.Params(changed={changed!r})"

    def _args(self) -> Tuple[Optional[str], Optional[str]]:
        return self._file, self._overrides


def params(
    overrides: Optional[Dict[str, Optional[float]]] = None, file: Optional[str] = None
) -> Params:
    """The effective parameter set: the built-in defaults, then a params file (``file``, any
    file ``pumpgrind --params FILE`` accepts, e.g. the output of ``pumpgrind params --json``),
    then ``overrides`` (key -> value in the key's unit, ``None`` to derive a derivable one).

    Raises PumpgrindInputError for an unknown key (with the nearest valid one), a value out
    of range, or a bad file (the CLI's message, starting with the file name).
    """
    return Params(file, overrides)


def _pargs(p: Optional[Params]) -> Tuple[Optional[str], Optional[str]]:
    if p is None:
        return None, None
    if not isinstance(p, Params):
        raise PumpgrindInputError(
            f"params = {p!r}: give a pumpgrind.Params (from pumpgrind.params(...)) or None"
        )
    return p._args()


def _coeffs(name: str, x: Any) -> list:
    a = _np.asarray(x, dtype=float)
    if a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1:
        raise PumpgrindInputError(
            f"{name}: give a one-dimensional sequence of coefficients, not shape {a.shape}"
        )
    return a.tolist()


class TransferFunction:
    """A SISO transfer function num(s)/den(s): ``num``, ``den`` numpy float64 arrays of
    coefficients in descending powers of s (as python-control)."""

    def __init__(self, num: Any, den: Any, poles: Optional[Sequence[complex]] = None):
        self.num = _np.asarray(num, dtype=_np.float64).reshape(-1)
        self.den = _np.asarray(den, dtype=_np.float64).reshape(-1)
        self._poles = None if poles is None else _np.asarray(poles, dtype=_np.complex128)

    def poles(self) -> _np.ndarray:
        """The poles (roots of den), complex128, as pumpgrind computes them."""
        if self._poles is None:
            self._poles = _np.roots(self.den).astype(_np.complex128)
        return self._poles

    def __iter__(self):
        # `num, den = tf` and the functions that take (num, den) accept a TransferFunction.
        return iter((self.num, self.den))

    def __repr__(self) -> str:
        return f"TransferFunction(num={self.num.tolist()}, den={self.den.tolist()})"


def _complexes(zs: Sequence[Any]) -> list:
    out = []
    for z in zs:
        if isinstance(z, dict):
            out.append(complex(_num(z["re"]), _num(z["im"])))
        elif isinstance(z, (list, tuple)):
            out.append(complex(_num(z[0]), _num(z[1])))
        else:
            out.append(complex(_num(z), 0.0))
    return out


def _num(x: Any) -> float:
    if x == "inf":
        return float("inf")
    if x == "-inf":
        return float("-inf")
    return float(x)


def _tf(view: Dict[str, Any]) -> TransferFunction:
    return TransferFunction(view["num"], view["den"], _complexes(view["poles"]))


class Plant:
    """One cylinder's linearised plant (Eq. 20–27).

    Attributes: ``bore_mm``, ``rod_mm``, ``stroke_mm``, ``variant``; ``position`` (Y/U, m/V),
    ``load`` (Y/F_L, m/N), ``force`` (F/U, N/V, Eq. 27 after cancellation), ``contact_force``
    (F_c/U through the contact with the housing, N/V) and ``contact_sensed`` (K_s·F_c/U, V/V)
    as :class:`TransferFunction`; ``coefficients`` (b0, a3, a2, a1 of Eq. 24 and the
    air-spring stiffness, SI) as a dict.
    """

    def __init__(self, doc: Dict[str, Any], params: Optional[Params]):
        self.bore_mm: float = doc["bore_mm"]
        self.rod_mm: float = doc["rod_mm"]
        self.stroke_mm: float = doc["stroke_mm"]
        self.variant: str = doc["variant"]
        self.coefficients: Dict[str, float] = doc["coefficients"]
        self.position = _tf(doc["position"])
        self.load = _tf(doc["load"])
        self.force = _tf(doc["force"])
        self.contact_force = _tf(doc["contact_force"])
        self.contact_sensed = _tf(doc["contact_sensed"])
        self.params = params

    def poles(self) -> _np.ndarray:
        """The poles of the position channel Y/U (complex128)."""
        return self.position.poles()

    def __repr__(self) -> str:
        return (
            f"pumpgrind.Plant(bore_mm={self.bore_mm}, rod_mm={self.rod_mm}, "
            f"stroke_mm={self.stroke_mm}, variant={self.variant!r})"
        )


def plant(
    bore_mm: float,
    stroke_mm: float,
    rod_mm: Optional[float] = None,
    variant: str = "paper",
    params: Optional[Params] = None,
) -> Plant:
    """The plant of the cylinder of bore ``bore_mm`` and stroke ``stroke_mm`` (mm); the rod
    ``rod_mm`` comes from the cylinder table for a standard bore (80, 63, 50, 32 mm by
    default) and must be given for any other. ``variant`` is ``"paper"`` or ``"corrected"``
    (docs/model.md). Same numbers as ``pumpgrind tf --bore … --stroke … --json``."""
    file, ov = _pargs(params)
    doc = _json.loads(
        _core.plant_json(float(bore_mm), float(stroke_mm), _opt(rod_mm), variant, file, ov)
    )
    return Plant(doc, params)


def _cylinders(
    p: Optional[Plant], params: Optional[Params], variant: str
) -> Tuple[Tuple[Optional[float], Optional[float], Optional[float]], str, Tuple[Optional[str], Optional[str]]]:
    """What the plants' studies take for a :class:`Plant` (its dimensions, variant and
    parameters unless ``params`` is given) or for ``None`` (every cylinder of the table):
    ``((bore_mm, stroke_mm, rod_mm), variant, (file, overrides))``."""
    if p is None:
        return (None, None, None), variant, _pargs(params)
    return (p.bore_mm, p.stroke_mm, p.rod_mm), p.variant, _pargs(p.params if params is None else params)


def _opt(x: Optional[float]) -> Optional[float]:
    return None if x is None else float(x)


def _numden(num: Any, den: Any = None) -> Tuple[list, list]:
    if den is None:
        if isinstance(num, TransferFunction):
            return _coeffs("num", num.num), _coeffs("den", num.den)
        if _is_control(num):
            tf = from_control(num)
            return _coeffs("num", tf.num), _coeffs("den", tf.den)
        raise PumpgrindInputError(
            "give num and den (descending powers of s), a pumpgrind.TransferFunction "
            "or a control.TransferFunction"
        )
    return _coeffs("num", num), _coeffs("den", den)


def hurwitz(
    poly_or_tf: Any = None,
    den: Any = None,
    amplitude: float = 1.0,
    loop: str = "position",
    contact: str = "spring-damper",
    variant: str = "paper",
    params: Optional[Params] = None,
) -> Dict[str, Any]:
    """Hurwitz and Routh stability analysis (Eq. 28–42): the dict ``pumpgrind hurwitz
    --json`` prints for the same input, every key (docs/json.md).

    ``hurwitz([1, 2, 3, 4])``: of a polynomial (descending powers), as ``hurwitz --poly``.
    ``hurwitz(num, den)`` or ``hurwitz(tf)``: of the loop closed with unity feedback, with
    its steady-state errors for inputs of amplitude ``amplitude``, as ``hurwitz --num --den
    --amplitude``. Keys: ``label``, ``characteristic``, ``normalized``, ``scaling``,
    ``hurwitz_matrix``, ``minors``, ``relative_minors``, ``stable``, ``marginal``,
    ``verdict``, ``reason``, ``rhp_roots``, ``imag_roots``, ``count_method``, ``root_check``,
    ``routh``, ``routh_special``, ``routh_scaled``, ``routh_overflow``, ``steady_state``
    (``None`` for a polynomial).

    ``hurwitz(plant)`` (a :class:`Plant`) or ``hurwitz()`` (every cylinder of the table,
    ``variant`` and ``params`` apply): the ``loop`` (``"position"`` or ``"force"``, through
    ``contact``) closed with unity feedback, as ``hurwitz [--bore --stroke] --loop
    --contact --variant``: ``{"cylinders": [...]}``, each case with the keys above and the
    cylinder's ``bore_mm``, ``rod_mm``, ``stroke_mm``, ``loop``, ``variant``, ``f_min``
    (N·s/m), ``k_crit`` and ``w_crit`` (rad/s).
    """
    a = float(amplitude)
    if isinstance(poly_or_tf, Plant) or (poly_or_tf is None and den is None):
        dims, variant, (file, ov) = _cylinders(poly_or_tf, params, variant)
        return _json.loads(_core.hurwitz_plants_json(*dims, variant, loop, contact, a, file, ov))
    if den is None and not isinstance(poly_or_tf, TransferFunction) and not _is_control(
        poly_or_tf
    ):
        return _json.loads(_core.hurwitz_poly_json(_coeffs("poly", poly_or_tf), a))
    num, d = _numden(poly_or_tf, den)
    return _json.loads(_core.hurwitz_tf_json(num, d, a))


def routh(poly_or_tf: Any, den: Any = None) -> _np.ndarray:
    """The Routh array (rows from s^n down to s^0) of :func:`hurwitz`'s polynomial, as a 2-D
    float64 array, each row padded with zeros (of the normalized polynomial, see
    docs/json.md). ``poly_or_tf``: a polynomial, (num, den) or a transfer function."""
    if poly_or_tf is None or isinstance(poly_or_tf, Plant):
        raise PumpgrindInputError(
            "routh: give a polynomial, num and den or a transfer function (for a cylinder's "
            "loop: hurwitz(plant)['cylinders'][0]['routh'])"
        )
    rows = hurwitz(poly_or_tf, den)["routh"]
    width = max(len(r) for r in rows)
    return _np.array([[_num(x) for x in r] + [0.0] * (width - len(r)) for r in rows])


def step_info(num: Any, den: Any = None, band: float = 0.02) -> Dict[str, Any]:
    """Exact step metrics of num/den (the continuous response over [0, ∞), not a sampled
    one): ``rise_time`` (10→90 %, s), ``settling_time`` (into ±band, s), ``settling_min``,
    ``settling_max``, ``overshoot`` and ``undershoot`` (%), ``peak``, ``peak_time`` (s),
    ``steady_state``, ``settled``, ``not_settled``, ``band``. As ``step_info`` of
    ``pumpgrind step --num … --den … --settle-band … --json``."""
    n, d = _numden(num, den)
    return _json.loads(_core.step_info_json(n, d, float(band)))


def step(num: Any, den: Any = None, t: Any = None) -> Tuple[_np.ndarray, _np.ndarray]:
    """The unit step response of num/den as ``(t, y)`` float64 arrays (s, output units).

    ``t=None``: the CLI's automatic horizon and grid (``pumpgrind step --num --den --csv``).
    ``t``: a uniform grid starting at 0 (e.g. ``numpy.linspace(0, 5, 501)``), or a number:
    the horizon t_final (s) on the automatic number of samples."""
    n, d = _numden(num, den)
    if t is None:
        return _core.step_arrays(n, d)
    grid = _np.asarray(t, dtype=float)
    if grid.ndim == 0:
        return _core.step_arrays(n, d, float(grid))
    if grid.ndim != 1 or grid.size < 2 or grid[0] != 0.0:
        raise PumpgrindInputError(
            "t: give a uniform time grid starting at 0 with at least 2 points "
            "(e.g. numpy.linspace(0, 5, 501)), or the horizon t_final in s"
        )
    steps = _np.diff(grid)
    if not _np.allclose(steps, steps[0], rtol=1e-9, atol=0.0) or steps[0] <= 0:
        raise PumpgrindInputError("t: the grid must be uniform and increasing")
    return _core.step_arrays(n, d, float(grid[-1]), int(grid.size))


def margins(num: Any, den: Any = None) -> Dict[str, Any]:
    """Gain margin (dB) at the phase crossover (rad/s), phase margin (degrees) at the gain
    crossover (rad/s), and delay margin (s) of the open loop num/den, as ``margins`` of
    ``pumpgrind bode --num … --den … --json``."""
    n, d = _numden(num, den)
    return _json.loads(_core.margins_json(n, d))


def closed_loop(
    num: Any, den: Any = None, pid: Sequence[float] = (1.0, 0.0, 0.0, 0.0)
) -> TransferFunction:
    """The loop C·G/(1 + C·G) closed with unity feedback around the PID
    ``pid = (kp, ki, kd, tf)`` (C = kp + ki/s + kd·s/(tf·s + 1); tf in s) and G = num/den."""
    n, d = _numden(num, den)
    kp, ki, kd, tf = (float(x) for x in pid)
    cn, cd = _core.closed_loop(n, d, kp, ki, kd, tf)
    return TransferFunction(cn, cd)


def tune(
    plant_or_tf: Any = None,
    form: str = "pi",
    target_settle: float = 2.0,
    overshoot: float = _TARGET["overshoot"],
    phase_margin: float = _TARGET["phase_margin"],
    gain_margin_db: float = _TARGET["gain_margin_db"],
    band: float = _TARGET["band"],
    loop: str = "position",
    contact: str = "spring-damper",
    variant: str = "paper",
    step_amplitude: Optional[float] = None,
    paper: bool = False,
    params: Optional[Params] = None,
    progress: Optional[Callable[[int, int], Any]] = None,
):
    """PID gains of ``form`` (``"p"``, ``"pi"``, ``"pd"``, ``"pid"``) that settle within
    ``target_settle`` s into ±``band`` with at most ``overshoot`` % overshoot, a phase margin
    of ``phase_margin`` degrees and a gain margin of ``gain_margin_db`` dB (Section 6).

    ``plant_or_tf``: a :class:`Plant` (its ``loop``, ``"position"`` or ``"force"``), ``None``
    for every cylinder of the table (Table 3 regenerated; ``variant`` applies), or any
    transfer function (num, den), :class:`TransferFunction` or ``control.TransferFunction``.
    For cylinders returns the list ``results`` of ``pumpgrind tune --json`` (one dict per
    cylinder; ``paper=True``: the paper's controllers evaluated, as ``tune --paper``); for a
    transfer function one dict (``form``, ``pid``, ``step_info``, ``margins``, ``met``,
    ``stop_reason``, ``evaluations``). The GIL is released while tuning; ``progress(done,
    total)`` is called after each cylinder (from worker threads)."""
    target = (float(target_settle), float(overshoot), float(phase_margin), float(gain_margin_db), float(band))
    if isinstance(plant_or_tf, Plant) or plant_or_tf is None:
        dims, variant, (file, ov) = _cylinders(plant_or_tf, params, variant)
        text = _core.tune_plants_json(
            *dims,
            variant,
            loop,
            contact,
            form,
            *target,
            _opt(step_amplitude),
            bool(paper),
            progress,
            file,
            ov,
        )
        return _json.loads(text)
    n, d = _numden(*(plant_or_tf if isinstance(plant_or_tf, tuple) else (plant_or_tf,)))
    return _json.loads(_core.tune_tf_json(n, d, form, *target))


def table3(
    target_settle: float = 2.0,
    overshoot: float = _TARGET["overshoot"],
    phase_margin: float = _TARGET["phase_margin"],
    gain_margin_db: float = _TARGET["gain_margin_db"],
    band: float = _TARGET["band"],
    variant: str = "paper",
    params: Optional[Params] = None,
) -> Dict[str, Any]:
    """Table 3: for every cylinder the paper's gain (``paper``: Kp and the settling time it
    gives on our model, or None where the paper has no row) beside a PI controller tuned to
    the target (``tuned``: a ``tune --json`` result); ``paper`` at the top level lists the
    paper's controllers evaluated (``tune --paper --json``). GIL released."""
    file, ov = _pargs(params)
    return _json.loads(
        _core.table3_json(
            variant,
            float(target_settle),
            float(overshoot),
            float(phase_margin),
            float(gain_margin_db),
            float(band),
            file,
            ov,
        )
    )


def fig19(
    bore_mm: float = 80.0,
    stroke_mm: float = 50.0,
    rod_mm: Optional[float] = None,
    variant: str = "paper",
    contact: str = "spring-damper",
    pid: Optional[Sequence[float]] = None,
    t_final: Optional[float] = None,
    params: Optional[Params] = None,
) -> Dict[str, Any]:
    """Fig. 19: the force loop under the paper's pulse disturbance (Table 4), without PID,
    with PID, and with PID without the pulses (``pid = (kp, ki, kd, tf)``, None: the paper's
    controller; ``t_final`` in s, None: the paper's horizon). The cases carry the numbers of
    ``pumpgrind disturb --json``. GIL released."""
    file, ov = _pargs(params)
    p = None if pid is None else tuple(float(x) for x in pid)
    return _json.loads(
        _core.fig19_json(
            float(bore_mm), float(stroke_mm), _opt(rod_mm), variant, contact, p, _opt(t_final), file, ov
        )
    )


def compare(params: Optional[Params] = None, variant: str = "paper") -> Dict[str, Any]:
    """The paper's numbers beside ours: settling times of the position and force loops
    without PID at L = 100 mm (Fig. 7, 9–10), with Fig. 13's gains, and Fig. 19's average
    errors (``pumpgrind report``'s comparison). Each entry: ``bore_mm``, ``paper``, ``ours``."""
    file, ov = _pargs(params)
    return _json.loads(_core.compare_json(variant, file, ov))


def _is_control(x: Any) -> bool:
    return type(x).__module__.startswith("control") and hasattr(x, "num") and hasattr(x, "den")


def to_control(tf: Any):
    """A ``control.TransferFunction`` of a :class:`TransferFunction` (or (num, den)).
    Needs python-control (``pip install control``)."""
    try:
        import control  # noqa: PLC0415 (optional dependency)
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("to_control needs python-control: pip install control") from e
    num, den = (tf.num, tf.den) if isinstance(tf, TransferFunction) else tf
    return control.TransferFunction(_np.asarray(num, float), _np.asarray(den, float))


def from_control(sys: Any) -> TransferFunction:
    """A :class:`TransferFunction` of a SISO ``control.TransferFunction``."""
    num = getattr(sys, "num_array", None)
    den = getattr(sys, "den_array", None)
    if num is None:
        num, den = sys.num, sys.den
    try:
        n = _np.asarray(num[0][0], dtype=float)
        d = _np.asarray(den[0][0], dtype=float)
    except (TypeError, IndexError) as e:
        raise PumpgrindInputError("from_control: give a SISO control.TransferFunction") from e
    if len(num) != 1 or len(num[0]) != 1:
        raise PumpgrindInputError(
            f"from_control: a {len(num)}×{len(num[0])} system: give a SISO transfer function"
        )
    return TransferFunction(n, d)
