"""DLC 1.2 load-case batches: bin probabilities, lifetime DELs, DELs against fatpack, the
Kaimal wind of the IEC classes, resume, Dask, bad input.

Every expected value is computed here independently of the code under test: IEC 61400-1's
Rayleigh CDF and Kaimal spectrum are typed from the standard, the lifetime damage is summed
by hand from cycles whose rainflow count is known, DELs are recounted with fatpack.
"""

from __future__ import annotations

import math
import subprocess
import sys
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

import gearsym
from gearsym.errors import InputError, InputWarning

ROOT = Path(__file__).resolve().parents[1]
KW2 = {"type": "kw2", "dt": 0.01, "k": 1.8e-5}
SMALL = dict(options={"turbine": "aero"}, hub_height=10.0, controller=KW2, wind="4:24:10",
             seeds=2, t_end=30.0, discard=5.0, serial=True, progress=False)
SECONDS_PER_YEAR = 365.25 * 24 * 3600
#: IEC 61400-1 ed. 3, Table 1
V_REF = {"I": 50.0, "II": 42.5, "III": 37.5}
I_REF = {"A": 0.16, "B": 0.14, "C": 0.12}


def rayleigh_cdf(v, v_ave):
    """IEC 61400-1 eq. (9): P_R(V0) = 1 - exp(-pi (V0 / 2 V_ave)^2)."""
    return 1.0 - np.exp(-np.pi * (np.asarray(v, dtype=float) / (2.0 * v_ave)) ** 2)


def kaimal(f, v, category, z_hub):
    """IEC 61400-1 Annex B: the Kaimal spectrum of the longitudinal component."""
    sigma1 = I_REF[category] * (0.75 * v + 5.6)
    L1 = 8.1 * (0.7 * z_hub if z_hub <= 60 else 42.0)
    return 4 * sigma1**2 * (L1 / v) / (1 + 6 * f * L1 / v) ** (5 / 3), sigma1, L1


@pytest.fixture(scope="module")
def small():
    """A small batch: 3 wind speeds x 2 seeds, 30 s cases (the uninterrupted reference)."""
    return gearsym.loads("gear4-torsional", "table1", **SMALL)


# ---------------------------------------------------------------------------------------------
# bins and their probabilities
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("cls", ["I", "II", "III"])
def test_rayleigh_bin_probabilities_equal_the_closed_form_cdf(cls):
    from scipy import integrate

    from gearsym.dlc.definition import wind_bins
    from gearsym.inputs.wind import bin_probabilities, weibull_cdf

    v_ave = 0.2 * V_REF[cls]
    bins = wind_bins("4:24:2", cut_in=3.0, cut_out=25.0, v_ave=v_ave)
    np.testing.assert_array_equal(bins.centres, np.arange(4.0, 24.5, 2.0))
    np.testing.assert_array_equal(bins.edges, np.arange(3.0, 25.5, 2.0))
    expect = np.diff(rayleigh_cdf(bins.edges, v_ave))
    np.testing.assert_allclose(bins.probabilities, expect, rtol=1e-13, atol=0)
    # the Rayleigh density integrated numerically over each bin
    pdf = lambda v: np.pi * v / (2 * v_ave**2) * np.exp(-np.pi * v**2 / (4 * v_ave**2))  # noqa: E731
    quad = [integrate.quad(pdf, a, b, epsabs=0, epsrel=1e-13)[0]
            for a, b in zip(bins.edges[:-1], bins.edges[1:], strict=True)]
    np.testing.assert_allclose(bins.probabilities, quad, rtol=1e-12)
    assert bins.coverage == pytest.approx(1.0, abs=1e-15)
    assert bins.operating == pytest.approx(rayleigh_cdf(25.0, v_ave) - rayleigh_cdf(3.0, v_ave),
                                           rel=1e-14)
    # the far tail, where 1 - F is tiny: the survival function keeps its digits
    far = bin_probabilities([60.0, 70.0, 80.0], v_ave)
    np.testing.assert_allclose(far, np.diff(-np.exp(-np.pi * (np.array([60.0, 70, 80]) /
                                                              (2 * v_ave)) ** 2)), rtol=1e-12)
    assert weibull_cdf(0.0, v_ave) == 0.0 and weibull_cdf(-1.0, v_ave) == 0.0


def test_weibull_of_another_shape_equals_scipy():
    from scipy import stats

    from gearsym.inputs.wind import bin_probabilities

    v_ave, k = 8.5, 2.7
    dist = stats.weibull_min(c=k, scale=v_ave / math.gamma(1 + 1 / k))
    assert dist.mean() == pytest.approx(v_ave, rel=1e-13)
    edges = np.array([3.0, 5.5, 9.0, 14.0, 25.0])
    np.testing.assert_allclose(bin_probabilities(edges, v_ave, k), np.diff(dist.cdf(edges)),
                               rtol=1e-12)


def test_bins_of_uneven_speeds_and_a_single_speed():
    from gearsym.dlc.definition import wind_bins

    with pytest.warns(InputWarning, match="span 3.5-17 m/s"):
        b = wind_bins([5.0, 8.0, 14.0], cut_in=3.0, cut_out=25.0, v_ave=10.0)
    np.testing.assert_array_equal(b.edges, [3.5, 6.5, 11.0, 17.0])
    with pytest.warns(InputWarning, match="span 10-12 m/s"):
        one = wind_bins(11.0, cut_in=3.0, cut_out=25.0, v_ave=10.0, bin_width=2.0)
    np.testing.assert_array_equal(one.edges, [10.0, 12.0])
    np.testing.assert_array_equal(wind_bins(None, v_ave=10.0).centres, np.arange(4.0, 24.5, 2))
    clipped = wind_bins("4:24:4", cut_in=3.0, cut_out=25.0, v_ave=10.0)
    np.testing.assert_array_equal(clipped.edges, [3, 6, 10, 14, 18, 22, 25])


def test_bins_that_leave_part_of_the_operating_range_out_say_how_much():
    from gearsym.dlc.definition import wind_bins

    with pytest.warns(InputWarning, match=r"span 6-20 m/s .*operating range 3-25 m/s"):
        b = wind_bins("7:19:2", cut_in=3.0, cut_out=25.0, v_ave=10.0)
    expect = (rayleigh_cdf(20, 10) - rayleigh_cdf(6, 10)) / (rayleigh_cdf(25, 10) -
                                                              rayleigh_cdf(3, 10))
    assert b.coverage == pytest.approx(expect, rel=1e-12)


def test_case_seeds_are_distinct_and_do_not_move_when_the_batch_grows():
    from gearsym.dlc.definition import case_seed

    seeds = {(v, s): case_seed(0, v, s) for v in np.arange(4.0, 25, 2) for s in range(6)}
    assert len(set(seeds.values())) == len(seeds)
    assert case_seed(0, 12.0, 3) == seeds[(12.0, 3)] and case_seed(1, 12.0, 3) != seeds[(12.0, 3)]


# ---------------------------------------------------------------------------------------------
# lifetime DEL
# ---------------------------------------------------------------------------------------------
def _history(n_small, a, big, dt=0.01):
    """0, B, B-a, B, ..., B, 0: n_small full cycles of range a (rainflow, ASTM E1049 5.4.4)
    and the residue 0 -> B -> 0, two half cycles of range B."""
    y = [0.0, big] + [big - a, big] * n_small + [0.0]
    return np.arange(len(y)) * dt, np.array(y)


def test_the_history_helper_has_the_cycles_it_claims():
    from gearsym.fatigue import rainflow_cycles

    _, y = _history(5, 2.0, 10.0)
    c = rainflow_cycles(y)
    full = c[c[:, 2] == 1.0]
    half = c[c[:, 2] == 0.5]
    assert len(full) == 5 and np.all(full[:, 0] == 2.0)
    assert len(half) == 2 and np.all(half[:, 0] == 10.0)


@pytest.mark.parametrize("m", [4.0, 8.7])
@pytest.mark.parametrize("n_eq", [None, 1e7])
def test_lifetime_del_from_per_case_dels_equals_a_hand_computation(m, n_eq):
    from gearsym.dlc.result import lifetime_loads
    from gearsym.fatigue import damage_equivalent_load, lifetime_damage_equivalent_load

    # 2 bins x 2 seeds of known cycles and different durations
    spec = [[(3, 2.0, 10.0, 0.01), (7, 1.5, 12.0, 0.02)], [(4, 3.0, 20.0, 0.01),
                                                            (2, 5.0, 18.0, 0.03)]]
    p = np.array([0.3, 0.1])
    f_eq, years = 0.5, 20.0
    dels = np.zeros((2, 2))
    T = np.zeros((2, 2))
    for j in range(2):
        for s in range(2):
            t, y = _history(*spec[j][s][:3], dt=spec[j][s][3])
            r = damage_equivalent_load(t, y, m, f_eq)
            dels[j, s], T[j, s] = r.del_, r.duration
    # by hand: every case's Miner sum n a^m + B^m, per second of its bin, over the lifetime
    t_life = years * SECONDS_PER_YEAR
    total = 0.0
    for j in range(2):
        sums = [n * a**m + big**m for n, a, big, _ in spec[j]]
        secs = [(2 * n + 2) * dt for n, _, _, dt in spec[j]]
        total += p[j] * t_life * sum(sums) / sum(secs)
    expect = (total / (f_eq * t_life if n_eq is None else n_eq)) ** (1 / m)
    got = lifetime_damage_equivalent_load(dels, p, m, durations=T, f_eq=f_eq, lifetime=years,
                                          n_eq=n_eq)
    assert got == pytest.approx(expect, rel=1e-12)
    # the result's tables: the same lifetime DEL, and each bin's DEL that of its pooled cycles
    bin_del, life = lifetime_loads(dels[:, :, None], T, p, [m], f_eq=f_eq, lifetime=years,
                                   n_eq=n_eq)
    assert life[0] == pytest.approx(expect, rel=1e-12)
    for j in range(2):
        sums = [n * a**m + big**m for n, a, big, _ in spec[j]]
        secs = [(2 * n + 2) * dt for n, _, _, dt in spec[j]]
        assert bin_del[j, 0] == pytest.approx((sum(sums) / (f_eq * sum(secs))) ** (1 / m),
                                              rel=1e-12)


def test_lifetime_del_of_a_failed_case_is_nan_and_bad_input_is_refused():
    from gearsym.fatigue import lifetime_damage_equivalent_load as life

    assert math.isnan(life([[1.0, np.nan]], [1.0], 4.0))
    assert life([[0.0, 0.0]], [1.0], 4.0) == 0.0
    # a huge range and exponent: no overflow
    assert life([[1e200]], [1.0], 10.0) == pytest.approx(1e200, rel=1e-12)
    for kw, match in ((dict(dels=[[1.0]], probabilities=[1.0, 2.0]), "one probability"),
                      (dict(dels=[[1.0]], probabilities=[-1.0]), "probabilities"),
                      (dict(dels=[[-1.0]], probabilities=[1.0]), ">= 0")):
        with pytest.raises(InputError, match=match):
            life(m=4.0, **kw)
    with pytest.raises(InputError, match="lifetime"):
        life([[1.0]], [1.0], 4.0, lifetime=0.0)


def test_several_exponents_from_one_counting_equal_one_each():
    from gearsym.fatigue import damage_equivalent_load, damage_equivalent_loads

    rng = np.random.default_rng(1)
    t = np.arange(2000) * 0.01
    y = np.cumsum(rng.standard_normal(2000))
    many = damage_equivalent_loads(t, y, [3.0, 4.0, 10.0], 2.0)
    for r in many:
        assert r.del_ == damage_equivalent_load(t, y, r.m, 2.0).del_


# ---------------------------------------------------------------------------------------------
# DELs against fatpack
# ---------------------------------------------------------------------------------------------
def fatpack_del(y, m, n_eq, k):
    """fatpack's rainflow on ``k`` load classes (four-point method), the residue counted as
    half cycles (ASTM E1049 5.4.4), Miner's sum: (sum n S^m / n_eq)^(1/m), and sum n."""
    import fatpack

    rev, _ = fatpack.find_reversals(y, k=k)
    cyc, res = fatpack.find_rainflow_cycles(rev)
    full = np.abs(cyc[:, 1] - cyc[:, 0]) if len(cyc) else np.zeros(0)
    half = np.abs(np.diff(res))
    S = np.concatenate([full, half])
    n = np.concatenate([np.ones_like(full), np.full_like(half, 0.5)])
    return float((np.sum(n * S**m) / n_eq) ** (1 / m)), float(n.sum())


@pytest.mark.parametrize("m", [3.0, 4.0, 8.7, 10.0])
def test_dels_equal_fatpack_on_a_history_on_its_class_grid(m):
    """fatpack snaps every sample to the middle of its load class; a history of integers from
    0 to k lies on the class middles of k classes, so both count the same cycles exactly."""
    from gearsym.fatigue import damage_equivalent_load

    y = np.cumsum(np.random.default_rng(3).integers(-3, 4, 5000)).astype(float)
    y -= y.min()
    t = np.arange(len(y)) * 0.01
    ours = damage_equivalent_load(t, y, m)
    theirs, n = fatpack_del(y, m, ours.n_eq, int(y.max()))
    assert ours.del_ == pytest.approx(theirs, rel=1e-13)
    assert float(ours.counts.sum()) == n


def test_dels_of_a_batch_case_agree_with_fatpack_within_the_class_width(small):
    """A case of the batch run again alone (the same wind, controller and step): its mesh
    force and shaft torque give the batch's DELs bit for bit, and fatpack on 2^16 load classes
    agrees within the bound of its classification: every reversal moves by at most half a
    class dY, so by Minkowski's inequality |DEL_fatpack - DEL| <= dY (sum n / N_eq)^(1/m)."""
    from gearsym.dlc.definition import case_seed
    from gearsym.fatigue import damage_equivalent_load
    from gearsym.inputs.controllers import make_controller
    from gearsym.inputs.wind import iec_site, kaimal_wind

    ds = small.dataset
    j, s = 1, 1
    v = float(ds["wind_speed"].values[j])
    assert int(ds["seed_value"].values[j, s]) == case_seed(0, v, s)
    site = iec_site("I", "B", z_hub=10.0, diameter=2.0)
    tab = kaimal_wind(v, site, 0.0, 30.0, 0.05, case_seed(0, v, s))
    model = gearsym.load_model("gear4-torsional", options={"turbine": "aero"})
    run = gearsym.simulate(model, "table1", t_end=30.0, dt=ds.attrs["dt"], every=10,
                           inputs={"v_wind": tab}, controller=make_controller(KW2),
                           discard=5.0)
    keep = run.t >= 5.0
    p = run.params
    series = {"mesh_force": run.signal("mesh_force"),
              "torque_ls": p["K_l"] * (run.signal("theta1") - run.signal("theta2")) +
              p["C_l"] * (run.signal("theta1_dot") - run.signal("theta2_dot"))}
    k = 2**16
    for label, sig, m in (("torque_ls m=4", "torque_ls", 4.0),
                          ("mesh_force m=8.7", "mesh_force", 8.7)):
        y, t = series[sig][keep], run.t[keep]
        ours = damage_equivalent_load(t, y, m)
        assert float(ds["del"].sel(load=label).values[j, s]) == ours.del_
        theirs, n = fatpack_del(y, m, ours.n_eq, k)
        dY = (y.max() - y.min()) / k
        assert abs(ours.del_ - theirs) <= dY * (n / ours.n_eq) ** (1 / m)
        assert abs(ours.del_ - theirs) < 1e-4 * ours.del_
    w = tab(run.t[keep])
    assert float(ds["wind_mean"].values[j, s]) == pytest.approx(float(np.mean(w)), rel=1e-14)
    assert float(ds["wind_std"].values[j, s]) == pytest.approx(float(np.std(w)), rel=1e-12)


# ---------------------------------------------------------------------------------------------
# Kaimal wind of the IEC classes
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("category,v", [("A", 6.0), ("B", 12.0), ("C", 20.0)])
def test_kaimal_series_std_is_sigma1_of_the_category(category, v):
    """Gaussian (random-amplitude) series of 600 s: the variance of each is a sum of
    independent exponential terms S(f_k)/P |z_k|^2, so its mean over the seeds is
    sum S(f_k)/P with a standard error sqrt(sum (S(f_k)/P)^2 / seeds). That mean is
    sigma1^2 of the category times the part of the Kaimal spectrum the series resolves
    (between half a frequency step and the Nyquist frequency, in closed form:
    F(f) = 1 - (1 + 6 f L1/V)^(-2/3))."""
    from scipy import integrate

    from gearsym.inputs.wind import iec_site, kaimal_samples

    site = iec_site("II", category, z_hub=90.0, diameter=126.0)
    P, dt, seeds = 600.0, 0.05, 48
    n = int(round(P / dt))
    k = np.arange(1, (n - 1) // 2 + 1)
    S, sigma1, L1 = kaimal(k / P, v, category, 90.0)
    var = np.array([np.var(kaimal_samples(v, site, 0.0, P, dt, seed,
                                          "random-amplitude")[1][:-1]) for seed in range(seeds)])
    expect = np.sum(S / P)
    se = math.sqrt(np.sum((S / P) ** 2) / seeds)
    assert abs(var.mean() - expect) < 4 * se
    assert se < 0.05 * expect   # the test can tell a wrong sigma1 (or category) apart
    a = L1 / v
    band = (1 + 6 * a * 0.5 / P) ** (-2 / 3) - (1 + 6 * a * (k[-1] + 0.5) / P) ** (-2 / 3)
    # the sum is the midpoint rule of that integral: its error is at most
    # sum h^3/24 max S'' over each cell, S'' decreasing: at the cell's left edge
    h = 1 / P
    d2 = 4 * sigma1**2 * a * (5 / 3) * (8 / 3) * (6 * a) ** 2 * (
        1 + 6 * a * (k / P - h / 2)) ** (-11 / 3)
    bound = h**3 / 24 * np.sum(d2)
    assert abs(expect - sigma1**2 * band) <= bound
    assert bound < 0.02 * expect
    quad = integrate.quad(lambda f: kaimal(f, v, category, 90.0)[0], 0.5 / P,
                          (k[-1] + 0.5) / P, limit=500, epsrel=1e-10)[0]
    assert quad == pytest.approx(sigma1**2 * band, rel=1e-8)
    assert 0.8 < band < 1.0   # std ~ sigma1: the rest lies below 1/(2P) and above Nyquist
    assert math.sqrt(var.mean()) == pytest.approx(sigma1 * math.sqrt(band),
                                                  rel=2 * se / expect + bound / expect)


@pytest.mark.parametrize("method", ["random-phase", "random-amplitude"])
def test_kaimal_series_spectrum_has_the_kaimal_shape(method):
    """The periodogram 2 |X_k|^2 P / N^2 of the series: with random phases it is the Kaimal
    spectrum at every frequency; with random amplitudes its average over seeds and over a band
    of M frequencies is the band's mean spectrum to within 5/sqrt(M seeds) (each ordinate is
    S(f_k) times a unit exponential)."""
    from gearsym.inputs.wind import iec_site, kaimal_samples

    v, z = 10.0, 40.0
    site = iec_site("I", "A", z_hub=z, diameter=80.0)
    P, dt, seeds = 600.0, 0.1, 24 if method == "random-amplitude" else 1
    n = int(round(P / dt))
    k = np.arange(1, (n - 1) // 2 + 1)
    S = kaimal(k / P, v, "A", z)[0]
    per = np.zeros(len(k))
    for seed in range(seeds):
        u = kaimal_samples(v, site, 0.0, P, dt, seed, method)[1][:-1] - v
        X = np.fft.rfft(u)
        per += 2 * np.abs(X[k]) ** 2 * P / n**2 / seeds
    if method == "random-phase":
        np.testing.assert_allclose(per, S, rtol=1e-9)
        return
    edges = np.unique(np.geomspace(1, len(k) + 1, 12).astype(int))
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sl = slice(lo - 1, hi - 1)
        m = hi - lo
        ratio = per[sl].mean() / S[sl].mean()
        assert abs(ratio - 1) < 5 / math.sqrt(m * seeds), (lo, hi, ratio)


def test_the_batch_winds_are_those_of_the_class_and_category(small):
    from gearsym.dlc.definition import case_seed
    from gearsym.inputs.wind import iec_site, kaimal_wind

    ds = small.dataset
    assert ds.attrs["turbine_class"] == "I" and ds.attrs["category"] == "B"
    assert ds.attrs["v_ave"] == 0.2 * 50.0
    site = iec_site("I", "B", z_hub=10.0, diameter=2.0)
    assert site.sigma1(14.0) == pytest.approx(0.14 * (0.75 * 14 + 5.6), rel=1e-15)
    t = np.arange(0.0, 30.0 + 1e-9, ds.attrs["dt"] * ds.attrs["every"])
    t = t[t >= 5.0]
    for j, v in enumerate(ds["wind_speed"].values):
        for s in range(2):
            w = kaimal_wind(float(v), site, 0.0, 30.0, 0.05, case_seed(0, float(v), s))(t)
            assert float(ds["wind_mean"].values[j, s]) == pytest.approx(np.mean(w), rel=1e-12)


# ---------------------------------------------------------------------------------------------
# the batch: result, resume, Dask
# ---------------------------------------------------------------------------------------------
def test_the_result_holds_every_case_and_a_summary(small, tmp_path):
    ds = small.to_dataset()
    assert ds.sizes == {"wind_speed": 3, "seed": 2, "load": 2, "signal": 2}
    assert list(ds["load"].values) == ["torque_ls m=4", "mesh_force m=8.7"]
    assert not ds["failed"].values.any() and small.n_failed == 0
    assert np.all(ds["del"].values > 0) and np.all(np.isfinite(ds["lifetime_del"].values))
    np.testing.assert_allclose(ds["duration"].values, 25.0, rtol=1e-12)
    # the bin DEL lies between its seeds' DELs, the lifetime DEL below the largest bin DEL
    d, b = ds["del"].values, ds["bin_del"].values
    assert np.all(b >= d.min(axis=1) - 1e-12) and np.all(b <= d.max(axis=1) + 1e-12)
    assert np.all(ds["lifetime_del"].values < b.max(axis=0))
    text = str(small)
    assert "lifetime DEL" in text and "torque_ls" in text and "mesh_force" in text
    assert "IEC class I, turbulence category B" in text
    path = small.save(tmp_path / "x.nc")
    back = gearsym.load_loads(path)
    for name in ds.data_vars:
        np.testing.assert_array_equal(back.dataset[name].values, ds[name].values)
    assert back.lifetime == small.lifetime
    small.plot(tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 10_000
    assert gearsym.dlc.LoadsResult(ds).to_dict()["loads"][0]["signal"] == "torque_ls"


def _equal(a, b):
    for name in a.data_vars:
        x, y = a[name].values, b[name].values
        if x.dtype.kind == "f":
            assert np.array_equal(x, y, equal_nan=True), name
        else:
            assert np.array_equal(x, y), name


def test_an_interrupted_batch_resumes_to_the_uninterrupted_result_bit_for_bit(small, tmp_path):
    from gearsym.dlc import batch

    out = tmp_path / "run"

    def stop_after_two(n):
        if n == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt) as err:
        gearsym.loads("gear4-torsional", "table1", out=out, chunk=1, on_chunk=stop_after_two,
                      **SMALL)
    assert "2 of 6 cases kept in" in str(err.value) and "resume=True" in str(err.value)
    assert len(list((out / "loads.nc.parts").glob("part-*.npz"))) == 2
    with pytest.raises(InputError, match="add resume=True to continue it"):
        gearsym.loads("gear4-torsional", "table1", out=out, chunk=1, **SMALL)
    # another batch (other seeds) refuses the checkpoint
    with pytest.raises(InputError, match="checkpoint of another batch .*differs in cases"):
        gearsym.loads("gear4-torsional", "table1", out=out, resume=True,
                      **{**SMALL, "seed": 1})
    computed = []
    real = batch.compute_cases

    def counting(task):
        computed.append(len(task["cases"]))
        return real(task)

    batch.compute_cases = counting
    try:
        res = gearsym.loads("gear4-torsional", "table1", out=out, chunk=3, resume=True, **SMALL)
    finally:
        batch.compute_cases = real
    assert sum(computed) == 4 and res.n_resumed == 2 and res.n_computed == 4
    assert not (out / "loads.nc.parts").exists() and (out / "loads.nc").exists()
    _equal(res.dataset, small.dataset)
    _equal(gearsym.load_loads(out).dataset, small.dataset)
    assert res.lifetime == small.lifetime


def test_a_dask_batch_equals_the_serial_one(small):
    res = gearsym.loads("gear4-torsional", "table1", **{**SMALL, "serial": False},
                        workers=2, processes=False, chunk=2)
    _equal(res.dataset, small.dataset)


def test_a_failing_case_fails_alone_and_the_lifetime_says_so():
    """A case whose run raises SimulationError (here: the runner's, above 20 m/s) is failed
    with its message; the other cases stand; the lifetime DEL is NaN."""
    from gearsym.errors import SimulationError
    from gearsym.inputs.controllers import make_controller

    def runner(model, params, *, inputs, **kw):
        if float(np.mean(inputs["v_wind"](np.linspace(0, 10, 50)))) > 20:
            raise SimulationError("the state became non-finite at step 7")
        return gearsym.simulate(model, params, inputs=inputs,
                                controller=make_controller(KW2), **kw)

    kw = {k: v for k, v in SMALL.items() if k != "controller"}
    res = gearsym.loads("gear4-torsional", "table1", runner=runner,
                        **{**kw, "t_end": 10.0, "discard": 1.0})
    ds = res.dataset
    assert res.n_failed == 2 and ds["failed"].values[2].all() and not ds["failed"].values[:2].any()
    assert "diverged: the state became non-finite at step 7" in str(ds["message"].values[2, 0])
    assert np.all(np.isnan(ds["del"].values[2])) and np.all(np.isfinite(ds["del"].values[:2]))
    assert np.all(np.isnan(ds["lifetime_del"].values))
    assert np.all(np.isfinite(ds["bin_del"].values[:2]))
    assert "2 cases failed" in str(res)


def test_a_runner_runs_each_case_and_equals_the_ensemble(small):
    """runner= (the options of simulate): simulate itself with a fresh built-in controller
    per case gives the ensemble's members bit for bit."""
    import functools

    from gearsym.inputs.controllers import make_controller

    class Fresh:
        def __call__(self, model, params, **kw):
            return gearsym.simulate(model, params, controller=make_controller(KW2), **kw)

    kw = {k: v for k, v in SMALL.items() if k != "controller"}
    res = gearsym.loads("gear4-torsional", "table1", runner=Fresh(), **kw)
    _equal(res.dataset, small.dataset)
    with pytest.raises(InputError, match="with runner= the runner drives the model"):
        gearsym.loads("gear4-torsional", "table1", runner=functools.partial(gearsym.simulate),
                      **SMALL)


# ---------------------------------------------------------------------------------------------
# models with several meshes
# ---------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_a_two_stage_gearbox_reports_every_mesh_force():
    """The two-stage description with an aerodynamic rotor: the low-speed shaft's torque and
    both meshes' forces, each DEL that of the case run alone."""
    from gearsym.dlc.definition import case_seed
    from gearsym.fatigue import damage_equivalent_load
    from gearsym.inputs.wind import iec_site, kaimal_wind

    data = tomllib.loads((ROOT / "examples" / "drivetrains" / "two-stage.toml").read_text())
    data["drivetrain"]["name"] = "two-stage-wind"
    data["sources"]["rotor_torque"]["aero"] = {"radius": "20 m", "wind_speed": "10 m/s",
                                               "power_coefficient": 0.45}
    model = gearsym.load_model(data, options={"turbine": "aero"})
    params = model.default_params()
    x0 = np.zeros(model.nx)
    with pytest.warns(InputWarning, match="span 6-14 m/s"):
        res = gearsym.loads(model, params, hub_height=40.0, wind=[8.0, 12.0], seeds=1,
                            t_end=2.0, discard=0.5, serial=True, progress=False, x0=x0,
                            wohler={"mesh": [8.7, 10.0]})
    ds = res.dataset
    assert list(ds["load"].values) == ["torque_low_speed m=4", "mesh_force_stage1 m=8.7",
                                       "mesh_force_stage1 m=10", "mesh_force_stage2 m=8.7",
                                       "mesh_force_stage2 m=10"]
    assert not ds["failed"].values.any()
    site = iec_site("I", "B", z_hub=40.0, diameter=40.0)
    v = 12.0
    tab = kaimal_wind(v, site, 0.0, 2.0, 0.05, case_seed(0, v, 0))
    run = gearsym.simulate(model, params, t_end=2.0, dt=ds.attrs["dt"], every=10,
                           inputs={"v_wind": tab}, discard=0.5, x0=x0)
    keep = run.t >= 0.5
    for sig, m in (("torque_low_speed", 4.0), ("mesh_force_stage2", 10.0)):
        expect = damage_equivalent_load(run.t[keep], run.signal(sig)[keep], m).del_
        assert float(ds["del"].sel(load=f"{sig} m={m:g}").values[1, 0]) == expect


def test_a_turbine_under_rosco_runs_each_case_through_its_runner():
    """The NREL 5-MW on its performance surface under ROSCO: each case is one
    simulate_rosco run with the case's wind (the same DELs as that run alone), rotor speed
    and low-speed-shaft torque near rated at 12 m/s."""
    pytest.importorskip("gearsym.rosco")
    pytest.importorskip("rosco")
    from gearsym.dlc import RoscoRunner
    from gearsym.dlc.definition import case_seed
    from gearsym.fatigue import damage_equivalent_load
    from gearsym.inputs.wind import iec_site, kaimal_wind
    from gearsym.rosco import simulate_rosco

    res = gearsym.loads("nrel5mw-aero", None, runner=RoscoRunner(), wind=[12.0], seeds=1,
                        bin_width=2.0, t_end=30.0, discard=10.0, serial=True, progress=False)
    ds = res.dataset
    assert list(ds["load"].values) == ["torque_drivetrain m=4"] and res.n_failed == 0
    site = iec_site("I", "B", z_hub=90.0, diameter=126.0)
    tab = kaimal_wind(12.0, site, 0.0, 30.0, 0.05, case_seed(0, 12.0, 0))
    run = simulate_rosco("nrel5mw-aero", None, wind=tab, t_end=30.0, every=10)
    keep = run.t >= 10.0
    y = run.signal("torque_drivetrain")[keep]
    assert float(ds["del"].values[0, 0, 0]) == damage_equivalent_load(run.t[keep], y, 4.0).del_
    assert 1.1 < float(ds["rotor_speed_mean"].values[0, 0]) < 1.4     # 12.1 rpm rated
    assert 3.0e6 < float(ds["mean"].values[0, 0, 0]) < 5.0e6          # 4.18 MN m rated


def test_a_short_case_under_rosco_is_its_simulate_rosco_run_and_the_runner_refuses_no_wind():
    """The runner on a 3 s case at 12 m/s: the batch's DEL of the drivetrain torque is that of
    the same wind's simulate_rosco run alone, bit for bit, with the runner's control interval
    and options passed on; a case without a wind is refused in one line; the runner is
    identified in a checkpoint by what it was given."""
    pytest.importorskip("gearsym.rosco")
    pytest.importorskip("rosco")
    from gearsym.dlc import RoscoRunner
    from gearsym.dlc.definition import case_seed
    from gearsym.fatigue import damage_equivalent_load
    from gearsym.inputs.wind import iec_site, kaimal_wind
    from gearsym.rosco import simulate_rosco

    runner = RoscoRunner(control_interval=0.02, options={"rotor_speed0": 1.2})
    assert runner.to_dict() == {"runner": "rosco", "discon": None, "control_interval": 0.02,
                                "options": {"rotor_speed0": 1.2}}
    assert repr(runner) == f"RoscoRunner({runner.to_dict()!r})"
    with pytest.warns(InputWarning, match="span 11-13 m/s"):
        res = gearsym.loads("nrel5mw-aero", None, runner=runner, wind=[12.0], seeds=1,
                            bin_width=2.0, t_end=3.0, discard=1.0, serial=True, progress=False)
    assert res.n_failed == 0
    site = iec_site("I", "B", z_hub=90.0, diameter=126.0)
    tab = kaimal_wind(12.0, site, 0.0, 3.0, 0.05, case_seed(0, 12.0, 0))
    run = simulate_rosco("nrel5mw-aero", None, wind=tab, t_end=3.0, every=10,
                         control_interval=0.02, rotor_speed0=1.2)
    keep = run.t >= 1.0
    expect = damage_equivalent_load(run.t[keep], run.signal("torque_drivetrain")[keep], 4.0)
    assert float(res.dataset["del"].values[0, 0, 0]) == expect.del_
    model = gearsym.load_model("nrel5mw-aero")
    with pytest.raises(InputError, match="ROSCO reads the wind from v_wind"):
        runner(model, None, inputs={"T_m": 1.0}, t_end=1.0)


# ---------------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------------
def run_cli(*args):
    p = subprocess.run([sys.executable, "-m", "gearsym", "loads", *args], capture_output=True,
                       text=True, timeout=300)
    return p.returncode, p.stdout, p.stderr


@pytest.mark.parametrize("args,match", [
    (["--wind", "2:24:2"], "2 m/s is below the cut-in wind speed 3 m/s"),
    (["--wind", "4:26:2"], "26 m/s is above the cut-out wind speed 25 m/s"),
    (["--wind", "4:30:2", "--cut-out", "30"], None),   # fine once the turbine's cut-out says so
    (["--seeds", "0"], "--seeds 0 must be a whole number >= 1"),
    (["--class", "IV"], "unknown turbine class 'IV'"),
    (["--category", "D"], "unknown turbulence category 'D'"),
    (["--wind", "4:2:2"], "STOP >= START"),
    (["--m", "mesh=-1"], "Wöhler exponents must be positive"),
])
def test_bad_input_is_one_line_and_exit_2(args, match, tmp_path):
    base = ["--option", "turbine=aero", "--hub-height", "10", "--out", str(tmp_path / "o"),
            "--t-end", "1e9", "--serial"]
    rc, out, err = run_cli(*base, *args)
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("gearsym: error: "), err
    if match is None:   # the definition passed: it is the time limit that refuses
        assert "--t-end" in lines[0] or "time limit" in lines[0] or "--force" in lines[0], err
    else:
        assert match in lines[0], err
    assert "Traceback" not in err and out == ""


def test_the_api_refuses_bad_definitions_in_one_message():
    with pytest.raises(InputError) as err:
        gearsym.loads("gear4-torsional", "table1", options={"turbine": "aero"},
                      hub_height=10.0, seeds=0, turbine_class="IV", wind="2:8:2")
    msg = str(err.value)
    assert "seeds=0" in msg and "'IV'" in msg
    with pytest.raises(InputError, match="takes no wind"):
        gearsym.loads("gear4-torsional", "table1", hub_height=10.0, wind=[8.0], seeds=1)
    with pytest.raises(InputError, match="hub_height= is needed"):
        gearsym.loads("gear4-torsional", "table1", options={"turbine": "aero"})
    with pytest.raises(InputError, match="unknown signal 'nope'"):
        gearsym.loads("gear4-torsional", "table1", signals=["nope"], **SMALL)
    with pytest.raises(InputError, match="needs its Wöhler exponent"):
        gearsym.loads("gear4-torsional", "table1", signals=["T_m"], **SMALL)
    with pytest.raises(InputError, match="Python controller keeps its state"):
        gearsym.loads("gear4-torsional", "table1", **{**SMALL, "controller": lambda t, y: {}})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InputError, match="discard"):
            gearsym.loads("gear4-torsional", "table1", **{**SMALL, "discard": 30.0})


def test_the_cli_writes_the_result_the_figure_and_the_table(tmp_path):
    out = tmp_path / "o"
    args = ["--option", "turbine=aero", "--hub-height", "10", "--controller", "kw2",
            "--controller-set", "k=1.8e-5", "--controller-set", "dt=0.01", "--wind", "6,14",
            "--seeds", "1", "--t-end", "12", "--discard", "2", "--serial", "--out", str(out),
            "--m", "mesh=8.7,10"]
    rc, stdout, err = run_cli(*args)
    assert rc == 0, err
    assert {p.name for p in out.iterdir()} == {"loads.nc", "del_vs_wind.png", "summary.txt"}
    assert "lifetime DEL" in stdout and "mesh_force m=10" in stdout
    assert (out / "summary.txt").read_text().strip() in stdout
    res = gearsym.load_loads(out)
    assert list(res.dataset["load"].values) == ["torque_ls m=4", "mesh_force m=8.7",
                                                "mesh_force m=10"]
    rc, _, err = run_cli(*args)
    assert rc == 2 and "exists" in err and "--force" in err


@pytest.mark.slow
def test_ctrl_c_of_the_cli_keeps_the_finished_cases_and_resume_completes_them(tmp_path):
    import re
    import signal
    import time

    out = tmp_path / "o"
    args = [sys.executable, "-m", "gearsym", "loads", "--option", "turbine=aero",
            "--hub-height", "10", "--wind", "4:24:4", "--seeds", "2", "--t-end", "400",
            "--discard", "10", "--chunk", "1", "--serial", "--out", str(out)]
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    parts = out / "loads.nc.parts"
    t0 = time.monotonic()
    while not list(parts.glob("part-*.npz")) and time.monotonic() - t0 < 240:
        time.sleep(0.2)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    line = err.strip().splitlines()[-1]
    m = re.fullmatch(r"gearsym: interrupted: (\d+) of 12 cases kept in .*loads\.nc\.parts: "
                     r"run it again with --resume to continue", line)
    assert m, err
    kept = int(m.group(1))
    assert 1 <= kept < 12 and len(list(parts.glob("part-*.npz"))) == kept
    done = subprocess.run(args + ["--resume"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert f"12 cases, {kept} from the checkpoint" in done.stdout
    assert not parts.exists() and gearsym.load_loads(out).n_failed == 0
