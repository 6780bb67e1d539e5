"""Ctrl-C while the command line is still being imported is "interrupted", exit 130, no traceback
(the import of typer, rich and z3 takes seconds on a loaded machine: a user can hit Ctrl-C then)."""

from __future__ import annotations

import builtins
import sys
from typing import Any

import pytest

import syncguard.cli


def test_ctrl_c_during_the_import_exits_130(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    real_import = builtins.__import__

    def interrupted_import(name: str, *args: Any, **kwargs: Any) -> Any:
        if name == "syncguard.cli.main":
            raise KeyboardInterrupt
        return real_import(name, *args, **kwargs)

    monkeypatch.delitem(sys.modules, "syncguard.cli.main", raising=False)
    monkeypatch.setattr(builtins, "__import__", interrupted_import)
    monkeypatch.setattr(syncguard.cli, "_exit_now", sys.exit)  # os._exit would end pytest
    with pytest.raises(SystemExit) as exited:
        syncguard.cli.entry_point()
    assert exited.value.code == 130
    assert capsys.readouterr().err == "interrupted\n"


def test_the_entry_point_runs_the_command_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(sys, "argv", ["syncguard", "--version"])
    with pytest.raises(SystemExit) as exited:
        syncguard.cli.entry_point()
    assert exited.value.code == 0
    assert capsys.readouterr().out.startswith("syncguard ")
