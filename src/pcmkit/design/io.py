"""Design files: TOML in (validated with pydantic), TOML out, and the built-in designs.

A design file is either in the *generic* form (``[materials.*]``, ``[sections.*]``,
``[[actuators]]``, ``[[rods]]``) or uses the *Delta shorthand* (a ``[delta]`` table that
expands to the generic form; see :func:`expand_delta`), never both. Every problem is reported as
``"<file>: <field path>: <problem>"`` (:class:`~pcmkit.design.schema.DesignError`); unknown keys,
wrong types (a string where a number is expected), NaN/inf and out-of-range values are errors,
nothing is clamped, normalised or dropped.

Generic form (all values SI; angles in rad except fields ending in ``_deg``)::

    name = "my-robot"                  # required
    description = "..."                # optional
    notes = "which numbers are published, which are assumptions"
    gravity = [0.0, 0.0, 9.81]         # m/s^2, default [0, 0, 0]
    platform_mass = 0.0                # kg, default 0
    platform_com = [0.0, 0.0, 0.0]     # m, platform frame: its centre of mass (default 0)
    platform_inertia = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # kg m^2 about it: xx yy zz xy xz yz
    principal = "position"             # or "pose"; default from the number of inputs (3 / 6)
    home_inputs = [0.3, 0.3, 0.3]      # and/or home_position = [x, y, z] (+ home_orientation)

    [model]                            # all optional
    rod_model = "kirchhoff"            # or "cosserat"
    self_weight = false
    segments = 4                       # 1..64
    steps_per_segment = 10             # 1..10000

    [materials.nitinol]
    youngs_modulus = 58e9              # Pa
    poisson_ratio = 0.33               # exactly one of poisson_ratio / shear_modulus
    density = 6450.0                   # kg/m^3
    strain_limit = 0.04                # optional; stress_limit (Pa) optional too

    [sections.rod2mm]
    radius = 0.001                     # circular (+ shear_coefficient, default Cowper's); or
                                       # bending_stiffness, torsional_stiffness, axial_stiffness
                                       # (+ shear_stiffness, area, outer_radius)

    [[actuators]]                      # kind: linear_guide | rotary_arm | rod_feed
    kind = "linear_guide"
    name = "guide 1"                   # optional, default "actuator <index>"
    origin = [0.45, 0.0, 0.0]
    direction = [-0.7071067811865476, 0.0, -0.7071067811865476]   # unit to 1e-9
    limits = [0.0, 0.6]
    home = 0.3
    max_speed = 0.1                    # optional; max_acceleration optional

    [[rods]]
    actuator = 0                       # index into [[actuators]]
    offset = [0.0, 0.05, 0.0]          # default [0, 0, 0]
    base_orientation = [1.0, 0.0, 0.0, 0.0]        # default identity
    length = 0.7                       # omit for a rod_feed actuator
    material = "nitinol"
    section = "rod2mm"
    proximal_joint = "clamped"         # or "clamped_free_twist"
    distal_joint = "spherical"         # or "clamped", "clamped_free_twist"
    attachment = [0.06, 0.05, 0.0]     # platform frame
    attachment_orientation = [1.0, 0.0, 0.0, 0.0]  # default identity
    tilt_limit = 0.5235987755982988    # rad, optional, spherical joints only
    joint_axis = [-0.35, 0.0, 0.9367496997597597]  # unit, platform frame: the joint's
                                       # mounting axis (spherical, clamped_free_twist);
                                       # default the z axis of attachment_orientation

A ``rotary_arm`` actuator has ``axis_point``, ``axis``, ``zero_direction``, ``arm_length`` and
either ``limits``/``home`` (rad) or ``limits_deg``/``home_deg``; a ``rod_feed`` has ``origin``,
``limits`` (> 0) and ``home``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import tempfile
import tomllib
import types
import typing
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, Strict, ValidationError

from .._deprecation import warn_renamed
from .._files import publish
from .schema import (
    IDENTITY_QUATERNION,
    Actuator,
    Body,
    Design,
    DesignError,
    LinearGuide,
    Material,
    ModelOptions,
    RodFeed,
    RodSpec,
    RotaryArm,
    Section,
    _join,
    limits_problems,
    unit_norm_problem,
)

__all__ = [
    "load_design_file",
    "loads_design",
    "load_builtin",
    "read_design",
    "builtin_designs",
    "design_to_toml",
    "save_design",
    "expand_delta",
    "DELTA_DEFAULTS",
]

# ----------------------------------------------------------------------------------------------
# pydantic models of the file format (private: the public objects are the dataclasses)
# ----------------------------------------------------------------------------------------------

SFloat = Annotated[float, Strict()]  # strict: int accepted, str/bool rejected
SInt = Annotated[int, Strict()]
SStr = Annotated[str, Strict()]
SBool = Annotated[bool, Strict()]
Pos = Annotated[float, Strict(), Field(gt=0.0)]
NonNeg = Annotated[float, Strict(), Field(ge=0.0)]


def _unit(what: str):
    def check(value: list[float]) -> list[float]:
        problem = unit_norm_problem(value, what)
        if problem:
            raise ValueError(problem)
        return value

    return AfterValidator(check)


Vec2 = Annotated[list[SFloat], Field(min_length=2, max_length=2)]
Vec3 = Annotated[list[SFloat], Field(min_length=3, max_length=3)]
Vec4 = Annotated[list[SFloat], Field(min_length=4, max_length=4)]
UnitVec3 = Annotated[Vec3, _unit("vector")]
Quat = Annotated[Vec4, _unit("quaternion")]
_IDENTITY = list(IDENTITY_QUATERNION)


class _FileModel(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class _MaterialFile(_FileModel):
    youngs_modulus: Pos
    poisson_ratio: Annotated[float, Strict(), Field(gt=-1.0, lt=0.5)] | None = None
    shear_modulus: Pos | None = None
    density: NonNeg
    strain_limit: Pos | None = None
    stress_limit: Pos | None = None


class _SectionFile(_FileModel):
    radius: Pos | None = None
    shear_coefficient: Pos | None = None
    bending_stiffness: Pos | None = None
    torsional_stiffness: Pos | None = None
    axial_stiffness: Pos | None = None
    shear_stiffness: Pos | None = None
    area: Pos | None = None
    outer_radius: Pos | None = None


class _ActuatorFile(_FileModel):
    name: Annotated[str, Strict(), Field(min_length=1)] | None = None
    max_speed: Pos | None = None
    max_acceleration: Pos | None = None


class _LinearGuideFile(_ActuatorFile):
    kind: Literal["linear_guide"]
    origin: Vec3
    direction: UnitVec3
    limits: Vec2
    home: SFloat


class _RotaryArmFile(_ActuatorFile):
    kind: Literal["rotary_arm"]
    axis_point: Vec3
    axis: UnitVec3
    zero_direction: UnitVec3
    arm_length: Pos
    limits: Vec2 | None = None
    home: SFloat | None = None
    limits_deg: Vec2 | None = None
    home_deg: SFloat | None = None


class _RodFeedFile(_ActuatorFile):
    kind: Literal["rod_feed"]
    origin: Vec3
    limits: Vec2
    home: SFloat


_ACTUATOR_FILES: dict[str, type[_ActuatorFile]] = {
    "linear_guide": _LinearGuideFile,
    "rotary_arm": _RotaryArmFile,
    "rod_feed": _RodFeedFile,
}
_AnyActuatorFile = Annotated[
    _LinearGuideFile | _RotaryArmFile | _RodFeedFile, Field(discriminator="kind")
]

_Proximal = Literal["clamped", "clamped_free_twist"]
_Distal = Literal["spherical", "clamped", "clamped_free_twist"]


class _RodFile(_FileModel):
    actuator: Annotated[int, Strict(), Field(ge=0)]
    offset: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    base_orientation: Quat = Field(default_factory=lambda: list(_IDENTITY))
    length: Pos | None = None
    material: SStr
    section: SStr
    proximal_joint: _Proximal
    distal_joint: _Distal
    attachment: Vec3
    attachment_orientation: Quat = Field(default_factory=lambda: list(_IDENTITY))
    tilt_limit: Annotated[float, Strict(), Field(gt=0.0, le=math.pi)] | None = None
    joint_axis: UnitVec3 | None = None


Vec6 = Annotated[list[SFloat], Field(min_length=6, max_length=6)]


class _BodyFile(_FileModel):
    name: Annotated[str, Strict(), Field(min_length=1)]
    mass: NonNeg
    position: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    inertia: Vec6 = Field(default_factory=lambda: [0.0] * 6)


class _ModelFile(_FileModel):
    rod_model: Literal["kirchhoff", "cosserat"] = "kirchhoff"
    self_weight: SBool = False
    segments: Annotated[int, Strict(), Field(ge=1, le=64)] = 4
    steps_per_segment: Annotated[int, Strict(), Field(ge=1, le=10000)] = 10


class _DeltaFile(_FileModel):
    family: Literal["keops", "vertical", "horizontal", "rotational"]
    azimuths_deg: Annotated[list[SFloat], Field(min_length=3, max_length=3)] = Field(
        default_factory=lambda: [0.0, 120.0, 240.0]
    )
    guide_radius: Pos | None = None
    inclination_deg: Annotated[float, Strict(), Field(ge=0.0, le=90.0)] | None = None
    motor_radius: NonNeg | None = None
    arm_length: Pos | None = None
    limits: Vec2 | None = None
    home: SFloat | None = None
    limits_deg: Vec2 | None = None
    home_deg: SFloat | None = None
    max_speed: Pos | None = None
    max_acceleration: Pos | None = None
    clamp_half_spacing: Pos = 0.05
    platform_pair_radius: NonNeg = 0.06
    platform_half_spacing: Pos = 0.05
    rod_length: Pos = 0.7
    material: SStr
    section: SStr
    proximal_joint: _Proximal = "clamped"
    distal_joint: _Distal = "spherical"
    tilt_limit_deg: Annotated[float, Strict(), Field(gt=0.0, le=180.0)] | None = None
    joint_axis: Any = None  # "home" or [3]: checked in _expand_delta, with its own messages


class _DesignFile(_FileModel):
    name: Annotated[str, Strict(), Field(min_length=1)]
    description: SStr = ""
    notes: SStr = ""
    gravity: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    platform_mass: NonNeg = 0.0
    platform_com: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    platform_inertia: Vec6 = Field(default_factory=lambda: [0.0] * 6)
    bodies: list[_BodyFile] = Field(default_factory=list)
    principal: Literal["position", "pose"] | None = None
    home_inputs: Annotated[list[SFloat], Field(min_length=1)] | None = None
    home_position: Vec3 | None = None
    home_orientation: Quat | None = None
    model: _ModelFile = Field(default_factory=_ModelFile)
    materials: dict[str, _MaterialFile] = Field(default_factory=dict)
    sections: dict[str, _SectionFile] = Field(default_factory=dict)
    actuators: list[_AnyActuatorFile] | None = None
    rods: list[_RodFile] | None = None
    delta: _DeltaFile | None = None


# ----------------------------------------------------------------------------------------------
# turning pydantic errors into "<field path>: <problem>"
# ----------------------------------------------------------------------------------------------

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _key(name: str) -> str:
    """A TOML key, quoted if it is not a bare key."""
    return name if _BARE_KEY.fullmatch(name) else _toml_str(name)


def _strip_tags(loc: Sequence[int | str]) -> list[int | str]:
    """Drop the discriminator tags pydantic inserts into locations (actuators[0].linear_guide)."""
    out: list[int | str] = []
    for k, item in enumerate(loc):
        if (
            k >= 2
            and isinstance(item, str)
            and item in _ACTUATOR_FILES
            and isinstance(loc[k - 1], int)
            and loc[k - 2] == "actuators"
        ):
            continue
        out.append(item)
    return out


def _path(loc: Sequence[int | str]) -> str:
    parts = ""
    for item in loc:
        if isinstance(item, int):
            parts += f"[{item}]"
        else:
            parts += ("." if parts else "") + _key(item)
    return parts


def _unwrap(tp: Any) -> Any:
    """Strip Annotated and Optional from a type."""
    while True:
        origin = typing.get_origin(tp)
        if origin is Annotated:
            tp = typing.get_args(tp)[0]
            continue
        if origin in (typing.Union, types.UnionType):
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            if len(args) == 1:
                tp = args[0]
                continue
        return tp


def _model_at(loc: Sequence[int | str]) -> type[BaseModel] | None:
    """The file-format model class at ``loc`` (a pydantic location, tags included), or None."""
    tp: Any = _DesignFile
    for key in loc:
        tp = _unwrap(tp)
        origin = typing.get_origin(tp)
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            if not isinstance(key, str) or key not in tp.model_fields:
                return None
            tp = tp.model_fields[key].annotation
        elif origin is list and isinstance(key, int):
            tp = typing.get_args(tp)[0]
        elif origin is dict and isinstance(key, str):
            tp = typing.get_args(tp)[1]
        elif origin in (typing.Union, types.UnionType) and key in _ACTUATOR_FILES:
            tp = _ACTUATOR_FILES[key]  # discriminated union: the tag names the branch
        else:
            return None
    tp = _unwrap(tp)
    return tp if isinstance(tp, type) and issubclass(tp, BaseModel) else None


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _got(value: Any) -> str:
    return f"got {type(value).__name__} {_short(value)}"


def _pydantic_problems(exc: ValidationError) -> list[tuple[str, str]]:
    problems: list[tuple[str, str]] = []
    for err in exc.errors(include_url=False):
        loc = list(err["loc"])
        kind = err["type"]
        ctx = err.get("ctx") or {}
        value = err.get("input")
        tagged = list(loc)
        loc = _strip_tags(loc)
        if kind == "missing":
            msg = "required field missing"
        elif kind == "extra_forbidden":
            model = _model_at(tagged[:-1])
            allowed = ", ".join(model.model_fields) if model is not None else ""
            msg = f"unknown key {str(loc[-1])!r}" + (
                f"; allowed keys here: {allowed}" if allowed else ""
            )
        elif kind in ("float_type", "float_parsing"):
            msg = f"expected a number (int or float), {_got(value)}"
        elif kind in ("int_type", "int_parsing", "int_from_float"):
            msg = f"expected an integer, {_got(value)}"
        elif kind == "string_type":
            msg = f"expected a string, {_got(value)}"
        elif kind == "bool_type":
            msg = f"expected true or false, {_got(value)}"
        elif kind == "finite_number":
            msg = f"must be a finite number, got {_short(value)}"
        elif kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
            sym = {
                "greater_than": ">",
                "greater_than_equal": ">=",
                "less_than": "<",
                "less_than_equal": "<=",
            }[kind]
            bound = next(iter(ctx.values()))
            msg = f"must be {sym} {bound!r}, got {_short(value)}"
        elif kind in ("too_short", "too_long"):
            lo = _bounds_of(tagged)
            n = ctx.get("actual_length")
            want = (
                f"exactly {lo[0]}"
                if lo and lo[0] == lo[1]
                else (
                    f"at least {ctx.get('min_length')}"
                    if kind == "too_short"
                    else f"at most {ctx.get('max_length')}"
                )
            )
            msg = f"expected {want} values, got {n}: {_short(value)}"
        elif kind == "literal_error":
            msg = f"must be one of {ctx.get('expected')}, got {_short(value)}"
        elif kind == "list_type":
            msg = f"expected an array [...], {_got(value)}"
        elif kind in ("model_type", "model_attributes_type", "dict_type"):
            msg = f"expected a table, {_got(value)}"
        elif kind == "union_tag_invalid":
            loc = [*loc, "kind"]
            msg = f"unknown actuator kind {ctx.get('tag')!r}; allowed: {ctx.get('expected_tags')}"
        elif kind == "union_tag_not_found":
            loc = [*loc, "kind"]
            msg = f"required field missing (one of {', '.join(map(repr, _ACTUATOR_FILES))})"
        elif kind == "value_error":
            msg = str(ctx.get("error", err["msg"]))
        else:
            msg = f"{err['msg']}, got {_short(value)}"
        problems.append((_path(loc), msg))
    return problems


def _bounds_of(loc: Sequence[int | str]) -> tuple[int, int] | None:
    """(min_length, max_length) of the list field at ``loc``, if known."""
    if not loc or not isinstance(loc[-1], str):
        return None
    model = _model_at(loc[:-1])
    if model is None or loc[-1] not in model.model_fields:
        return None
    tp = model.model_fields[loc[-1]].annotation
    metadata = list(model.model_fields[loc[-1]].metadata)
    while True:
        if typing.get_origin(tp) is Annotated:
            metadata.extend(typing.get_args(tp)[1:])
            tp = typing.get_args(tp)[0]
            continue
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if typing.get_origin(tp) in (typing.Union, types.UnionType) and len(args) == 1:
            tp = args[0]
            continue
        break
    lo = hi = None
    for m in metadata:
        for item in getattr(m, "metadata", [m]):
            lo = getattr(item, "min_length", lo)
            hi = getattr(item, "max_length", hi)
    return (lo, hi) if lo is not None and hi is not None else None


# ----------------------------------------------------------------------------------------------
# building the Design
# ----------------------------------------------------------------------------------------------

#: Defaults of the ``[delta]`` shorthand per family (docs/model.md section 3; SI units, except the
#: ``_deg`` fields). ``max_speed`` = 0.1 m/s is the paper's test speed; ``max_acceleration``
#: (1 m/s^2, and 0.4 rad/s / 4 rad/s^2 for the 0.25 m rotary arm, i.e. the same clamp speed and
#: acceleration) is an assumption.
DELTA_DEFAULTS: dict[str, dict[str, Any]] = {
    "keops": {
        "guide_radius": 0.45,
        "inclination_deg": 45.0,
        "limits": (0.0, 0.6),
        "home": 0.3,
        "max_speed": 0.1,
        "max_acceleration": 1.0,
    },
    "vertical": {
        "guide_radius": 0.30,
        "limits": (0.0, 0.6),
        "home": 0.3,
        "max_speed": 0.1,
        "max_acceleration": 1.0,
    },
    "horizontal": {
        "guide_radius": 0.60,
        "limits": (0.0, 0.5),
        "home": 0.3,
        "max_speed": 0.1,
        "max_acceleration": 1.0,
    },
    "rotational": {
        "motor_radius": 0.10,
        "arm_length": 0.25,
        "limits_deg": (-30.0, 90.0),
        "home_deg": 45.0,
        "max_speed": 0.4,
        "max_acceleration": 4.0,
    },
}
_DELTA_FAMILY_KEYS = {
    "guide_radius",
    "inclination_deg",
    "motor_radius",
    "arm_length",
    "limits",
    "home",
    "limits_deg",
    "home_deg",
}
_DELTA_ALLOWED = {
    "keops": {"guide_radius", "inclination_deg", "limits", "home"},
    "vertical": {"guide_radius", "limits", "home"},
    "horizontal": {"guide_radius", "limits", "home"},
    "rotational": {"motor_radius", "arm_length", "limits", "home", "limits_deg", "home_deg"},
}
_DEFAULT_TILT_LIMIT_DEG = 30.0


class _Problems:
    """Ordered, de-duplicated list of (path, problem)."""

    def __init__(self) -> None:
        self.items: dict[tuple[str, str], None] = {}

    def add(self, path: str, problem: str) -> None:
        self.items[(path, problem)] = None

    def extend(self, prefix: str, err: DesignError) -> None:
        for path, problem in err.problems:
            self.add(_join(prefix, path), problem)

    def __bool__(self) -> bool:
        return bool(self.items)

    def raise_if_any(self, source: str) -> None:
        if self.items:
            raise DesignError(source, list(self.items))


def _angle_form(
    spec: Any,
    prefix: str,
    problems: _Problems,
    default_deg: tuple[tuple[float, float], float] | None,
) -> tuple[tuple[float, float], float] | None:
    """Limits and home of an angular input in rad, from ``limits``/``home`` or ``*_deg``."""
    rad = (spec.limits is not None, spec.home is not None)
    deg = (spec.limits_deg is not None, spec.home_deg is not None)
    if not any(rad) and not any(deg):
        if default_deg is None:
            problems.add(_join(prefix, "limits"), "required field missing (or limits_deg in deg)")
            problems.add(_join(prefix, "home"), "required field missing (or home_deg in deg)")
            return None
        (lo, hi), home = default_deg
        return (math.radians(lo), math.radians(hi)), math.radians(home)
    if any(rad) and any(deg):
        problems.add(
            _join(prefix, "limits_deg" if deg[0] else "home_deg"),
            "give either limits and home (rad) or limits_deg and home_deg (deg), not a mix",
        )
        return None
    if any(rad):
        if not all(rad):
            missing = "home" if rad[0] else "limits"
            problems.add(
                _join(prefix, missing),
                "required field missing (given together with "
                f"{'limits' if rad[0] else 'home'}, in rad)",
            )
            return None
        return (spec.limits[0], spec.limits[1]), spec.home
    if not all(deg):
        missing = "home_deg" if deg[0] else "limits_deg"
        problems.add(
            _join(prefix, missing),
            "required field missing (given together with "
            f"{'limits_deg' if deg[0] else 'home_deg'}, in deg)",
        )
        return None
    bad = limits_problems(spec.limits_deg, spec.home_deg, "deg")
    for path, problem in bad:
        problems.add(_join(prefix, path + "_deg"), problem)
    if bad:
        return None
    lo, hi = spec.limits_deg
    return (math.radians(lo), math.radians(hi)), math.radians(spec.home_deg)


def _build_actuator(spec: _ActuatorFile, index: int, problems: _Problems) -> Actuator | None:
    prefix = f"actuators[{index}]"
    common = {
        "name": spec.name if spec.name is not None else f"actuator {index}",
        "max_speed": spec.max_speed,
        "max_acceleration": spec.max_acceleration,
    }
    try:
        if isinstance(spec, _LinearGuideFile):
            return LinearGuide(
                origin=spec.origin,
                direction=spec.direction,
                limits=spec.limits,
                home=spec.home,
                **common,
            )
        if isinstance(spec, _RodFeedFile):
            return RodFeed(origin=spec.origin, limits=spec.limits, home=spec.home, **common)
        assert isinstance(spec, _RotaryArmFile)
        angles = _angle_form(spec, prefix, problems, None)
        if angles is None:
            return None
        return RotaryArm(
            axis_point=spec.axis_point,
            axis=spec.axis,
            zero_direction=spec.zero_direction,
            arm_length=spec.arm_length,
            limits=angles[0],
            home=angles[1],
            **common,
        )
    except DesignError as err:
        problems.extend(prefix, err)
        return None


def _build_materials(data: _DesignFile, problems: _Problems) -> dict[str, Material]:
    out: dict[str, Material] = {}
    for name, spec in data.materials.items():
        prefix = f"materials.{_key(name)}"
        if (spec.poisson_ratio is None) == (spec.shear_modulus is None):
            state = "both given" if spec.poisson_ratio is not None else "neither given"
            problems.add(prefix, f"give exactly one of poisson_ratio and shear_modulus ({state})")
            continue
        try:
            out[name] = Material.isotropic(
                name,
                spec.youngs_modulus,
                spec.density,
                poisson_ratio=spec.poisson_ratio,
                shear_modulus=spec.shear_modulus,
                strain_limit=spec.strain_limit,
                stress_limit=spec.stress_limit,
            )
        except DesignError as err:
            problems.extend(prefix, err)
    return out


_GENERAL_REQUIRED = ("bending_stiffness", "torsional_stiffness", "axial_stiffness")
_GENERAL_OPTIONAL = ("shear_stiffness", "area", "outer_radius")


def _check_sections(data: _DesignFile, problems: _Problems) -> None:
    for name, spec in data.sections.items():
        prefix = f"sections.{_key(name)}"
        given = [k for k in _GENERAL_REQUIRED + _GENERAL_OPTIONAL if getattr(spec, k) is not None]
        if spec.shear_coefficient is not None and spec.radius is None:
            problems.add(
                f"{prefix}.shear_coefficient",
                "applies only to a circular section (radius); a general section gives "
                "shear_stiffness (GA, N) instead",
            )
        if spec.radius is not None:
            if given:
                problems.add(
                    prefix,
                    "give either radius (circular section) or "
                    "bending_stiffness, torsional_stiffness and axial_stiffness "
                    f"(general section), not both: found radius and {', '.join(given)}",
                )
            continue
        missing = [k for k in _GENERAL_REQUIRED if getattr(spec, k) is None]
        if missing and not given:
            problems.add(
                prefix,
                "give radius (circular section) or bending_stiffness, "
                "torsional_stiffness and axial_stiffness (general section)",
            )
        else:
            for k in missing:
                problems.add(f"{prefix}.{k}", "required field missing (general section)")


def _section(spec: _SectionFile, material: Material) -> Section:
    if spec.radius is not None:
        return Section.circular(spec.radius, material, shear_coefficient=spec.shear_coefficient)
    return Section.general(
        material,
        bending_stiffness=spec.bending_stiffness,  # type: ignore[arg-type]
        torsional_stiffness=spec.torsional_stiffness,  # type: ignore[arg-type]
        axial_stiffness=spec.axial_stiffness,  # type: ignore[arg-type]
        shear_stiffness=spec.shear_stiffness,
        area=spec.area,
        outer_radius=spec.outer_radius,
    )


def _reference(
    kind: str, table: Mapping[str, Any], name: str, path: str, problems: _Problems
) -> bool:
    if name in table:
        return True
    defined = ", ".join(repr(k) for k in table) or f"none (add a [{kind}.{_key(name)}] table)"
    problems.add(path, f"unknown {kind[:-1]} {name!r}; defined {kind}: {defined}")
    return False


def expand_delta(
    delta: Mapping[str, Any],
    materials: Mapping[str, Material],
    sections: Mapping[str, Section],
    home_inputs: Sequence[float] | None = None,
) -> tuple[tuple[Actuator, ...], tuple[RodSpec, ...]]:
    """Expand the ``[delta]`` shorthand into actuators and rods (docs/model.md sections 2.3 and 3).

    Paper frame, z DOWN: ``e_r = (cos az, sin az, 0)``, ``e_t = (-sin az, cos az, 0)``,
    ``e_z = (0, 0, 1)`` for each azimuth ``az`` of ``azimuths_deg``. Clamp centre ``a``:

    ==========  ========================================================  ==================
    family      actuator                                                  input
    ==========  ========================================================  ==================
    keops       LinearGuide, origin R e_r, direction -cos(al) e_r         rho (m), [0, 0.6]
                - sin(al) e_z: a = (R - rho cos al) e_r - rho sin al e_z
    vertical    LinearGuide, origin R e_r, direction -e_z                 rho (m), [0, 0.6]
    horizontal  LinearGuide, origin R e_r, direction -e_r                 rho (m), [0, 0.5]
    rotational  RotaryArm, axis_point R_m e_r, axis -e_t, zero e_r, arm   theta, [-30, 90] deg
                l: a = (R_m + l cos theta) e_r + l sin theta e_z
    ==========  ========================================================  ==================

    with R = ``guide_radius`` (0.45, 0.30, 0.60 m), al = ``inclination_deg`` (45),
    R_m = ``motor_radius`` (0.10 m), l = ``arm_length`` (0.25 m). Each actuator carries two rods
    ("+" first): base ``a +- clamp_half_spacing e_t``, tangent +z (identity orientation),
    attachment ``platform_pair_radius e_r +- platform_half_spacing e_t`` (same sign, so each
    pair is a parallelogram), length ``rod_length``.

    A spherical platform joint is mounted along ``joint_axis`` (platform frame): by default
    ``"home"``, along its rod at the unloaded home pose (the three home inputs equal, the
    azimuths 120 deg apart: then the platform is centred and level and the axis comes from
    the rod's planar elastica, :mod:`pcmkit.design._home_axis`), computed once here; or a unit
    vector ``[a_r, a_t, a_z]`` of components along e_r, e_t, e_z of the rod's actuator, the
    "-" rod's mirrored (``a_t`` negated) so that each pair stays symmetric; ``[0, 0, 1]`` is
    the platform normal.

    Parameters
    ----------
    delta : mapping
        The ``[delta]`` table's keys (unknown keys raise); unspecified ones take
        :data:`DELTA_DEFAULTS` and the defaults listed in the file format.
    materials : mapping of str to Material
    sections : mapping of str to Section
        Sections by name (built for the delta's material).
    home_inputs : sequence of float, optional
        The design's home inputs if they are not the table's ``home`` (a file's top-level
        ``home_inputs``); ``joint_axis = "home"`` is computed there.

    Returns
    -------
    actuators : tuple of Actuator
    rods : tuple of RodSpec

    Raises
    ------
    DesignError
        With field paths ``delta.<key>`` (source ``"<python>"``).

    Examples
    --------
    >>> m = Material.isotropic("nitinol", 58e9, 6450.0, poisson_ratio=0.33)
    >>> acts, rods = expand_delta({"family": "vertical", "material": "nitinol",
    ...                            "section": "r1"}, {"nitinol": m},
    ...                           {"r1": Section.circular(0.001, m)})
    >>> len(acts), len(rods), acts[0].direction
    (3, 6, (0.0, 0.0, -1.0))
    >>> [round(math.degrees(math.acos(r.joint_axis[2])), 2) for r in rods[:2]]  # home rods
    [30.21, 30.21]
    """
    try:
        spec = _DeltaFile.model_validate(dict(delta))
    except ValidationError as exc:
        raise DesignError(
            "<python>", [(_join("delta", p), m) for p, m in _pydantic_problems(exc)]
        ) from None
    problems = _Problems()
    result = _expand_delta(spec, materials, sections, problems, home_inputs)
    problems.raise_if_any("<python>")
    assert result is not None
    return result


def _delta_joint_axis(spec: _DeltaFile, problems: _Problems) -> str | tuple[float, ...] | None:
    """``delta.joint_axis`` checked: "home", a unit [a_r, a_t, a_z], or None (a problem)."""
    value = spec.joint_axis
    if spec.distal_joint != "spherical":
        if value is not None:
            problems.add("delta.joint_axis",
                         f"applies only to distal_joint = 'spherical', not {spec.distal_joint!r}"
                         " (the other joints are held along the platform's z axis)")
        return None
    if value is None or value == "home":
        return "home"
    expected = ('must be "home" (along the rod at the home pose) or a unit vector '
                "[a_r, a_t, a_z] (components along e_r, e_t, e_z of the rod's actuator)")
    if isinstance(value, str) or not isinstance(value, list | tuple) or len(value) != 3:
        problems.add("delta.joint_axis", f"{expected}, {_got(value)}")
        return None
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, int | float):
            problems.add(f"delta.joint_axis[{i}]", f"expected a number (int or float), {_got(v)}")
            return None
        if not math.isfinite(v):
            problems.add(f"delta.joint_axis[{i}]", f"must be a finite number, got {v!r}")
            return None
    axis = tuple(float(v) for v in value)
    problem = unit_norm_problem(axis, "vector")
    if problem:
        problems.add("delta.joint_axis", problem)
        return None
    return axis


def _home_axes(
    spec: _DeltaFile,
    actuators: Sequence[Actuator],
    rods: Sequence[RodSpec],
    home_inputs: Sequence[float] | None,
    problems: _Problems,
) -> list[tuple[float, float, float]] | None:
    """Each rod's tip tangent at the unloaded home pose (``joint_axis = "home"``)."""
    from ._home_axis import home_joint_axis

    az = sorted(a % 360.0 for a in spec.azimuths_deg)
    gaps = [az[1] - az[0], az[2] - az[1], az[0] + 360.0 - az[2]]
    if max(abs(g - 120.0) for g in gaps) > 1e-9:
        problems.add("delta.joint_axis",
                     '"home" needs azimuths_deg 120 deg apart (the home platform is then '
                     f"centred and level), got {_short(spec.azimuths_deg)}; give a unit "
                     "vector [a_r, a_t, a_z] instead")
        return None
    inputs = list(home_inputs) if home_inputs is not None else [a.home for a in actuators]
    if len(inputs) != len(actuators) or max(inputs) - min(inputs) > 1e-12 * max(
            1.0, max(abs(v) for v in inputs)):
        problems.add("delta.joint_axis",
                     '"home" needs the three home inputs equal (a symmetric home pose), got '
                     f"{_short(inputs)}; give a unit vector [a_r, a_t, a_z] instead")
        return None
    axes = []
    for i, rod in enumerate(rods):
        base = [p + o for p, o in zip(actuators[rod.actuator].moving_point(inputs[0]),
                                      rod.offset, strict=True)]
        try:
            axes.append(tuple(float(v) for v in home_joint_axis(base, rod.attachment,
                                                                rod.length)))
        except ValueError as exc:
            problems.add("delta.joint_axis", f'"home": rod {i + 1}: {exc}')
            return None
    return axes


def _expand_delta(
    spec: _DeltaFile,
    materials: Mapping[str, Material],
    sections: Mapping[str, Section],
    problems: _Problems,
    home_inputs: Sequence[float] | None = None,
) -> tuple[tuple[Actuator, ...], tuple[RodSpec, ...]] | None:
    family = spec.family
    allowed = _DELTA_ALLOWED[family]
    for key in sorted(_DELTA_FAMILY_KEYS - allowed):
        if getattr(spec, key) is not None:
            problems.add(
                f"delta.{key}",
                f"does not apply to family {family!r} (its parameters: "
                f"{', '.join(sorted(allowed))})",
            )
    ok_m = _reference("materials", materials, spec.material, "delta.material", problems)
    ok_s = _reference("sections", sections, spec.section, "delta.section", problems)
    tilt_deg = spec.tilt_limit_deg
    if spec.distal_joint != "spherical":
        if tilt_deg is not None:
            problems.add(
                "delta.tilt_limit_deg",
                f"applies only to distal_joint = 'spherical', not {spec.distal_joint!r}",
            )
    elif tilt_deg is None:
        tilt_deg = _DEFAULT_TILT_LIMIT_DEG
    axis_spec = _delta_joint_axis(spec, problems)
    if problems or not (ok_m and ok_s):
        return None

    defaults = DELTA_DEFAULTS[family]

    def get(key: str) -> Any:
        value = getattr(spec, key)
        return defaults.get(key) if value is None else value

    if family == "rotational":
        angles = _angle_form(
            spec,
            "delta",
            problems,
            None
            if any(
                getattr(spec, k) is not None for k in ("limits", "home", "limits_deg", "home_deg")
            )
            else (defaults["limits_deg"], defaults["home_deg"]),
        )
        if angles is None:
            return None
        limits, home = angles
    else:
        limits, home = tuple(get("limits")), get("home")

    material = materials[spec.material]
    section = sections[spec.section]
    tilt = None if tilt_deg is None else math.radians(tilt_deg)
    h, p, hp = spec.clamp_half_spacing, spec.platform_pair_radius, spec.platform_half_spacing
    actuators: list[Actuator] = []
    rods: list[RodSpec] = []
    for k, az_deg in enumerate(spec.azimuths_deg):
        az = math.radians(az_deg)
        e_r = (math.cos(az), math.sin(az), 0.0)
        e_t = (-math.sin(az), math.cos(az), 0.0)
        common = {
            "limits": limits,
            "home": home,
            "max_speed": get("max_speed"),
            "max_acceleration": get("max_acceleration"),
        }
        try:
            actuator: Actuator
            if family == "rotational":
                rm = get("motor_radius")
                actuator = RotaryArm(
                    name=f"motor {k + 1}",
                    axis_point=(rm * e_r[0], rm * e_r[1], 0.0),
                    axis=(-e_t[0], -e_t[1], -e_t[2]),
                    zero_direction=e_r,
                    arm_length=get("arm_length"),
                    **common,
                )
            else:
                r = get("guide_radius")
                if family == "keops":
                    alpha = math.radians(get("inclination_deg"))
                    direction = (
                        -math.cos(alpha) * e_r[0],
                        -math.cos(alpha) * e_r[1],
                        -math.sin(alpha),
                    )
                elif family == "vertical":
                    direction = (0.0, 0.0, -1.0)
                else:
                    direction = (-e_r[0], -e_r[1], -e_r[2])
                actuator = LinearGuide(
                    name=f"guide {k + 1}",
                    origin=(r * e_r[0], r * e_r[1], 0.0),
                    direction=direction,
                    **common,
                )
        except DesignError as err:
            problems.extend("delta", err)
            return None
        actuators.append(actuator)
        for sign in (1.0, -1.0):
            axis = None
            if isinstance(axis_spec, tuple):  # the "-" rod's mirrored: pairs stay symmetric
                a_r, a_t, a_z = axis_spec[0], sign * axis_spec[1], axis_spec[2]
                axis = tuple(a_r * e_r[c] + a_t * e_t[c] + (a_z if c == 2 else 0.0)
                             for c in range(3))
            rods.append(
                RodSpec(
                    actuator=k,
                    offset=(sign * h * e_t[0], sign * h * e_t[1], 0.0),
                    length=spec.rod_length,
                    proximal_joint=spec.proximal_joint,
                    distal_joint=spec.distal_joint,
                    attachment=(
                        p * e_r[0] + sign * hp * e_t[0],
                        p * e_r[1] + sign * hp * e_t[1],
                        0.0,
                    ),
                    material=material,
                    section=section,
                    tilt_limit=tilt,
                    joint_axis=axis,
                )
            )
    if axis_spec == "home":
        axes = _home_axes(spec, actuators, rods, home_inputs, problems)
        if axes is None:
            return None
        rods = [dataclasses.replace(r, joint_axis=a) for r, a in zip(rods, axes, strict=True)]
    return tuple(actuators), tuple(rods)


def _build(data: _DesignFile, source: str) -> Design:
    problems = _Problems()
    has_delta = data.delta is not None
    has_generic = data.actuators is not None or data.rods is not None
    if has_delta and has_generic:
        found = [k for k in ("actuators", "rods") if getattr(data, k) is not None]
        problems.add(
            "delta",
            "a file has either a [delta] table or [[actuators]] + [[rods]], "
            f"not both (found [delta] and {' and '.join(f'[[{k}]]' for k in found)})",
        )
    elif not has_delta and not has_generic:
        problems.add(
            "actuators",
            "required field missing: give [[actuators]] and [[rods]], or a [delta] table",
        )
    elif has_generic:
        for key, other in (("actuators", "rods"), ("rods", "actuators")):
            if getattr(data, key) is None:
                problems.add(
                    key, f"required field missing (a file with [[{other}]] needs [[{key}]] too)"
                )
    problems.raise_if_any(source)

    materials = _build_materials(data, problems)
    _check_sections(data, problems)

    # which (section, material) pairs are used, and references
    used_m: set[str] = set()
    used_s: set[str] = set()
    if data.delta is not None:
        used_m.add(data.delta.material)
        used_s.add(data.delta.section)
        _reference("materials", data.materials, data.delta.material, "delta.material", problems)
        _reference("sections", data.sections, data.delta.section, "delta.section", problems)
    else:
        assert data.rods is not None
        for i, rod in enumerate(data.rods):
            used_m.add(rod.material)
            used_s.add(rod.section)
            _reference("materials", data.materials, rod.material, f"rods[{i}].material", problems)
            _reference("sections", data.sections, rod.section, f"rods[{i}].section", problems)
    if problems:  # a bad reference would also make its target look unused
        problems.raise_if_any(source)
    for kind, table, used in (
        ("material", data.materials, used_m),
        ("section", data.sections, used_s),
    ):
        for name in table:
            if name not in used:
                problems.add(
                    f"{kind}s.{_key(name)}",
                    f"{kind} is defined but not used by any rod (remove it or refer to it)",
                )
    problems.raise_if_any(source)

    section_cache: dict[tuple[str, str], Section] = {}

    def section_for(section_name: str, material_name: str) -> Section | None:
        key = (section_name, material_name)
        if key not in section_cache:
            try:
                section_cache[key] = _section(data.sections[section_name], materials[material_name])
            except DesignError as err:
                problems.extend(f"sections.{_key(section_name)}", err)
                return None
        return section_cache[key]

    home_inputs = data.home_inputs
    if data.delta is not None:
        section = section_for(data.delta.section, data.delta.material)
        problems.raise_if_any(source)
        assert section is not None
        if data.home_position is not None and home_inputs is None:
            if data.delta.distal_joint == "spherical" and data.delta.joint_axis in (None, "home"):
                problems.add("delta.joint_axis",
                             '"home" is computed at the home inputs: give home_inputs (or '
                             "delta.home) rather than home_position, or a unit vector "
                             "[a_r, a_t, a_z]")
                problems.raise_if_any(source)
        expanded = _expand_delta(data.delta, materials, {data.delta.section: section}, problems,
                                 home_inputs)
        problems.raise_if_any(source)
        assert expanded is not None
        actuators, rods = expanded
        if home_inputs is None and data.home_position is None:
            home_inputs = [a.home for a in actuators]
    else:
        assert data.actuators is not None and data.rods is not None
        built = [_build_actuator(spec, i, problems) for i, spec in enumerate(data.actuators)]
        rod_list: list[RodSpec] = []
        for i, rod in enumerate(data.rods):
            section = section_for(rod.section, rod.material)
            if section is None:
                continue
            try:
                rod_list.append(
                    RodSpec(
                        actuator=rod.actuator,
                        offset=rod.offset,
                        base_orientation=rod.base_orientation,
                        length=rod.length,
                        proximal_joint=rod.proximal_joint,
                        distal_joint=rod.distal_joint,
                        attachment=rod.attachment,
                        attachment_orientation=rod.attachment_orientation,
                        material=materials[rod.material],
                        section=section,
                        tilt_limit=rod.tilt_limit,
                        joint_axis=None if rod.joint_axis is None else tuple(rod.joint_axis),
                    )
                )
            except DesignError as err:
                problems.extend(f"rods[{i}]", err)
        problems.raise_if_any(source)
        actuators = tuple(a for a in built if a is not None)
        rods = tuple(rod_list)

    bodies = []
    body_problems = _Problems()
    for i, body in enumerate(data.bodies):
        try:
            bodies.append(Body(name=body.name, mass=body.mass, position=tuple(body.position),
                               inertia=tuple(body.inertia)))
        except DesignError as err:
            body_problems.extend(f"bodies[{i}]", err)
    body_problems.raise_if_any(source)
    model = data.model
    return Design(
        name=data.name,
        description=data.description,
        source=source,
        actuators=actuators,
        rods=rods,
        gravity=data.gravity,
        platform_mass=data.platform_mass,
        platform_com=tuple(data.platform_com),
        platform_inertia=tuple(data.platform_inertia),
        bodies=tuple(bodies),
        model=ModelOptions(
            rod_model=model.rod_model,
            self_weight=model.self_weight,
            segments=model.segments,
            steps_per_segment=model.steps_per_segment,
        ),
        home_inputs=None if home_inputs is None else tuple(home_inputs),
        home_position=None if data.home_position is None else tuple(data.home_position),
        home_orientation=None if data.home_orientation is None else tuple(data.home_orientation),
        principal=data.principal,
        notes=data.notes,
    )


def _design_from_mapping(data: Mapping[str, Any], source: str) -> Design:
    try:
        parsed = _DesignFile.model_validate(dict(data))
    except ValidationError as exc:
        raise DesignError(source, _pydantic_problems(exc)) from None
    return _build(parsed, source)


_TOML_POSITION = re.compile(r"\s*\(at line (\d+), column (\d+)\)\s*$")


def loads_design(text: str, source: str = "<string>") -> Design:
    """Parse and validate a design from TOML text.

    Parameters
    ----------
    text : str
        TOML document (generic form or ``[delta]`` shorthand).
    source : str
        Name used in error messages and stored as :attr:`Design.source`.

    Returns
    -------
    Design

    Raises
    ------
    DesignError
        ``"<source>: <field path>: <problem>"`` per problem; for a TOML syntax error the
        "field path" is ``line L, column C``.

    Examples
    --------
    >>> text = design_to_toml(load_builtin("vertical-delta"))
    >>> loads_design(text, "copy.toml").n_rods
    6
    >>> try:
    ...     loads_design('name = "x"\\nfoo = = 1\\n', "bad.toml")
    ... except DesignError as err:
    ...     print(err)
    bad.toml: line 2, column 7: TOML syntax error: Invalid value
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        message = str(exc)
        match = _TOML_POSITION.search(message)
        where = ""
        if match:
            where = f"line {match.group(1)}, column {match.group(2)}"
            message = message[: match.start()]
        elif message.endswith("(at end of document)"):
            where = f"line {text.count(chr(10)) + 1} (end of document)"
            message = message[: -len("(at end of document)")].rstrip()
        raise DesignError(source, [(where, f"TOML syntax error: {message}")]) from None
    return _design_from_mapping(data, source)


def load_design_file(path: str | os.PathLike[str]) -> Design:
    """Load and validate a design TOML file.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    Design
        With ``source`` = the path as given.

    Raises
    ------
    DesignError
        If the file cannot be read, is not valid TOML, or describes an invalid design.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     p = save_design(load_builtin("keops-delta"), pathlib.Path(tmp) / "k.toml")
    ...     load_design_file(p) == load_builtin("keops-delta")
    True
    """
    source = os.fspath(path)
    try:
        raw = Path(path).read_bytes()
    except FileNotFoundError:
        raise DesignError(source, [("", "file not found")]) from None
    except OSError as exc:
        raise DesignError(source, [("", f"cannot read file: {exc.strerror or exc}")]) from None
    try:
        text = raw.decode("utf-8-sig")  # a BOM, as some Windows editors write, is not content
    except UnicodeDecodeError as exc:
        raise DesignError(source, [("", f"not UTF-8 text (byte {exc.start})")]) from None
    return loads_design(text, source)


def _builtin_dir() -> Any:
    return resources.files("pcmkit.design").joinpath("builtin")


def builtin_designs() -> list[str]:
    """Names of the built-in designs (sorted).

    Returns
    -------
    list of str

    Examples
    --------
    >>> builtin_designs()
    ['horizontal-delta', 'keops-delta', 'rotational-delta', 'stewart-gough', 'vertical-delta']
    """
    return sorted(
        entry.name[: -len(".toml")]
        for entry in _builtin_dir().iterdir()
        if entry.name.endswith(".toml") and entry.is_file()
    )


def load_builtin(name: str) -> Design:
    """Load a built-in design by name.

    Parameters
    ----------
    name : str
        One of :func:`builtin_designs` (a ``"builtin:"`` prefix is accepted).

    Returns
    -------
    Design
        With ``source = "builtin:<name>"``.

    Raises
    ------
    DesignError
        For an unknown name (the message lists the built-in names).

    Examples
    --------
    >>> d = load_builtin("rotational-delta")
    >>> d.source, type(d.actuators[0]).__name__
    ('builtin:rotational-delta', 'RotaryArm')
    """
    key = name.removeprefix("builtin:")
    names = builtin_designs()
    if key not in names:
        raise DesignError(
            f"builtin:{key}",
            [("", f"unknown builtin design {key!r}; builtin designs: {', '.join(names)}")],
        )
    text = _builtin_dir().joinpath(f"{key}.toml").read_text(encoding="utf-8")
    return loads_design(text, f"builtin:{key}")


def read_design(name_or_path: str | os.PathLike[str]) -> Design:
    """Read a built-in design by name, or a design file by path, as a :class:`Design`.

    (:func:`pcmkit.load_design` reads it too and builds the :class:`~pcmkit.Robot`.) This
    function was called ``load_design``; that name still works but warns.

    Parameters
    ----------
    name_or_path : str or path-like
        A name from :func:`builtin_designs` (or ``"builtin:<name>"``), else a file path.

    Returns
    -------
    Design

    Raises
    ------
    DesignError
        For a name that is neither a built-in design nor an existing file (listing the built-in
        names), or an invalid file.

    Examples
    --------
    >>> read_design("keops-delta").name
    'keops-delta'
    >>> try:
    ...     read_design("no-such-robot")
    ... except DesignError as err:
    ...     print(str(err).split(";")[0])
    no-such-robot: no builtin design or file of that name
    """
    if isinstance(name_or_path, str):
        key = name_or_path.removeprefix("builtin:")
        if key in builtin_designs():
            return load_builtin(key)
        if name_or_path.startswith("builtin:"):
            return load_builtin(key)  # raises, listing the names
        looks_like_path = (
            os.sep in name_or_path or "/" in name_or_path or name_or_path.endswith(".toml")
        )
        if not looks_like_path and not Path(name_or_path).exists():
            raise DesignError(
                name_or_path,
                [
                    (
                        "",
                        "no builtin design or file of that name; "
                        f"builtin designs: {', '.join(builtin_designs())}",
                    )
                ],
            )
    return load_design_file(name_or_path)


def load_design(name_or_path: str | os.PathLike[str]) -> Design:
    """Deprecated name of :func:`read_design`: warns (:class:`DeprecationWarning`), then reads.

    Renamed because :func:`pcmkit.load_design` of the same name returns a Robot.

    Parameters
    ----------
    name_or_path : str or path-like
        As for :func:`read_design`.

    Returns
    -------
    Design

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     load_design("keops-delta") == read_design("keops-delta")
    True
    >>> caught[0].category.__name__
    'DeprecationWarning'
    """
    warn_renamed("pcmkit.design.load_design", "pcmkit.design.read_design")
    return read_design(name_or_path)


# ----------------------------------------------------------------------------------------------
# writing
# ----------------------------------------------------------------------------------------------


def _toml_str(text: str) -> str:
    out = ['"']
    for ch in text:
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _toml_text(text: str) -> str:
    """A string value; multi-line literal when that keeps it exact and readable."""
    if (
        "\n" in text
        and "'''" not in text
        and not text.endswith("'")
        and "\r" not in text
        and not any(ord(c) < 0x20 and c not in "\n\t" or ord(c) == 0x7F for c in text)
    ):
        return "'''\n" + text + "'''"
    return _toml_str(text)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"cannot write non-finite number {value!r}")
        return repr(value)
    if isinstance(value, str):
        return _toml_text(value)
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def _section_table(section: Section, material: Material) -> dict[str, float]:
    if section.radius is not None:
        if Section.circular(section.radius, material) == section:
            return {"radius": section.radius}
        # written as radius + coefficient only if that reads back exactly
        kappa = section.shear_stiffness / (material.shear_modulus * section.area)
        if Section.circular(section.radius, material, shear_coefficient=kappa) == section:
            return {"radius": section.radius, "shear_coefficient": kappa}
    table = {
        "bending_stiffness": section.bending_stiffness,
        "torsional_stiffness": section.torsional_stiffness,
        "axial_stiffness": section.axial_stiffness,
        "shear_stiffness": section.shear_stiffness,
        "area": section.area,
    }
    if section.outer_radius is not None:
        table["outer_radius"] = section.outer_radius
    return table


def _material_table(material: Material) -> dict[str, float]:
    table: dict[str, float] = {"youngs_modulus": material.youngs_modulus}
    if material.poisson_ratio is not None:
        table["poisson_ratio"] = material.poisson_ratio
    else:
        table["shear_modulus"] = material.shear_modulus
    table["density"] = material.density
    if material.strain_limit is not None:
        table["strain_limit"] = material.strain_limit
    if material.stress_limit is not None:
        table["stress_limit"] = material.stress_limit
    return table


def design_to_toml(design: Design) -> str:
    """The design as a TOML document in the generic form (a ``[delta]`` file comes out expanded).

    Every number is written exactly (``repr`` of the float), so loading the text gives an equal
    :class:`Design` (``source`` excepted: it is provenance, not part of equality).

    Parameters
    ----------
    design : Design

    Returns
    -------
    str

    Raises
    ------
    ValueError
        If two different materials share a name (their table keys would collide).

    Examples
    --------
    >>> text = design_to_toml(load_builtin("stewart-gough"))
    >>> text.count("[[rods]]"), 'kind = "rod_feed"' in text
    (6, True)
    """
    lines = [
        "# pcmkit design file (generic form), written by pcmkit.design.save_design.",
        "# SI units (m, N, Pa, kg, s); angles in rad; quaternions unit, scalar first (w, x, y, z).",
        f"# Source: {design.source}",
        "",
    ]

    def put(key: str, value: Any) -> None:
        lines.append(f"{_key(key)} = {_toml_value(value)}")

    put("name", design.name)
    put("description", design.description)
    put("notes", design.notes)
    put("principal", design.principal)
    put("gravity", design.gravity)
    put("platform_mass", design.platform_mass)
    put("platform_com", design.platform_com)
    put("platform_inertia", design.platform_inertia)
    if design.home_inputs is not None:
        put("home_inputs", design.home_inputs)
    if design.home_position is not None:
        put("home_position", design.home_position)
        put("home_orientation", design.home_orientation)

    lines += ["", "[model]"]
    for key in ("rod_model", "self_weight", "segments", "steps_per_segment"):
        put(key, getattr(design.model, key))

    materials: dict[str, Material] = {}
    for rod in design.rods:
        other = materials.setdefault(rod.material.name, rod.material)
        if other != rod.material:
            raise ValueError(f"two different materials share the name {rod.material.name!r}")
    for name, material in materials.items():
        lines += ["", f"[materials.{_key(name)}]"]
        for key, value in _material_table(material).items():
            put(key, value)

    section_names: dict[tuple[tuple[str, float], ...], str] = {}
    rod_sections: list[str] = []
    for rod in design.rods:
        table = tuple(_section_table(rod.section, rod.material).items())
        if table not in section_names:
            section_names[table] = f"section_{len(section_names)}"
        rod_sections.append(section_names[table])
    for table, name in section_names.items():
        lines += ["", f"[sections.{name}]"]
        for key, value in table:
            put(key, value)

    for k, act in enumerate(design.actuators):
        lines += ["", f"[[actuators]]  # index {k}"]
        put("kind", act.kind)
        put("name", act.name)
        if isinstance(act, LinearGuide):
            put("origin", act.origin)
            put("direction", act.direction)
        elif isinstance(act, RotaryArm):
            put("axis_point", act.axis_point)
            put("axis", act.axis)
            put("zero_direction", act.zero_direction)
            put("arm_length", act.arm_length)
        elif isinstance(act, RodFeed):
            put("origin", act.origin)
        else:  # pragma: no cover - Design only holds these
            raise TypeError(f"cannot write actuator {type(act).__name__}")
        put("limits", act.limits)
        put("home", act.home)
        if isinstance(act, RotaryArm):
            lines[-2] += (
                f"  # deg: [{math.degrees(act.limits[0]):g}, {math.degrees(act.limits[1]):g}]"
            )
            lines[-1] += f"  # deg: {math.degrees(act.home):g}"
        if act.max_speed is not None:
            put("max_speed", act.max_speed)
        if act.max_acceleration is not None:
            put("max_acceleration", act.max_acceleration)

    for i, rod in enumerate(design.rods):
        lines += ["", f"[[rods]]  # index {i}"]
        put("actuator", rod.actuator)
        put("offset", rod.offset)
        put("base_orientation", rod.base_orientation)
        if rod.length is not None:
            put("length", rod.length)
        put("material", rod.material.name)
        put("section", rod_sections[i])
        put("proximal_joint", rod.proximal_joint)
        put("distal_joint", rod.distal_joint)
        put("attachment", rod.attachment)
        put("attachment_orientation", rod.attachment_orientation)
        if rod.tilt_limit is not None:
            put("tilt_limit", rod.tilt_limit)
            lines[-1] += f"  # {math.degrees(rod.tilt_limit):g} deg"
        if rod.joint_axis is not None:
            put("joint_axis", rod.joint_axis)
    for k, body in enumerate(design.bodies):
        lines += ["", f"[[bodies]]  # index {k}"]
        put("name", body.name)
        put("mass", body.mass)
        put("position", body.position)
        put("inertia", body.inertia)
    return "\n".join(lines) + "\n"


def save_design(design: Design, path: str | os.PathLike[str]) -> Path:
    """Write the design to ``path`` as TOML (atomically: temporary file, then ``os.replace``).

    Parameters
    ----------
    design : Design
    path : str or path-like

    Returns
    -------
    pathlib.Path
        The path written.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     p = save_design(load_builtin("horizontal-delta"), pathlib.Path(tmp) / "h.toml")
    ...     p.name, load_design_file(p).n_inputs
    ('h.toml', 3)
    """
    target = Path(path)
    text = design_to_toml(design)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        mode = target.stat().st_mode & 0o7777 if target.exists() else 0o644
        os.chmod(tmp_name, mode)
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        publish(tmp_name, target)
    except BaseException:
        try:
            os.unlink(tmp_name)
        except FileNotFoundError:
            pass
        raise
    return target
