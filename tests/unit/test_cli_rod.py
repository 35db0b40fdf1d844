"""`pcmkit rod`: self-weight options, the clamp reaction, stability and the exit status."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pcmkit.cli import main

ROD = ["rod", "--length", "0.7", "--radius", "0.001", "--youngs", "58e9", "--poisson", "0.33"]


def _json(capsys, *extra):
    code = main([*ROD, *extra, "--json"])
    return code, json.loads(capsys.readouterr().out)


def test_self_weight_hangs_the_rod_and_the_clamp_holds_it(capsys):
    code, d = _json(capsys, "--tip-force", "0,0,0", "--self-weight", "6450", "--gravity",
                    "0,0,9.81")
    weight = 6450 * np.pi * 1e-6 * 0.7 * 9.81
    assert code == 0 and d["stable"] is True
    assert d["clamp_reaction_force"] == pytest.approx([0, 0, -weight], rel=1e-12)
    assert d["base_force"] == pytest.approx([0, 0, weight], rel=1e-12)


@pytest.mark.parametrize("extra, text", [
    (["--self-weight", "6450"], "give both"),
    (["--gravity", "0,0,9.81"], "give both"),
    (["--self-weight", "6450", "--gravity", "0,9.81"], "--gravity: expected 3 numbers"),
    (["--self-weight", "-1", "--gravity", "0,0,9.81"], "--self-weight"),
])
def test_bad_self_weight_options_exit_2_naming_the_option(capsys, extra, text):
    assert main([*ROD, "--tip-force", "0,0,0", *extra]) == 2
    assert text in capsys.readouterr().err


def test_an_unbuckled_compressed_rod_is_never_printed_as_a_valid_answer(capsys):
    # 2.2 times the Euler load: the answer is the buckled shape, stable, exit 0
    assert main([*ROD, "--tip-force", "0,0,-0.5"]) == 0
    out = capsys.readouterr().out
    assert "buckled shape" in out and "stability:       stable" in out
