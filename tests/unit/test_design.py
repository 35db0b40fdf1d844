"""Tests of the design layer: built-in designs, Delta geometry (docs/model.md sections 2.3 and
3), TOML round trip, and the error messages for bad design files."""

from __future__ import annotations

import dataclasses
import math
import pickle
from pathlib import Path

import numpy as np
import pytest

from pcmkit.design import (
    Design,
    DesignError,
    LinearGuide,
    Material,
    ModelOptions,
    RodFeed,
    RodSpec,
    RotaryArm,
    Section,
    builtin_designs,
    design_to_toml,
    load_builtin,
    load_design_file,
    loads_design,
    read_design,
    save_design,
)

BUILTIN_DIR = Path(__file__).resolve().parents[2] / "src" / "pcmkit" / "design" / "builtin"
EXPECTED_BUILTINS = [
    "horizontal-delta",
    "keops-delta",
    "rotational-delta",
    "stewart-gough",
    "vertical-delta",
]
AZIMUTHS = np.radians([0.0, 120.0, 240.0])


def frame(az: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """docs/model.md section 2.3: e_r, e_t, e_z (paper frame, z down)."""
    return (
        np.array([math.cos(az), math.sin(az), 0.0]),
        np.array([-math.sin(az), math.cos(az), 0.0]),
        np.array([0.0, 0.0, 1.0]),
    )


def builtin_text(name: str) -> str:
    return (BUILTIN_DIR / f"{name}.toml").read_text(encoding="utf-8")


def write(tmp_path: Path, text: str, name: str = "robot.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def error_of(tmp_path: Path, text: str, name: str = "robot.toml") -> DesignError:
    path = write(tmp_path, text, name)
    with pytest.raises(DesignError) as info:
        load_design_file(path)
    assert str(path) in str(info.value)
    return info.value


# ----------------------------------------------------------------------------------------------
# built-in designs
# ----------------------------------------------------------------------------------------------


def test_builtin_names():
    assert builtin_designs() == EXPECTED_BUILTINS


@pytest.mark.parametrize("name", EXPECTED_BUILTINS)
def test_every_builtin_loads(name):
    design = load_builtin(name)
    assert isinstance(design, Design)
    assert design.name == name
    assert design.source == f"builtin:{name}"
    assert design.n_rods == 6
    assert design.notes.strip(), "every builtin must say what is published and what is assumed"
    assert "ssumed" in design.notes
    assert read_design(name) == design
    if name == "stewart-gough":
        assert design.n_inputs == 6 and design.principal == "pose"
    else:
        assert design.n_inputs == 3 and design.principal == "position"
        assert design.home_inputs is not None and design.home_position is None
        assert design.home_orientation is None
        assert design.gravity == (0.0, 0.0, 9.81)
        assert design.model == ModelOptions()  # kirchhoff, no self weight: the paper's model


@pytest.mark.parametrize("name", EXPECTED_BUILTINS)
def test_builtin_file_states_published_and_assumed(name):
    text = builtin_text(name)
    assert "PUBLISHED" in text or "LITERATURE" in text
    assert "ASSUMED" in text


def test_delta_builtins_state_model_values_explicitly():
    # the builtin files spell out every [delta] number instead of relying on defaults
    for name in ("keops-delta", "vertical-delta", "horizontal-delta", "rotational-delta"):
        text = builtin_text(name)
        for key in (
            "azimuths_deg",
            "clamp_half_spacing",
            "platform_pair_radius",
            "platform_half_spacing",
            "rod_length",
            "tilt_limit_deg",
            "max_speed",
            "max_acceleration",
        ):
            assert f"\n{key} = " in text, (name, key)


def test_nitinol_and_section_of_delta():
    rod = load_builtin("keops-delta").rods[0]
    m, s = rod.material, rod.section
    assert (m.youngs_modulus, m.poisson_ratio, m.density) == (58e9, 0.33, 6450.0)
    assert m.shear_modulus == pytest.approx(58e9 / 2.66, rel=1e-15)
    assert m.strain_limit == 0.04
    r = 0.001
    assert s.radius == r and s.outer_radius == r
    assert s.area == pytest.approx(math.pi * r**2, rel=1e-15)
    assert s.bending_stiffness == pytest.approx(58e9 * math.pi * r**4 / 4, rel=1e-15)
    assert s.torsional_stiffness == pytest.approx(58e9 / 2.66 * math.pi * r**4 / 2, rel=1e-15)
    assert s.axial_stiffness == pytest.approx(58e9 * math.pi * r**2, rel=1e-15)
    kappa = 6 * 1.33 / (7 + 6 * 0.33)
    assert s.shear_stiffness == pytest.approx(kappa * 58e9 / 2.66 * math.pi * r**2, rel=1e-15)


# ----------------------------------------------------------------------------------------------
# geometry (docs/model.md sections 2.3 and 3, computed independently here)
# ----------------------------------------------------------------------------------------------


def check_delta_rods(design: Design, inputs, clamp_centre) -> None:
    """Rod bases at a_k +- 0.05 e_t ("+" first), attachments 0.06 e_r +- 0.05 e_t, 0.7 m."""
    bases = design.rod_base_positions(inputs)
    for k, az in enumerate(AZIMUTHS):
        e_r, e_t, _ = frame(az)
        a = clamp_centre(az, inputs[k])
        for j, sign in enumerate((1.0, -1.0)):
            i = 2 * k + j
            rod = design.rods[i]
            assert rod.actuator == k
            np.testing.assert_allclose(bases[i], a + sign * 0.05 * e_t, atol=1e-15)
            np.testing.assert_allclose(rod.attachment, 0.06 * e_r + sign * 0.05 * e_t, atol=1e-15)
            assert rod.length == 0.7
            assert rod.base_orientation == (1.0, 0.0, 0.0, 0.0)
            assert rod.attachment_orientation == (1.0, 0.0, 0.0, 0.0)
            assert (rod.proximal_joint, rod.distal_joint) == ("clamped", "spherical")
            assert rod.tilt_limit == pytest.approx(math.radians(30.0), rel=1e-15)
    # each pair is a parallelogram: base spacing = attachment spacing, both along e_t
    np.testing.assert_allclose(
        bases[0] - bases[1],
        np.subtract(design.rods[0].attachment, design.rods[1].attachment),
        atol=1e-15,
    )
    # every attachment point at radius sqrt(0.06^2 + 0.05^2) ~ 0.078 m
    for rod in design.rods:
        assert math.hypot(rod.attachment[0], rod.attachment[1]) == pytest.approx(
            math.sqrt(0.06**2 + 0.05**2), rel=1e-14
        )


@pytest.mark.parametrize("rho", [0.0, 0.3])
def test_keops_clamp_positions(rho):
    design = load_builtin("keops-delta")
    alpha = math.radians(45.0)

    def a(az, rho_k):
        e_r, _, e_z = frame(az)
        return (0.45 - rho_k * math.cos(alpha)) * e_r + (-rho_k * math.sin(alpha)) * e_z

    for k, az in enumerate(AZIMUTHS):
        act = design.actuators[k]
        assert isinstance(act, LinearGuide)
        np.testing.assert_allclose(act.moving_point(rho), a(az, rho), atol=1e-15)
        assert act.limits == (0.0, 0.6) and act.home == 0.3
        assert act.max_speed == 0.1
    check_delta_rods(design, [rho] * 3, a)
    if rho == 0.0:  # the guide's outer end: radius 0.45 m, z = 0
        np.testing.assert_allclose(design.actuators[0].moving_point(0.0), [0.45, 0.0, 0.0])
    else:  # rho = 0.3 moves the carriage up (-z) and inward
        p = design.actuators[0].moving_point(0.3)
        assert p[2] == pytest.approx(-0.3 / math.sqrt(2), rel=1e-14)
        assert p[0] == pytest.approx(0.45 - 0.3 / math.sqrt(2), rel=1e-14)


def test_vertical_and_horizontal_clamp_positions():
    vertical = load_builtin("vertical-delta")
    horizontal = load_builtin("horizontal-delta")
    assert all(a.limits == (0.0, 0.6) for a in vertical.actuators)
    assert all(a.limits == (0.0, 0.5) for a in horizontal.actuators)
    for rho in (0.0, 0.25, 0.5):
        check_delta_rods(vertical, [rho] * 3, lambda az, r: 0.30 * frame(az)[0] - r * frame(az)[2])
        check_delta_rods(horizontal, [rho] * 3, lambda az, r: (0.60 - r) * frame(az)[0])
    # mixed inputs: each actuator moves only its own pair
    rho = [0.1, 0.2, 0.4]
    check_delta_rods(vertical, rho, lambda az, r: 0.30 * frame(az)[0] - r * frame(az)[2])


def test_rotational_arm_matches_model_formula():
    design = load_builtin("rotational-delta")
    for k, az in enumerate(AZIMUTHS):
        act = design.actuators[k]
        assert isinstance(act, RotaryArm)
        e_r, e_t, e_z = frame(az)
        # axis = -e_t so that cross(axis, e_r) = +e_z (theta > 0 swings the clamp down)
        np.testing.assert_allclose(np.cross(act.axis, act.zero_direction), e_z, atol=1e-15)
        np.testing.assert_allclose(act.axis, -e_t, atol=1e-15)
        assert act.arm_length == 0.25
        assert act.limits == pytest.approx((math.radians(-30.0), math.radians(90.0)), rel=1e-15)
        assert act.home == pytest.approx(math.pi / 4, rel=1e-15)
        for theta_deg in (-30.0, 0.0, 45.0, 90.0):
            t = math.radians(theta_deg)
            expected = (0.10 + 0.25 * math.cos(t)) * e_r + (0.25 * math.sin(t)) * e_z
            np.testing.assert_allclose(act.moving_point(t), expected, atol=1e-15)
    # theta > 0: down (+z, the paper frame points down) and inward
    p0, p1 = design.actuators[0].moving_point(0.0), design.actuators[0].moving_point(0.5)
    assert p1[2] > p0[2] and p1[0] < p0[0]
    assert design.home_inputs == pytest.approx((math.pi / 4,) * 3, rel=1e-15)

    def a(az, t):
        e_r, _, e_z = frame(az)
        return (0.10 + 0.25 * math.cos(t)) * e_r + (0.25 * math.sin(t)) * e_z

    check_delta_rods(design, [math.radians(45.0)] * 3, a)


def test_stewart_gough_geometry():
    design = load_builtin("stewart-gough")
    base_deg = [-10, 10, 110, 130, 230, 250]
    platform_deg = [-50, 50, 70, 170, 190, 290]
    assert design.gravity == (0.0, 0.0, 0.0)
    assert design.home_inputs is None
    assert design.home_position == (0.0, 0.0, 0.48)
    assert design.home_orientation == (1.0, 0.0, 0.0, 0.0)
    for i, rod in enumerate(design.rods):
        act = design.actuators[i]
        assert isinstance(act, RodFeed)
        assert rod.actuator == i and rod.length is None and rod.offset == (0.0, 0.0, 0.0)
        assert act.limits == (0.2, 1.0) and act.limits[0] <= act.home <= act.limits[1]
        base = design.rod_base_positions([0.5] * 6)[i]
        for point, deg in ((base, base_deg[i]), (np.asarray(rod.attachment), platform_deg[i])):
            assert math.hypot(point[0], point[1]) == pytest.approx(0.087, rel=1e-14)
            assert point[2] == 0.0
            assert math.degrees(math.atan2(point[1], point[0])) % 360 == pytest.approx(
                deg % 360, abs=1e-12
            )
        assert (rod.proximal_joint, rod.distal_joint) == (
            "clamped_free_twist",
            "clamped_free_twist",
        )
        assert rod.base_orientation == rod.attachment_orientation == (1.0, 0.0, 0.0, 0.0)
        assert rod.tilt_limit is None
        m, s = rod.material, rod.section
        assert (m.youngs_modulus, m.poisson_ratio, m.density) == (207e9, 0.305, 8000.0)
        assert s.radius == 0.00065
    np.testing.assert_allclose(
        design.rod_lengths([0.3, 0.4, 0.5, 0.6, 0.7, 0.8]), [0.3, 0.4, 0.5, 0.6, 0.7, 0.8]
    )


# ----------------------------------------------------------------------------------------------
# round trip
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", EXPECTED_BUILTINS)
def test_round_trip(tmp_path, name):
    design = load_builtin(name)
    path = save_design(design, tmp_path / f"{name}.toml")
    again = load_design_file(path)
    assert again == design
    assert again.source == str(path)
    assert read_design(str(path)) == design
    # a second save gives the same text (stable output); no temporary files left behind
    save_design(again, tmp_path / "second.toml")
    body = design_to_toml(design).split("\n", 3)[3]  # drop the header naming the source
    assert (tmp_path / "second.toml").read_text().split("\n", 3)[3] == body
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([f"{name}.toml", "second.toml"])


def test_round_trip_of_changed_options_and_general_section(tmp_path):
    base = load_builtin("keops-delta").with_options(rod_model="cosserat", segments=8)
    steel = Material.isotropic("steel", 200e9, 7900.0, shear_modulus=79e9, stress_limit=1e9)
    section = Section.general(
        steel,
        bending_stiffness=0.05,
        torsional_stiffness=0.04,
        axial_stiffness=1.5e5,
        outer_radius=0.0011,
    )
    rods = list(base.rods)
    rods[3] = dataclasses.replace(
        rods[3],
        material=steel,
        section=section,
        distal_joint="clamped",
        tilt_limit=None,
        joint_axis=None,  # a clamped joint's frame is its attachment_orientation
        attachment_orientation=(0.0, 1.0, 0.0, 0.0),
    )
    design = dataclasses.replace(
        base,
        rods=tuple(rods),
        home_inputs=(0.1, 0.2, 0.3),
        home_position=(0.0, 0.0, 0.6),
        platform_mass=0.25,
        notes="multi\nline 'notes' with \"quotes\" and \\ backslash",
    )
    assert design.home_orientation == (1.0, 0.0, 0.0, 0.0)
    again = load_design_file(save_design(design, tmp_path / "changed.toml"))
    assert again == design
    assert again.model.rod_model == "cosserat" and again.model.segments == 8
    assert again.rods[3].section.radius is None
    assert again.rods[3].section.shear_stiffness == pytest.approx(0.9 * 79 / 200 * 1.5e5)


def test_shear_coefficient_of_a_circular_section(tmp_path):
    sg = load_builtin("stewart-gough")
    for rod in sg.rods:  # Till et al.'s Kse: GA = G A exactly
        assert rod.section.shear_stiffness == rod.material.shear_modulus * rod.section.area
    text = builtin_text("stewart-gough")
    cowper = loads_design(text.replace("shear_coefficient = 1.0", ""), "cowper.toml")
    kappa = 6 * 1.305 / (7 + 6 * 0.305)
    assert cowper.rods[0].section.shear_stiffness == pytest.approx(
        kappa * sg.rods[0].section.shear_stiffness, rel=1e-14)
    other = loads_design(text.replace("shear_coefficient = 1.0", "shear_coefficient = 0.75"))
    assert other.rods[0].section.shear_stiffness == pytest.approx(
        0.75 * sg.rods[0].section.shear_stiffness, rel=1e-14)
    for design in (sg, other):  # written back as radius + coefficient (or stiffnesses): equal
        assert load_design_file(save_design(design, tmp_path / "sg.toml")) == design
    assert "shear_coefficient = 1.0" in design_to_toml(sg)
    err = error_of(tmp_path, text.replace("shear_coefficient = 1.0", "shear_coefficient = 0.0"))
    assert_problem(err, "sections.rod_r0p65mm.shear_coefficient", "> 0")
    general = keops().replace(
        "radius = 0.001 ", "bending_stiffness = 0.05\ntorsional_stiffness = 0.04\n"
        "axial_stiffness = 1.5e5\nshear_coefficient = 0.9\n")
    assert_problem(error_of(tmp_path, general), "sections.rod2mm.shear_coefficient",
                   "circular section", "shear_stiffness")


def test_save_replaces_existing_file(tmp_path):
    path = write(tmp_path, "old content", "d.toml")
    save_design(load_builtin("vertical-delta"), path)
    assert load_design_file(path) == load_builtin("vertical-delta")
    assert [p.name for p in tmp_path.iterdir()] == ["d.toml"]


# ----------------------------------------------------------------------------------------------
# bad designs: each error names the file and the field
# ----------------------------------------------------------------------------------------------


def keops() -> str:
    return builtin_text("keops-delta")


def generic() -> str:
    return design_to_toml(load_builtin("keops-delta"))


def assert_problem(err: DesignError, path: str, *fragments: str) -> None:
    lines = str(err).splitlines()
    matching = [line for line in lines if f": {path}: " in line]
    assert matching, f"no problem at {path!r} in:\n{err}"
    for fragment in fragments:
        assert any(fragment in line for line in matching), (fragment, matching)


def test_missing_required_field(tmp_path):
    err = error_of(tmp_path, keops().replace('name = "keops-delta"\n', ""))
    assert_problem(err, "name", "required field missing")
    err = error_of(tmp_path, generic().replace("attachment = [0.06, 0.05, 0.0]\n", "", 1))
    assert_problem(err, "rods[0].attachment", "required field missing")
    err = error_of(tmp_path, keops().replace("density = 6450.0", ""))
    assert_problem(err, "materials.nitinol.density", "required field missing")


def test_negative_radius(tmp_path):
    err = error_of(tmp_path, keops().replace("radius = 0.001", "radius = -0.001"))
    assert_problem(err, "sections.rod2mm.radius", "> 0", "-0.001")


def test_nan_and_inf(tmp_path):
    err = error_of(tmp_path, keops().replace("rod_length = 0.7", "rod_length = nan"))
    assert_problem(err, "delta.rod_length", "finite")
    err = error_of(
        tmp_path, generic().replace("gravity = [0.0, 0.0, 9.81]", "gravity = [0.0, 0.0, inf]")
    )
    assert_problem(err, "gravity[2]", "finite")


def test_string_for_a_number(tmp_path):
    err = error_of(tmp_path, keops().replace("youngs_modulus = 58e9", 'youngs_modulus = "58e9"'))
    assert_problem(err, "materials.nitinol.youngs_modulus", "expected a number", "str")
    err = error_of(tmp_path, generic().replace("segments = 4", "segments = 4.0"))
    assert_problem(err, "model.segments", "expected an integer")
    err = error_of(tmp_path, generic().replace("platform_mass = 0.0", "platform_mass = true"))
    assert_problem(err, "platform_mass", "expected a number", "bool")


def test_int_accepted_for_float(tmp_path):
    design = load_design_file(
        write(tmp_path, keops().replace("rod_length = 0.7", "rod_length = 1"))
    )
    assert design.rods[0].length == 1.0 and isinstance(design.rods[0].length, float)


def test_unknown_keys(tmp_path):
    err = error_of(tmp_path, "colour = 'red'\n" + keops())
    assert_problem(err, "colour", "unknown key", "allowed keys here: name")
    err = error_of(tmp_path, keops().replace("[sections.rod2mm]", "[sections.rod2mm]\ndiam = 2e-3"))
    assert_problem(err, "sections.rod2mm.diam", "unknown key", "radius")
    err = error_of(tmp_path, keops().replace("[model]", "[model]\nsolver = 'fast'"))
    assert_problem(err, "model.solver", "unknown key", "segments")
    err = error_of(
        tmp_path,
        generic().replace('kind = "linear_guide"', 'kind = "linear_guide"\naxis = [0, 0, 1]', 1),
    )
    assert_problem(err, "actuators[0].axis", "unknown key", "direction")
    err = error_of(
        tmp_path, keops().replace('family = "keops"', 'family = "keops"\nmotor_radius = 0.1')
    )
    assert_problem(err, "delta.motor_radius", "does not apply to family 'keops'")


def test_home_outside_limits(tmp_path):
    err = error_of(tmp_path, keops().replace("home = 0.3 ", "home = 0.7 "))
    assert_problem(err, "delta.home", "[0.0, 0.6]", "0.7")
    err = error_of(tmp_path, generic().replace("home = 0.3\n", "home = -0.1\n", 1))
    assert_problem(err, "actuators[0].home", "within limits")
    err = error_of(
        tmp_path,
        generic().replace("home_inputs = [0.3, 0.3, 0.3]", "home_inputs = [0.3, 0.3, 0.61]"),
    )
    assert_problem(err, "home_inputs[2]", "actuators[2].limits")
    rot = builtin_text("rotational-delta").replace("home_deg = 45.0", "home_deg = 95.0")
    assert_problem(error_of(tmp_path, rot), "delta.home_deg", "[-30.0, 90.0] deg")
    err = error_of(tmp_path, generic().replace("limits = [0.0, 0.6]", "limits = [0.6, 0.0]", 1))
    assert_problem(err, "actuators[0].limits", "increasing")


def test_non_unit_quaternion_and_direction(tmp_path):
    text = generic().replace(
        "base_orientation = [1.0, 0.0, 0.0, 0.0]", "base_orientation = [1.0, 0.1, 0.0, 0.0]", 1
    )
    assert_problem(error_of(tmp_path, text), "rods[0].base_orientation", "unit quaternion")
    sg = builtin_text("stewart-gough").replace(
        "home_orientation = [1.0, 0.0, 0.0, 0.0]", "home_orientation = [0.7, 0.7, 0.0, 0.0]"
    )
    assert_problem(error_of(tmp_path, sg), "home_orientation", "unit quaternion")
    # even a tiny deviation (1e-6) is an error: nothing is normalised silently
    text = generic().replace(
        "direction = [-0.7071067811865476, -0.0, -0.7071067811865475]",
        "direction = [-0.70711, 0.0, -0.70711]",
        1,
    )
    assert_problem(error_of(tmp_path, text), "actuators[0].direction", "unit vector")


def test_rod_referencing_missing_actuator(tmp_path):
    err = error_of(tmp_path, generic().replace("actuator = 2\n", "actuator = 3\n", 1))
    assert_problem(err, "rods[4].actuator", "does not exist", "0..2")
    err = error_of(tmp_path, generic().replace("actuator = 2\n", "actuator = 1\n"))
    assert_problem(err, "actuators[2]", "not used by any rod")


def test_both_poisson_ratio_and_shear_modulus(tmp_path):
    text = keops().replace("poisson_ratio = 0.33", "poisson_ratio = 0.33\nshear_modulus = 2e10")
    assert_problem(error_of(tmp_path, text), "materials.nitinol", "exactly one of", "both")
    text = keops().replace("poisson_ratio = 0.33", "")
    assert_problem(error_of(tmp_path, text), "materials.nitinol", "exactly one of", "neither")
    text = keops().replace("poisson_ratio = 0.33", "poisson_ratio = 0.5")
    assert_problem(error_of(tmp_path, text), "materials.nitinol.poisson_ratio", "< 0.5")


def test_both_delta_and_generic(tmp_path):
    text = keops() + generic()[generic().index("[[actuators]]") :]
    assert_problem(error_of(tmp_path, text), "delta", "either", "not both")
    err = error_of(tmp_path, 'name = "empty"\n')
    assert_problem(err, "actuators", "[delta]")


def test_malformed_toml(tmp_path):
    text = keops().replace("home = 0.3 ", "home = = 0.3")
    line = 1 + text[: text.index("home = = 0.3")].count("\n")
    err = error_of(tmp_path, text, "broken.toml")
    assert f"broken.toml: line {line}, column" in str(err)
    assert "TOML syntax error" in str(err)


def test_other_file_errors(tmp_path):
    with pytest.raises(DesignError, match="missing.toml: file not found"):
        load_design_file(tmp_path / "missing.toml")
    with pytest.raises(DesignError) as info:
        read_design("no-such-design")
    for name in EXPECTED_BUILTINS:
        assert name in str(info.value)
    with pytest.raises(DesignError, match="keops-delta"):
        load_builtin("keops")


def test_more_semantic_errors(tmp_path):
    sg = builtin_text("stewart-gough")
    err = error_of(
        tmp_path,
        sg.replace("offset = [0.0, 0.0, 0.0]", "offset = [0.0, 0.0, 0.0]\nlength = 0.5", 1),
    )
    assert_problem(err, "rods[0].length", "rod_feed")
    err = error_of(tmp_path, sg.replace("limits = [0.2, 1.0]", "limits = [0.0, 1.0]", 1))
    assert_problem(err, "actuators[0].limits", "> 0")
    err = error_of(tmp_path, generic().replace("length = 0.7\n", "", 1))
    assert_problem(err, "rods[0].length", "required")
    err = error_of(tmp_path, keops().replace('material = "nitinol"', 'material = "nitinal"'))
    assert_problem(err, "delta.material", "unknown material 'nitinal'", "'nitinol'")
    err = error_of(tmp_path, generic().replace('principal = "position"', 'principal = "pose"'))
    assert_problem(err, "principal", "6 inputs")
    err = error_of(tmp_path, generic().replace('kind = "linear_guide"', 'kind = "slider"', 1))
    assert_problem(err, "actuators[0].kind", "'slider'", "linear_guide")
    err = error_of(tmp_path, generic().replace("gravity = [0.0, 0.0, 9.81]", "gravity = [9.81]"))
    assert_problem(err, "gravity", "exactly 3")
    err = error_of(
        tmp_path, generic().replace('distal_joint = "spherical"', 'distal_joint = "clamped"', 1)
    )
    assert_problem(err, "rods[0].tilt_limit", "spherical")
    rot = builtin_text("rotational-delta").replace("home_deg = 45.0", "home_deg = 45.0\nhome = 1.0")
    assert_problem(error_of(tmp_path, rot), "delta.limits_deg", "not a mix")
    # (a table appended after [delta] would sit inside it; put the extra material first)
    text = keops().replace(
        "[materials.nitinol]",
        "[materials.steel]\nyoungs_modulus = 2e11\n"
        "shear_modulus = 8e10\ndensity = 0\n\n[materials.nitinol]",
    )
    assert_problem(error_of(tmp_path, text), "materials.steel", "not used")
    err = error_of(tmp_path, generic().replace("home_inputs = [0.3, 0.3, 0.3]\n", ""))
    assert_problem(err, "home_inputs", "home_position")


def test_several_problems_one_line_each(tmp_path):
    text = (
        keops()
        .replace("radius = 0.001", "radius = -1")
        .replace("density = 6450.0", 'density = "heavy"')
    )
    err = error_of(tmp_path, text)
    assert len(str(err).splitlines()) == 2
    assert {p for p, _ in err.problems} == {"sections.rod2mm.radius", "materials.nitinol.density"}
    assert pickle.loads(pickle.dumps(err)).problems == err.problems


# ----------------------------------------------------------------------------------------------
# Python-side construction is validated too
# ----------------------------------------------------------------------------------------------


def test_python_objects_validate():
    with pytest.raises(DesignError, match="exactly one"):
        Material.isotropic("m", 1e9, 1000.0)
    with pytest.raises(DesignError, match="shear_modulus"):
        Material("m", 1e9, 1e8, 0.3, 1000.0)  # G inconsistent with nu
    with pytest.raises(DesignError, match="radius"):
        Section.circular(0.0, Material.isotropic("m", 1e9, 1000.0, poisson_ratio=0.3))
    with pytest.raises(DesignError, match="zero_direction"):
        RotaryArm(
            name="m",
            axis_point=(0, 0, 0),
            axis=(0, 0, 1),
            zero_direction=(0, 0.6, 0.8),
            arm_length=0.2,
            limits=(0, 1),
            home=0.5,
        )
    with pytest.raises(DesignError, match="direction"):
        LinearGuide(name="g", origin=(0, 0, 0), direction=(0, 0, 2), limits=(0, 1), home=0.5)
    with pytest.raises(DesignError, match="origin"):
        RodFeed(name="f", origin=("0", 0, 0), limits=(0.2, 1), home=0.5)
    design = load_builtin("keops-delta")
    with pytest.raises(DesignError, match="model.segments"):
        design.with_options(segments=0)
    with pytest.raises(DesignError, match="model.solver"):
        design.with_options(solver="x")
    with pytest.raises(DesignError, match=r"rods\[0\].actuator"):
        dataclasses.replace(
            design, rods=(dataclasses.replace(design.rods[0], actuator=9),) + design.rods[1:]
        )
    with pytest.raises(dataclasses.FrozenInstanceError):
        design.name = "changed"  # type: ignore[misc]
    guide = LinearGuide(name="g", origin=[0, 0, 0], direction=[0, 0, 1], limits=[0, 1], home=0)
    assert guide.origin == (0.0, 0.0, 0.0) and guide.limits == (0.0, 1.0)
    rod = dataclasses.replace(design.rods[0], offset=[0, 0, 0])
    assert isinstance(rod, RodSpec) and rod.offset == (0.0, 0.0, 0.0)


def test_loads_design_and_shorthand_defaults():
    minimal = """
name = "mini"
[materials.nitinol]
youngs_modulus = 58e9
poisson_ratio = 0.33
density = 6450.0
[sections.r1]
radius = 0.001
[delta]
family = "keops"
material = "nitinol"
section = "r1"
"""
    design = loads_design(minimal, "mini.toml")
    full = load_builtin("keops-delta")
    # the shorthand's defaults are the values of docs/model.md section 3, as in the builtin file
    assert design.actuators == full.actuators
    assert [dataclasses.replace(r, material=full.rods[0].material) for r in design.rods] == list(
        full.rods
    )
    assert design.home_inputs == (0.3, 0.3, 0.3)


# ----------------------------------------------------------------------------------------------
# joint mounting axes
# ----------------------------------------------------------------------------------------------

HOME = '\njoint_axis = "home"'  # the [delta] key (the notes mention it too)


@pytest.mark.parametrize("name", [n for n in EXPECTED_BUILTINS if n.endswith("-delta")])
def test_builtin_delta_joints_are_mounted_along_the_home_rods(name):
    assert 'joint_axis = "home"' in builtin_text(name)
    design = load_builtin(name)
    assert "mounting axis" in design.notes and "home" in design.notes
    for rod in design.rods:
        axis = np.array(rod.joint_axis)
        assert rod.mounting_axis == rod.joint_axis
        assert np.linalg.norm(axis) == pytest.approx(1.0, abs=1e-15)
        # in the vertical plane through the rod's horizontal offset, leaning along it
        base = np.array(design.actuators[rod.actuator].moving_point(design.home_inputs[0]))
        w = (np.array(rod.attachment) - base - np.array(rod.offset))[:2]
        assert abs(axis[0] * w[1] - axis[1] * w[0]) < 1e-15
        assert axis[:2] @ w > 0 and axis[2] > 0


def test_delta_joint_axis_as_a_vector(tmp_path):
    text = keops().replace(HOME, "\njoint_axis = [0.0, 0.6, 0.8]")
    design = loads_design(text)
    for k, az in enumerate(AZIMUTHS):
        e_r, e_t, e_z = frame(az)
        for sign, rod in zip((1.0, -1.0), design.rods[2 * k:2 * k + 2], strict=True):
            np.testing.assert_allclose(rod.joint_axis, sign * 0.6 * e_t + 0.8 * e_z, atol=1e-15)
    normal = loads_design(keops().replace(HOME, "\njoint_axis = [0, 0, 1]"))
    assert all(rod.mounting_axis == (0.0, 0.0, 1.0) for rod in normal.rods)
    # left out: mounted along the home rods
    assert loads_design(keops().replace(HOME, "")) == load_builtin("keops-delta")


def test_bad_joint_axes(tmp_path):
    for value, fragment in (('"up"', 'must be "home"'), ("[0.0, 0.0, 2.0]", "unit vector"),
                            ("[0.0, 1.0]", 'must be "home"'), ('[0.0, "a", 1.0]', "number")):
        err = error_of(tmp_path, keops().replace(HOME, f"\njoint_axis = {value}"))
        path = "delta.joint_axis[1]" if '"a"' in value else "delta.joint_axis"
        assert_problem(err, path, fragment)
    err = error_of(tmp_path, keops().replace("azimuths_deg = [0.0, 120.0, 240.0]",
                                             "azimuths_deg = [0.0, 100.0, 240.0]"))
    assert_problem(err, "delta.joint_axis", "120 deg apart", "unit vector")
    top = "\nplatform_mass = 0.0 "
    err = error_of(tmp_path, keops().replace(top, "\nhome_inputs = [0.3, 0.3, 0.35]" + top))
    assert_problem(err, "delta.joint_axis", "home inputs equal")
    err = error_of(tmp_path, keops().replace(top, "\nhome_position = [0.0, 0.0, 0.46]" + top))
    assert_problem(err, "delta.joint_axis", "home_inputs")
    clamped = keops().replace('distal_joint = "spherical"', 'distal_joint = "clamped"').replace(
        "tilt_limit_deg = 30.0", "")
    assert_problem(error_of(tmp_path, clamped), "delta.joint_axis", "only to distal_joint")
    # generic form: a unit vector, per rod; a free-twist joint's axis is its attachment z axis
    text = generic()
    line = next(ln for ln in text.splitlines() if ln.startswith("joint_axis = "))
    err = error_of(tmp_path, text.replace(line, "joint_axis = [0.5, 0.5, 0.5]", 1))
    assert_problem(err, "rods[0].joint_axis", "unit vector")
    sg = builtin_text("stewart-gough").replace(
        "attachment_orientation = [1.0, 0.0, 0.0, 0.0]",
        "attachment_orientation = [1.0, 0.0, 0.0, 0.0]\njoint_axis = [0.6, 0.0, 0.8]", 1)
    assert_problem(error_of(tmp_path, sg), "rods[0].joint_axis", "clamped_free_twist",
                   "z axis of attachment_orientation")
    same = builtin_text("stewart-gough").replace(
        "attachment_orientation = [1.0, 0.0, 0.0, 0.0]",
        "attachment_orientation = [1.0, 0.0, 0.0, 0.0]\njoint_axis = [0.0, 0.0, 1.0]", 1)
    assert loads_design(same).rods[0].mounting_axis == (0.0, 0.0, 1.0)
    with pytest.raises(DesignError, match="joint_axis: does not apply to a clamped joint"):
        dataclasses.replace(load_builtin("keops-delta").rods[0], distal_joint="clamped",
                            tilt_limit=None)
