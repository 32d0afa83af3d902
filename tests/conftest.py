"""Shared fixtures of the test suite.

* Every test session runs against its own, empty compile cache (``$GEARSYM_CACHE`` points into
  pytest's temporary directory; pytest-xdist's workers share one), so the tests neither read
  nor pollute the user's cache.
* A test that takes a ``model_name`` argument is run once per model of
  ``generated/manifest.json`` (``gear6``, ``gear4``, ``gear4_smooth``, and ``gear4-paper`` as
  soon as it is generated), so new variants are covered without editing the tests.
* ``table1`` is the paper's Table 1 parameter set; ``draw_params``/``draw_states`` draw
  seeded random parameters around it and states that put the mesh deflection u on the drive
  side, in the backlash gap and on the back side.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]

if os.environ.get("PYTEST_XDIST_WORKER"):
    # two workers on two cores: an OpenMP team (an ensemble's threads, by default one per core)
    # that waits at a barrier sleeps instead of spinning, so that it does not take the core the
    # other worker needs (the results do not depend on the wait policy)
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


#: at most this many pytest-xdist workers for ``-n auto`` (the default, pyproject.toml): the
#: workers share one compile cache, and workers that need the same model before it is built
#: each derive and compile it; beyond a few workers that duplicated work outgrows the gain
MAX_AUTO_WORKERS = 4


def pytest_xdist_auto_num_workers(config: pytest.Config) -> int | None:
    """Workers for ``-n auto``: one per core the process may run on, at most
    :data:`MAX_AUTO_WORKERS`; none (the tests in this process) on one core.
    ``PYTEST_XDIST_AUTO_NUM_WORKERS`` still decides when set."""
    if os.environ.get("PYTEST_XDIST_AUTO_NUM_WORKERS"):
        return None  # xdist's own reading of it
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (
        os.cpu_count() or 1)
    return 0 if cores < 2 else min(cores, MAX_AUTO_WORKERS)


def manifest_models() -> list[str]:
    """Artifact names of every generated model (the keys of the manifest's ``variants``)."""
    from gearsym import _manifest

    return sorted(_manifest.manifest()["variants"])


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    if "model_name" not in metafunc.fixturenames:
        return
    for mark in metafunc.definition.iter_markers("parametrize"):
        names = mark.args[0] if mark.args else mark.kwargs.get("argnames", "")
        if "model_name" in (names.replace(" ", "").split(",") if isinstance(names, str)
                            else names):
            return  # the test chose its own models
    metafunc.parametrize("model_name", manifest_models(), scope="session")


# ---------------------------------------------------------------------------------------------
# environment
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="session", autouse=True)
def gearsym_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A private compile cache for the whole session (also inherited by subprocesses).

    Under pytest-xdist every worker has a temporary directory of its own below the session's;
    the workers share one cache there, so that a model is compiled (and an on-demand option set
    or drivetrain derived) once per session, not once per worker. The cache is safe for
    concurrent use: libraries and derived models are renamed into place atomically.
    """
    if os.environ.get("PYTEST_XDIST_WORKER"):
        d = tmp_path_factory.getbasetemp().parent / "gearsym-cache"
        d.mkdir(exist_ok=True)
    else:
        d = tmp_path_factory.mktemp("gearsym-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GEARSYM_CACHE", str(d))
        # the tests choose their backend explicitly; a user's choice must not leak in
        mp.delenv("GEARSYM_BACKEND", raising=False)
        yield d


@pytest.fixture
def run_python(gearsym_cache: Path):
    """Run ``python -c code`` in a fresh interpreter; returns the CompletedProcess.

    ``env`` entries override the current environment (a value of None removes the variable);
    the working directory defaults to the session's temporary directory (outside the checkout).
    """

    def run(code: str, env: dict[str, str | None] | None = None, cwd: Path | None = None,
            timeout: float = 120) -> subprocess.CompletedProcess:
        e = dict(os.environ)
        for k, v in (env or {}).items():
            if v is None:
                e.pop(k, None)
            else:
                e[k] = v
        return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              env=e, cwd=str(cwd or gearsym_cache.parent), timeout=timeout)

    return run


# ---------------------------------------------------------------------------------------------
# models and parameters
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="session")
def table1():
    """The paper's Table 1 parameter set (completed by documented assumptions)."""
    import gearsym

    return gearsym.load_params("table1")


_MODELS: dict[tuple[str, str], object] = {}


def _load(name: str, backend: str):
    import gearsym

    key = (name, backend)
    if key not in _MODELS:
        _MODELS[key] = gearsym.load_model(name, backend=backend)
    return _MODELS[key]


@pytest.fixture(scope="session")
def c_model(model_name: str):
    """The model with the C backend (compiled once per session into the private cache)."""
    return _load(model_name, "c")


@pytest.fixture(scope="session")
def ca_model(model_name: str):
    """The model with the CasADi backend."""
    return _load(model_name, "casadi")


@pytest.fixture(scope="session")
def load_c():
    """``load_c(name)``: a model with the C backend, shared across the session."""
    return lambda name: _load(name, "c")


def _draw_params(model, table1, rng: np.random.Generator, n: int, spread: float = 0.5):
    """(n, np) parameter vectors: Table 1 values times random factors in [1-spread, 1+spread]
    (positive: every value keeps its sign); the printed-error switches of gear4-paper 0 or 1."""
    switches = set(model.switch_names)
    cols = []
    for name in model.param_names:
        if name in switches:
            cols.append(rng.integers(0, 2, n).astype(float))
        else:
            cols.append(float(table1[name]) * rng.uniform(1 - spread, 1 + spread, n))
    return np.ascontiguousarray(np.column_stack(cols))


def _draw_states(model, P: np.ndarray, rng: np.random.Generator, reach: float = 3.0):
    """(n, nx) states whose mesh deflection u spans about ±2·reach·sigma.

    The gear-wheel coordinates are scaled by sigma (theta2 by sigma/r2, theta3 by sigma/r3,
    x2 and x3 by sigma) so that all three backlash branches (u > sigma, |u| <= sigma,
    u < -sigma) occur often; the outer shafts (theta1, theta4) get O(1) rad; every rate is
    its coordinate's scale times up to 20 1/s.
    """
    n = P.shape[0]
    ix = {k: i for i, k in enumerate(model.param_names)}
    sig = P[:, ix["sigma"]]
    nq = model.nx // 2
    X = np.empty((n, model.nx))
    for j, c in enumerate(model.coordinates):
        if c == "theta2":
            s = reach * sig / P[:, ix["r2"]]
        elif c == "theta3":
            s = reach * sig / P[:, ix["r3"]]
        elif c in ("x2", "x3"):
            s = reach * sig
        else:
            s = np.ones(n)
        X[:, j] = s * rng.uniform(-1, 1, n)
        X[:, nq + j] = 20.0 * s * rng.uniform(-1, 1, n)
    return np.ascontiguousarray(X)


@pytest.fixture(scope="session")
def draw_params(table1):
    """``draw_params(model, rng, n, spread=0.5)`` → (n, np) random parameter vectors."""
    return lambda model, rng, n, spread=0.5: _draw_params(model, table1, rng, n, spread)


@pytest.fixture(scope="session")
def draw_states():
    """``draw_states(model, P, rng)`` → (n, nx) states spanning the three backlash branches."""
    return _draw_states


# ---------------------------------------------------------------------------------------------
# the two tiers
# ---------------------------------------------------------------------------------------------
#: test functions of the slow tier, chosen by measurement (``tests/tiers.py``), besides those
#: marked ``@pytest.mark.slow`` in their file
SLOW_LIST = REPO / "tests" / "slow.txt"


def slow_functions() -> set[str]:
    """``tests/test_x.py::test_f`` of every line of ``tests/slow.txt`` (comments dropped);
    none while ``tests/tiers.py --run`` measures (``GEARSYM_TIERS_MEASURE=1``)."""
    if not SLOW_LIST.exists() or os.environ.get("GEARSYM_TIERS_MEASURE") == "1":
        return set()
    out = set()
    for line in SLOW_LIST.read_text().splitlines():
        name = line.split("#", 1)[0].strip()
        if name:
            out.add(name)
    return out


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    slow = slow_functions()
    if not slow:
        return
    for item in items:
        try:
            rel = item.path.relative_to(REPO).as_posix()
        except ValueError:
            continue
        name = f"{rel}::{item.nodeid.split('::', 1)[1].split('[', 1)[0]}" \
            if "::" in item.nodeid else rel
        if name in slow:
            item.add_marker(pytest.mark.slow)


def rigid_body_speeds(model) -> dict[str, float]:
    """Every body's speed over the rotor's in the rigid-body mode: the null vector of the
    linearisation's stiffness block (checked to be one), keyed by body name."""
    import gearsym

    lin = gearsym.linearize(model, model.default_params())
    n = model.nx // 2
    _, s, vt = np.linalg.svd(lin.A[n:, :n])
    assert s[-1] < 1e-9 * s[0]
    v = dict(zip(model.coordinates, vt[-1], strict=True))
    return {k[len("theta_"):]: val / v["theta_rotor"] for k, val in v.items()}
