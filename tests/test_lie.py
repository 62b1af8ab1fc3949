"""Property tests for prox_env.physics.lie against independent truth.

Truth comes from scipy.linalg.expm / logm, numpy.cross, finite differences,
conservation laws and (where installed) 100-digit mpmath; never from the module
under test alone.  Samples: random, near identity (theta ~ 1e-8), within 1e-6 and
1e-12 of pi, and exactly pi.  Ordering: xi = [Omega; nu], eta = [Theta; beta].
"""
import numba
import numpy as np
import pytest
from scipy.linalg import expm, logm

from prox_env.physics import lie

PI = np.pi
AXES = [np.array(a, dtype=float) / np.linalg.norm(a) for a in
        ([1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [-1, 1, 1], [1, -2, 3],
         [0, -1, 1], [-3, 0.5, -0.2])]


def _unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _thetas(rng):
    """Rotation vectors: random (|Theta| < 3.1), near identity, near pi."""
    out = [_unit(rng) * t for t in rng.uniform(0.0, 3.1, 30)]
    out += [_unit(rng) * t for t in 10.0 ** rng.uniform(-9, -7, 10)]
    out += [_unit(rng) * (PI - d) for d in 10.0 ** rng.uniform(-12, -6, 10)]
    out += [a * (PI - 1e-6) for a in AXES] + [a * (PI - 1e-12) for a in AXES]
    return out


def _etas(rng, thetas):
    return [np.r_[th, rng.normal(scale=3.0, size=3)] for th in thetas]


def _vee6_logm(g):
    L = logm(g)
    assert np.abs(np.imag(L)).max() < 1e-12
    return lie.vee6(np.ascontiguousarray(np.real(L)))


def _jr_inverse(eta):
    """G = J_r^-1 with J_r = int_0^1 expm(-s ad_eta) ds (block-expm, scipy)."""
    M = np.zeros((12, 12))
    M[:6, :6] = -lie.ad(eta)
    M[:6, 6:] = np.eye(6)
    return np.linalg.inv(expm(M)[:6, 6:])


# ------------------------------------------------------------------ 1. G
def test_G_matches_finite_difference_of_log():
    """G(eta) xi = d/dt log(exp(eta^) exp(t xi^))^v at t = 0 (the ground truth of docs/model.md §2)."""
    rng = np.random.default_rng(1)
    ths = [_unit(rng) * t for t in rng.uniform(0.0, 3.1, 40)]
    ths += [_unit(rng) * t for t in 10.0 ** rng.uniform(-9, -7, 10)]
    ths += [a * 3.1 for a in AXES]
    h = 1e-5
    for eta in _etas(rng, ths):
        xi = rng.normal(size=6)
        g = expm(lie.hat6(eta))
        fd = (_vee6_logm(g @ expm(h * lie.hat6(xi)))
              - _vee6_logm(g @ expm(-h * lie.hat6(xi)))) / (2 * h)
        np.testing.assert_allclose(lie.G(eta) @ xi, fd, rtol=0,
                                   atol=1e-6 * np.abs(fd).max())


def test_G_is_inverse_right_jacobian():
    """Closed-form check on all samples incl. exactly pi (block expm, no FD)."""
    rng = np.random.default_rng(2)
    ths = _thetas(rng) + [a * PI for a in AXES]
    for eta in _etas(rng, ths):
        Gt = _jr_inverse(eta)
        np.testing.assert_allclose(lie.G(eta), Gt, rtol=0, atol=1e-10 * np.abs(Gt).max())


def test_G_series_equals_block_form():
    rng = np.random.default_rng(3)
    ths = _thetas(rng) + [_unit(rng) * t for t in rng.uniform(3.0, PI, 30)]
    ths += [a * PI for a in AXES] + [_unit(rng) * t for t in (0.0, 1.0, 1.5, 2.0)]
    for eta in _etas(rng, ths):
        Gs = lie.G(eta)
        np.testing.assert_allclose(lie.G_block(eta), Gs, rtol=0, atol=1e-10 * np.abs(Gs).max())
        np.testing.assert_array_equal(lie.G_block(eta)[:3, 3:], 0.0)


def test_G_coefficients_against_mpmath():
    """alpha, beta (the cot/csc^2 forms of docs/model.md §2) to 1e-12 relative, both sides of the thresholds."""
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 100
    grid = np.r_[10.0 ** np.linspace(-9, 0.5, 200), np.linspace(0.5, PI, 200),
                 lie.SERIES_THETA_CD * (1 + np.array([-1e-15, 0, 1e-15])), 1.0]
    for t in grid:
        x = mp.mpf(float(t))
        cot, csc2 = mp.cot(x / 2), 1 / mp.sin(x / 2) ** 2
        a_true = (2 - 3 * x / 4 * cot - x ** 2 / 8 * csc2) / x ** 2
        b_true = (1 - x / 4 * cot - x ** 2 / 8 * csc2) / x ** 4
        a, b = lie._g_coeffs(float(t))
        assert abs(a - float(a_true)) <= 1e-12 * abs(float(a_true)), t
        assert abs(b - float(b_true)) <= 1e-12 * abs(float(b_true)), t
    assert lie._g_coeffs(0.0) == pytest.approx((1 / 12, -1 / 720), rel=1e-15)


def test_series_branch_coefficients_against_mpmath():
    """a1..a3 and c, d (the documented thresholds) to 1e-15 / 1e-13 relative."""
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 100
    grid = np.r_[10.0 ** np.linspace(-9, 0.5, 200), np.linspace(0.5, PI, 200),
                 lie.SERIES_THETA_A3 * (1 + np.array([-1e-15, 0, 1e-15])),
                 lie.SERIES_THETA_CD * (1 + np.array([-1e-15, 0, 1e-15])), lie.TINY_THETA]
    for t in grid:
        x = mp.mpf(float(t))
        c = (1 - x / 2 * mp.cot(x / 2)) / x ** 2
        truth = [mp.sin(x) / x, (1 - mp.cos(x)) / x ** 2, (x - mp.sin(x)) / x ** 3,
                 c, (c - mp.mpf(1) / 12) / x ** 2]
        got = list(lie._rodrigues_coeffs(float(t))) + list(lie._jacobian_inv_coeffs(float(t)))
        for k, (g, tr) in enumerate(zip(got, truth)):
            tol = 1e-13 if k == 4 else 1e-15
            assert abs(g - float(tr)) <= tol * abs(float(tr)), (t, k, g, float(tr))


# ------------------------------------------------------------------ 2. exp / log
def test_exp_matches_scipy_expm():
    rng = np.random.default_rng(4)
    ths = _thetas(rng) + [a * PI for a in AXES] + [np.zeros(3)]
    for eta in _etas(rng, ths):
        np.testing.assert_allclose(lie.exp_so3(eta[:3]), expm(lie.hat3(eta[:3])), atol=1e-14)
        Ge = expm(lie.hat6(eta))
        np.testing.assert_allclose(lie.exp_se3(eta), Ge, atol=1e-14 * np.abs(Ge).max())
        R = lie.exp_so3(eta[:3])
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-15)


def test_left_jacobian_is_integral_of_exp():
    """S(Theta) = int_0^1 exp(s [Theta]x) ds (block expm)."""
    rng = np.random.default_rng(5)
    for th in _thetas(rng) + [a * PI for a in AXES]:
        M = np.zeros((6, 6))
        M[:3, :3] = lie.hat3(th)
        M[:3, 3:] = np.eye(3)
        np.testing.assert_allclose(lie.left_jacobian_so3(th), expm(M)[:3, 3:], atol=1e-14)


def test_log_so3_round_trip():
    rng = np.random.default_rng(6)
    for th in _thetas(rng):
        t = np.linalg.norm(th)
        err = np.abs(lie.log_so3(lie.exp_so3(th)) - th).max()
        assert err <= (1e-14 * t if t < 1e-6 else 1e-13), (t, err)
    for _ in range(50):  # rotations not built by our exp
        R = expm(lie.hat3(rng.normal(scale=2.0, size=3)))
        np.testing.assert_allclose(lie.exp_so3(lie.log_so3(R)), R, atol=1e-14)
    assert np.linalg.norm(lie.log_so3(np.eye(3))) == 0.0


def test_log_se3_round_trip_and_scipy():
    rng = np.random.default_rng(7)
    for eta in _etas(rng, _thetas(rng)):
        t = np.linalg.norm(eta[:3])
        g = lie.exp_se3(eta)
        back = lie.log_se3(g)
        np.testing.assert_allclose(back[:3], eta[:3], rtol=1e-12 if t < 1e-6 else 0, atol=1e-13)
        np.testing.assert_allclose(back[3:], eta[3:], atol=1e-13)
        np.testing.assert_allclose(lie.exp_se3(back), g, atol=1e-13)
        if t < 3.0:
            np.testing.assert_allclose(back, _vee6_logm(g), atol=1e-11)


def test_log_at_exactly_pi_is_a_valid_logarithm():
    """Half-turn convention: |Theta| = pi, largest-magnitude component positive."""
    rng = np.random.default_rng(8)
    for a in AXES + [_unit(rng) for _ in range(20)]:
        for sign in (1.0, -1.0):
            R = lie.exp_so3(sign * PI * a)
            th = lie.log_so3(R)
            assert np.linalg.norm(th) == pytest.approx(PI, abs=1e-14)
            assert th[np.argmax(np.abs(th))] > 0
            np.testing.assert_allclose(np.abs(th), PI * np.abs(a), atol=1e-14)
            np.testing.assert_allclose(lie.exp_so3(th), R, atol=1e-14)
            g = lie.se3(R, rng.normal(size=3))
            np.testing.assert_allclose(lie.exp_se3(lie.log_se3(g)), g, atol=1e-13)


# ------------------------------------------------------------------ 3. Ad / ad / coad
def _random_g(rng):
    return lie.se3(expm(lie.hat3(rng.normal(size=3))), rng.normal(scale=10.0, size=3))


def test_Ad_homomorphism_and_conjugation():
    rng = np.random.default_rng(9)
    for _ in range(30):
        g, h, xi = _random_g(rng), _random_g(rng), rng.normal(size=6)
        np.testing.assert_allclose(lie.Ad(g @ h), lie.Ad(g) @ lie.Ad(h), atol=1e-12)
        conj = lie.vee6(g @ lie.hat6(xi) @ np.linalg.inv(g))
        np.testing.assert_allclose(lie.Ad(g) @ xi, conj, atol=1e-12)
        np.testing.assert_allclose(lie.inverse_se3(g), np.linalg.inv(g), atol=1e-13)
        np.testing.assert_allclose(lie.Ad(lie.inverse_se3(g)), np.linalg.inv(lie.Ad(g)),
                                   atol=1e-11)


def test_ad_is_bracket_and_derivative_of_Ad():
    rng = np.random.default_rng(10)
    for _ in range(30):
        xi, zeta = rng.normal(size=6), rng.normal(size=6)
        X, Z = lie.hat6(xi), lie.hat6(zeta)
        np.testing.assert_allclose(lie.ad(xi) @ zeta, lie.vee6(X @ Z - Z @ X), atol=1e-13)
        e = 1e-6
        fd = (lie.Ad(expm(e * X)) - lie.Ad(expm(-e * X))) / (2 * e)
        np.testing.assert_allclose(fd, lie.ad(xi), atol=1e-8)


def test_coad_is_transpose_and_gives_rigid_body_equations():
    """I xi_dot = ad*_xi I xi conserves spatial momentum: [J W_dot; m nu_dot] =
    [(J Omega) x Omega; m nu x Omega] (Euler; body-frame translation)."""
    rng = np.random.default_rng(11)
    for _ in range(30):
        xi = rng.normal(size=6)
        Om, nu = xi[:3], xi[3:]
        np.testing.assert_array_equal(lie.coad(xi), lie.ad(xi).T)
        expected = np.block([[-lie.hat3(Om), -lie.hat3(nu)], [np.zeros((3, 3)), -lie.hat3(Om)]])
        np.testing.assert_array_equal(lie.coad(xi), expected)
        L = rng.normal(size=(3, 3))
        J, m = L @ L.T + 3 * np.eye(3), rng.uniform(10, 100)
        f = lie.coad(xi) @ np.r_[J @ Om, m * nu]
        np.testing.assert_allclose(f[:3], np.cross(J @ Om, Om), atol=1e-12)
        np.testing.assert_allclose(f[3:], m * np.cross(nu, Om), atol=1e-12)
        # independent physics: d/dt (R J Omega) = 0 and d/dt (R m nu) = 0 in ECI
        np.testing.assert_allclose(np.cross(Om, J @ Om) + f[:3], 0.0, atol=1e-12)
        np.testing.assert_allclose(np.cross(Om, m * nu) + f[3:], 0.0, atol=1e-11)


# ------------------------------------------------------------------ 4. hat / vee
def test_hat_vee():
    rng = np.random.default_rng(12)
    for _ in range(20):
        a, c, xi = rng.normal(size=3), rng.normal(size=3), rng.normal(size=6)
        np.testing.assert_allclose(lie.hat3(a) @ c, np.cross(a, c), atol=1e-15)
        np.testing.assert_array_equal(lie.vee3(lie.hat3(a)), a)
        np.testing.assert_array_equal(lie.hat3(a), -lie.hat3(a).T)
        np.testing.assert_array_equal(lie.vee6(lie.hat6(xi)), xi)
        p = rng.normal(size=3)
        np.testing.assert_allclose(lie.hat6(xi) @ np.r_[p, 1.0],
                                   np.r_[np.cross(xi[:3], p) + xi[3:], 0.0], atol=1e-15)
    np.testing.assert_array_equal(lie.hat6(np.arange(6.0))[3], 0.0)
    R, b = lie.exp_so3(np.array([0.1, 0.2, 0.3])), np.array([1.0, 2.0, 3.0])
    np.testing.assert_array_equal(lie.se3(R, b), np.block([[R, b[:, None]], [0, 0, 0, 1]]))


# ------------------------------------------------------------------ 5. sig / sat
def test_sig_hand_values():
    x = np.array([-4.0, -0.25, 0.0, 0.25, 9.0])
    np.testing.assert_allclose(lie.sig(x, 0.5), [-2.0, -0.5, 0.0, 0.5, 3.0], rtol=1e-15)
    np.testing.assert_array_equal(lie.sig(x, 1.0), x)
    np.testing.assert_array_equal(lie.sig(x, 0.0), [-1.0, -1.0, 0.0, 1.0, 1.0])
    np.testing.assert_allclose(lie.sig(np.array([-8.0, 8.0]), 1 / 3), [-2.0, 2.0], rtol=1e-15)
    assert lie.sig(np.array([0.0]), 19 / 20)[0] == 0.0


def test_sat_hand_values():
    eps = 0.98
    x = np.array([-2.0, -0.98, -0.49, 0.0, 0.49, 0.98, 0.98 + 1e-12, 2.0])
    np.testing.assert_allclose(lie.sat(x, eps), [-1, -1, -0.5, 0, 0.5, 1, 1, 1], rtol=1e-15)
    assert lie.sat(np.array([eps]), eps)[0] == 1.0  # boundary |x| = eps: x/eps = 1
    np.testing.assert_array_equal(lie.sat(np.array([0.5, -0.5]), 0.25), [1.0, -1.0])


# ------------------------------------------------------------------ 6. regressions
def test_regression_no_nan_at_half_turn():
    """log at theta = pi (trace = -1, or below -1 by round-off) must not give NaN."""
    rng = np.random.default_rng(13)
    below = 0
    for a in AXES + [_unit(rng) for _ in range(200)]:
        R_built = 2.0 * np.outer(a, a) - np.eye(3)  # exact half-turn, trace ~ -1
        below += np.trace(R_built) < -1.0
        for R in (R_built, lie.exp_so3(PI * a), lie.exp_so3((PI - 1e-12) * a)):
            th = lie.log_so3(R)
            assert np.all(np.isfinite(th))
            np.testing.assert_allclose(lie.exp_so3(th), R, atol=1e-13)
            g = lie.se3(R, rng.normal(size=3))
            eta = lie.log_se3(g)
            assert np.all(np.isfinite(eta))
            np.testing.assert_allclose(lie.exp_se3(eta), g, atol=1e-12)
            for M in (lie.G(eta), lie.G_block(eta)):
                assert np.all(np.isfinite(M))
    assert below > 0  # the trace < -1 case was actually exercised


def test_callable_from_numba_kernels():
    @numba.njit
    def kernel(eta, xi):
        g = lie.exp_se3(eta)
        return lie.G(lie.log_se3(g)) @ xi, lie.Ad(lie.inverse_se3(g)) @ xi

    eta, xi = np.array([0.1, -0.2, 0.3, 1.0, 2.0, 3.0]), np.ones(6)
    a, b = kernel(eta, xi)
    np.testing.assert_allclose(a, lie.G(eta) @ xi, atol=1e-13)
    np.testing.assert_allclose(b, np.linalg.inv(lie.Ad(lie.exp_se3(eta))) @ xi, atol=1e-12)
