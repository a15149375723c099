"""Parameter sets of the toolbox: frozen dataclasses in SI units, validated on construction.

Each class is one section of a config file (``[actuator]``, ``[lqr]``, ...). Fields carry their
unit, allowed range and meaning in ``dataclasses.field(metadata=...)``; construction checks every
value against that range and raises :class:`~nsea_control.exceptions.ConfigError` naming the field
(``actuator.I_m``) and the range. The defaults are the paper's simulation values
(``configs/paper_sim.toml``), so ``Config()`` is the paper's setup.

Fields whose names end in ``_deg``, ``_mm``, ``_hz``, ``_s``, ``_Nm``, ``_A`` or ``_C`` (degrees
Celsius) hold those units; everything
else is SI. Derived SI values are properties (``ProfileParams.alpha_max`` [rad]).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, NamedTuple

import numpy as np

from .exceptions import ConfigError

__all__ = [
    "SECTIONS",
    "ActuatorParams",
    "Config",
    "ControllerParams",
    "DriveParams",
    "ElementParams",
    "FrictionParams",
    "GearboxParams",
    "LQRParams",
    "LoadParams",
    "MotorParams",
    "PlantParams",
    "ProfileParams",
    "RequirementsParams",
    "ScheduleParams",
    "SearchParams",
    "SensorsParams",
    "SimulationParams",
    "StepParams",
    "ThermalParams",
    "TrackingParams",
    "TransparencyParams",
    "UncertaintyParams",
    "check_hardware",
    "require_config",
]

_INF = math.inf


def _param(
    default: Any,
    kind: str = "float",
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    choices: Sequence[str] | None = None,
    unit: str = "",
    doc: str = "",
) -> Any:
    """Declare a validated field: ``kind`` is one of float, int, str, bool, floats, pairs,
    strs, matrix2, or any of those prefixed with ``?`` (optional, ``None`` when absent)."""
    meta = {
        "kind": kind,
        "lo": lo,
        "hi": hi,
        "lo_open": lo_open,
        "hi_open": hi_open,
        "choices": tuple(choices) if choices else None,
        "unit": unit,
        "doc": doc,
    }
    if isinstance(default, list):
        default = tuple(tuple(d) if isinstance(d, list) else d for d in default)
    return field(default=default, metadata=meta)


def _range_text(meta: dict) -> str:
    lo, hi = meta["lo"], meta["hi"]
    unit = f" {meta['unit']}" if meta["unit"] else ""
    if meta["choices"]:
        return "one of " + ", ".join(repr(c) for c in meta["choices"])
    if meta["kind"].lstrip("?") == "str":
        return "a file path (relative paths resolve against the config file)"
    if meta["kind"].lstrip("?") == "bool":
        return "true, false"
    lo_txt = None if lo is None else f"{lo:g} {'<' if meta['lo_open'] else '<='}"
    hi_txt = None if hi is None else f"{'<' if meta['hi_open'] else '<='} {hi:g}"
    if lo_txt and hi_txt:
        return f"{lo_txt} value {hi_txt}{unit}"
    if lo_txt:
        return f"value {'>' if meta['lo_open'] else '>='} {lo:g}{unit}"
    if hi_txt:
        return f"value {hi_txt}{unit}"
    return "any finite number"


def _check_number(value: Any, meta: dict, key: str, integer: bool) -> float | int:
    want = "an integer" if integer else "a number"
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(key, f"expected {want}, got {value!r}", _range_text(meta))
    if integer and not float(value).is_integer():
        raise ConfigError(key, f"expected an integer, got {value!r}", _range_text(meta))
    if math.isnan(value) or (math.isinf(value) and meta["hi"] != _INF):
        raise ConfigError(key, f"must be finite, got {value!r}", _range_text(meta))
    lo, hi = meta["lo"], meta["hi"]
    too_low = lo is not None and (value <= lo if meta["lo_open"] else value < lo)
    too_high = hi is not None and (value >= hi if meta["hi_open"] else value > hi)
    if too_low or too_high:
        raise ConfigError(key, f"{value!r} is out of range", _range_text(meta))
    return int(value) if integer else float(value)


def _check_value(value: Any, meta: dict, key: str) -> Any:
    kind = meta["kind"].lstrip("?")
    if kind in ("float", "int"):
        return _check_number(value, meta, key, integer=kind == "int")
    if kind == "bool":
        if not isinstance(value, bool):
            raise ConfigError(key, f"expected true or false, got {value!r}", "true, false")
        return value
    if kind == "str":
        if not isinstance(value, str):
            raise ConfigError(key, f"expected a string, got {value!r}", _range_text(meta))
        if meta["choices"] and value not in meta["choices"]:
            raise ConfigError(key, f"unknown value {value!r}", _range_text(meta))
        return value
    if kind in ("floats", "strs", "pairs", "matrix2"):
        if isinstance(value, str) or not isinstance(value, Sequence | np.ndarray):
            raise ConfigError(key, f"expected a list, got {value!r}", _range_text(meta))
        items = list(value)
        if kind == "strs":
            return tuple(
                _check_value(v, {**meta, "kind": "str"}, f"{key}[{i}]") for i, v in enumerate(items)
            )
        if kind == "floats":
            return tuple(
                _check_value(v, {**meta, "kind": "float"}, f"{key}[{i}]")
                for i, v in enumerate(items)
            )
        width = 2
        rows = []
        for i, row in enumerate(items):
            if (
                isinstance(row, str)
                or not isinstance(row, Sequence | np.ndarray)
                or len(row) != width
            ):
                raise ConfigError(
                    key,
                    f"entry {i} must be a list of {width} numbers, got {row!r}",
                    "[[a, b], ...]",
                )
            rows.append(
                tuple(
                    _check_value(v, {**meta, "kind": "float"}, f"{key}[{i}][{j}]")
                    for j, v in enumerate(row)
                )
            )
        if kind == "matrix2" and len(rows) != 2:
            raise ConfigError(
                key, f"expected a 2x2 matrix, got {len(rows)} rows", "[[q11, q12], [q21, q22]]"
            )
        return tuple(rows)
    raise AssertionError(f"unknown field kind {kind}")  # pragma: no cover


class FieldDoc(NamedTuple):
    """The documentation of one config field (``nsea config --fields``, the docs' reference)."""

    name: str
    """Field name, as written in the config file."""
    doc: str
    """What the field means."""
    unit: str
    """Unit of the value, ``""`` when dimensionless or not a number."""
    allowed: str
    """Allowed values, as the error messages state them."""
    default: Any
    """Default value (``None``: absent unless given)."""


class _Params:
    """Base of the parameter sections: validates every field on construction."""

    SECTION: ClassVar[str] = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            meta = f.metadata
            if not meta:
                continue
            if value is None and meta["kind"].startswith("?"):
                continue
            checked = _check_value(value, meta, f"{self.SECTION}.{f.name}")
            object.__setattr__(self, f.name, checked)
        self._check()

    def _check(self) -> None:
        """Cross-field checks; override in sections that need them."""

    def _fail(self, name: str, problem: str, allowed: str = "") -> None:
        raise ConfigError(f"{self.SECTION}.{name}", problem, allowed)

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python view of the fields (tuples as lists), as written in a config file."""

        def plain(v: Any) -> Any:
            return [plain(x) for x in v] if isinstance(v, tuple) else v

        return {
            f.name: plain(getattr(self, f.name))
            for f in dataclasses.fields(self)  # type: ignore[arg-type]
            if getattr(self, f.name) is not None
        }

    @classmethod
    def field_table(cls) -> list[FieldDoc]:
        """One :class:`FieldDoc` (name, meaning, unit, allowed range, default) per field."""
        out = []
        for f in dataclasses.fields(cls):  # type: ignore[arg-type]
            m = f.metadata
            row = FieldDoc(f.name, m.get("doc", ""), m.get("unit", ""), _range_text(m), f.default)
            out.append(row)
        return out

    @classmethod
    def field_docs(cls) -> dict[str, str]:
        """``{name: "meaning [unit] (allowed: range)"}`` for every field, for help texts."""
        out = {}
        for row in cls.field_table():
            unit = f" [{row.unit}]" if row.unit else ""
            out[row.name] = f"{row.doc}{unit} (allowed: {row.allowed})"
        return out


@dataclass(frozen=True)
class ActuatorParams(_Params):
    """Motor and gearbox of the actuator (SPEC section 3, paper Table III)."""

    SECTION: ClassVar[str] = "actuator"

    I_m: float = _param(8.32e-5, lo=1e-9, hi=1, unit="kg m^2", doc="motor inertia")
    """Motor rotor inertia [kg m^2] (1e-9 and up: the rotor of a 6 mm micromotor; below it the
    loop's poles overflow the LQR design's arithmetic)."""
    R_m: float = _param(1.5e-4, lo=0, hi=10, unit="Nms/rad", doc="motor-side viscous friction")
    """Viscous friction at the motor shaft [Nms/rad]."""
    g_m: float = _param(5.25e-2, lo=0, hi=100, lo_open=True, unit="Nm/A", doc="torque constant")
    """Motor torque constant [Nm/A]."""
    n: float = _param(
        43.0, lo=0, hi=1e5, lo_open=True, doc="gear ratio (motor turns per output turn)"
    )
    """Gear ratio [-]."""
    input: str = _param(
        "current", "str", choices=("current", "torque"), doc="control input of the linear model"
    )
    """Control input: motor current ``i`` [A] or motor torque ``tau_m`` [Nm]."""

    @property
    def input_gain(self) -> float:
        """Motor torque per unit of control input: ``g_m`` for current, 1 for torque [Nm/unit]."""
        return self.g_m if self.input == "current" else 1.0


@dataclass(frozen=True)
class MotorParams(_Params):
    """Motor electrics (SPEC section 7): ``L i' = v - R_w i - k_e theta'`` with the back-EMF
    constant ``k_e = actuator.g_m`` (SI). A current-loop drive integrates them; the thermal model
    and the voltage limits read them. The defaults are EXAMPLE values of a 24 V motor with the
    paper's torque constant (no-load speed ``V_bus / g_m`` = 457 rad/s), not a datasheet's."""

    SECTION: ClassVar[str] = "motor"

    R_w: float = _param(
        0.3, lo=0, hi=1e3, lo_open=True, unit="Ohm", doc="winding (terminal) resistance"
    )
    """Winding resistance, terminal to terminal [Ohm]."""
    L: float = _param(2e-4, lo=0, hi=10, lo_open=True, unit="H", doc="winding inductance")
    """Winding inductance, terminal to terminal [H]."""
    V_bus: float = _param(24.0, lo=0, hi=1e4, lo_open=True, unit="V", doc="bus voltage")
    """Supply voltage of the drive: its output saturates at ``+-V_bus`` [V]."""


@dataclass(frozen=True)
class DriveParams(_Params):
    """The motor drive (SPEC section 7): an ideal current source (the paper's), or a PI current
    loop on the motor electrics (``[motor]``) at its own rate, its voltage saturating at
    ``+-motor.V_bus``; either with a current limit."""

    SECTION: ClassVar[str] = "drive"

    kind: str = _param(
        "ideal", "str", choices=("ideal", "current_loop"),
        doc="drive: ideal current source, or a PI current loop on the motor electrics",
    )  # fmt: skip
    """``"ideal"`` (current follows the command at once) or ``"current_loop"``."""
    current_limit_A: float = _param(
        _INF, lo=0, hi=_INF, lo_open=True, unit="A", doc="largest current the drive delivers"
    )
    """Current limit of the drive [A] (``inf``: none)."""
    rate_hz: float = _param(
        10_000.0, lo=0, hi=1e7, lo_open=True, unit="Hz", doc="sample rate of the current loop"
    )
    """Sample rate of the PI current loop [Hz]."""
    bandwidth_hz: float = _param(
        1000.0, lo=0, hi=1e6, lo_open=True, unit="Hz",
        doc="bandwidth the current loop's gains are set for (K_p = 2 pi f L, K_i = 2 pi f R_w)",
    )  # fmt: skip
    """Bandwidth of the closed current loop [Hz]."""

    @property
    def on(self) -> bool:
        """Whether the drive is a current loop on the motor electrics."""
        return self.kind == "current_loop"

    def _check(self) -> None:
        if self.on and self.bandwidth_hz > self.rate_hz / 5.0:
            self._fail("bandwidth_hz", f"{self.bandwidth_hz:g} is above a fifth of the loop's "
                       f"rate_hz = {self.rate_hz:g}",
                       f"bandwidth_hz <= rate_hz / 5 = {self.rate_hz / 5:g} Hz")  # fmt: skip


@dataclass(frozen=True)
class ThermalParams(_Params):
    """Two-node thermal model of the motor (SPEC section 7): winding -> housing (``R_th1``,
    winding time constant), housing -> ambient (``R_th2``, housing time constant); the winding's
    resistance rises with its temperature (copper, 0.0039 /K, ``motor.R_w`` at ambient). Gives
    the rated (continuous) and peak output torque and the winding temperature over a run. The
    defaults are EXAMPLE values of a small flat brushless motor, not a datasheet's."""

    SECTION: ClassVar[str] = "thermal"

    R_th1: float = _param(
        1.9, lo=0, hi=1e3, lo_open=True, unit="K/W", doc="thermal resistance winding-housing"
    )
    """Thermal resistance from the winding to the housing [K/W]."""
    R_th2: float = _param(
        3.6, lo=0, hi=1e3, lo_open=True, unit="K/W", doc="thermal resistance housing-ambient"
    )
    """Thermal resistance from the housing to the ambient [K/W]."""
    tau_winding_s: float = _param(
        25.0, lo=0, hi=1e6, lo_open=True, unit="s", doc="thermal time constant of the winding"
    )
    """Thermal time constant of the winding, ``R_th1 C_winding`` [s]."""
    tau_housing_s: float = _param(
        190.0, lo=0, hi=1e7, lo_open=True, unit="s", doc="thermal time constant of the housing"
    )
    """Thermal time constant of the housing, ``R_th2 C_housing`` [s]."""
    T_ambient_C: float = _param(
        25.0, lo=-100, hi=200, unit="degC", doc="ambient temperature (and of the run's start)"
    )
    """Ambient temperature, and the temperature a run starts at [degC]."""
    T_max_C: float = _param(
        125.0, lo=-100, hi=400, unit="degC", doc="largest allowed winding temperature"
    )
    """Largest allowed winding temperature [degC]."""
    peak_current_A: float = _param(
        _INF, lo=0, hi=_INF, lo_open=True, unit="A",
        doc="peak current of the motor (inf: the drive's limit, else what the bus drives)",
    )  # fmt: skip
    """Peak (short-time) current [A]; ``inf``: the drive's current limit, or ``V_bus / R_w``."""

    def _check(self) -> None:
        if self.T_max_C <= self.T_ambient_C:
            self._fail("T_max_C", f"{self.T_max_C:g} is not above T_ambient_C = "
                       f"{self.T_ambient_C:g}", f"T_max_C > {self.T_ambient_C:g} degC")  # fmt: skip


@dataclass(frozen=True)
class FrictionParams(_Params):
    """Motor-side Coulomb and Stribeck friction beside the viscous ``actuator.R_m`` (SPEC
    section 7), sign-regularised: ``tau_f = (tau_c + (tau_s - tau_c) exp(-(w/w_s)^2))
    tanh(w/w_eps) + R_m w``. Off (viscous only, the paper's eq 7) while ``tau_s_Nm = 0``."""

    SECTION: ClassVar[str] = "friction"

    tau_c_Nm: float = _param(0.0, lo=0, hi=100, unit="Nm", doc="Coulomb friction torque")
    """Coulomb friction torque at the motor shaft [Nm]."""
    tau_s_Nm: float = _param(
        0.0, lo=0, hi=100, unit="Nm", doc="static (breakaway) friction torque, >= tau_c_Nm"
    )
    """Static friction torque at the motor shaft [Nm]; 0 turns the component off."""
    w_s_rad_s: float = _param(
        1.0, lo=0, hi=1e4, lo_open=True, unit="rad/s", doc="Stribeck speed (motor side)"
    )
    """Speed over which the static excess fades to Coulomb friction [rad/s]."""
    w_eps_rad_s: float = _param(
        0.02, lo=0, hi=1e3, lo_open=True, unit="rad/s",
        doc="velocity scale of the sign regularisation (breakaway within 1 % of tau_s when "
        "w_eps << w_s)",
    )  # fmt: skip
    """Velocity scale of the ``tanh`` that regularises the sign of the speed [rad/s]."""

    @property
    def on(self) -> bool:
        """Whether the Coulomb/Stribeck terms are on."""
        return self.tau_s_Nm > 0.0

    def _check(self) -> None:
        if self.tau_s_Nm < self.tau_c_Nm:
            self._fail("tau_s_Nm", f"{self.tau_s_Nm:g} is below tau_c_Nm = {self.tau_c_Nm:g}",
                       f"tau_s_Nm >= tau_c_Nm = {self.tau_c_Nm:g} Nm")  # fmt: skip
        if self.w_eps_rad_s >= self.w_s_rad_s and self.tau_s_Nm > self.tau_c_Nm:
            self._fail("w_eps_rad_s", f"{self.w_eps_rad_s:g} is not below w_s_rad_s = "
                       f"{self.w_s_rad_s:g} (the regularisation would hide the Stribeck peak)",
                       f"w_eps_rad_s < w_s_rad_s = {self.w_s_rad_s:g} rad/s")  # fmt: skip


@dataclass(frozen=True)
class LoadParams(_Params):
    """A load on the output instead of the fixed output (SPEC section 7):
    ``J_L q_ddot = tau - b_L q_dot - k_env q + tau_d``. Off (the paper's fixed output, the limit
    ``J_L -> inf``) while ``J_L = inf``."""

    SECTION: ClassVar[str] = "load"

    J_L: float = _param(
        _INF, lo=0, hi=_INF, lo_open=True, unit="kg m^2",
        doc="load inertia at the output (inf: the output is fixed)",
    )  # fmt: skip
    """Load inertia [kg m^2]; ``inf`` keeps the output fixed."""
    b_L: float = _param(0.0, lo=0, hi=1e6, unit="Nms/rad", doc="viscous damping of the load")
    """Viscous damping of the load [Nms/rad]."""
    k_env: float = _param(
        0.0, lo=0, hi=1e9, unit="Nm/rad", doc="environment stiffness about q = 0 (0: free load)"
    )
    """Stiffness of an environment (contact) holding the load about ``q = 0`` [Nm/rad]."""
    tau_d_Nm: float = _param(
        0.0, lo=-1e6, hi=1e6, unit="Nm", doc="constant disturbance torque on the load"
    )
    """Constant disturbance torque on the load [Nm]."""

    @property
    def on(self) -> bool:
        """Whether the output drives a load."""
        return math.isfinite(self.J_L)

    def _check(self) -> None:
        if self.on:
            return
        for name in ("b_L", "k_env", "tau_d_Nm"):
            if getattr(self, name) != 0.0:
                self._fail(name, f"{getattr(self, name):g} acts on a load, but J_L = inf "
                           "(the output is fixed)", "0 unless load.J_L is finite")  # fmt: skip


@dataclass(frozen=True)
class GearboxParams(_Params):
    """Gearbox efficiency and backlash (SPEC section 7), off by default.

    The motor supplies ``tau/(n eta)`` driving the spring and receives ``tau eta/n`` back-driven
    (the switch regularised on the motor speed); a dead zone of ``backlash_deg`` lies between
    gear output and spring. Off (rigid and lossless, the paper's eq 7) while ``efficiency = 1``
    and ``backlash_deg = 0``."""

    SECTION: ClassVar[str] = "gearbox"

    efficiency: float = _param(
        1.0, lo=0, hi=1, lo_open=True,
        doc="efficiency eta in each direction of power flow (1: lossless)",
    )  # fmt: skip
    """Gearbox efficiency ``eta`` [-], ``0 < eta <= 1``; 1 is the paper's lossless gear."""
    efficiency_w_eps_rad_s: float = _param(
        0.1, lo=0, hi=1e3, lo_open=True, unit="rad/s",
        doc="motor-speed scale of the tanh that regularises the power-flow switch",
    )  # fmt: skip
    """Motor-speed scale of the regularised switch between driving and back-driven [rad/s]:
    below it the loss fades to zero at rest (see :mod:`nsea_control.model.gearbox`)."""
    backlash_deg: float = _param(
        0.0, lo=0, hi=180, hi_open=True, unit="deg",
        doc="total backlash between gear output and spring, output side (at most the spring's "
        "alpha_max)",
    )  # fmt: skip
    """Total width of the dead zone between the gear output and the spring [deg]; the encoders
    (so the controller) see the deflection with the gap included."""

    @property
    def on(self) -> bool:
        """Whether the gearbox is lossy or has backlash."""
        return self.efficiency < 1.0 or self.backlash_deg > 0.0

    @property
    def backlash(self) -> float:
        """Total backlash [rad]."""
        return math.radians(self.backlash_deg)


@dataclass(frozen=True)
class PlantParams(_Params):
    """Model mismatch (SPEC section 7): the plant's spring, when not the controllers' profile.

    The controllers believe ``[profile]``. ``profile = "model"`` (default): the plant has the
    same spring; ``"csv"``: a measured-style table ``profile_csv`` (``alpha_rad,tau_Nm`` or
    ``alpha_deg,tau_Nm``); ``"scaled"``: the ``[profile]`` torque times ``stiffness_scale``."""

    SECTION: ClassVar[str] = "plant"

    profile: str = _param(
        "model", "str", choices=("model", "csv", "scaled"),
        doc="the plant's spring: the controllers' [profile], a CSV table, or the [profile] "
        "scaled",
    )  # fmt: skip
    """Source of the plant's true spring (the controllers keep ``[profile]``)."""
    profile_csv: str | None = _param(
        None, "?str", doc="path of the plant's (alpha, tau) table (profile = 'csv'), relative "
        "to the config",
    )  # fmt: skip
    """Path of the plant's spring table (relative paths resolve against the config file)."""
    stiffness_scale: float = _param(
        1.0, lo=0, hi=1e3, lo_open=True,
        doc="factor on the [profile] torque and stiffness (profile = 'scaled')",
    )  # fmt: skip
    """Factor on the believed torque and stiffness that gives the plant's [-]."""

    @property
    def on(self) -> bool:
        """Whether the plant's spring differs from the controllers' belief."""
        return self.profile != "model"

    def _check(self) -> None:
        if self.profile == "csv" and not self.profile_csv:
            self._fail("profile_csv", "is required for profile = 'csv'", "path of an alpha,tau CSV")
        if self.profile != "csv" and self.profile_csv:
            self._fail("profile_csv", f"is used by profile = 'csv' only, got profile = "
                       f"{self.profile!r}", "absent unless profile = 'csv'")  # fmt: skip
        if self.profile != "scaled" and self.stiffness_scale != 1.0:
            self._fail("stiffness_scale", f"{self.stiffness_scale:g} is used by profile = "
                       f"'scaled' only, got profile = {self.profile!r}",
                       "1 unless profile = 'scaled'")  # fmt: skip


@dataclass(frozen=True)
class SensorsParams(_Params):
    """Encoders, torque-sensor noise and delay between the actuator and its controller.

    What the controller reads (SPEC section 7): motor and output encoders in counts per
    revolution, Gaussian noise on the torque reading (seeded), and a delay of every reading in
    whole controller samples. Off (exact sensing, the paper's model) while every field but
    ``noise_seed`` is 0. Noise and delay act at controller samples: they need
    ``controller.sampled = true``; the encoders must resolve the deflection range (a deflection
    step ``2 pi/(n motor_cpr) + 2 pi/output_cpr`` at most 1/20 of the profile's ``alpha_max``)."""

    SECTION: ClassVar[str] = "sensors"

    motor_cpr: int = _param(
        0, "int", lo=0, hi=1e9, unit="counts/rev",
        doc="motor encoder counts per motor revolution (0: the motor angle is read exactly)",
    )  # fmt: skip
    """Motor encoder resolution [counts per motor revolution]; 0 reads the angle exactly."""
    output_cpr: int = _param(
        0, "int", lo=0, hi=1e9, unit="counts/rev",
        doc="output encoder counts per output revolution (0: the output angle is read exactly)",
    )  # fmt: skip
    """Output encoder resolution [counts per output revolution]; 0 reads the angle exactly."""
    torque_noise_Nm: float = _param(
        0.0, lo=0, hi=100, unit="Nm",
        doc="standard deviation of the Gaussian noise on the torque reading at every controller "
        "sample (needs controller.sampled = true)",
    )  # fmt: skip
    """Standard deviation of the torque-reading noise [Nm]."""
    noise_seed: int = _param(
        0, "int", lo=0, hi=2**32 - 1,
        doc="seed of the noise (a run is reproducible; each scenario of a batch draws its own)",
    )  # fmt: skip
    """Seed of the torque noise [-]."""
    delay_samples: int = _param(
        0, "int", lo=0, hi=4, unit="samples",
        doc="delay of every reading in whole controller samples (needs controller.sampled = "
        "true)",
    )  # fmt: skip
    """Delay of the sensed signals [controller samples]."""
    torque_offset_Nm: float = _param(
        0.0, lo=-100, hi=100, unit="Nm",
        doc="zero error of the torque reading, added at every controller sample (needs "
        "controller.sampled = true)",
    )  # fmt: skip
    """Offset (zero error) of the torque reading [Nm]."""
    deflection_offset_rad: float = _param(
        0.0, lo=-0.05, hi=0.05, unit="rad",
        doc="zero error of the deflection reading, added to the sensed deflection",
    )  # fmt: skip
    """Offset (zero error) of the deflection reading [rad]; the controller's torque and
    stiffness estimates are its belief at the offset deflection."""

    @property
    def on(self) -> bool:
        """Whether the sensors differ from exact sensing."""
        return bool(self.motor_cpr or self.output_cpr or self.torque_noise_Nm > 0
                    or self.delay_samples or self.torque_offset_Nm
                    or self.deflection_offset_rad)  # fmt: skip


@dataclass(frozen=True)
class LQRParams(_Params):
    """LQR weights ``J = integral x'Qx + R u^2`` on the state ``x = [tau, tau_dot]``."""

    SECTION: ClassVar[str] = "lqr"

    Q: tuple = _param(
        [[1.0, 0.0], [0.0, 7e-5]],
        "matrix2",
        lo=-1e12,
        hi=1e12,
        doc="state weight on [tau, tau_dot], symmetric positive semi-definite",
    )
    """State weight, 2x2 symmetric positive semi-definite [1/Nm^2, 1/(Nm/s)^2]."""
    R: float = _param(5e-2, lo=0, hi=1e12, lo_open=True, doc="input weight")
    """Input weight [1/A^2] (or [1/Nm^2] for torque input)."""
    engine: str = _param(
        "closed-form",
        "str",
        choices=("closed-form", "python-control"),
        doc="Riccati solver of the sweep",
    )
    """Sweep engine: exact closed form of this 2x2 plant, or python-control ``lqr``."""

    def _check(self) -> None:
        Q = np.array(self.Q, dtype=float)
        scale = max(np.abs(Q).max(), 1e-300)
        if abs(Q[0, 1] - Q[1, 0]) > 1e-12 * scale:
            self._fail(
                "Q",
                f"not symmetric (Q12 = {Q[0, 1]:g}, Q21 = {Q[1, 0]:g})",
                "symmetric 2x2 with eigenvalues >= 0",
            )
        eig = np.linalg.eigvalsh(Q)
        if eig.min() < -1e-12 * scale:
            self._fail(
                "Q",
                f"not positive semi-definite (eigenvalues {eig[0]:g}, {eig[1]:g})",
                "symmetric 2x2 with eigenvalues >= 0",
            )
        if eig.max() <= 0:
            self._fail(
                "Q",
                "is zero: the LQR would not control anything",
                "symmetric 2x2 with eigenvalues >= 0, not all zero",
            )

    @property
    def Q_matrix(self) -> np.ndarray:
        """``Q`` as an array, shape (2, 2)."""
        return np.array(self.Q, dtype=float)


@dataclass(frozen=True)
class ScheduleParams(_Params):
    """Stiffness grid of the LQR sweep and the N2(k) fit to export."""

    SECTION: ClassVar[str] = "schedule"

    k_min: float = _param(
        30.0, lo=0, hi=1e9, lo_open=True, unit="Nm/rad", doc="lowest stiffness of the grid"
    )
    """Lowest stiffness of the grid [Nm/rad]."""
    k_max: float = _param(
        300.0, lo=0, hi=1e9, lo_open=True, unit="Nm/rad", doc="highest stiffness of the grid"
    )
    """Highest stiffness of the grid [Nm/rad]."""
    n_points: int = _param(100, "int", lo=2, hi=100_000_000, doc="number of grid points")
    """Number of grid points [-]."""
    spacing: str = _param("linear", "str", choices=("linear", "log"), doc="grid spacing")
    """Grid spacing between ``k_min`` and ``k_max``."""
    k_values: tuple | None = _param(
        None,
        "?floats",
        lo=0,
        hi=1e9,
        lo_open=True,
        unit="Nm/rad",
        doc="explicit grid, strictly increasing (replaces k_min/k_max/n_points)",
    )
    """Explicit stiffness grid [Nm/rad]; when given it replaces the regular grid."""
    fit: str = _param(
        "power",
        "str",
        choices=("power", "rational", "rational2", "exact", "lut"),
        doc="N2(k) law exported as nsea_N2",
    )
    """Form of the exported N2(k) law (see :mod:`nsea_control.design.schedule`)."""
    lut_points: int = _param(64, "int", lo=2, hi=65536, doc="entries of the exported lookup table")
    """Entries of the exported lookup table [-]."""

    def _check(self) -> None:
        if self.k_values is not None:
            k = np.asarray(self.k_values)
            if k.size < 2:
                self._fail(
                    "k_values",
                    f"needs at least 2 points, got {k.size}",
                    "strictly increasing list of >= 2 positive stiffnesses",
                )
            bad = np.flatnonzero(np.diff(k) <= 0)
            if bad.size:
                i = int(bad[0])
                self._fail(
                    "k_values",
                    f"not strictly increasing at index {i + 1} ({k[i]:g} then {k[i + 1]:g})",
                    "strictly increasing list of >= 2 positive stiffnesses",
                )
        elif self.k_max <= self.k_min:
            self._fail(
                "k_max",
                f"{self.k_max:g} is not above k_min = {self.k_min:g}",
                f"k_max > k_min = {self.k_min:g} Nm/rad",
            )

    def grid(self) -> np.ndarray:
        """The stiffness grid [Nm/rad], shape (n_points,)."""
        if self.k_values is not None:
            return np.asarray(self.k_values, dtype=float)
        if self.spacing == "log":
            return np.geomspace(self.k_min, self.k_max, self.n_points)
        return np.linspace(self.k_min, self.k_max, self.n_points)


@dataclass(frozen=True)
class ProfileParams(_Params):
    """Torque-deflection profile of the elastic element used by controller and simulator."""

    SECTION: ClassVar[str] = "profile"

    kind: str = _param(
        "sinh", "str", choices=("sinh", "polynomial", "table", "element"), doc="profile family"
    )
    """``sinh``: ``tau = k0 lam sinh(alpha/lam)``; ``polynomial``: odd polynomial ``coeffs``;
    ``table``: (alpha, tau) CSV ``csv``; ``element``: the magnet element of ``[element]``."""
    k0: float = _param(30.0, lo=0, hi=1e9, lo_open=True, unit="Nm/rad", doc="base stiffness (sinh)")
    """Base stiffness of the sinh profile [Nm/rad]."""
    lam: float = _param(
        0.0413, lo=0, hi=100, lo_open=True, unit="rad", doc="progression length (sinh)"
    )
    """Progression length of the sinh profile [rad]."""
    alpha_max_deg: float = _param(
        10.0,
        lo=0,
        hi=180,
        lo_open=True,
        hi_open=True,
        unit="deg",
        doc="end of the valid deflection range (sinh, polynomial)",
    )
    """Largest valid deflection [deg]."""
    coeffs: tuple | None = _param(
        None,
        "?floats",
        lo=-1e12,
        hi=1e12,
        doc="odd polynomial coefficients c1, c3, c5, ... of alpha^1, alpha^3, ...",
    )
    """Odd polynomial ``tau = sum_j coeffs[j] alpha^(2j+1)`` [Nm/rad^(2j+1)]."""
    csv: str | None = _param(
        None, "?str", doc="path of the (alpha, tau) table, relative to the config"
    )
    """Path of the table profile CSV (relative paths resolve against the config file)."""

    def _check(self) -> None:
        if self.kind == "polynomial" and not self.coeffs:
            self._fail("coeffs", "is required for kind = 'polynomial'", "list of odd coefficients")
        if self.kind == "table" and not self.csv:
            self._fail("csv", "is required for kind = 'table'", "path of an alpha,tau CSV")

    @property
    def alpha_max(self) -> float:
        """Largest valid deflection [rad]."""
        return math.radians(self.alpha_max_deg)


@dataclass(frozen=True)
class ElementParams(_Params):
    """Magnet elastic element geometry and force data (SPEC section 2)."""

    SECTION: ClassVar[str] = "element"

    shape: str = _param("box", "str", choices=("box", "arc"), doc="magnet shape")
    """Magnet shape: rectangular box or arc segment."""
    N: int = _param(3, "int", lo=1, hi=200, doc="magnet segments per half")
    """Magnet segments per half [-]."""
    alpha_max_deg: float = _param(
        10.0,
        lo=0,
        hi=180,
        lo_open=True,
        hi_open=True,
        unit="deg",
        doc="deflection at which a magnet pair touches",
    )
    """Deflection at which a pair touches [deg]."""
    R2_mm: float = _param(60.0, lo=0, hi=10_000, lo_open=True, unit="mm", doc="outer magnet radius")
    """Outer radius of the magnets [mm]."""
    R1_mm: float | None = _param(
        None,
        "?float",
        lo=0,
        hi=10_000,
        unit="mm",
        doc="inner magnet radius (default R2 - b for box)",
    )
    """Inner radius of the magnets [mm]."""
    a_mm: float | None = _param(
        None,
        "?float",
        lo=0,
        hi=10_000,
        lo_open=True,
        unit="mm",
        doc="box thickness along the magnetisation (default: largest that fits, eq 3)",
    )
    """Box thickness along the magnetisation [mm]."""
    b_mm: float | None = _param(
        None,
        "?float",
        lo=0,
        hi=10_000,
        lo_open=True,
        unit="mm",
        doc="box radial length (default R2/2)",
    )
    """Box radial length [mm]."""
    h_mm: float = _param(12.0, lo=0, hi=10_000, lo_open=True, unit="mm", doc="axial magnet height")
    """Axial height of the magnets [mm]."""
    beta_deg: float | None = _param(
        None,
        "?float",
        lo=0,
        hi=180,
        lo_open=True,
        unit="deg",
        doc="arc angle of one magnet (default beta_max, eq 1)",
    )
    """Angle of one arc magnet [deg]."""
    grade: str = _param(
        "N52",
        "str",
        choices=("N35", "N38", "N40", "N42", "N45", "N48", "N50", "N52"),
        doc="NdFeB grade (sets the remanence)",
    )
    """Magnet grade."""
    force_source: str = _param(
        "physics", "str", choices=("physics", "vendor"), doc="pair force data"
    )
    """Pair force from magnet physics or a vendor table."""
    vendor_csv: str | None = _param(
        None, "?str", doc="gap_mm,force_N table (force_source = 'vendor')"
    )
    """Vendor force table path (relative paths resolve against the config file)."""
    quoted_max_force_N: float | None = _param(
        None,
        "?float",
        lo=0,
        hi=1e7,
        lo_open=True,
        unit="N",
        doc="scale the pair force to this contact force",
    )
    """Quoted maximum repelling force the pair force is scaled to [N]."""
    density_kg_m3: float = _param(
        7500.0, lo=0, hi=30_000, lo_open=True, unit="kg/m^3", doc="magnet density (mass)"
    )
    """Magnet density, for the magnet mass [kg/m^3] (sintered NdFeB: 7500)."""

    def _check(self) -> None:
        if self.alpha_max_deg >= 180.0 / self.N:
            self._fail(
                "alpha_max_deg",
                f"{self.alpha_max_deg:g} deg leaves no room for magnets with N = {self.N}",
                f"alpha_max < pi/N = {180.0 / self.N:.6g} deg",
            )
        if self.force_source == "vendor" and not self.vendor_csv:
            self._fail(
                "vendor_csv",
                "is required for force_source = 'vendor'",
                "path of a gap_mm,force_N CSV",
            )


@dataclass(frozen=True)
class ControllerParams(_Params):
    """Torque controllers: scheduled law, fixed-gain comparisons, sampling."""

    SECTION: ClassVar[str] = "controller"

    schedule: str = _param(
        "exact",
        "str",
        choices=("exact", "fit", "lut"),
        doc="N2(k) law of the gain-scheduled controller",
    )
    """N2(k) law used by the scheduled controller in simulation."""
    k_low: float = _param(
        30.0, lo=0, hi=1e9, lo_open=True, unit="Nm/rad", doc="design stiffness of 'low'"
    )
    """Design stiffness of the fixed-gain ``low`` controller [Nm/rad]."""
    k_high: float = _param(
        300.0, lo=0, hi=1e9, lo_open=True, unit="Nm/rad", doc="design stiffness of 'high'"
    )
    """Design stiffness of the fixed-gain ``high`` controller [Nm/rad]."""
    sampled: bool = _param(False, "bool", doc="simulate a sampled controller")
    """Simulate the sampled (discrete, ZOH) controller instead of the continuous one."""
    rate_hz: float = _param(
        200.0, lo=0, hi=1e6, lo_open=True, unit="Hz", doc="controller rate when sampled"
    )
    """Controller rate of the sampled controller [Hz]."""
    derivative_filter_hz: float = _param(
        50.0,
        lo=0,
        hi=1e6,
        lo_open=True,
        unit="Hz",
        doc="cut-off of the torque-rate filter when sampled",
    )
    """First-order filter cut-off on the torque-rate estimate of the sampled controller [Hz]."""
    current_limit_A: float = _param(
        _INF, lo=0, hi=_INF, lo_open=True, unit="A", doc="motor current limit (inf: none)"
    )
    """Motor current saturation [A]."""
    design: str = _param(
        "continuous",
        "str",
        choices=("continuous", "lqrd", "dlqr"),
        doc="gain design: continuous LQR of eq 8, or sampled-data LQR of eq 8 held by ZOH at "
        "rate_hz ('lqrd': the continuous cost over each sample, as MATLAB's lqrd; 'dlqr': Q, R "
        "per sample); nsea gains --discrete exports it ('lqrd' when 'continuous')",
    )
    """Gain design: the continuous LQR, or the discrete (sampled-data) LQR at ``rate_hz`` by
    ``"lqrd"`` (exact discrete equivalent of the continuous cost) or ``"dlqr"`` (the
    continuous weights per sample); see :mod:`nsea_control.design.discrete`."""
    delay_samples: int = _param(
        0,
        "int",
        lo=0,
        hi=1,
        unit="samples",
        doc="computation delay the discrete design accounts for (1: the command of a sample "
        "is applied at the next one)",
    )
    """Samples of computation delay in the discrete design, 0 or 1 [samples]."""


@dataclass(frozen=True)
class SimulationParams(_Params):
    """Numerical settings of the non-linear simulator."""

    SECTION: ClassVar[str] = "simulation"

    dt_s: float = _param(1e-4, lo=0, hi=1e-2, lo_open=True, unit="s", doc="fixed integration step")
    """Fixed integration step [s]."""
    settle_periods: int = _param(
        4, "int", lo=1, hi=1000, doc="sine periods discarded before the fundamental is read"
    )
    """Periods simulated before the steady-state periods of a sine test [-]."""
    measure_periods: int = _param(
        2, "int", lo=1, hi=1000, doc="sine periods the fundamental is read from"
    )
    """Steady-state periods analysed in a sine test [-]."""
    method: str = _param(
        "rk4", "str", choices=("rk4", "solve_ivp"), doc="integrator (solve_ivp: scipy reference)"
    )
    """Integrator: batch fixed-step RK4, or the scipy ``solve_ivp`` reference (slow)."""
    steps_per_period: int = _param(
        200, "int", lo=20, hi=1_000_000, doc="least integration steps per sine period"
    )
    """Fewest integration steps per period of a sine test [-]."""
    sine_max_dt_s: float = _param(
        4e-3, lo=0, hi=1e-1, lo_open=True, unit="s", doc="largest integration step of sine tests"
    )
    """Largest integration step of a sine test [s] (bounds the step at low frequencies)."""
    time_budget_s: float = _param(
        600.0,
        lo=0,
        hi=1e7,
        lo_open=True,
        unit="s",
        doc="refuse a simulation estimated to need more compute time than this",
    )
    """Largest estimated compute time of one simulation batch [s]; a run above it is refused
    before it starts, naming the field that makes it long."""


@dataclass(frozen=True)
class StepParams(_Params):
    """Step-response experiment (SPEC section 5)."""

    SECTION: ClassVar[str] = "experiments.step"

    levels_Nm: tuple = _param(
        [[0.0, 1.0], [4.0, 5.0], [9.0, 10.0]],
        "pairs",
        lo=-1e6,
        hi=1e6,
        unit="Nm",
        doc="(from, to) torque pairs",
    )
    """Torque steps as (from, to) pairs [Nm]."""
    t_step_s: float = _param(0.05, lo=0, hi=1e3, unit="s", doc="time of the step")
    """Time of the step [s]."""
    duration_s: float = _param(0.6, lo=0, hi=1e3, lo_open=True, unit="s", doc="simulated time")
    """Length of each simulation [s]."""
    controllers: tuple = _param(
        ["gs", "low", "high"], "strs", choices=("gs", "low", "high"), doc="controllers to compare"
    )
    """Controllers to compare: gain-scheduled, fixed low-k, fixed high-k."""

    def _check(self) -> None:
        if not self.levels_Nm:
            self._fail("levels_Nm", "is empty", "list of [from, to] torque pairs")
        if not self.controllers:
            self._fail("controllers", "is empty", "non-empty subset of 'gs', 'low', 'high'")
        if self.t_step_s >= self.duration_s:
            self._fail(
                "t_step_s",
                f"{self.t_step_s:g} is not before duration_s = {self.duration_s:g}",
                f"0 <= t_step_s < {self.duration_s:g} s",
            )


@dataclass(frozen=True)
class _SweepParams(_Params):
    """Shared frequency-grid fields and checks of the sine experiments."""

    def _check(self) -> None:
        if self.f_max_hz <= self.f_min_hz:  # type: ignore[attr-defined]
            self._fail(
                "f_max_hz",
                f"{self.f_max_hz:g} is not above f_min_hz = "  # type: ignore[attr-defined]
                f"{self.f_min_hz:g}",
                f"f_max_hz > {self.f_min_hz:g} Hz",
            )  # type: ignore[attr-defined]
        decades = math.log10(self.f_max_hz / self.f_min_hz)  # type: ignore[attr-defined]
        if decades / (self.n_freqs - 1) > 1.0 + 1e-9:  # type: ignore[attr-defined]
            # a crossing or a peak between frequencies further apart is interpolated, not found
            self._fail(
                "n_freqs",
                f"{self.n_freqs} puts the test frequencies "  # type: ignore[attr-defined]
                f"{10.0 ** (decades / (self.n_freqs - 1)):.3g}x apart over "  # type: ignore[attr-defined]
                f"{self.f_min_hz:g}-{self.f_max_hz:g} Hz",  # type: ignore[attr-defined]
                f"n_freqs >= {1 + math.ceil(decades - 1e-9)}: at most a decade between test "
                "frequencies",
            )

    def freqs(self) -> np.ndarray:
        """Log-spaced test frequencies [Hz], shape (n_freqs,)."""
        return np.geomspace(self.f_min_hz, self.f_max_hz, self.n_freqs)  # type: ignore[attr-defined]


@dataclass(frozen=True)
class TrackingParams(_SweepParams):
    """Torque-tracking frequency response (SPEC section 5)."""

    SECTION: ClassVar[str] = "experiments.tracking"

    offsets_Nm: tuple = _param(
        [0.0, 9.0], "floats", lo=-1e6, hi=1e6, unit="Nm", doc="torque offsets"
    )
    """Torque offsets of the sine reference [Nm]."""
    amplitude_Nm: float = _param(1.0, lo=0, hi=1e6, lo_open=True, unit="Nm", doc="sine amplitude")
    """Amplitude of the sine reference [Nm]."""
    f_min_hz: float = _param(0.5, lo=0, hi=1e5, lo_open=True, unit="Hz", doc="lowest frequency")
    """Lowest test frequency [Hz]."""
    f_max_hz: float = _param(60.0, lo=0, hi=1e5, lo_open=True, unit="Hz", doc="highest frequency")
    """Highest test frequency [Hz]."""
    n_freqs: int = _param(30, "int", lo=2, hi=10_000, doc="number of log-spaced frequencies")
    """Number of log-spaced test frequencies [-]."""


@dataclass(frozen=True)
class TransparencyParams(_SweepParams):
    """Transparency: constant torque reference, imposed output motion (SPEC section 5)."""

    SECTION: ClassVar[str] = "experiments.transparency"

    tau_refs_Nm: tuple = _param(
        [0.0, 9.0], "floats", lo=-1e6, hi=1e6, unit="Nm", doc="torque references"
    )
    """Constant torque references [Nm]."""
    velocity_amplitude_rad_s: float = _param(
        0.5,
        lo=0,
        hi=1e4,
        lo_open=True,
        unit="rad/s",
        doc="amplitude of the imposed output velocity",
    )
    """Amplitude of the imposed sinusoidal output velocity [rad/s]."""
    f_min_hz: float = _param(0.5, lo=0, hi=1e5, lo_open=True, unit="Hz", doc="lowest frequency")
    """Lowest test frequency [Hz]."""
    f_max_hz: float = _param(30.0, lo=0, hi=1e5, lo_open=True, unit="Hz", doc="highest frequency")
    """Highest test frequency [Hz]."""
    n_freqs: int = _param(25, "int", lo=2, hi=10_000, doc="number of log-spaced frequencies")
    """Number of log-spaced test frequencies [-]."""


SPREAD_SUPPORT = {"uniform": 1.0, "normal": 3.0}
"""Half-width of the standard draw of ``[uncertainty] distribution`` (a normal one is truncated at
3 standard deviations)."""


@dataclass(frozen=True)
class UncertaintyParams(_Params):
    """Parameter spread of the Monte Carlo study (``nsea montecarlo``): each factor multiplies the
    nominal value of the plant; the controller stays the nominal design (what is flashed)."""

    SECTION: ClassVar[str] = "uncertainty"

    distribution: str = _param(
        "uniform",
        "str",
        choices=("uniform", "normal"),
        doc="uniform: factor 1 + rel U(-1, 1); normal: 1 + rel N(0, 1) truncated at 3 sd",
    )
    """Shape of every spread: ``uniform`` on ``1 +- rel``, or ``normal`` with relative standard
    deviation ``rel`` truncated at 3 standard deviations."""
    I_m_rel: float = _param(0.0, lo=0, hi=1, hi_open=True, doc="relative spread of I_m")
    """Relative spread of the motor inertia ``I_m`` [-]."""
    R_m_rel: float = _param(0.0, lo=0, hi=1, hi_open=True, doc="relative spread of R_m")
    """Relative spread of the motor damping ``R_m`` [-]."""
    g_m_rel: float = _param(0.0, lo=0, hi=1, hi_open=True, doc="relative spread of g_m")
    """Relative spread of the torque constant ``g_m`` [-]."""
    profile_scale_rel: float = _param(
        0.0, lo=0, hi=1, hi_open=True, doc="relative spread of the plant's spring torque"
    )
    """Relative spread of a factor on the plant's spring torque (and stiffness) [-]: magnet
    remanence and gap errors; the controller keeps the nominal profile (a model mismatch)."""
    friction_rel: float = _param(
        0.0, lo=0, hi=1, hi_open=True,
        doc="relative spread of the Coulomb and Stribeck friction torques",
    )  # fmt: skip
    """Relative spread of one factor on ``[friction] tau_c_Nm`` and ``tau_s_Nm`` [-] (needs
    them above 0)."""
    remanence_rel: float = _param(
        0.0, lo=0, hi=1, hi_open=True, doc="relative spread of the magnets' remanence"
    )
    """Relative spread of the magnets' remanence ``B_r`` [-]: repelling magnets push with the
    product of their remanences, so the spring torque (and stiffness) scales with the factor
    squared, on top of ``profile_scale_rel``."""
    delay_samples_max: int = _param(
        0, "int", lo=0, hi=4, doc="reading delay drawn per sample, uniform on 0..this [samples]"
    )
    """Largest delay of the sensors' readings [controller samples]: each sample's delay is a
    whole number drawn uniformly from ``0 .. delay_samples_max`` (needs a sampled controller)."""
    torque_offset_Nm: float = _param(
        0.0, lo=0, hi=10, unit="Nm",
        doc="spread of the torque reading's offset: uniform on +-this, or normal with this sd "
        "(needs a sampled controller)",
    )  # fmt: skip
    """Spread of the torque sensor's zero error [Nm], added to ``[sensors] torque_offset_Nm``:
    uniform on ``+-torque_offset_Nm`` or normal with that standard deviation (truncated at 3
    sd); it enters the torque reading at every controller sample (needs a sampled
    controller)."""
    deflection_offset_rad: float = _param(
        0.0, lo=0, hi=0.05, unit="rad",
        doc="spread of the deflection reading's offset: uniform on +-this, or normal with this "
        "sd",
    )  # fmt: skip
    """Spread of the deflection sensor's (encoders') zero error [rad], added to ``[sensors]
    deflection_offset_rad`` (uniform or normal like ``torque_offset_Nm``); the controller's
    torque and stiffness estimates are its belief at the offset deflection. Its support must
    stay within a quarter of the spring's range ``alpha_max``."""
    gap_offset_mm: float = _param(
        0.0, lo=0, hi=5, unit="mm",
        doc="spread of the magnets' position error as an offset of every pair's gap: uniform on "
        "+-this, or normal with this sd (needs [profile] kind = 'element')",
    )  # fmt: skip
    """Spread of the magnets' position error [mm], as one offset added to the gap of every
    repelling pair (both sides): uniform on ``+-gap_offset_mm`` or normal with that standard
    deviation. Each sample's spring is the slice model of the ``[element]`` with its offset
    (:func:`~nsea_control.element.gap_offset_profiles`): a positive offset keeps the faces
    apart (softer), a negative one closes them before ``alpha_max`` (stiffer, shorter range;
    the support must keep at least half the range). Needs ``[profile] kind = "element"`` and
    the plant's spring the element (``[plant] profile = "model"``)."""
    max_overshoot_pct: float = _param(20.0, lo=0, hi=1e3, unit="%", doc="yield: largest overshoot")
    """Yield limit: largest overshoot of any step [%]."""
    max_settling_time_s: float = _param(
        0.2, lo=0, hi=1e3, lo_open=True, unit="s", doc="yield: longest 2 % settling time"
    )
    """Yield limit: longest 2 % settling time of any step [s]."""
    max_steady_state_error_Nm: float = _param(
        0.05, lo=0, hi=1e3, unit="Nm", doc="yield: largest steady-state error"
    )
    """Yield limit: largest steady-state error of any step [Nm]."""
    min_bandwidth_hz: float = _param(
        0.0, lo=0, hi=1e5, unit="Hz",
        doc="yield: least -3 dB torque bandwidth at every preload (bode study; 0: no limit)",
    )  # fmt: skip
    """Yield limit of the bode study (``--studies step,bode``): least -3 dB torque-tracking
    bandwidth of every controller at every ``[experiments.tracking]`` offset [Hz]; 0 sets no
    limit."""
    chunk_samples: int = _param(
        256, "int", lo=1, hi=1_000_000, doc="samples per chunk of work (one compiled batch each)"
    )
    """Samples per chunk: each chunk is one compiled batch of ``samples x levels x controllers``
    scenarios, the unit a worker runs and the run stores (``--resume``)."""

    @property
    def support(self) -> float:
        """Half-width of the standard draw's support [-]: 1 (uniform), 3 (normal, truncated at
        3 sd); a spread ``x`` reaches ``x`` times this."""
        return SPREAD_SUPPORT[self.distribution]

    def _check(self) -> None:
        reach = self.support
        for name in ("I_m_rel", "R_m_rel", "g_m_rel", "profile_scale_rel", "friction_rel",
                     "remanence_rel"):  # fmt: skip
            rel = getattr(self, name)
            if reach * rel >= 1.0:
                self._fail(
                    name,
                    f"{rel:g} puts zero or negative values in the support of the "
                    f"{self.distribution} distribution (factor 1 - {reach:g} x {rel:g})",
                    f"0 <= {name} < {1 / reach:.4g} for {self.distribution}",
                )


_REQUIREMENT_KEYS = (
    "torque_range_Nm",
    "min_base_stiffness_Nm_per_rad",
    "min_deflection_deg",
    "max_R2_mm",
    "h_mm",
    "max_h_mm",
    "max_magnet_volume_mm3",
    "min_bandwidth_hz",
    "max_transparency_error_Nm",
)
"""The keys of ``[requirements]`` that state a requirement (the others qualify one)."""


@dataclass(frozen=True)
class RequirementsParams(_Params):
    """What a magnet-spring design must achieve (``nsea design``): every key optional, at least
    one requirement; a requirements file is a config plus this section."""

    SECTION: ClassVar[str] = "requirements"

    torque_range_Nm: float | None = _param(
        None, "?float", lo=0, hi=1e6, lo_open=True, unit="Nm",
        doc="torque the element reaches both ways: peak torque tau(alpha_max) >= this",
    )  # fmt: skip
    """Symmetric torque range ``+-torque_range_Nm``: the element's peak torque (at contact,
    ``tau(alpha_max)``) must reach it [Nm]."""
    min_base_stiffness_Nm_per_rad: float | None = _param(
        None, "?float", lo=0, hi=1e9, lo_open=True, unit="Nm/rad",
        doc="least base stiffness k0 = k(0)",
    )  # fmt: skip
    """Least base stiffness ``k0 = k(0)`` [Nm/rad]."""
    min_deflection_deg: float | None = _param(
        None, "?float", lo=0, hi=90, lo_open=True, unit="deg",
        doc="least deflection range alpha_max",
    )  # fmt: skip
    """Least deflection range ``alpha_max`` [deg]."""
    max_R2_mm: float | None = _param(
        None, "?float", lo=0, hi=10_000, lo_open=True, unit="mm", doc="largest outer radius R2"
    )
    """Largest outer magnet radius ``R2`` [mm] (the element's size)."""
    h_mm: float | None = _param(
        None, "?float", lo=0, hi=10_000, lo_open=True, unit="mm",
        doc="axial height the magnets must have (a catalogue side of this length, within 0.01 mm)",
    )  # fmt: skip
    """Axial height of the magnets [mm]: only a catalogue block with a side of this length
    (within 0.01 mm), placed axially, meets it."""
    max_h_mm: float | None = _param(
        None, "?float", lo=0, hi=10_000, lo_open=True, unit="mm",
        doc="largest axial magnet height",
    )  # fmt: skip
    """Largest axial magnet height [mm]."""
    max_magnet_volume_mm3: float | None = _param(
        None, "?float", lo=0, hi=1e12, lo_open=True, unit="mm^3",
        doc="largest volume of all magnets of the element together (4N boxes)",
    )  # fmt: skip
    """Largest total magnet volume, all ``4N`` boxes [mm^3]."""
    min_bandwidth_hz: float | None = _param(
        None, "?float", lo=0, hi=1e5, lo_open=True, unit="Hz",
        doc="least small-signal torque bandwidth (-3 dB, output fixed, gain-scheduled LQR) at "
        "every preload of bandwidth_preloads_Nm",
    )  # fmt: skip
    """Least -3 dB torque bandwidth of the linearised gain-scheduled loop (output fixed) at
    every preload of ``bandwidth_preloads_Nm`` [Hz]."""
    bandwidth_preloads_Nm: tuple | None = _param(
        None, "?floats", lo=0, hi=1e6, unit="Nm",
        doc="preloads at which the bandwidth is required (default [0])",
    )  # fmt: skip
    """Torque preloads of the bandwidth requirement [Nm] (default ``[0]``)."""
    max_transparency_error_Nm: float | None = _param(
        None, "?float", lo=0, hi=1e6, lo_open=True, unit="Nm",
        doc="largest torque error amplitude under imposed output motion at "
        "transparency_preload_Nm, transparency_frequency_hz and transparency_velocity_rad_s",
    )  # fmt: skip
    """Largest amplitude of the torque error ``tau - tau_ref`` when the output is moved with a
    sinusoidal velocity (linearised loop; the transparency study of SPEC section 5) [Nm]."""
    transparency_preload_Nm: float = _param(
        0.0, lo=0, hi=1e6, unit="Nm", doc="constant torque reference of the transparency test"
    )
    """Constant torque reference of the transparency requirement ("at low torque") [Nm]."""
    transparency_frequency_hz: float = _param(
        5.0, lo=0, hi=1e5, lo_open=True, unit="Hz", doc="frequency of the imposed output velocity"
    )
    """Frequency of the imposed output velocity [Hz]."""
    transparency_velocity_rad_s: float | None = _param(
        None, "?float", lo=0, hi=1e4, lo_open=True, unit="rad/s",
        doc="amplitude of the imposed output velocity (default "
        "experiments.transparency.velocity_amplitude_rad_s)",
    )  # fmt: skip
    """Amplitude of the imposed output velocity [rad/s]."""
    volume_weight: float = _param(
        0.5, lo=0, hi=1,
        doc="ranking: 1 ranks by magnet volume alone, 0 by the smallest relative margin alone",
    )  # fmt: skip
    """Weight of the magnet volume against the requirement margins in the ranking [-]."""

    def _check(self) -> None:
        if all(getattr(self, k) is None for k in _REQUIREMENT_KEYS):
            self._fail(
                "",
                "states no requirement",
                "at least one of " + ", ".join(_REQUIREMENT_KEYS),
            )
        if self.bandwidth_preloads_Nm is not None and not self.bandwidth_preloads_Nm:
            self._fail("bandwidth_preloads_Nm", "is empty", "a list of preloads >= 0 Nm")

    def _fail(self, name: str, problem: str, allowed: str = "") -> None:
        raise ConfigError(f"{self.SECTION}.{name}" if name else self.SECTION, problem, allowed)

    @property
    def stated(self) -> tuple[str, ...]:
        """The requirement keys this section states, in the order of the field list."""
        return tuple(k for k in _REQUIREMENT_KEYS if getattr(self, k) is not None)

    @property
    def preloads(self) -> tuple[float, ...]:
        """Preloads of the bandwidth requirement [Nm] (``(0.0,)`` unless given)."""
        return self.bandwidth_preloads_Nm if self.bandwidth_preloads_Nm else (0.0,)


@dataclass(frozen=True)
class SearchParams(_Params):
    """The design space of ``nsea design``: segment counts, deflection ranges, radii, grades."""

    SECTION: ClassVar[str] = "search"

    N_values: tuple = _param(
        [2.0, 3.0, 4.0, 5.0, 6.0, 8.0], "floats", lo=1, hi=200,
        doc="segment counts per half to try (whole numbers)",
    )  # fmt: skip
    """Segment counts per half [-]."""
    alpha_max_deg_values: tuple = _param(
        [6.0, 8.0, 10.0, 12.0, 15.0, 20.0], "floats", lo=0, hi=90, lo_open=True, unit="deg",
        doc="deflection ranges alpha_max to try (pairs with no room for magnets are skipped)",
    )  # fmt: skip
    """Deflection ranges ``alpha_max`` [deg]; one with ``alpha_max >= 180/N`` is skipped."""
    R2_step_mm: float = _param(
        5.0, lo=0, hi=1000, lo_open=True, unit="mm",
        doc="grid of the outer radius: multiples of this, from the smallest that fits (eq 3)",
    )  # fmt: skip
    """Outer radii are multiples of this, from the smallest one at which the two boxes of a
    segment fit (eq 3, ``R2 >= b + a / tan(beta/2)``) [mm]."""
    R2_steps: int = _param(4, "int", lo=1, hi=100, doc="outer radii tried per magnet and angle")
    """Outer radii per (magnet, N, alpha_max) [-]."""
    grades: tuple | None = _param(
        None, "?strs", choices=("N35", "N38", "N40", "N42", "N45", "N48", "N50", "N52"),
        doc="grades to try (default: every grade the catalogue lists for a size)",
    )  # fmt: skip
    """Grades to try; a catalogue size offered in none of them is left out."""
    force_scale: float = _param(
        1.0, lo=0, hi=10, lo_open=True,
        doc="factor on the physics pair force of every magnet (e.g. a vendor's quoted force over "
        "the model's); the designs written carry it as quoted_max_force_N",
    )  # fmt: skip
    """Factor on the physics (Akoun & Yonnet) pair force of every catalogue magnet [-]."""

    def _check(self) -> None:
        for name in ("N_values", "alpha_max_deg_values"):
            if not getattr(self, name):
                self._fail(name, "is empty", "a non-empty list")
        for i, v in enumerate(self.N_values):
            if v != round(v):
                self._fail(f"N_values[{i}]", f"{v:g} is not a whole number", "integers >= 1")
        if self.grades is not None and not self.grades:
            self._fail("grades", "is empty", "a non-empty list of grades")

    @property
    def N(self) -> tuple[int, ...]:
        """``N_values`` as sorted unique integers."""
        return tuple(sorted({int(v) for v in self.N_values}))


SECTIONS: dict[str, tuple[str, type[_Params]]] = {
    "actuator": ("actuator", ActuatorParams),
    "motor": ("motor", MotorParams),
    "drive": ("drive", DriveParams),
    "thermal": ("thermal", ThermalParams),
    "friction": ("friction", FrictionParams),
    "load": ("load", LoadParams),
    "gearbox": ("gearbox", GearboxParams),
    "sensors": ("sensors", SensorsParams),
    "lqr": ("lqr", LQRParams),
    "schedule": ("schedule", ScheduleParams),
    "profile": ("profile", ProfileParams),
    "plant": ("plant", PlantParams),
    "element": ("element", ElementParams),
    "controller": ("controller", ControllerParams),
    "simulation": ("simulation", SimulationParams),
    "experiments.step": ("step", StepParams),
    "experiments.tracking": ("tracking", TrackingParams),
    "experiments.transparency": ("transparency", TransparencyParams),
    "uncertainty": ("uncertainty", UncertaintyParams),
    "requirements": ("requirements", RequirementsParams),
    "search": ("search", SearchParams),
}
"""Config section name -> (attribute of :class:`Config`, parameter class)."""


@dataclass(frozen=True)
class Config:
    """A whole configuration: one validated parameter set per section.

    ``Config()`` is the paper's simulation setup. Load files with
    :func:`nsea_control.load_config`.
    """

    actuator: ActuatorParams = field(default_factory=ActuatorParams)
    """Motor and gearbox."""
    motor: MotorParams = field(default_factory=MotorParams)
    """Motor electrics (example values by default; used by a current-loop drive)."""
    drive: DriveParams = field(default_factory=DriveParams)
    """Motor drive (an ideal current source by default)."""
    thermal: ThermalParams = field(default_factory=ThermalParams)
    """Two-node thermal model of the motor (example values by default)."""
    friction: FrictionParams = field(default_factory=FrictionParams)
    """Motor-side Coulomb and Stribeck friction (off by default)."""
    load: LoadParams = field(default_factory=LoadParams)
    """Load on the output (off by default: the output is fixed)."""
    gearbox: GearboxParams = field(default_factory=GearboxParams)
    """Gearbox efficiency and backlash (off by default: rigid and lossless)."""
    sensors: SensorsParams = field(default_factory=SensorsParams)
    """Encoders, torque noise and delay (off by default: exact sensing)."""
    lqr: LQRParams = field(default_factory=LQRParams)
    """LQR weights and engine."""
    schedule: ScheduleParams = field(default_factory=ScheduleParams)
    """Stiffness grid and exported fit."""
    profile: ProfileParams = field(default_factory=ProfileParams)
    """Element torque profile."""
    plant: PlantParams = field(default_factory=PlantParams)
    """The plant's spring when it differs from the profile (off by default: model mismatch)."""
    element: ElementParams | None = None
    """Magnet element, present when the config has an ``[element]`` section."""
    controller: ControllerParams = field(default_factory=ControllerParams)
    """Controllers."""
    simulation: SimulationParams = field(default_factory=SimulationParams)
    """Simulator settings."""
    step: StepParams = field(default_factory=StepParams)
    """Step experiment."""
    tracking: TrackingParams = field(default_factory=TrackingParams)
    """Tracking (Bode) experiment."""
    transparency: TransparencyParams = field(default_factory=TransparencyParams)
    """Transparency experiment."""
    uncertainty: UncertaintyParams = field(default_factory=UncertaintyParams)
    """Parameter spread of the Monte Carlo study."""
    requirements: RequirementsParams | None = None
    """Requirements of a design search (``nsea design``), when the config has the section."""
    search: SearchParams | None = None
    """Design space of a design search, when the config has the section (else its defaults)."""
    source: str = "<defaults>"
    """File the config was read from, with the ``--set`` overrides applied to it if any."""
    name: str = "defaults"
    """Short name (file stem)."""
    file: str = ""
    """Path of the config file alone ("" for ``Config()``)."""
    overrides: tuple[str, ...] = ()
    """The ``--set`` items (``section.key=value``) applied on top of the file."""

    def origin(self, key: str) -> str:
        """What an error about field ``key`` (``"lqr.R"``) names as its source.

        ``"--set"`` when an override set that field, else the config file (or ``source`` for a
        config built in Python).

        Examples
        --------
        >>> Config(file="c.toml", overrides=("lqr.R=1",)).origin("lqr.R")
        '--set'
        >>> Config(file="c.toml", overrides=("lqr.R=1",)).origin("lqr.Q")
        'c.toml'
        """
        field_key = key.split("[")[0].strip()
        for item in self.overrides:
            dotted = item.partition("=")[0].strip()
            if dotted == field_key or field_key.startswith(dotted + "."):
                return "--set"
        return self.file or self.source

    def to_dict(self) -> dict[str, Any]:
        """Nested plain dict in config-file layout (``experiments.step`` nested), for provenance."""
        out: dict[str, Any] = {}
        for path, (attr, _cls) in SECTIONS.items():
            section = getattr(self, attr)
            if section is None:
                continue
            node = out
            *parents, last = path.split(".")
            for p in parents:
                node = node.setdefault(p, {})
            node[last] = section.to_dict()
        return out


def check_hardware(config: Config) -> None:
    """Refuse hardware whose parts cannot work together (one :class:`ConfigError` naming the
    field, the bound and where it came from).

    With a current-loop drive: the control input must be the current; the drive's current limit
    must be one the bus can drive through the winding at rest (``V_bus / R_w``); the current loop
    must run at least as fast as a sampled torque controller.

    Examples
    --------
    >>> cfg = Config(drive=DriveParams(kind="current_loop", current_limit_A=100.0))
    >>> check_hardware(cfg)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    nsea_control.exceptions.ConfigError: <defaults>: drive.current_limit_A: 100 A is above ...
    """
    d, m, c = config.drive, config.motor, config.controller
    if not d.on:
        return

    def refuse(key: str, problem: str, allowed: str) -> None:
        raise ConfigError(key, problem, allowed, config.source)

    if config.actuator.input != "current":
        refuse("actuator.input",
               f"{config.actuator.input!r}: a current-loop drive takes a current command",
               "'current' with drive.kind = 'current_loop'")  # fmt: skip
    stall = m.V_bus / m.R_w
    if math.isfinite(d.current_limit_A) and d.current_limit_A > stall:
        refuse(
            "drive.current_limit_A",
            f"{d.current_limit_A:g} A is above what motor.V_bus / "
            f"motor.R_w = {stall:.4g} A can drive",
            f"current_limit_A <= {stall:.4g} A",
        )
    if not c.sampled:
        return
    if d.rate_hz < c.rate_hz:
        refuse("drive.rate_hz", f"{d.rate_hz:g} Hz: the current loop is slower than the torque "
               f"controller (controller.rate_hz = {c.rate_hz:g} Hz)",
               f"rate_hz >= {c.rate_hz:g} Hz")  # fmt: skip
    ratio = d.rate_hz / c.rate_hz
    if abs(ratio - round(ratio)) > 1e-9 * ratio:
        refuse("drive.rate_hz", f"{d.rate_hz:g} Hz is not a whole multiple of controller.rate_hz "
               f"= {c.rate_hz:g} Hz (the two loops share one clock)",
               f"rate_hz = m x {c.rate_hz:g} Hz, m = 1, 2, ...")  # fmt: skip


def require_config(config: Any, name: str = "config") -> Config:
    """``config`` itself if it is a :class:`Config`, else a :class:`ConfigError` saying how.

    The numerics take :class:`Config` objects only (they never read files); a path or a shipped
    name is resolved by :func:`nsea_control.load_config` or the factories of
    :mod:`nsea_control.build`.

    Examples
    --------
    >>> require_config("paper_sim")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    nsea_control.exceptions.ConfigError: argument: config: expected a Config, got str ...
    """
    if isinstance(config, Config):
        return config
    shown = f" {config!r}" if isinstance(config, str) else ""
    example = repr(config) if isinstance(config, str) else "'paper_sim'"
    raise ConfigError(
        name,
        f"expected a Config, got {type(config).__name__}{shown}",
        f"a Config; load a file or shipped name with nsea_control.load_config({example})",
        "argument",
    )
