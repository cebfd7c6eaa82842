"""The command line: help texts, clear one-line errors for bad input."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from reasonnav.cli import build_parser, main


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "reasonnav.cli", *args], capture_output=True, text=True, timeout=120)


def test_top_level_help_lists_commands() -> None:
    text = build_parser().format_help()
    for cmd in ("run", "explore", "world", "tree", "bench", "ros", "sim"):
        assert cmd in text


@pytest.mark.parametrize("cmd", [["run", "--help"], ["explore", "--help"], ["world", "show", "--help"],
                                 ["bench", "--help"]])
def test_subcommand_help(cmd: list[str]) -> None:
    proc = _run(*cmd)
    assert proc.returncode == 0, proc.stderr
    assert "usage" in proc.stdout.lower()


def test_malformed_floor_plan_gives_one_line_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nfloors: []\n")
    proc = _run("world", "validate", str(bad))
    assert proc.returncode == 2
    assert "bad.yaml" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_unknown_world_name_is_a_clear_error() -> None:
    proc = _run("world", "validate", "no_such_world")
    assert proc.returncode == 2
    assert "no_such_world" in proc.stderr and "Traceback" not in proc.stderr


def test_bad_start_pose() -> None:
    assert main(["run", "--world", "small", "--start", "north-ish", "--quiet"]) == 2


def test_world_validate_builtin(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["world", "validate", "hospital"]) == 0
    assert "valid" in capsys.readouterr().out


def test_openai_backend_without_a_key_is_a_clear_error(monkeypatch: pytest.MonkeyPatch,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    monkeypatch.delenv("REASONNAV_API_KEY", raising=False)
    monkeypatch.delenv("REASONNAV_BASE_URL", raising=False)
    assert main(["run", "--world", "small", "--backend", "openai", "--quiet"]) == 2
    assert "OPENAI_API_KEY" in capsys.readouterr().err
