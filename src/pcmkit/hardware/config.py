"""Hardware files: per-axis calibration and connection of the motor controllers (TOML).

A hardware file says how the design's inputs map onto the controllers of a real robot: one
``[[axes]]`` table per actuator, in the design's order, optionally completed by an
``[axis_defaults]`` table whose fields apply to every axis that does not set them::

    design = "keops-delta"            # optional: the design this file is for (checked)
    controller = "dryve-d1"           # the only controller so far
    timeout_s = 0.5                   # reply timeout of one request, s (0 < t <= 10)
    poll_interval_s = 0.02            # position/health polling while waiting, s
    ack_timeout_s = 1.0               # wait for a controller to acknowledge a set-point, s
    write_software_limits = false     # also write the limits to the controllers (0x607B)

    [axis_defaults]
    units_per_metre = 100000.0        # controller position units per metre (the feed)
    direction = 1                     # +1: units grow with the input; -1: they decrease
    zero_offset = 0.0                 # the input (m) at controller position 0 after homing
    homing_method = 17                # CiA 402 homing method (0x6098): 1..35 or 37
    homing_speed = 0.01               # m/s, search for the switch (0x6099:1)

    [[axes]]
    name = "guide 1"                  # optional; must equal the design's actuator name
    host = "192.168.1.11"             # optional here; --hosts gives or overrides it

Per-axis fields (units are the design's input units: m, or rad for rotary arms):

==========================  =========================================================
``units_per_metre``         controller units per metre, > 0 (linear inputs); or
``units_per_rad``           controller units per radian, > 0 (rotary inputs)
``direction``               1 or -1 (default 1)
``zero_offset``             input at controller position 0 (default 0)
``homing_method``           CiA 402 method, 1..35 or 37 (required)
``homing_speed``            search speed, > 0, at most max_speed (default max_speed/10)
``homing_zero_speed``       zero-search speed (0x6099:2), default homing_speed / 2
``homing_acceleration``     (0x609A) > 0, at most max_acceleration (default the latter)
``homing_timeout_s``        0 < t <= 600 (default 60)
``max_speed``               optional, > 0: lowers the design's, or gives a missing one
``max_acceleration``        optional, > 0: same
``quick_stop_deceleration`` optional, > 0 (0x6085; default max_acceleration)
``limits``                  optional [lower, upper] within the design's stroke
``position_window``         |reported - target| accepted as reached, 0 < w <= 0.05
                            (default 0.0005)
``feed_constant``           optional [feed, shaft revolutions] expected in 0x6092:1/2;
                            the driver refuses a controller that reports other values
``host``, ``port``          controller address (port default 502)
``unit_id``                 Modbus unit identifier 0..255 (default 0)
==========================  =========================================================

Every problem is reported as ``"<file>: <field path>: <problem>"`` like the design files
(:class:`HardwareError` is a :class:`~pcmkit.DesignError`); unknown keys, wrong types,
NaN/inf and out-of-range values are errors, nothing is clamped or dropped.

Examples
--------
>>> text = '''
... [axis_defaults]
... units_per_metre = 100000.0
... homing_method = 17
... [[axes]]
... [[axes]]
... direction = -1
... [[axes]]
... '''
>>> hw = loads_hardware(text, "rig.toml")
>>> len(hw.axes), hw.axes[1].direction, hw.axes[0].to_counts(0.3)
(3, -1, 30000.0)
>>> loads_hardware("[[axes]]\\nunits_per_metre = -1\\nhoming_method = 17", "rig.toml")
Traceback (most recent call last):
...
pcmkit.hardware.config.HardwareError: rig.toml: axes[0].units_per_metre: must be > 0, got -1
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, Strict, ValidationError

from ..design.schema import DesignError

__all__ = [
    "CONTROLLERS",
    "HOMING_METHODS",
    "AxisCalibration",
    "HardwareConfig",
    "HardwareError",
    "hardware_template",
    "load_hardware",
    "loads_hardware",
]

#: Controllers a hardware file may name.
CONTROLLERS = ("dryve-d1",)
#: CiA 402 homing methods (object 0x6098) accepted in a hardware file.
HOMING_METHODS = tuple(list(range(1, 36)) + [37])
_INT32 = 2**31 - 1


class HardwareError(DesignError):
    """A hardware file is invalid or does not fit the design.

    One line per problem, ``"<file>: <field path>: <problem>"`` (see
    :class:`pcmkit.DesignError`).

    Examples
    --------
    >>> print(HardwareError("rig.toml", [("axes[0].direction", "must be 1 or -1, got 0")]))
    rig.toml: axes[0].direction: must be 1 or -1, got 0
    """


# ---------------------------------------------------------------------------------------------
# file models (pydantic)
# ---------------------------------------------------------------------------------------------

SFloat = Annotated[float, Strict()]
Pos = Annotated[float, Strict(), Field(gt=0.0)]
SInt = Annotated[int, Strict()]
SStr = Annotated[str, Strict()]


class _FileModel(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class _AxisFields(_FileModel):
    name: SStr | None = None
    host: Annotated[str, Strict(), Field(min_length=1)] | None = None
    port: Annotated[int, Strict(), Field(ge=1, le=65535)] | None = None
    unit_id: Annotated[int, Strict(), Field(ge=0, le=255)] | None = None
    units_per_metre: Annotated[float, Strict(), Field(gt=0.0, le=1e9)] | None = None
    units_per_rad: Annotated[float, Strict(), Field(gt=0.0, le=1e9)] | None = None
    direction: Literal[1, -1] | None = None
    zero_offset: SFloat | None = None
    homing_method: SInt | None = None
    homing_speed: Pos | None = None
    homing_zero_speed: Pos | None = None
    homing_acceleration: Pos | None = None
    homing_timeout_s: Annotated[float, Strict(), Field(gt=0.0, le=600.0)] | None = None
    max_speed: Pos | None = None
    max_acceleration: Pos | None = None
    quick_stop_deceleration: Pos | None = None
    limits: Annotated[list[SFloat], Field(min_length=2, max_length=2)] | None = None
    position_window: Annotated[float, Strict(), Field(gt=0.0, le=0.05)] | None = None
    feed_constant: (
        Annotated[list[Annotated[int, Strict(), Field(ge=1, le=_INT32)]],
                  Field(min_length=2, max_length=2)] | None
    ) = None


class _HardwareFile(_FileModel):
    design: SStr | None = None
    controller: Literal["dryve-d1"] = "dryve-d1"
    timeout_s: Annotated[float, Strict(), Field(gt=0.0, le=10.0)] = 0.5
    poll_interval_s: Annotated[float, Strict(), Field(ge=0.001, le=1.0)] = 0.02
    ack_timeout_s: Annotated[float, Strict(), Field(gt=0.0, le=10.0)] = 1.0
    write_software_limits: Annotated[bool, Strict()] = False
    axis_defaults: dict[str, Any] = Field(default_factory=dict)
    axes: Annotated[list[dict[str, Any]], Field(min_length=1)]


# ---------------------------------------------------------------------------------------------
# the validated objects
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class AxisCalibration:
    """Calibration and address of one axis (see the module docstring for the fields).

    ``counts = direction * (input - zero_offset) * units_per_unit``.

    Examples
    --------
    >>> cal = AxisCalibration(units_per_unit=1000.0, direction=-1, zero_offset=0.5,
    ...                       homing_method=17)
    >>> cal.to_counts(0.25), cal.from_counts(-250.0)
    (250.0, 0.75)
    """

    units_per_unit: float
    homing_method: int
    direction: int = 1
    zero_offset: float = 0.0
    name: str | None = None
    host: str | None = None
    port: int = 502
    unit_id: int = 0
    homing_speed: float | None = None
    homing_zero_speed: float | None = None
    homing_acceleration: float | None = None
    homing_timeout_s: float = 60.0
    max_speed: float | None = None
    max_acceleration: float | None = None
    quick_stop_deceleration: float | None = None
    limits: tuple[float, float] | None = None
    position_window: float = 0.0005
    feed_constant: tuple[int, int] | None = None
    unit_field: str = "units_per_metre"

    def to_counts(self, value: float) -> float:
        """Controller position units (not rounded) of an input value."""
        return self.direction * (float(value) - self.zero_offset) * self.units_per_unit

    def from_counts(self, counts: float) -> float:
        """Input value of a controller position."""
        return self.zero_offset + self.direction * float(counts) / self.units_per_unit

    def rate_to_counts(self, rate: float) -> float:
        """Controller units/s (or /s^2) of a speed (acceleration) in input units."""
        return abs(float(rate)) * self.units_per_unit


@dataclass(frozen=True)
class HardwareConfig:
    """A validated hardware file: controller settings and one calibration per axis.

    Build one with :func:`load_hardware` / :func:`loads_hardware`, or directly.

    Examples
    --------
    >>> import pcmkit
    >>> hw = HardwareConfig(axes=tuple(AxisCalibration(1e5, 17) for _ in range(3)))
    >>> hw.check_design(pcmkit.load_design("keops-delta").design)
    >>> hw.with_hosts(["10.0.0.1", "10.0.0.2", "10.0.0.3"]).axes[2].host
    '10.0.0.3'
    """

    axes: tuple[AxisCalibration, ...]
    source: str = "<python>"
    design: str | None = None
    controller: str = "dryve-d1"
    timeout_s: float = 0.5
    poll_interval_s: float = 0.02
    ack_timeout_s: float = 1.0
    write_software_limits: bool = False

    def with_hosts(self, hosts: Sequence[str]) -> HardwareConfig:
        """A copy whose axes have these hosts (one per axis, in order)."""
        if len(hosts) != len(self.axes):
            raise HardwareError(self.source, [("axes", f"{len(hosts)} hosts given for "
                                               f"{len(self.axes)} axes")])
        axes = tuple(dataclasses.replace(a, host=h) for a, h in zip(self.axes, hosts,
                                                                     strict=True))
        return dataclasses.replace(self, axes=axes)

    def check_design(self, design: Any) -> None:
        """Check that this file fits a design; raise :class:`HardwareError` if not.

        Checks the number of axes, names, the unit field against the actuator kind, limits
        within the stroke, speeds and accelerations against the design's (a hardware file
        may lower them, not raise them), homing speeds against max_speed, and that the
        controller positions of the limits fit in 32 bits.

        Parameters
        ----------
        design : Design or Robot
        """
        design = getattr(design, "design", design)
        problems: list[tuple[str, str]] = []
        acts = design.actuators
        if self.design is not None and self.design != design.name:
            problems.append(("design", f"this file is for {self.design!r}, the design is "
                             f"{design.name!r}"))
        if len(self.axes) != len(acts):
            problems.append(("axes", f"expected {len(acts)} [[axes]] tables (one per actuator "
                             f"of {design.name}), got {len(self.axes)}"))
            raise HardwareError(self.source, problems)
        for i, (cal, act) in enumerate(zip(self.axes, acts, strict=True)):
            p = f"axes[{i}]"
            rotary = act.kind == "rotary_arm"
            unit = "rad" if rotary else "m"
            want = "units_per_rad" if rotary else "units_per_metre"
            if cal.unit_field != want:
                problems.append((f"{p}.{cal.unit_field}", f"{act.name} is a {act.kind} (input "
                                 f"in {unit}): give {want}"))
            if cal.name is not None and cal.name != act.name:
                problems.append((f"{p}.name", f"must be the design's actuator name "
                                 f"{act.name!r} (axes are in the design's order), got "
                                 f"{cal.name!r}"))
            lo, hi = float(act.limits[0]), float(act.limits[1])
            if cal.limits is not None:
                a, b = cal.limits
                if not a < b:
                    problems.append((f"{p}.limits", f"must be increasing, got [{a!r}, {b!r}]"))
                elif a < lo or b > hi:
                    problems.append((f"{p}.limits", f"must lie within the design's stroke "
                                     f"[{lo!r}, {hi!r}] {unit}, got [{a!r}, {b!r}]"))
                else:
                    lo, hi = a, b
            vmax = _lower(act.max_speed, cal.max_speed)
            amax = _lower(act.max_acceleration, cal.max_acceleration)
            for field_name, value in (("homing_speed", cal.homing_speed),
                                      ("homing_zero_speed", cal.homing_zero_speed)):
                if value is not None and vmax is not None and value > vmax:
                    problems.append((f"{p}.{field_name}", f"must be <= max_speed {vmax!r} "
                                     f"{unit}/s, got {value!r}"))
            if (cal.homing_acceleration is not None and amax is not None
                    and cal.homing_acceleration > amax):
                problems.append((f"{p}.homing_acceleration", f"must be <= max_acceleration "
                                 f"{amax!r} {unit}/s^2, got {cal.homing_acceleration!r}"))
            for bound in (lo, hi):
                c = cal.to_counts(bound)
                if not abs(c) <= _INT32:
                    problems.append((f"{p}.{cal.unit_field}", f"the limit {bound!r} {unit} is "
                                     f"{c:.4g} controller units, beyond the 32-bit range"))
                    break
            if cal.position_window >= 0.5 * (hi - lo):
                problems.append((f"{p}.position_window", f"must be < half the stroke "
                                 f"({0.5 * (hi - lo)!r} {unit}), got {cal.position_window!r}"))
        if problems:
            raise HardwareError(self.source, problems)


def _lower(design_value: float | None, file_value: float | None) -> float | None:
    if design_value is None:
        return file_value
    if file_value is None:
        return design_value
    return min(design_value, file_value)


# ---------------------------------------------------------------------------------------------
# loading
# ---------------------------------------------------------------------------------------------


def load_hardware(path: str | os.PathLike[str]) -> HardwareConfig:
    """Read and validate a hardware TOML file.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    HardwareConfig

    Raises
    ------
    HardwareError
        The file cannot be read, is not TOML, or has invalid fields (each named).
    """
    source = os.fspath(path)
    try:
        with open(source, "rb") as fh:
            raw = fh.read()
    except OSError as exc:
        raise HardwareError(source, [("", f"cannot read the file: {exc.strerror or exc}")]) \
            from None
    try:
        text = raw.decode("utf-8-sig")  # a BOM, as an editor on Windows may write, is dropped
    except UnicodeDecodeError as exc:
        raise HardwareError(source, [("", f"not a UTF-8 text file ({exc.reason})")]) from None
    return loads_hardware(text, source)


def loads_hardware(text: str, source: str = "<string>") -> HardwareConfig:
    """Parse and validate hardware TOML text; ``source`` names it in messages.

    Returns
    -------
    HardwareConfig
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise HardwareError(source, [("", f"not valid TOML: {exc}")]) from None
    return hardware_from_mapping(data, source)


def hardware_from_mapping(data: Mapping[str, Any], source: str = "<python>") -> HardwareConfig:
    """Validate a parsed hardware file (a dict as from :mod:`tomllib`)."""
    try:
        top = _HardwareFile.model_validate(dict(data))
    except ValidationError as exc:
        raise HardwareError(source, _problems(exc)) from None
    try:
        defaults = _AxisFields.model_validate(top.axis_defaults)
    except ValidationError as exc:
        raise HardwareError(source, _problems(exc, "axis_defaults")) from None
    for key in ("name", "host"):
        if getattr(defaults, key) is not None:
            raise HardwareError(source, [(f"axis_defaults.{key}", "must be set per axis")])
    base = defaults.model_dump(exclude_none=True)
    problems: list[tuple[str, str]] = []
    axes: list[AxisCalibration] = []
    for i, entry in enumerate(top.axes):
        p = f"axes[{i}]"
        try:
            fields = _AxisFields.model_validate(entry)
        except ValidationError as exc:
            problems.extend(_problems(exc, p))
            continue
        merged = {**base, **fields.model_dump(exclude_none=True)}
        cal = _calibration(merged, p, problems)
        if cal is not None:
            axes.append(cal)
    if problems:
        raise HardwareError(source, problems)
    return HardwareConfig(
        axes=tuple(axes),
        source=source,
        design=top.design,
        controller=top.controller,
        timeout_s=top.timeout_s,
        poll_interval_s=top.poll_interval_s,
        ack_timeout_s=top.ack_timeout_s,
        write_software_limits=top.write_software_limits,
    )


def _calibration(m: dict[str, Any], p: str, problems: list[tuple[str, str]]
                 ) -> AxisCalibration | None:
    n_before = len(problems)
    per_m, per_rad = m.pop("units_per_metre", None), m.pop("units_per_rad", None)
    if (per_m is None) == (per_rad is None):
        what = "both" if per_m is not None else "neither"
        problems.append((p, f"give exactly one of units_per_metre (linear input) or "
                         f"units_per_rad (rotary input), got {what}"))
    method = m.get("homing_method")
    if method is None:
        problems.append((f"{p}.homing_method", "required field is missing (CiA 402 homing "
                         "method, 1..35 or 37; in [axis_defaults] or in this axis)"))
    elif method not in HOMING_METHODS:
        problems.append((f"{p}.homing_method", f"must be a CiA 402 homing method 1..35 or 37, "
                         f"got {method}"))
    if "limits" in m:
        lo, hi = m["limits"]
        if not lo < hi:
            problems.append((f"{p}.limits", f"must be increasing [lower, upper], got "
                             f"[{lo!r}, {hi!r}]"))
        m["limits"] = (float(lo), float(hi))
    if "feed_constant" in m:
        m["feed_constant"] = tuple(m["feed_constant"])
    zero = m.get("zero_offset")
    if zero is not None and not math.isfinite(zero):
        problems.append((f"{p}.zero_offset", f"must be a finite number, got {zero!r}"))
    if len(problems) > n_before:
        return None
    unit_field = "units_per_metre" if per_m is not None else "units_per_rad"
    return AxisCalibration(units_per_unit=float(per_m if per_m is not None else per_rad),
                           unit_field=unit_field, **m)


_ALLOWED = sorted(_AxisFields.model_fields)


def _problems(exc: ValidationError, prefix: str = "") -> list[tuple[str, str]]:
    out = []
    for err in exc.errors():
        loc = [x for x in err["loc"]]
        path = prefix
        for part in loc:
            if isinstance(part, int):
                path += f"[{part}]"
            elif isinstance(part, str) and part.startswith(("function-", "constrained-")):
                continue
            else:
                path = f"{path}.{part}" if path else str(part)
        out.append((path, _message(err, prefix)))
    return out


def _message(err: Mapping[str, Any], prefix: str) -> str:
    kind = err["type"]
    ctx = err.get("ctx") or {}
    got = err.get("input")
    shown = repr(got) if not isinstance(got, dict) else "a table"
    if kind == "missing":
        return "required field is missing"
    if kind == "extra_forbidden":
        allowed = ", ".join(_ALLOWED) if prefix else ", ".join(sorted(_HardwareFile.model_fields))
        return f"unknown field (allowed: {allowed})"
    bounds = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
              "less_than_equal": "<="}
    if kind in bounds:
        bound = next(iter(ctx.values()))
        text = f"{bound:g}" if isinstance(bound, float) else str(bound)
        return f"must be {bounds[kind]} {text}, got {shown}"
    if kind == "finite_number":
        return f"must be a finite number, got {shown}"
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected')}, got {shown}"
    if kind in ("too_short", "too_long"):
        n, word = ((ctx.get("min_length"), "at least") if kind == "too_short"
                   else (ctx.get("max_length"), "at most"))
        count = len(got) if hasattr(got, "__len__") else shown
        return f"expected {word} {n} values, got {count}"
    if kind.endswith("_type") or kind.endswith("_parsing"):
        what = kind.split("_")[0]
        what = {"float": "number", "int": "integer", "bool": "true or false",
                "string": "string", "list": "list", "dict": "table"}.get(what, what)
        return f"expected {what}, got {type(got).__name__} {shown}"
    return f"{err['msg']}, got {shown}"


def hardware_template(robot: Any, hosts: Sequence[str] | None = None) -> str:
    """A hardware-file skeleton for a design, to fill in (calibration values are examples).

    Examples
    --------
    >>> import pcmkit
    >>> text = hardware_template(pcmkit.load_design("keops-delta"))
    >>> hw = loads_hardware(text, "template")
    >>> hw.design, len(hw.axes)
    ('keops-delta', 3)
    """
    design = getattr(robot, "design", robot)
    kinds = {a.kind for a in design.actuators}
    unit_field = "units_per_rad" if kinds == {"rotary_arm"} else "units_per_metre"
    if len({k == "rotary_arm" for k in kinds}) > 1:
        raise ValueError(f"{design.name}: mixed linear and rotary inputs: write the file by hand")
    lines = [
        f'design = "{design.name}"',
        'controller = "dryve-d1"',
        "timeout_s = 0.5",
        "poll_interval_s = 0.02",
        "",
        "[axis_defaults]",
        f"{unit_field} = 100000.0   # EXAMPLE: controller units per "
        f"{'rad' if unit_field == 'units_per_rad' else 'metre'}; measure it",
        "direction = 1",
        "zero_offset = 0.0",
        "homing_method = 17          # EXAMPLE: limit switch; check the controller setup",
        "",
    ]
    for i, act in enumerate(design.actuators):
        lines.append("[[axes]]")
        lines.append(f'name = "{act.name}"')
        if hosts is not None:
            lines.append(f'host = "{hosts[i]}"')
        lines.append("")
    return "\n".join(lines)
