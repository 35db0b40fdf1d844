"""Robot designs: validated immutable descriptions, TOML files, and the built-in designs.

>>> from pcmkit.design import read_design
>>> read_design("keops-delta").n_rods
6

``read_design`` was called ``load_design``: the old name still works but warns (it is not the
:func:`pcmkit.load_design` that builds a Robot).
"""

from .io import (
    builtin_designs,
    design_to_toml,
    load_builtin,
    load_design,  # noqa: F401 - the deprecated name of read_design, kept importable
    load_design_file,
    loads_design,
    read_design,
    save_design,
)
from .schema import (
    Actuator,
    Body,
    Design,
    DesignError,
    LinearGuide,
    MassProperties,
    Material,
    ModelOptions,
    RodFeed,
    RodSpec,
    RotaryArm,
    Section,
)

__all__ = [
    "Body",
    "Design",
    "MassProperties",
    "Material",
    "Section",
    "RodSpec",
    "Actuator",
    "LinearGuide",
    "RotaryArm",
    "RodFeed",
    "ModelOptions",
    "DesignError",
    "read_design",
    "load_design_file",
    "loads_design",
    "load_builtin",
    "builtin_designs",
    "save_design",
    "design_to_toml",
]
