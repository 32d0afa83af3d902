"""Runs as plain CSV (JSON sidecar), Parquet and pandas data frames."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import gearsym
from gearsym import load_run
from gearsym.errors import InputError

pd = pytest.importorskip("pandas")

OUTPUTS = ["u", "mesh_force", "T_t", "T_m", "lambda2", "contact"]


@pytest.fixture(scope="module")
def run():
    return gearsym.simulate(gearsym.load_model("gear4"), gearsym.load_params("table1"),
                            t_end=2.0, dt=0.01, every=5)


def test_csv_with_outputs_read_by_pandas_equals_the_run(run, tmp_path):
    path = run.save(tmp_path / "run.csv", outputs=OUTPUTS)
    df = pd.read_csv(path)  # no options
    assert list(df.columns) == ["t", *run.state_names, *OUTPUTS]
    np.testing.assert_array_equal(df["t"], run.t)  # repr() round-trips every double
    for i, s in enumerate(run.state_names):
        np.testing.assert_array_equal(df[s], run.x[:, i])
    for o in OUTPUTS:
        np.testing.assert_array_equal(df[o], run.signal(o))
    # the independent check of one output: u of gear4 typed here from eq. (7)
    p = run.params
    c, s = np.cos(p["beta"]), np.sin(p["beta"])
    u = (p["r2"] * (c + s) * df["theta2"] + p["r3"] * (c - s) * df["theta3"]
         - p["e_0"] * np.sin(2 * np.pi * p["f_e"] * df["t"]))
    np.testing.assert_allclose(df["u"], u, rtol=1e-12, atol=1e-15)
    assert not path.read_text().startswith("#")
    meta = json.loads((tmp_path / "run.csv.json").read_text())
    assert meta["units"]["theta1_dot"] == "rad/s" and meta["units"]["mesh_force"] == "N"
    assert meta["units"]["t"] == "s" and meta["model"]["variant"] == "gear4"
    assert meta["params"] == dict(run.params)


def test_load_run_reads_the_csv_and_its_sidecar(run, tmp_path):
    path = run.save(tmp_path / "run.csv", outputs=["u"])
    back = load_run(path)
    np.testing.assert_array_equal(back.t, run.t)
    np.testing.assert_array_equal(back.x, run.x)
    assert back.params == run.params and back.model_ref == run.model_ref
    np.testing.assert_array_equal(back.signal("mesh_force"), run.signal("mesh_force"))
    (tmp_path / "run.csv.json").unlink()
    with pytest.raises(InputError, match="not a gearsym run file.*run.csv.json"):
        load_run(path)


def test_load_run_still_reads_the_commented_csv_of_earlier_versions(run, tmp_path):
    meta = run.to_dict(samples=False)
    meta["format"] = 2
    path = tmp_path / "old.csv"
    lines = ["# gearsym run " + json.dumps(meta), ",".join(["t", *run.state_names])]
    lines += [",".join(repr(float(v)) for v in (t, *x)) for t, x in zip(run.t, run.x,
                                                                         strict=True)]
    path.write_text("\n".join(lines) + "\n")
    back = load_run(path)
    np.testing.assert_array_equal(back.x, run.x)
    assert back.params == run.params


def test_to_dataframe(run):
    df = run.to_dataframe(outputs=["u", "mesh_force"], inputs=True)
    assert df.index.name == "t"
    np.testing.assert_array_equal(df.index.to_numpy(), run.t)
    assert list(df.columns) == [*run.state_names, "u", "mesh_force", "T_t", "T_m"]
    np.testing.assert_array_equal(df["theta4_dot"], run.x[:, 7])
    np.testing.assert_array_equal(df["T_m"], run.signal("T_m"))
    assert df.attrs["units"]["T_m"] == "N m" and df.attrs["units"]["u"] == "m"
    assert df.attrs["gearsym"]["params"]["K_l"] == run.params["K_l"]
    with pytest.raises(InputError, match="unknown output"):
        run.to_dataframe(outputs=["nope"])


def test_parquet_roundtrip(run, tmp_path):
    pytest.importorskip("pyarrow")
    path = run.save(tmp_path / "run.parquet", outputs=["u", "contact"])
    df = pd.read_parquet(path)
    np.testing.assert_array_equal(df["t"], run.t)
    np.testing.assert_array_equal(df["u"], run.signal("u"))
    back = load_run(path)
    np.testing.assert_array_equal(back.x, run.x)
    assert back.params == run.params


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "gearsym", *args], capture_output=True,
                          text=True, cwd=cwd)


def test_cli_simulate_csv_with_outputs(tmp_path):
    r = _cli("simulate", "--t-end", "1", "--out", "r.csv", "--outputs", "u,mesh_force,contact",
             cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(tmp_path / "r.csv")
    assert list(df.columns)[-3:] == ["u", "mesh_force", "contact"]
    assert (tmp_path / "r.csv.json").is_file()
    for args, words in ((["--out", "a.csv", "--outputs", "u,bogus"], "unknown bogus"),
                        (["--out", "a.npz", "--outputs", "u"], "needs --out FILE.csv"),
                        (["--outputs", "u"], "needs --out")):
        r = _cli("simulate", "--t-end", "1", *args, cwd=tmp_path)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and words in r.stderr, r.stderr


def test_a_driven_run_keeps_the_inputs_it_saw(tmp_path):
    from gearsym.inputs import from_samples

    model = gearsym.load_model("gear4")
    tm = from_samples([0.0, 1.0, 2.0], [5.0, 9.0, 3.0], kind="linear")
    run = gearsym.simulate(model, gearsym.load_params("table1"), t_end=2.0, dt=0.01, every=5,
                           inputs={"T_m": tm})
    for suffix in (".csv", ".parquet"):
        if suffix == ".parquet":
            pytest.importorskip("pyarrow")
        path = run.save(tmp_path / f"driven{suffix}")
        back = load_run(path)
        np.testing.assert_array_equal(back.w, run.w)
        np.testing.assert_array_equal(back.signal("T_m"), tm(run.t))
    df = pd.read_csv(tmp_path / "driven.csv")
    np.testing.assert_array_equal(df["T_m"], run.signal("T_m"))
