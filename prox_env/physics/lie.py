"""SE(3) / SO(3) toolkit (the paper's Appendix; docs/model.md §2).

Ordering of every 6-vector in this package (the paper's, rotation FIRST):

* twist / body velocity  xi  = [Omega; nu]    (angular, then translational)
* exponential coordinates eta = [Theta; beta] (rotation, then translation)
* wrench                  u   = [tau; phi]    (torque, then force)

A configuration is g = [[R, b], [0, 1]] (4x4).  [a]x is the skew matrix with
[a]x c = a x c, and xi^ = [[ [Omega]x, nu ], [0, 0]].

Every function is ``numba.njit(cache=True)``: callable from Python and from other
compiled kernels.  Inputs and outputs are float64 numpy arrays.  Matrix products
are explicit loops (numba's ``@`` would need SciPy's BLAS at run time).

Small-angle care: all theta-dependent coefficients reduce to five functions,
a1 = sin(t)/t, a2 = (1-cos t)/t^2, a3 = (t-sin t)/t^3,
c = (1 - (t/2)cot(t/2))/t^2 and d = (c - 1/12)/t^2.  a1, a2 have no cancellation;
a3, c, d use Taylor series below the thresholds below, chosen by comparing with
100-digit mpmath on a grid t in [1e-9, pi]: max relative error of a3 <= 4e-16,
of c <= 7e-16, of d <= 2e-14 (worst: closed form just above its threshold), and
of G's alpha <= 3e-15 and beta <= 3e-14.
"""
import math as _math

import numba
import numpy as np

SERIES_THETA_A3 = 1.0  # a3 = (t - sin t)/t^3: 9-term series below, closed form above
SERIES_THETA_CD = 1.5  # c, d: 14-term Bernoulli series below (converges for t < 2*pi)
TINY_THETA = 1e-6  # a1, a2: two-term series only to avoid 0/0 (error < 1e-25)
HALF_TURN_TOL = 1e-14  # |cos(theta/2)| below this: a half-turn, log not unique

# c(t) = sum_n C[n] t^(2n),  C[n] = (-1)^n B_(2n+2) / (2n+2)!  (all positive)
_C_SERIES = np.array([
    8.333333333333333e-02, 1.388888888888889e-03, 3.306878306878307e-05,
    8.267195767195768e-07, 2.08767569878681e-08, 5.284190138687493e-10,
    1.3382536530684679e-11, 3.3896802963225827e-13, 8.586062056277845e-15,
    2.174868698558062e-16, 5.5090028283602295e-18, 1.3954464685812522e-19,
    3.534707039629467e-21, 8.953517427037546e-23])
# a3(t) = sum_k (-1)^k t^(2k) / (2k+3)!
_A3_SERIES = np.array([(-1.0) ** k / _math.factorial(2 * k + 3) for k in range(9)])


# ----------------------------------------------------------------- helpers
@numba.njit(cache=True)
def _horner(coefs, x):
    """sum_k coefs[k] x^k."""
    r = 0.0
    for k in range(coefs.shape[0] - 1, -1, -1):
        r = r * x + coefs[k]
    return r


@numba.njit(cache=True)
def mat_mul(A, B):
    """Matrix product A B (explicit loops: no BLAS needed inside compiled code)."""
    n, m, p = A.shape[0], A.shape[1], B.shape[1]
    C = np.zeros((n, p))
    for i in range(n):
        for k in range(m):
            a = A[i, k]
            for j in range(p):
                C[i, j] += a * B[k, j]
    return C


@numba.njit(cache=True)
def mat_vec(A, x):
    """Matrix-vector product A x (explicit loops)."""
    y = np.zeros(A.shape[0])
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            y[i] += A[i, j] * x[j]
    return y


@numba.njit(cache=True)
def norm(v):
    """Euclidean norm of a vector (explicit loop)."""
    acc = 0.0
    for i in range(v.shape[0]):
        acc += v[i] * v[i]
    return np.sqrt(acc)


@numba.njit(cache=True)
def _norm3(v):
    return np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


@numba.njit(cache=True)
def _rodrigues_coeffs(t):
    """(a1, a2, a3) = (sin t/t, (1-cos t)/t^2, (t-sin t)/t^3)  (Eq. 72, S of Eq. 70)."""
    if t < TINY_THETA:
        a1 = 1.0 - t * t / 6.0
        a2 = 0.5 - t * t / 24.0
    else:
        a1 = np.sin(t) / t
        s = np.sin(0.5 * t) / (0.5 * t)
        a2 = 0.5 * s * s  # 1 - cos t = 2 sin^2(t/2): no cancellation
    if t < SERIES_THETA_A3:
        a3 = _horner(_A3_SERIES, t * t)
    else:
        a3 = (t - np.sin(t)) / (t * t * t)
    return a1, a2, a3


@numba.njit(cache=True)
def _jacobian_inv_coeffs(t):
    """(c, d): c = (1 - (t/2)cot(t/2))/t^2 (-> 1/12), d = (c - 1/12)/t^2 (-> 1/720).

    c = 1/t^2 - (1+cos t)/(2 t sin t), the [Theta]x^2 coefficient of A (Eq. 71),
    of S^-1 and the k(theta) of T.  Finite up to t < 2*pi.
    """
    if t < SERIES_THETA_CD:
        x = t * t
        d = _horner(_C_SERIES[1:], x)
        c = _C_SERIES[0] + x * d
    else:
        h = 0.5 * t
        c = (1.0 - h * np.cos(h) / np.sin(h)) / (t * t)
        d = (c - 1.0 / 12.0) / (t * t)
    return c, d


@numba.njit(cache=True)
def _g_coeffs(t):
    """(alpha, beta) of Eq. 70 from c, d (see G)."""
    c, d = _jacobian_inv_coeffs(t)
    return 2.5 * c - 0.125 - 0.5 * t * t * c * c, 0.5 * (3.0 * d - c * c)


@numba.njit(cache=True)
def _so3_poly(W, p1, p2):
    """I + p1 W + p2 W^2 for a 3x3 W."""
    M = p1 * W + p2 * mat_mul(W, W)
    for i in range(3):
        M[i, i] += 1.0
    return M


# ----------------------------------------------------------------- hat / vee
@numba.njit(cache=True)
def hat3(w):
    """[w]x, the skew matrix with [w]x c = w x c."""
    W = np.zeros((3, 3))
    W[0, 1], W[0, 2] = -w[2], w[1]
    W[1, 0], W[1, 2] = w[2], -w[0]
    W[2, 0], W[2, 1] = -w[1], w[0]
    return W


@numba.njit(cache=True)
def vee3(W):
    """Inverse of hat3 (reads the lower-triangular entries)."""
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


@numba.njit(cache=True)
def hat6(xi):
    """xi^ = [[ [Omega]x, nu ], [0, 0]] for xi = [Omega; nu]."""
    X = np.zeros((4, 4))
    X[:3, :3] = hat3(xi[:3])
    X[:3, 3] = xi[3:6]
    return X


@numba.njit(cache=True)
def vee6(X):
    """Inverse of hat6: [Omega; nu]."""
    out = np.empty(6)
    out[:3] = vee3(X[:3, :3])
    out[3:] = X[:3, 3]
    return out


# ----------------------------------------------------------------- SO(3)
@numba.njit(cache=True)
def exp_so3(theta):
    """Rodrigues: R = I + (sin t/t)[Theta]x + ((1-cos t)/t^2)[Theta]x^2  (Eq. 72)."""
    a1, a2, _ = _rodrigues_coeffs(_norm3(theta))
    return _so3_poly(hat3(theta), a1, a2)


@numba.njit(cache=True)
def left_jacobian_so3(theta):
    """S(Theta) = I + ((1-cos t)/t^2)[Theta]x + ((t-sin t)/t^3)[Theta]x^2  (Eq. 70)."""
    _, a2, a3 = _rodrigues_coeffs(_norm3(theta))
    return _so3_poly(hat3(theta), a2, a3)


@numba.njit(cache=True)
def log_so3(R):
    """Theta = log(R)^v with |Theta| <= pi, via the unit quaternion (Shepperd).

    Shepperd's branch (largest of trace and diagonal) keeps every square root
    argument >= 1, so there is no clamping and no NaN at theta = pi; then
    theta = 2 atan2(|v|, w), which is accurate at both ends (1e-8 and pi).
    Half-turn convention: if |cos(theta/2)| <= HALF_TURN_TOL (theta within
    ~2e-14 of pi, where +Theta and -Theta are both logarithms), the returned
    Theta has |Theta| = pi and its largest-magnitude component positive.
    """
    out = np.empty(3)
    log_so3_into(R, out, np.empty(4))  # one implementation (below): q = [w, x, y, z]
    return out


# ----------------------------------------------------------------- without allocation
# The same arithmetic as mat_mul, mat_vec, hat3 and _so3_poly, operation for operation (so
# the results are bit-identical, tests/test_lie.py), writing into arrays the caller
# provides: the kernel's relative state allocates nothing. log_so3 is log_so3_into itself.
@numba.njit(cache=True)
def mat_mul_into(A, B, C):
    """C = A B (3x3 views; C must not overlap A or B), as :func:`mat_mul`."""
    for i in range(3):
        for j in range(3):
            C[i, j] = 0.0
    for i in range(3):
        for k in range(3):
            a = A[i, k]
            for j in range(3):
                C[i, j] += a * B[k, j]


@numba.njit(cache=True)
def mat_vec_into(A, x, y):
    """y = A x (3x3, 3; y must not overlap x), as :func:`mat_vec`."""
    for i in range(3):
        y[i] = 0.0
    for i in range(3):
        for j in range(3):
            y[i] += A[i, j] * x[j]


@numba.njit(cache=True)
def hat3_into(w, W):
    """W = [w]x, as :func:`hat3`."""
    for i in range(3):
        for j in range(3):
            W[i, j] = 0.0
    W[0, 1], W[0, 2] = -w[2], w[1]
    W[1, 0], W[1, 2] = w[2], -w[0]
    W[2, 0], W[2, 1] = -w[1], w[0]


@numba.njit(cache=True)
def so3_poly_into(w, p1, p2, M, W, WW):
    """M = I + p1 [w]x + p2 [w]x^2 (W, WW: 3x3 scratch), as ``_so3_poly(hat3(w), p1, p2)``."""
    hat3_into(w, W)
    mat_mul_into(W, W, WW)
    for i in range(3):
        for j in range(3):
            M[i, j] = p1 * W[i, j] + p2 * WW[i, j]
    for i in range(3):
        M[i, i] += 1.0


@numba.njit(cache=True)
def log_so3_into(R, out, q):
    """out = log(R)^v (3,): :func:`log_so3` (the one implementation; see its docstring for
    Shepperd's branch and the half-turn convention), q: 4 floats of scratch."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    i = 0
    for k in range(1, 3):
        if R[k, k] > R[i, i]:
            i = k
    if tr >= R[i, i]:
        s = 2.0 * np.sqrt(1.0 + tr)
        q[0] = 0.25 * s
        q[1] = (R[2, 1] - R[1, 2]) / s
        q[2] = (R[0, 2] - R[2, 0]) / s
        q[3] = (R[1, 0] - R[0, 1]) / s
    else:
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    sv = np.sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if sv == 0.0:
        for n in range(3):
            out[n] = 0.0
        return
    w = q[0]
    flip = False
    if abs(w) <= HALF_TURN_TOL:  # half-turn: fix the sign by the axis
        m = 0
        for k in range(1, 3):
            if abs(q[1 + k]) > abs(q[1 + m]):
                m = k
        flip = q[1 + m] < 0.0
        w = 0.0
    elif w < 0.0:  # q and -q are the same rotation: take |theta| < pi
        flip = True
        w = -w
    f = 2.0 * np.arctan2(sv, w) / sv
    for n in range(3):
        out[n] = f * (-q[1 + n] if flip else q[1 + n])


# ----------------------------------------------------------------- SE(3)
@numba.njit(cache=True)
def se3(R, b):
    """g = [[R, b], [0, 1]]."""
    g = np.zeros((4, 4))
    g[:3, :3] = R
    g[:3, 3] = b
    g[3, 3] = 1.0
    return g


@numba.njit(cache=True)
def exp_se3(eta):
    """exp(eta^) = [[R(Theta), S(Theta) beta], [0, 1]]  (Eq. 70, 72)."""
    th = eta[:3].copy()
    a1, a2, a3 = _rodrigues_coeffs(_norm3(th))
    W = hat3(th)
    return se3(_so3_poly(W, a1, a2), mat_vec(_so3_poly(W, a2, a3), eta[3:6]))


@numba.njit(cache=True)
def log_se3(g):
    """eta = log(g)^v = [Theta; S(Theta)^-1 b], |Theta| <= pi (see log_so3).

    S^-1 = I - 1/2 [Theta]x + c(t) [Theta]x^2 = A(-Theta) = A(Theta)^T, finite at pi.
    """
    th = log_so3(g[:3, :3])
    c, _ = _jacobian_inv_coeffs(_norm3(th))
    out = np.empty(6)
    out[:3] = th
    out[3:] = mat_vec(_so3_poly(hat3(th), -0.5, c), g[:3, 3])
    return out


@numba.njit(cache=True)
def inverse_se3(g):
    """g^-1 = [[R^T, -R^T b], [0, 1]]."""
    Rt = g[:3, :3].T.copy()
    return se3(Rt, -mat_vec(Rt, g[:3, 3]))


@numba.njit(cache=True)
def Ad(g):
    """Ad_g = [[R, 0], [[b]x R, R]], so that (g xi^ g^-1)^v = Ad_g xi  (Eq. 12)."""
    R = g[:3, :3].copy()
    M = np.zeros((6, 6))
    M[:3, :3], M[3:, 3:], M[3:, :3] = R, R, mat_mul(hat3(g[:3, 3]), R)
    return M


@numba.njit(cache=True)
def ad(xi):
    """ad_xi = [[ [Omega]x, 0 ], [ [nu]x, [Omega]x ]]; ad_xi zeta = [xi^, zeta^]^v (Eq. 13, 76)."""
    M = np.zeros((6, 6))
    Wo = hat3(xi[:3])
    M[:3, :3], M[3:, 3:], M[3:, :3] = Wo, Wo, hat3(xi[3:6])
    return M


@numba.njit(cache=True)
def coad(xi):
    """ad*_xi = ad_xi^T = [[ -[Omega]x, -[nu]x ], [0, -[Omega]x]]  (Eq. 14, 78)."""
    return ad(xi).T.copy()


@numba.njit(cache=True)
def G(eta):
    """G(eta) = I + 1/2 ad + alpha ad^2 + beta ad^4, ad = ad_eta  (Eq. 70, 25).

    eta_dot = G(eta) xi for h_dot = h xi^, h = exp(eta^).  With c, d as above:
    alpha = 5c/2 - 1/8 - t^2 c^2/2 (-> 1/12), beta = (3d - c^2)/2 (-> -1/720);
    algebraically equal to the cot/csc^2 forms of docs/model.md §2, but free of cancellation.
    """
    alpha, beta = _g_coeffs(_norm3(eta[:3]))
    X = ad(eta)
    X2 = mat_mul(X, X)
    M = 0.5 * X + alpha * X2 + beta * mat_mul(X2, X2)
    for i in range(6):
        M[i, i] += 1.0
    return M


@numba.njit(cache=True)
def ad_apply(xi, zeta):
    """ad_xi zeta = [Omega x z_w; nu x z_w + Omega x z_v] without forming the matrix."""
    out = np.empty(6)
    wx, wy, wz, vx, vy, vz = xi[0], xi[1], xi[2], xi[3], xi[4], xi[5]
    ax, ay, az, bx, by, bz = zeta[0], zeta[1], zeta[2], zeta[3], zeta[4], zeta[5]
    out[0] = wy * az - wz * ay
    out[1] = wz * ax - wx * az
    out[2] = wx * ay - wy * ax
    out[3] = vy * az - vz * ay + wy * bz - wz * by
    out[4] = vz * ax - vx * az + wz * bx - wx * bz
    out[5] = vx * ay - vy * ax + wx * by - wy * bx
    return out


@numba.njit(cache=True)
def G_apply(eta, v):
    """G(eta) v = v + 1/2 ad v + alpha ad^2 v + beta ad^4 v (ad = ad_eta, Eq. 70) by
    repeated :func:`ad_apply`: the product of :func:`G` with a vector, in ~100 flops
    instead of two 6x6 matrix products."""
    alpha, beta = _g_coeffs(_norm3(eta[:3]))
    w1 = ad_apply(eta, v)
    w2 = ad_apply(eta, w1)
    w4 = ad_apply(eta, ad_apply(eta, w2))
    return v + 0.5 * w1 + alpha * w2 + beta * w4


@numba.njit(cache=True)
def G_block(eta):
    """Block form of G (Eq. 71): [[A, 0], [T, A]], A = I + 1/2[Theta]x + c[Theta]x^2,

    T = 1/2 [S beta]x A + c (Theta beta^T + (Theta.beta) A) - c2 (S beta) Theta^T
        + c3 (Theta.beta) Theta Theta^T,
    with the printed coefficients rewritten (sin^2 t = (1-cos t)(1+cos t)):
    c2 = (1+cos t)(t-sin t)/(2t sin^2 t) = a3/(2 a2)             (1/6 at 0, 1/4 at pi),
    c3 = (1+cos t)(t+sin t)/(2t^3 sin^2 t) - 2/t^4 = c^2 - 3d   (1/360 at 0).
    """
    th = eta[:3].copy()
    bt = eta[3:6].copy()
    t = _norm3(th)
    _, a2, a3 = _rodrigues_coeffs(t)
    c, d = _jacobian_inv_coeffs(t)
    c2 = a3 / (2.0 * a2)
    c3 = c * c - 3.0 * d
    W = hat3(th)
    A = _so3_poly(W, 0.5, c)
    Sb = mat_vec(_so3_poly(W, a2, a3), bt)
    tb = th[0] * bt[0] + th[1] * bt[1] + th[2] * bt[2]
    T = 0.5 * mat_mul(hat3(Sb), A) + (c * tb) * A
    for i in range(3):
        for j in range(3):
            T[i, j] += c * th[i] * bt[j] - c2 * Sb[i] * th[j] + c3 * tb * th[i] * th[j]
    M = np.zeros((6, 6))
    M[:3, :3], M[3:, 3:], M[3:, :3] = A, A, T
    return M


# ----------------------------------------------------------------- sig / sat
@numba.njit(cache=True)
def sig(x, r):
    """sig(x)^r = |x|^r sgn(x), element-wise over a vector, sgn(0) = 0  (Eq. 35;
    :func:`sig_scalar` of each entry)."""
    out = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        out[i] = sig_scalar(x[i], r)
    return out


@numba.njit(cache=True)
def sig_scalar(x, r):
    """sig(x)^r = |x|^r sgn(x) of one number, sgn(0) = 0  (Eq. 35)."""
    return np.abs(x) ** r * np.sign(x)


@numba.njit(cache=True)
def sat(x, eps):
    """sat(x, eps) = x/eps if |x| <= eps else sgn(x), element-wise  (Eq. 42)."""
    return np.where(np.abs(x) <= eps, x / eps, np.sign(x))
