"""``pcmkit gui`` argument handling and the app factory, without a browser."""

from __future__ import annotations

import argparse

import pytest

pytest.importorskip("dash")

from pcmkit.gui.cli import add_gui_parser  # noqa: E402


def _args(*argv: str) -> argparse.Namespace:
    sub = argparse.ArgumentParser(prog="pcmkit").add_subparsers(dest="command")
    return add_gui_parser(sub).parse_args(list(argv))


def test_defaults():
    args = _args()
    assert (args.design, args.host, args.port) == ("keops-delta", "127.0.0.1", 8050)


def test_bad_design_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[delta]\nrod_length = -1\n')
    args = _args(str(bad))
    assert args.func(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("pcmkit: error:") and "bad.toml" in err
    args = _args("no-such-design")
    assert args.func(args) == 2


def test_bad_port_exits_2(capsys):
    with pytest.raises(SystemExit) as exc:  # refused by the parser, before any work
        _args("--port", "70000")
    assert exc.value.code == 2
    assert "--port" in capsys.readouterr().err


def test_create_app_serves_the_layout():
    from pcmkit.gui import create_app

    client = create_app("vertical-delta").server.test_client()
    r = client.get("/_dash-layout")
    assert r.status_code == 200 and b"design-select" in r.data
