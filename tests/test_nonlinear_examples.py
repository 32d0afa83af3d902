"""The docstring examples of gearsym.nonlinear run, the package ships, and its names are lazy."""

from __future__ import annotations

import doctest
import importlib
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
MODULES = ["lyapunov", "zero_one", "poincare", "classify"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name: str) -> None:
    mod = importlib.import_module(f"gearsym.nonlinear.{name}")
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_every_subpackage_is_listed_for_installation() -> None:
    listed = set(
        tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    )
    on_disk = {"gearsym." + p.parent.name for p in (REPO / "gearsym").glob("*/__init__.py")}
    assert on_disk <= listed, on_disk - listed


def test_lazy_names_resolve_and_import_nothing_heavy_up_front() -> None:
    import gearsym
    import gearsym.nonlinear as nl

    for name in nl.__all__:
        assert getattr(nl, name) is not None
    assert gearsym.lyapunov_spectrum is nl.lyapunov_spectrum
    assert gearsym.classify_response is nl.classify_response
    code = (
        "import sys, gearsym.nonlinear; "
        "print(any(m in sys.modules for m in ('numpy', 'scipy', 'matplotlib')))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == "False"
