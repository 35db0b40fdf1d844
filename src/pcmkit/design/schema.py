"""The validated, immutable description of a parallel continuum manipulator.

Everything here is a frozen dataclass: a :class:`Design` is built once (from a TOML file by
:mod:`pcmkit.design.io`, or directly in Python) and never changed by a computation. Each class
checks its own invariants in ``__post_init__`` and raises :class:`DesignError` naming the field
that is wrong and the allowed range; nothing is clamped, normalised or dropped silently.

Conventions (SI units throughout):

* lengths in m, forces in N, moduli in Pa, stiffnesses EI and GJ in N m^2, EA and GA in N,
  density in kg/m^3, angles in rad (only TOML fields ending in ``_deg`` are in degrees);
* vectors are tuples of float in the global (base) frame unless stated otherwise;
* quaternions are unit, scalar first ``(w, x, y, z)``; a rod frame's local z axis is the rod
  tangent.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import types
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import PcmkitError

__all__ = [
    "DesignError",
    "Material",
    "Section",
    "Actuator",
    "LinearGuide",
    "RotaryArm",
    "RodFeed",
    "RodSpec",
    "ModelOptions",
    "Body",
    "MassProperties",
    "Design",
    "circular_shear_coefficient",
    "IDENTITY_QUATERNION",
    "UNIT_TOLERANCE",
    "PROXIMAL_JOINTS",
    "DISTAL_JOINTS",
    "ACTUATOR_KINDS",
    "ROD_MODELS",
    "PRINCIPALS",
]

#: Tolerance on the norm of unit vectors and quaternions (|norm - 1| <= this).
UNIT_TOLERANCE = 1e-9
#: Identity rotation as a scalar-first quaternion.
IDENTITY_QUATERNION: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
#: Allowed proximal (base) joints of a rod.
PROXIMAL_JOINTS = ("clamped", "clamped_free_twist")
#: Allowed distal (platform) joints of a rod.
DISTAL_JOINTS = ("spherical", "clamped", "clamped_free_twist")
#: Actuator kinds, as written in the ``kind`` field of a TOML file.
ACTUATOR_KINDS = ("linear_guide", "rotary_arm", "rod_feed")
#: Rod models the solver offers.
ROD_MODELS = ("kirchhoff", "cosserat")
#: What the inputs control: the platform position (3 inputs) or its full pose (6 inputs).
PRINCIPALS = ("position", "pose")
#: Shear coefficient used when the Poisson ratio is unknown.
DEFAULT_SHEAR_COEFFICIENT = 0.9

_PYTHON_SOURCE = "<python>"
_MODEL_LIMITS = {"segments": (1, 64), "steps_per_segment": (1, 10000)}


class DesignError(PcmkitError, ValueError):
    """A design (file or Python object) is invalid.

    The message has one line per problem, ``"<source>: <field path>: <problem>"``, where
    ``source`` is the file path (or ``"builtin:<name>"``, ``"<python>"``) and the field path is
    written as in the TOML file, e.g. ``actuators[1].limits``.

    Parameters
    ----------
    source : str
        The file (or other origin) of the design.
    problems : iterable of (str, str)
        ``(field_path, problem)`` pairs; an empty field path leaves that part out.

    Attributes
    ----------
    source : str
    problems : tuple of (str, str)

    Examples
    --------
    >>> err = DesignError("robot.toml", [("actuators[1].limits", "must be increasing")])
    >>> print(err)
    robot.toml: actuators[1].limits: must be increasing
    >>> isinstance(err, ValueError)
    True
    """

    def __init__(self, source: str, problems: Iterable[tuple[str, str]]) -> None:
        self.source = str(source)
        self.problems: tuple[tuple[str, str], ...] = tuple(
            (str(path), str(problem)) for path, problem in problems
        )
        lines = [
            f"{self.source}: {path}: {problem}" if path else f"{self.source}: {problem}"
            for path, problem in self.problems
        ]
        super().__init__("\n".join(lines) if lines else f"{self.source}: invalid design")

    def __reduce__(self) -> tuple[Any, ...]:  # keep pickling (multiprocessing) working
        return (type(self), (self.source, self.problems))


# ----------------------------------------------------------------------------------------------
# small checking helpers shared by the classes below (and by pcmkit.design.io)
# ----------------------------------------------------------------------------------------------


def _is_real(value: object) -> bool:
    """True for int/float (and NumPy scalars), False for bool and everything else."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def _fmt(value: object) -> str:
    """Short repr of a value for an error message."""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, tuple | list) and all(_is_real(v) for v in value):
        return "[" + ", ".join(_fmt(float(v)) for v in value) + "]"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _type_name(value: object) -> str:
    return type(value).__name__


def unit_norm_problem(vector: Sequence[float], what: str = "vector") -> str | None:
    """Say why ``vector`` is not of unit norm (to :data:`UNIT_TOLERANCE`), or return None.

    Parameters
    ----------
    vector : sequence of float
    what : str
        Name of the thing in the message (``"vector"``, ``"quaternion"``).

    Returns
    -------
    str or None
        The problem, suggesting the normalised value; None if the norm is 1.

    Examples
    --------
    >>> unit_norm_problem([0.0, 0.0, 1.0]) is None
    True
    >>> unit_norm_problem([0.0, 0.0, 2.0])
    'must be a unit vector (|v| = 1 to 1e-09), got |v| = 2.0; did you mean [0.0, 0.0, 1.0]?'
    """
    norm = math.sqrt(math.fsum(float(v) * float(v) for v in vector))
    if abs(norm - 1.0) <= UNIT_TOLERANCE:
        return None
    symbol = "|q|" if what == "quaternion" else "|v|"
    hint = ""
    if norm > 0.0 and math.isfinite(norm):
        hint = "; did you mean " + _fmt([float(v) / norm for v in vector]) + "?"
    return (
        f"must be a unit {what} ({symbol} = 1 to {UNIT_TOLERANCE:g}), got {symbol} = {norm!r}{hint}"
    )


def limits_problems(
    limits: Sequence[float], home: float, unit: str = "", *, positive: bool = False
) -> list[tuple[str, str]]:
    """Problems with an actuator's ``limits`` and ``home`` (field-relative paths).

    Parameters
    ----------
    limits : (float, float)
        Lower and upper input limit; must increase.
    home : float
        Home input; must lie within the limits (inclusive).
    unit : str
        Unit used in messages (``"m"``, ``"deg"``, ...).
    positive : bool
        Whether the lower limit must be > 0 (rod-feed actuators).

    Returns
    -------
    list of (str, str)
        ``(field, problem)`` pairs, empty when all is well.

    Examples
    --------
    >>> limits_problems((0.0, 0.6), 0.3)
    []
    >>> limits_problems((0.0, 0.6), 0.7, "m")
    [('home', 'must lie within limits [0.0, 0.6] m, got 0.7 m')]
    """
    problems: list[tuple[str, str]] = []
    lo, hi = float(limits[0]), float(limits[1])
    u = f" {unit}" if unit else ""
    if not lo < hi:
        problems.append(("limits", f"must be increasing [lower, upper], got [{lo!r}, {hi!r}]"))
    if positive and not lo > 0.0:
        problems.append(("limits", f"lower limit must be > 0 (a free rod length), got {lo!r}{u}"))
    if lo < hi and not lo <= float(home) <= hi:
        problems.append(("home", f"must lie within limits [{lo!r}, {hi!r}]{u}, got {home!r}{u}"))
    return problems


class _Checker:
    """Collects ``(field, problem)`` pairs and coerces the fields of a frozen dataclass."""

    def __init__(self, obj: object) -> None:
        self.obj = obj
        self.problems: list[tuple[str, str]] = []

    def add(self, path: str, problem: str) -> None:
        self.problems.append((path, problem))

    def _set(self, name: str, value: object) -> None:
        object.__setattr__(self.obj, name, value)

    def number(
        self,
        name: str,
        *,
        optional: bool = False,
        gt: float | None = None,
        ge: float | None = None,
        lt: float | None = None,
        le: float | None = None,
    ) -> float | None:
        value = getattr(self.obj, name)
        if value is None and optional:
            return None
        if not _is_real(value):
            self.add(
                name, f"expected a number (int or float), got {_type_name(value)} {_fmt(value)}"
            )
            return None
        x = float(value)
        if not math.isfinite(x):
            self.add(name, f"must be a finite number, got {x!r}")
            return None
        for bound, ok, sym in (
            (gt, lambda b: x > b, ">"),
            (ge, lambda b: x >= b, ">="),
            (lt, lambda b: x < b, "<"),
            (le, lambda b: x <= b, "<="),
        ):
            if bound is not None and not ok(bound):
                self.add(name, f"must be {sym} {bound!r}, got {x!r}")
        self._set(name, x)
        return x

    def integer(self, name: str, lo: int | None = None, hi: int | None = None) -> int | None:
        value = getattr(self.obj, name)
        if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
            self.add(name, f"expected an integer, got {_type_name(value)} {_fmt(value)}")
            return None
        n = int(value)
        if (lo is not None and n < lo) or (hi is not None and n > hi):
            self.add(name, f"must be an integer in [{lo}, {hi}], got {n}")
        self._set(name, n)
        return n

    def string(self, name: str, *, choices: Sequence[str] | None = None, nonempty: bool = False):
        value = getattr(self.obj, name)
        if not isinstance(value, str):
            self.add(name, f"expected a string, got {_type_name(value)} {_fmt(value)}")
            return None
        if choices is not None and value not in choices:
            allowed = ", ".join(repr(c) for c in choices)
            self.add(name, f"must be one of {allowed}, got {value!r}")
        if nonempty and not value.strip():
            self.add(name, "must not be empty")
        return value

    def boolean(self, name: str) -> bool | None:
        value = getattr(self.obj, name)
        if not isinstance(value, bool | np.bool_):
            self.add(name, f"expected true or false, got {_type_name(value)} {_fmt(value)}")
            return None
        self._set(name, bool(value))
        return bool(value)

    def vector(
        self, name: str, n: int | None, *, optional: bool = False, unit: str | None = None
    ) -> tuple[float, ...] | None:
        """Coerce a sequence of n finite numbers to a tuple of float (n=None: any length)."""
        value = getattr(self.obj, name)
        if value is None and optional:
            return None
        if isinstance(value, np.ndarray):
            value = value.tolist()
        if isinstance(value, str | bytes) or not isinstance(value, Sequence):
            what = f"{n} numbers" if n else "a list of numbers"
            self.add(name, f"expected {what}, got {_type_name(value)} {_fmt(value)}")
            return None
        if n is not None and len(value) != n:
            self.add(name, f"expected {n} numbers, got {len(value)}: {_fmt(value)}")
            return None
        out: list[float] = []
        for i, v in enumerate(value):
            if not _is_real(v):
                self.add(
                    f"{name}[{i}]",
                    f"expected a number (int or float), got {_type_name(v)} {_fmt(v)}",
                )
                return None
            if not math.isfinite(float(v)):
                self.add(f"{name}[{i}]", f"must be a finite number, got {float(v)!r}")
                return None
            out.append(float(v))
        result = tuple(out)
        if unit is not None:
            problem = unit_norm_problem(result, unit)
            if problem:
                self.add(name, problem)
        self._set(name, result)
        return result

    def raise_if_any(self, source: str = _PYTHON_SOURCE, prefix: str = "") -> None:
        if self.problems:
            raise DesignError(source, [(_join(prefix, p), m) for p, m in self.problems])


def _checked_number(name: str, value: object, **bounds: float) -> float:
    """Check one number like :meth:`_Checker.number`; raise DesignError if it is bad."""
    c = _Checker(types.SimpleNamespace(**{name: value}))
    x = c.number(name, **bounds)
    c.raise_if_any()
    assert x is not None
    return x


def _join(prefix: str, path: str) -> str:
    if not prefix:
        return path
    if not path:
        return prefix
    return prefix + path if path.startswith("[") else f"{prefix}.{path}"


# ----------------------------------------------------------------------------------------------
# material and cross-section
# ----------------------------------------------------------------------------------------------


def circular_shear_coefficient(poisson_ratio: float | None) -> float:
    """Timoshenko shear coefficient of a solid circular section.

    ``kappa = 6 (1 + nu) / (7 + 6 nu)`` (Cowper 1966); when the Poisson ratio is unknown
    (a material given by its shear modulus), ``kappa = 0.9``.

    Parameters
    ----------
    poisson_ratio : float or None

    Returns
    -------
    float

    Examples
    --------
    >>> round(circular_shear_coefficient(0.33), 4)
    0.8886
    >>> circular_shear_coefficient(None)
    0.9
    """
    if poisson_ratio is None:
        return DEFAULT_SHEAR_COEFFICIENT
    nu = float(poisson_ratio)
    return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)


@dataclass(frozen=True)
class Material:
    """A linear-elastic isotropic rod material.

    Parameters
    ----------
    name : str
        Name (the TOML table key under ``[materials]``).
    youngs_modulus : float
        E in Pa, > 0.
    shear_modulus : float
        G in Pa, > 0; must equal ``E / (2 (1 + nu))`` (to 1e-12 relative) if ``poisson_ratio``
        is given.
    poisson_ratio : float or None
        nu in (-1, 0.5), or None when the material was given by its shear modulus.
    density : float
        kg/m^3, >= 0 (used for self-weight only).
    strain_limit : float or None
        Largest allowed strain (dimensionless, > 0), e.g. for workspace checks.
    stress_limit : float or None
        Largest allowed stress in Pa, > 0.

    Examples
    --------
    >>> m = Material.isotropic("nitinol", 58e9, 6450.0, poisson_ratio=0.33, strain_limit=0.04)
    >>> round(m.shear_modulus / 1e9, 3)
    21.805
    """

    name: str
    youngs_modulus: float
    shear_modulus: float
    poisson_ratio: float | None
    density: float
    strain_limit: float | None = None
    stress_limit: float | None = None

    def __post_init__(self) -> None:
        c = _Checker(self)
        c.string("name", nonempty=True)
        e = c.number("youngs_modulus", gt=0.0)
        g = c.number("shear_modulus", gt=0.0)
        nu = c.number("poisson_ratio", optional=True, gt=-1.0, lt=0.5)
        c.number("density", ge=0.0)
        c.number("strain_limit", optional=True, gt=0.0)
        c.number("stress_limit", optional=True, gt=0.0)
        if e is not None and g is not None and nu is not None and -1.0 < nu < 0.5:
            expected = e / (2.0 * (1.0 + nu))
            if abs(g - expected) > 1e-12 * expected:
                c.add(
                    "shear_modulus",
                    f"must equal E / (2 (1 + nu)) = {expected!r} Pa for poisson_ratio {nu!r}, "
                    f"got {g!r} (give only one of poisson_ratio and shear_modulus)",
                )
        c.raise_if_any()

    @classmethod
    def isotropic(
        cls,
        name: str,
        youngs_modulus: float,
        density: float,
        *,
        poisson_ratio: float | None = None,
        shear_modulus: float | None = None,
        strain_limit: float | None = None,
        stress_limit: float | None = None,
    ) -> Material:
        """Build a material from E and exactly one of the Poisson ratio or shear modulus.

        Parameters
        ----------
        name : str
        youngs_modulus : float
            Pa.
        density : float
            kg/m^3.
        poisson_ratio, shear_modulus : float, optional
            Exactly one must be given; G = E / (2 (1 + nu)) when nu is given.
        strain_limit, stress_limit : float, optional

        Returns
        -------
        Material

        Examples
        --------
        >>> Material.isotropic("steel", 200e9, 8000.0, shear_modulus=80e9).poisson_ratio is None
        True
        """
        if (poisson_ratio is None) == (shear_modulus is None):
            raise DesignError(
                _PYTHON_SOURCE,
                [("poisson_ratio", "give exactly one of poisson_ratio and shear_modulus")],
            )
        if poisson_ratio is not None:
            nu = _checked_number("poisson_ratio", poisson_ratio, gt=-1.0, lt=0.5)
            if not _is_real(youngs_modulus):
                shear_modulus = math.nan  # let __post_init__ report the bad E
            else:
                shear_modulus = float(youngs_modulus) / (2.0 * (1.0 + nu))
        return cls(
            name=name,
            youngs_modulus=youngs_modulus,
            shear_modulus=shear_modulus,  # type: ignore[arg-type]
            poisson_ratio=poisson_ratio,
            density=density,
            strain_limit=strain_limit,
            stress_limit=stress_limit,
        )


@dataclass(frozen=True)
class Section:
    """Cross-section stiffnesses of a rod (already multiplied by the material moduli).

    Parameters
    ----------
    radius : float or None
        Radius in m of a solid circular section, or None for a general section.
    area : float
        Cross-section area A in m^2 (used for self-weight rho A g).
    bending_stiffness : float
        EI in N m^2 (same about both principal axes).
    torsional_stiffness : float
        GJ in N m^2.
    axial_stiffness : float
        EA in N.
    shear_stiffness : float
        Effective GA in N (kappa G A), used by the Cosserat model only.
    outer_radius : float or None
        Largest distance of the section from its centre line in m, needed to compute surface
        strain and stress; equals ``radius`` for a circular section.

    Notes
    -----
    Circular section of radius r (:meth:`circular`): A = pi r^2, I = pi r^4 / 4, J = 2 I,
    EI = E I, GJ = G J, EA = E A, GA = kappa G A with the circular-section shear coefficient
    ``kappa = 6 (1 + nu) / (7 + 6 nu)`` when nu is known, else 0.9
    (:func:`circular_shear_coefficient`). A general section (:meth:`general`) takes EI, GJ, EA
    directly; by default A = EA / E (homogeneous section) and GA = kappa (G / E) EA with the same
    kappa.

    Examples
    --------
    >>> steel = Material.isotropic("steel", 200e9, 8000.0, poisson_ratio=0.3)
    >>> s = Section.circular(0.001, steel)
    >>> round(s.bending_stiffness, 9)  # E pi r^4 / 4 in N m^2
    0.157079633
    """

    radius: float | None
    area: float
    bending_stiffness: float
    torsional_stiffness: float
    axial_stiffness: float
    shear_stiffness: float
    outer_radius: float | None

    def __post_init__(self) -> None:
        c = _Checker(self)
        r = c.number("radius", optional=True, gt=0.0)
        c.number("area", gt=0.0)
        for name in (
            "bending_stiffness",
            "torsional_stiffness",
            "axial_stiffness",
            "shear_stiffness",
        ):
            c.number(name, gt=0.0)
        ro = c.number("outer_radius", optional=True, gt=0.0)
        if r is not None and ro != r:
            c.add("outer_radius", f"must equal radius {r!r} for a circular section, got {ro!r}")
        c.raise_if_any()

    @classmethod
    def circular(
        cls, radius: float, material: Material, *, shear_coefficient: float | None = None
    ) -> Section:
        """Solid circular section of the given radius made of ``material``.

        Parameters
        ----------
        radius : float
            m, > 0.
        material : Material
        shear_coefficient : float, optional
            kappa in GA = kappa G A, > 0; default :func:`circular_shear_coefficient`
            (Cowper's). 1.0 gives GA = G A, as Till et al.'s Kse = diag(GA, GA, EA).

        Returns
        -------
        Section

        Examples
        --------
        >>> nitinol = Material.isotropic("nitinol", 58e9, 6450.0, poisson_ratio=0.33)
        >>> s = Section.circular(0.001, nitinol)
        >>> round(s.axial_stiffness), round(s.torsional_stiffness / s.bending_stiffness, 6)
        (182212, 0.75188)
        >>> s1 = Section.circular(0.001, nitinol, shear_coefficient=1.0)
        >>> s1.shear_stiffness == nitinol.shear_modulus * s1.area
        True
        """
        r = _checked_number("radius", radius, gt=0.0)
        area = math.pi * r * r
        inertia = math.pi * r**4 / 4.0
        if shear_coefficient is None:
            kappa = circular_shear_coefficient(material.poisson_ratio)
        else:
            kappa = _checked_number("shear_coefficient", shear_coefficient, gt=0.0)
        return cls(
            radius=r,
            area=area,
            bending_stiffness=material.youngs_modulus * inertia,
            torsional_stiffness=material.shear_modulus * 2.0 * inertia,
            axial_stiffness=material.youngs_modulus * area,
            shear_stiffness=kappa * material.shear_modulus * area,
            outer_radius=r,
        )

    @classmethod
    def general(
        cls,
        material: Material,
        *,
        bending_stiffness: float,
        torsional_stiffness: float,
        axial_stiffness: float,
        shear_stiffness: float | None = None,
        area: float | None = None,
        outer_radius: float | None = None,
    ) -> Section:
        """Section given by its stiffnesses (defaults: A = EA / E, GA = kappa (G / E) EA).

        Parameters
        ----------
        material : Material
            Used only for the defaults of ``area`` and ``shear_stiffness``.
        bending_stiffness, torsional_stiffness : float
            EI and GJ in N m^2.
        axial_stiffness : float
            EA in N.
        shear_stiffness : float, optional
            GA in N; default ``kappa * G / E * EA`` with kappa of
            :func:`circular_shear_coefficient`.
        area : float, optional
            m^2; default ``EA / E``.
        outer_radius : float, optional
            m; needed for strain/stress checks.

        Returns
        -------
        Section

        Examples
        --------
        >>> steel = Material.isotropic("steel", 200e9, 8000.0, shear_modulus=80e9)
        >>> s = Section.general(steel, bending_stiffness=0.5, torsional_stiffness=0.4,
        ...                     axial_stiffness=2e5)
        >>> s.area, s.shear_stiffness
        (1e-06, 72000.0)
        """
        if shear_stiffness is None and _is_real(axial_stiffness):
            kappa = circular_shear_coefficient(material.poisson_ratio)
            shear_stiffness = (
                kappa * material.shear_modulus / material.youngs_modulus * float(axial_stiffness)
            )
        if area is None and _is_real(axial_stiffness):
            area = float(axial_stiffness) / material.youngs_modulus
        return cls(
            radius=None,
            area=area,  # type: ignore[arg-type]
            bending_stiffness=bending_stiffness,
            torsional_stiffness=torsional_stiffness,
            axial_stiffness=axial_stiffness,
            shear_stiffness=shear_stiffness,  # type: ignore[arg-type]
            outer_radius=outer_radius,
        )


# ----------------------------------------------------------------------------------------------
# actuators
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class Actuator:
    """Common part of every actuator (abstract: use a subclass).

    Parameters
    ----------
    name : str
        Human-readable name, e.g. ``"guide 1"``.
    limits : (float, float)
        Lower and upper input limit (m or rad, see the subclass), increasing.
    home : float
        Homing input, within ``limits``.
    max_speed : float or None
        Largest input speed (m/s or rad/s), > 0.
    max_acceleration : float or None
        Largest input acceleration (m/s^2 or rad/s^2), > 0.

    Attributes
    ----------
    kind : str
        ``"linear_guide"``, ``"rotary_arm"`` or ``"rod_feed"``.
    input_unit : str
        ``"m"`` or ``"rad"``.

    Examples
    --------
    >>> g = LinearGuide(name="g", origin=(0, 0, 0), direction=(0, 0, -1), limits=(0, 0.6),
    ...                 home=0.3)
    >>> isinstance(g, Actuator), g.kind, g.limits
    (True, 'linear_guide', (0.0, 0.6))
    """

    kind: str = ""
    name: str
    limits: tuple[float, float]
    home: float
    max_speed: float | None = None
    max_acceleration: float | None = None

    input_unit = "m"

    def __post_init__(self) -> None:
        if type(self) is Actuator:
            raise TypeError("Actuator is abstract: use LinearGuide, RotaryArm or RodFeed")
        c = _Checker(self)
        self._check(c)
        c.raise_if_any()

    def _check(self, c: _Checker) -> None:
        c.string("name", nonempty=True)
        limits = c.vector("limits", 2)
        home = c.number("home")
        c.number("max_speed", optional=True, gt=0.0)
        c.number("max_acceleration", optional=True, gt=0.0)
        if limits is not None and home is not None:
            for path, problem in limits_problems(
                limits, home, self.input_unit, positive=isinstance(self, RodFeed)
            ):
                c.add(path, problem)

    def moving_point(self, value: float) -> NDArray[np.float64]:
        """Position (m, global frame) of the actuator's moving point for input ``value``.

        Rod bases attached to this actuator sit at ``moving_point(value) + rod.offset``.

        Parameters
        ----------
        value : float
            Actuator input (m or rad).

        Returns
        -------
        ndarray, shape (3,)

        Examples
        --------
        >>> g = LinearGuide(name="g", origin=(1, 0, 0), direction=(0, 0, -1), limits=(0, 1),
        ...                 home=0)
        >>> g.moving_point(0.5).tolist()
        [1.0, 0.0, -0.5]
        """
        raise NotImplementedError  # pragma: no cover


@dataclass(frozen=True, kw_only=True)
class LinearGuide(Actuator):
    """A carriage on a straight guide: moving point = ``origin + input * direction``.

    Parameters
    ----------
    origin : (float, float, float)
        m, the moving point at input 0.
    direction : (float, float, float)
        Unit vector along which the carriage moves as the input (m) grows.
    name, limits, home, max_speed, max_acceleration
        See :class:`Actuator`; input in m.

    Examples
    --------
    >>> g = LinearGuide(name="g", origin=(0.3, 0, 0), direction=(0, 0, -1), limits=(0, 0.6),
    ...                 home=0.3)
    >>> g.moving_point(0.3).tolist()
    [0.3, 0.0, -0.3]
    """

    kind: str = field(default="linear_guide", init=False)
    origin: tuple[float, float, float]
    direction: tuple[float, float, float]

    def _check(self, c: _Checker) -> None:
        super()._check(c)
        c.vector("origin", 3)
        c.vector("direction", 3, unit="vector")

    def moving_point(self, value: float) -> NDArray[np.float64]:
        """Moving point ``origin + value * direction`` (m).

        Parameters
        ----------
        value : float
            Input in m.

        Returns
        -------
        ndarray, shape (3,)

        Examples
        --------
        >>> g = LinearGuide(name="g", origin=(0, 0, 0), direction=(1, 0, 0), limits=(0, 1),
        ...                 home=0)
        >>> g.moving_point(0.25).tolist()
        [0.25, 0.0, 0.0]
        """
        return np.asarray(self.origin) + float(value) * np.asarray(self.direction)


@dataclass(frozen=True, kw_only=True)
class RotaryArm(Actuator):
    """A motor turning an arm whose tip carries the rod clamp (kept level by a parallelogram).

    Moving point = ``axis_point + arm_length (cos t zero_direction + sin t (axis x
    zero_direction))`` for the input angle t (rad); the clamp translates without rotating.

    Parameters
    ----------
    axis_point : (float, float, float)
        A point (m) on the motor axis, the centre of the arm's circle.
    axis : (float, float, float)
        Unit vector along the motor axis (right-hand rule gives positive t).
    zero_direction : (float, float, float)
        Unit vector perpendicular to ``axis``: the arm direction at t = 0.
    arm_length : float
        m, > 0.
    name, limits, home, max_speed, max_acceleration
        See :class:`Actuator`; input in rad (TOML files may give ``limits_deg``/``home_deg``).

    Examples
    --------
    >>> a = RotaryArm(name="m", axis_point=(0.1, 0, 0), axis=(0, -1, 0),
    ...               zero_direction=(1, 0, 0), arm_length=0.25, limits=(-0.5, 1.5), home=0)
    >>> [round(float(x), 12) for x in a.moving_point(math.pi / 2)]
    [0.1, 0.0, 0.25]
    """

    kind: str = field(default="rotary_arm", init=False)
    axis_point: tuple[float, float, float]
    axis: tuple[float, float, float]
    zero_direction: tuple[float, float, float]
    arm_length: float

    input_unit = "rad"

    def _check(self, c: _Checker) -> None:
        super()._check(c)
        c.vector("axis_point", 3)
        axis = c.vector("axis", 3, unit="vector")
        zero = c.vector("zero_direction", 3, unit="vector")
        c.number("arm_length", gt=0.0)
        if axis is not None and zero is not None:
            dot = math.fsum(a * b for a, b in zip(axis, zero, strict=True))
            if abs(dot) > UNIT_TOLERANCE:
                c.add(
                    "zero_direction",
                    f"must be perpendicular to axis (|dot| <= {UNIT_TOLERANCE:g}), "
                    f"got dot = {dot!r}",
                )

    def moving_point(self, value: float) -> NDArray[np.float64]:
        """Arm tip for motor angle ``value`` (rad).

        Parameters
        ----------
        value : float
            Input angle t in rad.

        Returns
        -------
        ndarray, shape (3,)
            ``axis_point + arm_length (cos t e0 + sin t (axis x e0))``, e0 = zero_direction.

        Examples
        --------
        >>> a = RotaryArm(name="m", axis_point=(0, 0, 0), axis=(0, 0, 1),
        ...               zero_direction=(1, 0, 0), arm_length=2.0, limits=(-1, 2), home=0)
        >>> [round(float(x), 12) for x in a.moving_point(math.pi / 2)]
        [0.0, 2.0, 0.0]
        """
        e0 = np.asarray(self.zero_direction)
        e1 = np.cross(np.asarray(self.axis), e0)
        t = float(value)
        return np.asarray(self.axis_point) + self.arm_length * (math.cos(t) * e0 + math.sin(t) * e1)


@dataclass(frozen=True, kw_only=True)
class RodFeed(Actuator):
    """Rods pushed through fixed holes: the input is the free rod length (m).

    The rods using this actuator start at ``origin + rod.offset`` (fixed) and have free length
    equal to the input; their :attr:`RodSpec.length` is None.

    Parameters
    ----------
    origin : (float, float, float)
        m, reference point of the feed (usually the hole itself, with zero rod offset).
    name, limits, home, max_speed, max_acceleration
        See :class:`Actuator`; input in m, lower limit > 0.

    Examples
    --------
    >>> f = RodFeed(name="feed 1", origin=(0.087, 0, 0), limits=(0.2, 1.0), home=0.5)
    >>> f.moving_point(0.7).tolist()  # the hole does not move
    [0.087, 0.0, 0.0]
    """

    kind: str = field(default="rod_feed", init=False)
    origin: tuple[float, float, float]

    def _check(self, c: _Checker) -> None:
        super()._check(c)
        c.vector("origin", 3)

    def moving_point(self, value: float) -> NDArray[np.float64]:
        """The fixed ``origin`` (the input changes the rod length, not the base).

        Parameters
        ----------
        value : float
            Free rod length in m (unused here).

        Returns
        -------
        ndarray, shape (3,)

        Examples
        --------
        >>> RodFeed(name="f", origin=(0, 0, 0), limits=(0.2, 1), home=0.5).moving_point(1).tolist()
        [0.0, 0.0, 0.0]
        """
        return np.asarray(self.origin, dtype=float).copy()


# ----------------------------------------------------------------------------------------------
# rods, options, design
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class RodSpec:
    """One elastic rod: where it starts, how it is held at both ends, what it is made of.

    Parameters
    ----------
    actuator : int
        Index of the actuator that carries the rod's base.
    offset : (float, float, float)
        m, global frame: rod base minus the actuator's moving point (for a rod feed: minus its
        ``origin``). The clamp translates without rotating.
    base_orientation : (float, float, float, float)
        Unit quaternion (scalar first) of the rod frame at the base; the rod tangent is the
        frame's local z. Default identity (tangent = global +z).
    length : float or None
        Free length in m; None exactly when the actuator is a :class:`RodFeed`.
    proximal_joint : str
        ``"clamped"`` or ``"clamped_free_twist"``.
    distal_joint : str
        ``"spherical"``, ``"clamped"`` or ``"clamped_free_twist"``.
    attachment : (float, float, float)
        m, distal point in the platform frame.
    attachment_orientation : (float, float, float, float)
        Unit quaternion, platform frame: orientation a clamped distal end must match (its local
        z is the rod tangent). Default identity.
    material : Material
    section : Section
    tilt_limit : float or None
        rad in (0, pi], largest angle between the rod's tip tangent and the joint's mounting
        axis (:attr:`mounting_axis`); only for spherical joints.
    joint_axis : (float, float, float) or None
        Unit vector, platform frame: the mounting axis of a spherical or clamped_free_twist
        distal joint (a rod-end bearing's axis, a free-twist joint's twist axis), from which
        the joint tilt is measured. None: the z axis of ``attachment_orientation``. A
        clamped_free_twist joint holds the rod along that z axis, so its joint_axis must be
        that axis; a clamped joint takes none (its frame is ``attachment_orientation``).

    Examples
    --------
    >>> m = Material.isotropic("nitinol", 58e9, 6450.0, poisson_ratio=0.33)
    >>> rod = RodSpec(actuator=0, offset=(0, 0.05, 0), length=0.7, proximal_joint="clamped",
    ...               distal_joint="spherical", attachment=(0.06, 0.05, 0), material=m,
    ...               section=Section.circular(0.001, m))
    >>> rod.base_orientation, rod.tilt_limit, rod.mounting_axis
    ((1.0, 0.0, 0.0, 0.0), None, (0.0, 0.0, 1.0))
    """

    actuator: int
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    base_orientation: tuple[float, float, float, float] = IDENTITY_QUATERNION
    length: float | None
    proximal_joint: str
    distal_joint: str
    attachment: tuple[float, float, float]
    attachment_orientation: tuple[float, float, float, float] = IDENTITY_QUATERNION
    material: Material
    section: Section
    tilt_limit: float | None = None
    joint_axis: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        c = _Checker(self)
        c.integer("actuator", lo=0)
        c.vector("offset", 3)
        c.vector("base_orientation", 4, unit="quaternion")
        c.number("length", optional=True, gt=0.0)
        c.string("proximal_joint", choices=PROXIMAL_JOINTS)
        distal = c.string("distal_joint", choices=DISTAL_JOINTS)
        c.vector("attachment", 3)
        frame = c.vector("attachment_orientation", 4, unit="quaternion")
        n_problems = len(c.problems)
        axis = c.vector("joint_axis", 3, optional=True, unit="vector")
        if axis is not None and len(c.problems) == n_problems:
            if distal == "clamped":
                c.add("joint_axis", "does not apply to a clamped joint (its frame is "
                      "attachment_orientation); give it for spherical or clamped_free_twist")
            elif distal == "clamped_free_twist" and frame is not None:
                z = _quaternion_z(frame)
                if max(abs(a - b) for a, b in zip(axis, z, strict=True)) > UNIT_TOLERANCE:
                    c.add("joint_axis", "a clamped_free_twist joint holds the rod along the z "
                          f"axis of attachment_orientation, {_fmt(list(z))}; joint_axis must "
                          f"be that axis (to {UNIT_TOLERANCE:g}) or be left out, got "
                          f"{_fmt(list(axis))}")
        if not isinstance(self.material, Material):
            c.add("material", f"expected a Material, got {_type_name(self.material)}")
        if not isinstance(self.section, Section):
            c.add("section", f"expected a Section, got {_type_name(self.section)}")
        tilt = c.number("tilt_limit", optional=True, gt=0.0, le=math.pi)
        if tilt is not None and distal is not None and distal != "spherical":
            c.add("tilt_limit", f"applies only to a spherical distal joint, not {distal!r}")
        c.raise_if_any()

    @property
    def mounting_axis(self) -> tuple[float, float, float]:
        """Axis of the distal joint in the platform frame: ``joint_axis``, else the z axis of
        ``attachment_orientation``.

        Examples
        --------
        >>> m = Material.isotropic("steel", 200e9, 8000.0, poisson_ratio=0.3)
        >>> rod = RodSpec(actuator=0, length=0.5, proximal_joint="clamped",
        ...               distal_joint="spherical", attachment=(0.1, 0, 0), material=m,
        ...               section=Section.circular(0.001, m), joint_axis=(0.6, 0.0, 0.8))
        >>> rod.mounting_axis
        (0.6, 0.0, 0.8)
        """
        if self.joint_axis is not None:
            return self.joint_axis
        return _quaternion_z(self.attachment_orientation)


def _quaternion_z(q: Sequence[float]) -> tuple[float, float, float]:
    """Third column of the rotation matrix of a unit quaternion (scalar first)."""
    w, x, y, z = (float(v) for v in q)
    return (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y))


@dataclass(frozen=True, kw_only=True)
class ModelOptions:
    """Choices of the rod model and its discretisation.

    Parameters
    ----------
    rod_model : str
        ``"kirchhoff"`` (inextensible, unshearable; the paper's model) or ``"cosserat"``.
    self_weight : bool
        Whether rod weight (rho A g) is applied; default False (as in the paper).
    segments : int
        Shooting segments per rod, 1..64.
    steps_per_segment : int
        Integration steps per segment, 1..10000.

    Examples
    --------
    >>> ModelOptions()
    ModelOptions(rod_model='kirchhoff', self_weight=False, segments=4, steps_per_segment=10)
    """

    rod_model: str = "kirchhoff"
    self_weight: bool = False
    segments: int = 4
    steps_per_segment: int = 10

    def __post_init__(self) -> None:
        c = _Checker(self)
        c.string("rod_model", choices=ROD_MODELS)
        c.boolean("self_weight")
        for name, (lo, hi) in _MODEL_LIMITS.items():
            c.integer(name, lo, hi)
        c.raise_if_any(prefix="model")


def _inertia_problem(values: Sequence[float]) -> str | None:
    """Why six numbers [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (kg m^2) are not an inertia tensor."""
    J = inertia_matrix(values)
    lam = np.linalg.eigvalsh(J)
    scale = max(float(np.abs(lam).max()), 1e-300)
    if lam[0] < -1e-9 * scale:
        return (f"is not positive semidefinite (eigenvalues {', '.join(f'{x:.6g}' for x in lam)}"
                " kg m^2)")
    a, b, c = np.diag(J)
    if a + b < c - 1e-9 * scale or a + c < b - 1e-9 * scale or b + c < a - 1e-9 * scale:
        return (f"violates the triangle inequality of principal moments (Ixx, Iyy, Izz = "
                f"{a:.6g}, {b:.6g}, {c:.6g} kg m^2): no mass distribution has them")
    return None


def inertia_matrix(values: Sequence[float]) -> NDArray[np.float64]:
    """The symmetric 3 x 3 tensor of [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (kg m^2).

    Examples
    --------
    >>> inertia_matrix([1, 2, 3, 0.1, 0, 0])[0].tolist()
    [1.0, 0.1, 0.0]
    """
    xx, yy, zz, xy, xz, yz = (float(v) for v in values)
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


@dataclass(frozen=True, kw_only=True)
class Body:
    """A rigid body fixed to the platform (a sensor, a gripper, a payload).

    Parameters
    ----------
    name : str
    mass : float
        kg, >= 0.
    position : (float, float, float)
        m, its centre of mass in the platform frame.
    inertia : (float, float, float, float, float, float)
        kg m^2, [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] about its centre of mass in the platform
        frame (positive semidefinite); default zero (a point mass).

    Examples
    --------
    >>> Body(name="imu", mass=0.05, position=(0.0, 0.0, 0.01)).mass
    0.05
    """

    name: str
    mass: float
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: tuple[float, float, float, float, float, float] = (0.0,) * 6

    def __post_init__(self) -> None:
        c = _Checker(self)
        c.string("name", nonempty=True)
        c.number("mass", ge=0.0)
        c.vector("position", 3)
        inertia = c.vector("inertia", 6)
        if inertia is not None:
            problem = _inertia_problem(inertia)
            if problem:
                c.add("inertia", problem)
        c.raise_if_any()


@dataclass(frozen=True)
class MassProperties:
    """The platform with its bodies as one rigid body (platform frame).

    ``mass`` kg; ``com`` (3,) m, the centre of mass; ``inertia`` (3, 3) kg m^2 about it.
    """

    mass: float
    com: NDArray[np.float64]
    inertia: NDArray[np.float64]


def _combine(parts: Sequence[tuple[float, Sequence[float], NDArray[np.float64]]]
             ) -> MassProperties:
    """One body of parts (mass, centre of mass, inertia about it): the parallel-axis sum."""
    m = sum(p[0] for p in parts)
    if m <= 0.0:
        return MassProperties(0.0, np.zeros(3), np.zeros((3, 3)))
    com = sum(p[0] * np.asarray(p[1], dtype=float) for p in parts) / m
    J = np.zeros((3, 3))
    for mi, ci, Ji in parts:
        d = np.asarray(ci, dtype=float) - com
        J += Ji + mi * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return MassProperties(float(m), com, J)


@dataclass(frozen=True, kw_only=True)
class Design:
    """A complete, validated robot description (immutable).

    Parameters
    ----------
    name : str
    description : str
    source : str
        Where it came from: a file path, ``"builtin:<name>"`` or ``"<python>"``. Provenance
        only: it is not part of equality, so ``load(save(d)) == d``.
    actuators : tuple of Actuator
        Indexed from 0; input i belongs to actuator i.
    rods : tuple of RodSpec
    gravity : (float, float, float)
        m/s^2, global frame (applied to rods only if ``model.self_weight``, and to the platform
        mass).
    platform_mass : float
        kg, >= 0.
    platform_com : (float, float, float)
        m, the platform's centre of mass in the platform frame (default the reference point:
        its weight then adds no moment).
    platform_inertia : (float, float, float, float, float, float)
        kg m^2, [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] about the platform's centre of mass, platform
        frame (dynamics).
    bodies : tuple of Body
        Rigid bodies fixed to the platform (a sensor): their mass and centre of mass add to
        the platform's (:meth:`mass_properties`).
    model : ModelOptions
    home_inputs : tuple of float or None
        One input per actuator, each within its limits.
    home_position : (float, float, float) or None
        m, platform reference point at home (a solver derives the inputs by IK).
    home_orientation : (float, float, float, float) or None
        Unit quaternion of the platform at home; defaults to identity when ``home_position``
        is given and is None otherwise.
    principal : str or None
        ``"position"`` (3 inputs control the platform position, orientation parasitic) or
        ``"pose"`` (6 inputs control position and orientation). None: derived from the number
        of inputs (3 -> position, 6 -> pose). Always a str after construction.
    notes : str
        Which numbers are published and which are assumptions.

    Examples
    --------
    >>> from pcmkit.design import load_builtin
    >>> d = load_builtin("vertical-delta")
    >>> d.n_inputs, d.n_rods, d.principal
    (3, 6, 'position')
    >>> d.with_options(rod_model="cosserat").model.rod_model
    'cosserat'
    """

    name: str
    description: str = ""
    source: str = field(default=_PYTHON_SOURCE, compare=False)
    actuators: tuple[Actuator, ...]
    rods: tuple[RodSpec, ...]
    gravity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    platform_mass: float = 0.0
    platform_com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    platform_inertia: tuple[float, float, float, float, float, float] = (0.0,) * 6
    bodies: tuple[Body, ...] = ()
    model: ModelOptions = field(default_factory=ModelOptions)
    home_inputs: tuple[float, ...] | None = None
    home_position: tuple[float, float, float] | None = None
    home_orientation: tuple[float, float, float, float] | None = None
    principal: str | None = None
    notes: str = ""

    def __post_init__(self) -> None:
        c = _Checker(self)
        c.string("name", nonempty=True)
        c.string("description")
        c.string("notes")
        c.vector("gravity", 3)
        c.number("platform_mass", ge=0.0)
        c.vector("platform_com", 3)
        inertia = c.vector("platform_inertia", 6)
        if inertia is not None:
            problem = _inertia_problem(inertia)
            if problem:
                c.add("platform_inertia", problem)
        bodies = self._tuple_of(c, "bodies", Body)
        if bodies:
            names = [b.name for b in bodies]
            for k, name in enumerate(names):
                if names.index(name) != k:
                    c.add(f"bodies[{k}].name", f"{name!r} is used by bodies[{names.index(name)}]"
                          " too: names must be unique")
        if not isinstance(self.model, ModelOptions):
            c.add("model", f"expected ModelOptions, got {_type_name(self.model)}")
        actuators = self._tuple_of(c, "actuators", Actuator)
        rods = self._tuple_of(c, "rods", RodSpec)
        if actuators is None or rods is None:
            c.raise_if_any(self.source)
        assert actuators is not None and rods is not None
        n_inputs = len(actuators)
        if n_inputs == 0:
            c.add("actuators", "at least one actuator is required")
        if not rods:
            c.add("rods", "at least one rod is required")

        used = [0] * n_inputs
        for i, rod in enumerate(rods):
            if not 0 <= rod.actuator < n_inputs:
                c.add(
                    f"rods[{i}].actuator",
                    f"actuator index {rod.actuator} does not exist (the design has {n_inputs} "
                    f"actuators, indices 0..{n_inputs - 1})",
                )
                continue
            used[rod.actuator] += 1
            feed = isinstance(actuators[rod.actuator], RodFeed)
            if feed and rod.length is not None:
                c.add(
                    f"rods[{i}].length",
                    f"must not be given: actuator {rod.actuator} is a rod_feed, whose input is "
                    "the free rod length",
                )
            elif not feed and rod.length is None:
                c.add(f"rods[{i}].length", "required field missing (free rod length in m, > 0)")
        for k, count in enumerate(used):
            if count == 0:
                c.add(f"actuators[{k}]", "is not used by any rod")

        home = c.vector("home_inputs", None, optional=True)
        if home is not None:
            if len(home) != n_inputs:
                c.add(
                    "home_inputs", f"expected {n_inputs} values (one per actuator), got {len(home)}"
                )
            else:
                for k, (value, act) in enumerate(zip(home, actuators, strict=True)):
                    lo, hi = act.limits
                    if not lo <= value <= hi:
                        c.add(
                            f"home_inputs[{k}]",
                            f"must lie within actuators[{k}].limits [{lo!r}, {hi!r}] "
                            f"{act.input_unit}, got {value!r}",
                        )
        position = c.vector("home_position", 3, optional=True)
        if self.home_orientation is not None and self.home_position is None:
            c.add("home_orientation", "requires home_position")
        elif self.home_position is not None and self.home_orientation is None:
            object.__setattr__(self, "home_orientation", IDENTITY_QUATERNION)
        c.vector("home_orientation", 4, optional=True, unit="quaternion")
        if home is None and position is None and self.home_position is None:
            c.add("home_inputs", "give home_inputs or home_position (or both)")

        expected = {3: "position", 6: "pose"}
        if self.principal is None:
            if n_inputs in expected:
                object.__setattr__(self, "principal", expected[n_inputs])
            elif n_inputs:
                c.add(
                    "principal",
                    f'cannot be derived for {n_inputs} inputs: only 3 ("position") or 6 '
                    '("pose") inputs are supported',
                )
        else:
            principal = c.string("principal", choices=PRINCIPALS)
            need = {"position": 3, "pose": 6}.get(principal or "")
            if need is not None and n_inputs != need:
                c.add("principal", f"{principal!r} needs {need} inputs, the design has {n_inputs}")
        c.raise_if_any(self.source)

    def mass_properties(self) -> MassProperties:
        """The platform and its bodies as one rigid body: total mass, centre of mass and
        inertia about it (platform frame).

        Examples
        --------
        >>> from dataclasses import replace
        >>> from pcmkit.design import load_builtin
        >>> d = replace(load_builtin("keops-delta"), platform_mass=0.1,
        ...             bodies=(Body(name="imu", mass=0.1, position=(0.0, 0.0, 0.02)),))
        >>> mp = d.mass_properties()
        >>> round(mp.mass, 6), mp.com.round(6).tolist()
        (0.2, [0.0, 0.0, 0.01])
        """
        parts = [(self.platform_mass, self.platform_com, inertia_matrix(self.platform_inertia))]
        parts += [(b.mass, b.position, inertia_matrix(b.inertia)) for b in self.bodies]
        return _combine(parts)

    def _tuple_of(self, c: _Checker, name: str, cls: type) -> tuple[Any, ...] | None:
        """Coerce field ``name`` to a tuple of ``cls``; None (problems added) if it is not."""
        value = getattr(self, name)
        if isinstance(value, str) or not isinstance(value, Iterable):
            c.add(name, f"expected a sequence of {cls.__name__}, got {_type_name(value)}")
            return None
        items = tuple(value)
        object.__setattr__(self, name, items)
        bad = [i for i, item in enumerate(items) if not isinstance(item, cls)]
        for i in bad:
            c.add(f"{name}[{i}]", f"expected {cls.__name__}, got {_type_name(items[i])}")
        return None if bad else items

    @property
    def n_rods(self) -> int:
        """Number of rods.

        Examples
        --------
        >>> from pcmkit.design import load_builtin
        >>> load_builtin("stewart-gough").n_rods
        6
        """
        return len(self.rods)

    @property
    def n_inputs(self) -> int:
        """Number of inputs (= number of actuators).

        Examples
        --------
        >>> from pcmkit.design import load_builtin
        >>> load_builtin("keops-delta").n_inputs
        3
        """
        return len(self.actuators)

    def with_options(self, **options: Any) -> Design:
        """A copy of this design with some :class:`ModelOptions` fields changed.

        Parameters
        ----------
        **options
            ``rod_model``, ``self_weight``, ``segments``, ``steps_per_segment``.

        Returns
        -------
        Design

        Raises
        ------
        DesignError
            For an unknown option or a value out of range.

        Examples
        --------
        >>> from pcmkit.design import load_builtin
        >>> d = load_builtin("keops-delta").with_options(self_weight=True, segments=8)
        >>> d.model.self_weight, d.model.segments
        (True, 8)
        """
        allowed = [f.name for f in dataclasses.fields(ModelOptions)]
        unknown = [k for k in options if k not in allowed]
        if unknown:
            raise DesignError(
                self.source,
                [(f"model.{k}", f"unknown option; allowed: {', '.join(allowed)}") for k in unknown],
            )
        return dataclasses.replace(self, model=dataclasses.replace(self.model, **options))

    def rod_base_positions(self, inputs: ArrayLike) -> NDArray[np.float64]:
        """Base point of every rod (m, global frame) for the given inputs.

        Parameters
        ----------
        inputs : array_like, shape (n_inputs,)

        Returns
        -------
        ndarray, shape (n_rods, 3)
            ``actuators[rod.actuator].moving_point(inputs[rod.actuator]) + rod.offset``.

        Examples
        --------
        >>> from pcmkit.design import load_builtin
        >>> d = load_builtin("vertical-delta")
        >>> d.rod_base_positions([0.3, 0.3, 0.3])[0].round(12).tolist()  # az 0, "+" rod
        [0.3, 0.05, -0.3]
        """
        q = self._inputs_array(inputs)
        points = [self.actuators[r.actuator].moving_point(q[r.actuator]) for r in self.rods]
        return np.asarray(points, dtype=float).reshape(-1, 3) + np.asarray(
            [r.offset for r in self.rods], dtype=float
        ).reshape(-1, 3)

    def rod_lengths(self, inputs: ArrayLike) -> NDArray[np.float64]:
        """Free length of every rod (m): ``rod.length``, or the input of its rod feed.

        Parameters
        ----------
        inputs : array_like, shape (n_inputs,)

        Returns
        -------
        ndarray, shape (n_rods,)

        Examples
        --------
        >>> from pcmkit.design import load_builtin
        >>> load_builtin("stewart-gough").rod_lengths([0.5] * 6).tolist()
        [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
        """
        q = self._inputs_array(inputs)
        return np.array(
            [q[r.actuator] if r.length is None else r.length for r in self.rods], dtype=float
        )

    def _inputs_array(self, inputs: ArrayLike) -> NDArray[np.float64]:
        q = np.asarray(inputs, dtype=float).reshape(-1)
        if q.shape != (self.n_inputs,):
            raise ValueError(f"expected {self.n_inputs} inputs, got shape {np.shape(inputs)}")
        return q
