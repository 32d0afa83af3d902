"""The README's examples stay true: its Python block runs, its commands exist."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_python_block_runs(tmp_path, monkeypatch):
    text = README.read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "the README has a Python example"
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), ns)  # noqa: S102 - our own README
    assert ns["run"].x.shape[1] == ns["model"].nx
    assert ns["lin"].A.shape == (ns["model"].nx, ns["model"].nx)
    assert len(ns["modes"].frequencies_hz) > 0


def test_quick_start_has_exactly_two_commands():
    text = README.read_text()
    quick = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    cmds = re.findall(r"```bash\n(.*?)```", quick, flags=re.S)
    lines = [ln for c in cmds for ln in c.strip().splitlines()]
    assert len(lines) == 2
    assert "gearsym reproduce" in lines[0]
    assert "pytest" in lines[1]


def test_ci_runs_the_readme_test_command():
    text = README.read_text()
    quick = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    test_cmd = re.findall(r"```bash\n(.*?)```", quick, flags=re.S)[1].strip()
    ci = (README.parent / ".ci" / "run").read_text()
    assert test_cmd in ci


def test_every_documented_verb_has_help():
    from gearsym.cli import COMMANDS

    text = README.read_text()
    for verb in COMMANDS:
        assert f"gearsym {verb}" in text, verb
        r = subprocess.run([sys.executable, "-m", "gearsym", verb, "--help"],
                           capture_output=True, text=True)
        assert r.returncode == 0, (verb, r.stderr)


def test_public_api_names_are_not_shadowed_by_submodules():
    # a submodule named like a public function would replace it on the package once imported
    import importlib
    import pkgutil

    import gearsym

    for m in pkgutil.iter_modules(gearsym.__path__):
        importlib.import_module(f"gearsym.{m.name}")
    for name in gearsym.__all__:
        if name != "__version__":
            obj = getattr(gearsym, name)
            assert not isinstance(obj, type(gearsym)), f"gearsym.{name} is a module"


# the public names of gearsym.linear and gearsym.floquet when each was one module
LINEAR_NAMES = ["OperatingPointError", "OperatingPoint", "Linearization", "Modes",
                "ModeComparison", "Campbell", "FRF", "ModelFloquet", "averaged_parameters",
                "periodic_parameters", "operating_point", "linearize", "modes",
                "modes_from_linearization", "compare_modes", "campbell", "frf",
                "frf_from_linearization", "model_floquet", "model_stability_chart",
                "output_jacobian_function", "INPUTS", "DEFAULT_OUTPUTS",
                "EXCITATION_AMPLITUDES", "TWISTS"]
FLOQUET_NAMES = ["FloquetResult", "StabilityChart", "monodromy", "floquet",
                 "floquet_from_monodromy", "stability_chart", "load_chart"]


def test_subpackages_keep_their_names_and_no_submodule_shadows_one():
    # a submodule named like a name its package exports would replace it once imported
    import importlib
    import pkgutil
    import types

    for package, names in (("gearsym.linear", LINEAR_NAMES),
                           ("gearsym.floquet", FLOQUET_NAMES)):
        pkg = importlib.import_module(package)
        for m in pkgutil.iter_modules(pkg.__path__):
            assert m.name not in {*names, *pkg.__all__}, f"{package}.{m.name}"
            importlib.import_module(f"{package}.{m.name}")
        for name in [*names, *pkg.__all__]:
            obj = getattr(pkg, name)
            assert not isinstance(obj, types.ModuleType), f"{package}.{name} is a module"
    from gearsym.floquet import floquet
    from gearsym.linear import model_floquet

    assert callable(floquet) and model_floquet is importlib.import_module(
        "gearsym.floquet").model_floquet
