"""Tests of gearsym.mac: MAC properties and mode tracking through frequency crossings.

References: the MAC definition written out with ``np.vdot`` (loop over mode pairs), mass
orthogonality of the eigenvectors of the generalised symmetric eigenproblem K φ = ω² M φ
(scipy.linalg.eigh), and constructed sweeps whose true mode identities are known.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from gearsym.errors import InputError
from gearsym.mac import (
    mac_matrix,
    pair_modes,
    plot_mac,
    reorder,
    track_modes,
    track_sweep,
    tracking_mac,
)


def random_spd(rng: np.random.Generator, n: int) -> np.ndarray:
    X = rng.normal(size=(n, n))
    return X @ X.T + n * np.eye(n)


def reference_mac(a, b, w=None):
    w = np.eye(a.shape[0]) if w is None else w
    out = np.empty((a.shape[1], b.shape[1]))
    for i in range(a.shape[1]):
        for j in range(b.shape[1]):
            ai, bj = a[:, i], b[:, j]
            out[i, j] = abs(np.vdot(ai, w @ bj)) ** 2 / (
                np.vdot(ai, w @ ai).real * np.vdot(bj, w @ bj).real
            )
    return out


def test_hand_values_and_conjugation():
    assert mac_matrix([1.0, 0.0], [1.0, 1.0])[0, 0] == pytest.approx(0.5)
    # φaᴴφb = 1 + (−i)(−i) = 0: orthogonal under the Hermitian product (plain φaᵀφb = 2)
    assert mac_matrix([1.0, 1j], [1.0, -1j])[0, 0] == pytest.approx(0.0, abs=1e-15)
    assert mac_matrix([1.0, 1j], [2j, -2.0])[0, 0] == pytest.approx(1.0)  # = 2i·φa


def test_mass_normalised_modes_give_identity_only_with_the_mass_weight():
    rng = np.random.default_rng(0)
    n = 6
    M, K = random_spd(rng, n), random_spd(rng, n)
    _, phi = scipy.linalg.eigh(K, M)  # Φᵀ M Φ = I
    np.testing.assert_allclose(mac_matrix(phi, phi, weight=M), np.eye(n), atol=1e-12)
    plain = mac_matrix(phi, phi)
    assert np.max(plain - np.diag(np.diag(plain))) > 1e-3  # not orthogonal without M
    np.testing.assert_allclose(np.diag(plain), 1.0)
    np.testing.assert_allclose(mac_matrix(phi), plain)


def test_matches_reference_and_is_scale_and_phase_invariant():
    rng = np.random.default_rng(1)
    n, ma, mb = 5, 4, 3
    a = rng.normal(size=(n, ma)) + 1j * rng.normal(size=(n, ma))
    b = rng.normal(size=(n, mb)) + 1j * rng.normal(size=(n, mb))
    W = random_spd(rng, n)
    for w in (None, W):
        mac = mac_matrix(a, b, weight=w)
        assert mac.shape == (ma, mb)
        np.testing.assert_allclose(mac, reference_mac(a, b, w), rtol=1e-12)
        assert np.all((mac >= 0) & (mac <= 1))
        sa = rng.normal(size=ma) * np.exp(1j * rng.uniform(0, 2 * np.pi, ma))
        sb = rng.normal(size=mb) * np.exp(1j * rng.uniform(0, 2 * np.pi, mb))
        np.testing.assert_allclose(mac_matrix(a * sa, b * sb, weight=w), mac, rtol=1e-12)


def two_mode_sweep(p_values, rng):
    """ω1 = 1 + p rising, ω2 = 3 − p falling (cross at p = 1); shapes rotate by 0.3·p."""
    freqs, shapes, truth_rising = [], [], []
    for p in p_values:
        th = 0.3 * p
        R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        K = R @ np.diag([(1 + p) ** 2, (3 - p) ** 2]) @ R.T
        lam, vec = np.linalg.eigh(K)  # sorted ascending, as any eigensolver returns them
        vec = vec * rng.choice([-1.0, 1.0], size=2)  # arbitrary signs
        freqs.append(np.sqrt(lam))
        shapes.append(vec)
        # which sorted column is the rising mode (shape R[:, 0])
        truth_rising.append(int(np.argmax(np.abs(R[:, 0] @ vec))))
    return freqs, shapes, np.array(truth_rising)


def test_two_modes_tracked_through_their_crossing():
    rng = np.random.default_rng(2)
    p = np.linspace(0.0, 2.0, 40)  # p = 1 (the crossing) is not a grid point
    freqs, shapes, truth = two_mode_sweep(p, rng)
    order = track_modes(freqs, shapes)
    assert order.shape == (40, 2)
    np.testing.assert_array_equal(order[:, 0], truth)
    tracked = reorder(freqs, order)
    np.testing.assert_allclose(tracked[:, 0], 1 + p, rtol=1e-12)  # rising line
    np.testing.assert_allclose(tracked[:, 1], 3 - p, rtol=1e-12)  # falling line
    # the sort order swaps them after the crossing
    sorted_first = np.array([f[0] for f in freqs])
    assert np.any(np.abs(sorted_first - (1 + p)) > 0.5)
    assert np.all(tracking_mac(shapes, order) > 0.99)


def test_many_modes_with_several_crossings_and_mass_weight():
    rng = np.random.default_rng(3)
    n, n_steps = 6, 60
    M = random_spd(rng, n)
    L = np.linalg.cholesky(M)
    S = rng.normal(size=(n, n))
    S = 0.4 * (S - S.T)  # slow rotation of the shapes along the sweep
    p = np.linspace(0.0, 1.0, n_steps)
    f0 = np.array([1.0, 1.5, 2.0, 2.5, 3.0, 3.5])
    slope = np.array([2.2, -0.8, 1.4, -1.9, 0.3, -2.6])  # many crossings
    freqs, shapes, truths = [], [], []
    for pk in p:
        Q = scipy.linalg.expm(pk * S)
        phi_true = np.linalg.solve(L.T, Q)  # Φᵀ M Φ = I
        omega = f0 + slope * pk
        K = M @ phi_true @ np.diag(omega**2) @ phi_true.T @ M  # K Φ = M Φ Ω²
        lam, vec = scipy.linalg.eigh(K, M)
        # complex phases as a complex eigensolver could return
        vec = vec * np.exp(1j * rng.uniform(0, 2 * np.pi, n))
        freqs.append(np.sqrt(lam))
        shapes.append(vec)
        truths.append(np.argmax(mac_matrix(phi_true, vec, weight=M), axis=1))
    order = track_modes(freqs, shapes, weight=M)
    np.testing.assert_array_equal(order, np.array(truths))
    np.testing.assert_allclose(reorder(freqs, order), f0 + slope * p[:, None], rtol=1e-9)
    # sorting by frequency would have been wrong at most steps
    assert np.mean(np.any(np.array(truths) != np.arange(n), axis=1)) > 0.5


def test_frequency_tiebreak_for_repeated_shapes():
    # two modes with identical shape (MAC = 1 both ways): only frequency can separate them
    phi = np.array([[1.0, 1.0], [0.0, 0.0]]) + np.array([[0.0, 0.0], [1e-9, -1e-9]])
    freqs = [np.array([1.0, 2.0]), np.array([2.01, 1.01])]
    order = track_modes(freqs, [phi, phi[:, ::-1]], freq_weight=1e-3)
    np.testing.assert_array_equal(order[1], [1, 0])


def test_bad_input_is_rejected(tmp_path):
    phi = np.eye(3)
    with pytest.raises(InputError):
        mac_matrix(phi, np.eye(4))
    with pytest.raises(InputError):
        mac_matrix(phi, np.zeros((3, 1)))
    with pytest.raises(InputError):
        mac_matrix(phi, weight=np.triu(np.ones((3, 3))))
    with pytest.raises(InputError):
        track_modes([np.ones(3)], [phi, phi])
    with pytest.raises(InputError):
        track_modes([np.ones(3), np.ones(2)], [phi, phi[:, :2]])
    with pytest.raises(InputError):
        plot_mac(np.eye(2), labels_a=["a"], labels_b=["x", "y"])
    path = tmp_path / "mac.png"
    ax = plot_mac(mac_matrix(phi, phi + 0.1), ["a", "b", "c"], ["x", "y", "z"], path=str(path))
    assert path.stat().st_size > 0 and len(ax.texts) == 9


def test_pair_modes_is_the_best_assignment():
    """Against all permutations (brute force): the pairing maximises the summed MAC."""
    import itertools

    rng = np.random.default_rng(7)
    for _ in range(20):
        a = rng.normal(size=(4, 4)) + 1j * rng.normal(size=(4, 4))
        b = a + 0.8 * (rng.normal(size=(4, 4)) + 1j * rng.normal(size=(4, 4)))
        mac, partner = pair_modes(a, b)
        ref = reference_mac(a, b)
        np.testing.assert_allclose(mac, ref, rtol=1e-12)
        best = max(itertools.permutations(range(4)),
                   key=lambda p: sum(ref[i, p[i]] for i in range(4)))
        assert sum(ref[i, partner[i]] for i in range(4)) == pytest.approx(
            sum(ref[i, best[i]] for i in range(4)), rel=1e-12)


def test_pair_modes_rectangular_and_zero_shapes():
    e = np.eye(3)
    mac, partner = pair_modes(e, e[:, [2, 0]])  # three modes, two partners
    np.testing.assert_array_equal(partner, [1, -1, 0])
    assert mac.shape == (3, 2)
    a = np.column_stack([e[:, 0], np.zeros(3), e[:, 1]])
    with pytest.raises(InputError, match="zero"):
        pair_modes(a, e)
    mac, partner = pair_modes(a, e, zero_shapes=True)
    np.testing.assert_array_equal(mac[1], 0.0)
    assert partner[0] == 0 and partner[2] == 1 and partner[1] == 2


def test_track_sweep_with_missing_steps_and_a_changing_mode_count():
    """Four slowly rotating shapes; the columns of each step shuffled and phase-rotated. Mode
    2 is missing at steps 10-14 (overdamped), step 5 has no result, mode 3 only exists from
    step 20 on. The tracks must follow the true identities throughout."""
    rng = np.random.default_rng(11)
    n, n_steps = 5, 30
    S = rng.normal(size=(n, n))
    S = 0.3 * (S - S.T)
    Q0 = np.linalg.qr(rng.normal(size=(n, n)))[0]
    shapes, truth = [], []
    for k in range(n_steps):
        Q = scipy.linalg.expm(k / n_steps * S) @ Q0
        present = [i for i in range(4) if not (i == 2 and 10 <= k <= 14) and
                   not (i == 3 and k < 20)]
        if k == 5:
            shapes.append(None)
            truth.append(None)
            continue
        perm = rng.permutation(len(present))
        cols = [present[j] for j in perm]
        shapes.append(Q[:, cols] * np.exp(1j * rng.uniform(0, 2 * np.pi, len(cols))))
        row = np.full(4, -1)
        for c, mode in enumerate(cols):
            row[mode] = c
        truth.append(row)
    track_of = {mode: int(truth[0][mode]) for mode in range(3)}  # track i: column i of step 0
    track_of[3] = 3  # the late mode opens a new track
    orders = track_sweep(shapes)
    assert orders[5] is None
    for k, row in enumerate(orders):
        if row is None:
            continue
        for mode in range(4):
            assert row[track_of[mode]] == truth[k][mode], (k, mode)
    tm = tracking_mac(shapes, orders)
    assert tm.shape == (n_steps - 1, 4)
    assert np.all(np.isnan(tm[[4, 5]]))  # step 5 has no result
    assert np.all(np.isnan(tm[9:15, track_of[2]]))  # mode 2 missing at 10-14
    assert np.all(np.isnan(tm[:20, 3])) and np.all(tm[20:, 3] > 0.99)
    assert np.nanmin(tm) > 0.99
