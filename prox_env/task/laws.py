"""The compiled sliding-mode control laws (docs/model.md §5): TSMC (Eq. 37) and AVFTC
(Eq. 53-55, 64), as pure functions of arrays.

Two callers use them: the readable controllers of :mod:`prox_env.baselines` (a Python
object per controller: gains, schedule, adaptive estimates, diagnostics), and the
compiled step of :mod:`prox_env.task.kernel`, which runs a law for every row of the vector
env in the same call as the dynamics (the fast path of campaigns, and the base law of
the residual env). For the kernel a law is a code (``LAW_*``), a flat parameter vector
(``AV_*`` / ``TS_*`` offsets, packed by the baselines from their gains) and a state
vector (AVFTC's adaptive estimates); :func:`law_command` evaluates it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..physics import lie
from ..physics.dynamics import follower_acceleration, gravity_inputs
from ..physics.layout import FOLLOWER, LEADER, S_B, S_R, Layout
from ..physics.relative import body_twist, relative_pose, tracking_error, relative_twist

BOUNDARY_CORLESS_LEITMANN = 0  # switch on gamma ||s|| vs eps, inner branch gamma^2 s / eps
BOUNDARY_LITERAL = 1  # switch on ||s|| vs eps as printed, inner branch gamma s / eps
REGRESSOR_XI = 0  # Eq. 55a-b as printed: ||xi_tilde_j||
REGRESSOR_PSI = 1  # the proof's (Eq. 58) ||psi_j||
SWITCHING_SAT = 0  # TSMC's K_H sat(s, eps), the boundary layer of Remark 2 (Eq. 42)
SWITCHING_SGN = 1  # TSMC's K_H sgn(s) as printed in Eq. 37
#: Range of a law's length unit (m; 1 = SI, 1000 = km): beta and nu are divided by it
#: inside the law (docs/reproduction.md §5); the gains' ``length_unit_m`` is validated to it.
LENGTH_UNIT_RANGE = ((">=", 1e-3), ("<=", 1e6))

# --- the laws the kernel knows ---------------------------------------------------------
LAW_NONE = 0
LAW_AVFTC = 1
LAW_TSMC = 2
#: name -> code of the laws the kernel can run ("none": the zero command). The
#: controller registry (prox_env.baselines) maps its controllers onto these.
LAW_CODES = {"none": LAW_NONE, "avftc": LAW_AVFTC, "tsmc": LAW_TSMC}

AVFTC_LAYOUT = Layout("AVFTC parameters", "AV_", "AVFTC's gains (Eq. 53-55, 64), packed by "
                      "prox_env.baselines.kernel_law")
AV_GAMMA = AVFTC_LAYOUT.add("gamma", 6, "Γ of the sliding variable (Eq. 35), scheduled [D11]")
AV_P = AVFTC_LAYOUT.add("p", 6, "P = diag(p), gain of −P s (Eq. 53)")
AV_L = AVFTC_LAYOUT.add("l", 6, "L = diag(l), gain of −L sig(s)^r (Eq. 53)")
AV_R = AVFTC_LAYOUT.add("r", 1, "r, 0 < r < 1 (Eq. 35)")
AV_RHO = AVFTC_LAYOUT.add("rho", 1, "ρ of γ = ρ ĉ k̂ ‖ψ‖ (Eq. 64) and Eq. 55c-d")
AV_RHO1 = AVFTC_LAYOUT.add("rho1", 1, "ρ₁, the k1 adaptation rate (Eq. 55a)")
AV_RHO2 = AVFTC_LAYOUT.add("rho2", 1, "ρ₂, the k2 adaptation rate (Eq. 55b)")
AV_EPS = AVFTC_LAYOUT.add("eps", 1, "ε, the boundary layer (Eq. 64)")
AV_BOUNDARY = AVFTC_LAYOUT.add("boundary", 1, "BOUNDARY_CORLESS_LEITMANN or BOUNDARY_LITERAL")
AV_REGRESSOR = AVFTC_LAYOUT.add("regressor", 1, "REGRESSOR_XI or REGRESSOR_PSI")
AV_LIMIT = AVFTC_LAYOUT.add("limit", 1, "|estimate| beyond which the law has diverged")
AV_PERIOD = AVFTC_LAYOUT.add("period", 1, "control period (s): the estimates' Euler step [D7]")
AV_UNIT = AVFTC_LAYOUT.add("unit", 1, "the law's length unit (m): 1 metres, 1000 kilometres")
AV_SIZE = AVFTC_LAYOUT.close(globals())
AVFTC_STATE_LAYOUT = Layout("AVFTC estimates", "AV_EST_", "AVFTC's adaptive estimates "
                            "(Eq. 54-55), the law's state")
AV_EST_K1 = AVFTC_STATE_LAYOUT.add("k1", 1, "k̂₁ (Eq. 55a)")
AV_EST_K2 = AVFTC_STATE_LAYOUT.add("k2", 1, "k̂₂ (Eq. 55b)")
AV_EST_C1 = AVFTC_STATE_LAYOUT.add("c1", 1, "ĉ₁ (Eq. 55c)")
AV_EST_C2 = AVFTC_STATE_LAYOUT.add("c2", 1, "ĉ₂ (Eq. 55d)")
AV_STATE_SIZE = AVFTC_STATE_LAYOUT.close(globals())
TSMC_LAYOUT = Layout("TSMC parameters", "TS_", "TSMC's gains (Eq. 37) and its NOMINAL model, "
                     "packed by prox_env.baselines.kernel_law")
TS_GAMMA = TSMC_LAYOUT.add("gamma", 6, "Γ of the sliding variable (Eq. 35), scheduled [D11]")
TS_KH = TSMC_LAYOUT.add("kh", 6, "K_H, the switching gain (Eq. 37)")
TS_R = TSMC_LAYOUT.add("r", 1, "r, 0 < r < 1 (Eq. 35)")
TS_EPS = TSMC_LAYOUT.add("eps", 1, "ε, the boundary layer of sat (Remark 2)")
TS_DELTA = TSMC_LAYOUT.add("delta", 1, "δ, the floor of |eta_i| in K [D4]")
TS_J = TSMC_LAYOUT.add("j", (3, 3), "nominal inertia, row-major (kg m^2)")
TS_M = TSMC_LAYOUT.add("m", 1, "nominal mass (kg)")
TS_MU = TSMC_LAYOUT.add("mu", 1, "gravitational parameter of the model (m^3/s^2)")
TS_J2 = TSMC_LAYOUT.add("j2", 1, "J2 coefficient of the model")
TS_RE = TSMC_LAYOUT.add("re", 1, "Earth equatorial radius of the model (m)")
TS_GG_ON = TSMC_LAYOUT.add("gg_on", 1, "1: the model has the gravity gradient")
TS_J2_ON = TSMC_LAYOUT.add("j2_on", 1, "1: the model has J2")
TS_UNIT = TSMC_LAYOUT.add("unit", 1, "the law's length unit (m)")
TS_SWITCHING = TSMC_LAYOUT.add("switching", 1, "SWITCHING_SAT or SWITCHING_SGN")
TS_SIZE = TSMC_LAYOUT.close(globals())
#: Room for the state of any law in the per-episode accumulator.
LAW_STATE_SIZE = AV_STATE_SIZE
#: The parameter block of any law, in the kernel configuration vector: the law's own
#: parameters (room for the longest) first, where the laws read them (``params[AV_*]``),
#: then its initial state.
LAW_LAYOUT = Layout("law parameters", "LAW_", "the base law's parameter block")
LAW_GAINS = LAW_LAYOUT.add("gains", max(AV_SIZE, TS_SIZE), "the law's parameters "
                           "(AVFTC parameters or TSMC parameters), zero-padded")
LAW_STATE0 = LAW_LAYOUT.add("state0", LAW_STATE_SIZE, "the law's initial state (AVFTC: its "
                            "estimates k1(0), k2(0), c1(0), c2(0); zero for a law without one)")
LAW_PARAMS_SIZE = LAW_LAYOUT.close(globals())
assert LAW_GAINS == 0, "the laws read their parameters from the block's start"


def pack_law(layout: Layout, state0=None, **gains) -> np.ndarray:
    """A law's parameter block (:data:`LAW_LAYOUT`): its ``gains`` packed by ``layout``
    (:data:`AVFTC_LAYOUT` or :data:`TSMC_LAYOUT`, every field as a keyword), then
    ``state0`` (a value of :data:`LAW_STATE_SIZE` entries, a dict packed by
    :data:`AVFTC_STATE_LAYOUT`; None: zeros)."""
    block = np.zeros(LAW_LAYOUT["gains"].size)
    block[:layout.size] = layout.pack(**gains)
    if isinstance(state0, dict):
        state0 = AVFTC_STATE_LAYOUT.pack(**state0)
    return LAW_LAYOUT.pack(gains=block,
                           state0=np.zeros(LAW_STATE_SIZE) if state0 is None else state0)


LAW_OK = 0
LAW_DIVERGED = 1  # an adaptive estimate became non-finite or exceeded its limit


@njit(cache=True)
def in_length_unit(v, unit):
    """A 6-vector [rotational; translational] with its translational half divided by
    ``unit`` (m): SI values in the law's length unit (1000: kilometres). Exact for 1."""
    out = v.copy()
    for i in range(3, 6):
        out[i] = v[i] / unit
    return out


@njit(cache=True)
def sliding_variable(eta_tilde, xi_rel, gamma, r):
    """s = xi_rel + Gamma sig(eta_tilde)^r,  Gamma = diag(gamma), 0 < r < 1  (Eq. 35)."""
    s = np.empty(6)
    for i in range(6):
        s[i] = sliding_entry(eta_tilde[i], xi_rel[i], gamma[i], r)
    return s


@njit(cache=True)
def sliding_entry(eta_i, xi_i, gamma_i, r):
    """One entry of :func:`sliding_variable`: xi_i + gamma_i sig(eta_i)^r (Eq. 35)."""
    return xi_i + gamma_i * lie.sig_scalar(eta_i, r)


@njit(cache=True)
def terminal_gain(eta_tilde, gamma, r, delta):
    """K = diag(gamma_i r |eta_i|^(r-1)), the Jacobian of Gamma sig(eta)^r (Eq. 37).

    |eta_i|^(r-1) is singular at eta_i = 0; it is evaluated at max(|eta_i|, delta) [D4].
    """
    k = np.empty(6)
    for i in range(6):
        k[i] = gamma[i] * r * max(abs(eta_tilde[i]), delta) ** (r - 1.0)
    return k


@njit(cache=True)
def robust_term(s_j, gamma_j, epsilon, boundary):
    """u_s for one half (rotational or translational) of the sliding variable (Eq. 64)."""
    n = lie.norm(s_j)
    out = np.empty(s_j.shape[0])
    for i in range(s_j.shape[0]):
        out[i] = robust_entry(s_j[i], gamma_j, n, epsilon, boundary)
    return out


@njit(cache=True)
def robust_entry(s_ji, gamma_j, n, epsilon, boundary):
    """One entry of :func:`robust_term`: entry ``s_ji`` of a half whose norm is ``n``
    (Eq. 64; BOUNDARY_CORLESS_LEITMANN: switch on gamma n vs eps, inner branch
    gamma^2 s / eps; BOUNDARY_LITERAL: switch on n vs eps, inner branch gamma s / eps)."""
    if boundary == BOUNDARY_CORLESS_LEITMANN:
        if gamma_j * n > epsilon:
            return gamma_j * s_ji / n
        return gamma_j * gamma_j * s_ji / epsilon
    if n > epsilon:
        return gamma_j * s_ji / n
    return gamma_j * s_ji / epsilon


@njit(cache=True)
def avftc_law_into(eta, xi_rel, est, gamma, p, l, r, rho, rho1, rho2, epsilon, boundary,
                   regressor, unit, u, est_dot, s, w):
    """Eq. 53-55 into ``u`` (6,), ``est_dot`` (4,) and ``s`` (6,), without allocating
    (``w``: 12 floats of scratch): the one formula of :func:`avftc_law` and the kernel.
    ``est = [k1, k2, c1, c2]``; ``unit`` as in :func:`avftc_law`."""
    e, x = w[0:6], w[6:12]
    for i in range(6):  # in_length_unit: beta and nu in the law's unit
        e[i] = eta[i] / unit if i >= 3 else eta[i]
        x[i] = xi_rel[i] / unit if i >= 3 else xi_rel[i]
    for i in range(6):  # s = xi_rel + Gamma sig(eta)^r  (Eq. 35)
        s[i] = sliding_entry(e[i], x[i], gamma[i], r)
    k1, k2, c1, c2 = est[AV_EST_K1], est[AV_EST_K2], est[AV_EST_C1], est[AV_EST_C2]
    n_psi_tau = n_psi_phi = n_s_tau = n_s_phi = 0.0  # lie.norm's sums, in its order
    for i in range(3):
        q = gamma[i] * e[i]
        n_psi_tau += q * q
    for i in range(3):
        n_psi_tau += x[i] * x[i]
    for i in range(3):
        q = gamma[3 + i] * e[3 + i]
        n_psi_phi += q * q
    for i in range(3):
        n_psi_phi += x[3 + i] * x[3 + i]
    n_psi_tau, n_psi_phi = np.sqrt(n_psi_tau), np.sqrt(n_psi_phi)
    for i in range(3):
        n_s_tau += s[i] * s[i]
        n_s_phi += s[3 + i] * s[3 + i]
    n_s_tau, n_s_phi = np.sqrt(n_s_tau), np.sqrt(n_s_phi)
    for half, g_j, n in ((0, rho * c1 * k1 * n_psi_tau, n_s_tau),
                         (3, rho * c2 * k2 * n_psi_phi, n_s_phi)):
        for i in range(half, half + 3):  # u = -P s - L sig(s)^r - u_s  (Eq. 53, 64)
            u[i] = (-p[i] * s[i] - l[i] * lie.sig_scalar(s[i], r)
                    - robust_entry(s[i], g_j, n, epsilon, boundary))
    for i in range(3, 6):
        u[i] = u[i] * unit  # kg unit/s^2 -> N
    if regressor == REGRESSOR_XI:
        reg_tau = reg_phi = 0.0
        for i in range(3):
            reg_tau += x[i] * x[i]
            reg_phi += x[3 + i] * x[3 + i]
        reg_tau, reg_phi = np.sqrt(reg_tau), np.sqrt(reg_phi)
    else:
        reg_tau, reg_phi = n_psi_tau, n_psi_phi
    est_dot[0] = rho1 * n_s_tau * reg_tau  # Eq. 54-55
    est_dot[1] = rho2 * n_s_phi * reg_phi
    est_dot[2] = rho * c1 ** 3 * k1 * n_s_tau * n_psi_tau
    est_dot[3] = rho * c2 ** 3 * k2 * n_s_phi * n_psi_phi


@njit(cache=True)
def avftc_law(eta, xi_rel, est, gamma, p, l, r, rho, rho1, rho2, epsilon, boundary, regressor,
              unit=1.0):
    """Eq. 53-55. ``est = [k1, k2, c1, c2]``. Returns (u_c, est_dot, s).

    ``unit``: the law's length unit (m). beta and nu enter in that unit, the law runs
    there, and its force (kg unit/s^2) is converted back to N (docs/reproduction.md §5); s and
    the estimates' rates are in the law's units. 1 (metres) is the identity.
    (:func:`avftc_law_into` computes it.)"""
    u, est_dot, s = np.empty(6), np.empty(4), np.empty(6)
    avftc_law_into(eta, xi_rel, est, gamma, p, l, r, rho, rho1, rho2, epsilon, boundary,
                   regressor, unit, u, est_dot, s, np.empty(12))
    return u, est_dot, s


@njit(cache=True)
def inverse_adjoint_apply(Q, X, zeta):
    """Ad_{h^-1} zeta for h = [[Q, X], [0, 1]]: [Q^T z_w; Q^T (z_v + z_w x X)], the
    product of :func:`prox_env.physics.relative.inverse_relative_adjoint` with a vector."""
    out = np.empty(6)
    w = zeta[:3]
    c = np.cross(w, X)
    for i in range(3):
        out[i] = Q[0, i] * w[0] + Q[1, i] * w[1] + Q[2, i] * w[2]
        out[3 + i] = (Q[0, i] * (zeta[3] + c[0]) + Q[1, i] * (zeta[4] + c[1])
                      + Q[2, i] * (zeta[5] + c[2]))
    return out


@njit(cache=True)
def tsmc_law(eta, xi_rel, Q, X, R, b, xi, xi0, xi0_dot, J, m, mu, j2, r_earth, gg_on, j2_on,
             gamma, r, k_h, epsilon, delta, unit=1.0, switching=SWITCHING_SAT):
    """Eq. 37. ``J`` (3,3) and ``m`` are the nominal model. Returns (u_c, s).

    ``unit``: the length unit (m) of the sliding surface: s, K G(eta) xi_rel and the
    switching term are computed with beta and nu in that unit and their translational
    parts converted back to SI (docs/reproduction.md §5); the model terms are physical, so
    they do not depend on it. ``switching``: SWITCHING_SAT (K_H sat(s, eps), Remark 2)
    or SWITCHING_SGN (K_H sgn(s), Eq. 37 as printed)."""
    eta_l = in_length_unit(eta, unit)
    xi_l = in_length_unit(xi_rel, unit)
    s = sliding_variable(eta_l, xi_l, gamma, r)
    u_g = np.array(gravity_inputs(R.ravel(), b[0], b[1], b[2], J.ravel(), m, mu, j2, r_earth,
                                  gg_on, j2_on))
    omega, nu = xi[:3], xi[3:]
    rigid = np.empty(6)  # ad*_xi I xi, evaluated as [(J Omega) x Omega; m nu x Omega]
    rigid[:3] = np.cross(lie.mat_vec(J, omega), omega)
    rigid[3:] = m * np.cross(nu, omega)
    surface = terminal_gain(eta_l, gamma, r, delta) * lie.G_apply(eta_l, xi_l)
    if switching == SWITCHING_SGN:
        switch = k_h * np.sign(s)  # sgn(s), sgn(0) = 0
    else:
        switch = k_h * lie.sat(s, epsilon)
    for i in range(3, 6):  # back to SI: unit/s^2 -> m/s^2, kg unit/s^2 -> N
        surface[i] = surface[i] * unit
        switch[i] = switch[i] * unit
    # Ad_{h^-1} zeta = [Q^T z_w; Q^T (z_v + z_w x X)] for h = [[Q, X], [0, 1]] (Eq. 24)
    accel = (lie.ad_apply(xi, inverse_adjoint_apply(Q, X, xi0))
             - inverse_adjoint_apply(Q, X, xi0_dot) + surface)
    inertia_accel = np.empty(6)  # I (...), I = diag(J, m I3)
    inertia_accel[:3] = lie.mat_vec(J, accel[:3])
    inertia_accel[3:] = m * accel[3:]
    return -(u_g + rigid + inertia_accel + switch), s


@njit(cache=True)
def avftc_step(eta, xi_rel, params, state, u_out):
    """AVFTC's command into ``u_out`` (6,) and its estimates advanced by forward Euler
    over one control period [D7], in place in ``state`` (4,). Returns LAW_OK, or
    LAW_DIVERGED (``state`` untouched) when an estimate escapes."""
    w = np.empty(32)
    u, est_dot, s, new = w[0:6], w[6:10], w[10:16], w[16:20]
    avftc_law_into(eta, xi_rel, state, params[AV_GAMMA:AV_GAMMA + 6], params[AV_P:AV_P + 6],
                   params[AV_L:AV_L + 6], params[AV_R], params[AV_RHO], params[AV_RHO1],
                   params[AV_RHO2], params[AV_EPS], int(params[AV_BOUNDARY]),
                   int(params[AV_REGRESSOR]), params[AV_UNIT], u, est_dot, s, w[20:32])
    for i in range(AV_STATE_SIZE):
        new[i] = state[i] + params[AV_PERIOD] * est_dot[i]
    for i in range(AV_STATE_SIZE):
        if not (math.isfinite(new[i]) and abs(new[i]) <= params[AV_LIMIT]):
            return LAW_DIVERGED
    for i in range(AV_STATE_SIZE):
        state[i] = new[i]
    for i in range(6):
        u_out[i] = u[i]
    return LAW_OK


@njit(cache=True)
def tsmc_step(x, t, eta, xi_rel, params, p, u_out):
    """TSMC's command into ``u_out`` (6,) from the two-body state ``x`` at time t (the
    snapshot quantities of :func:`prox_env.physics.relative.control_snapshot`)."""
    Q, X = relative_pose(x)
    R = x[FOLLOWER + S_R:FOLLOWER + S_R + 9].copy().reshape(3, 3)
    b = x[FOLLOWER + S_B:FOLLOWER + S_B + 3].copy()
    xi = body_twist(x, FOLLOWER)
    xi0 = body_twist(x, LEADER)
    xi0_dot, _ = follower_acceleration(x, t, np.zeros(6), p)
    J = params[TS_J:TS_J + 9].copy().reshape(3, 3)
    u, _ = tsmc_law(eta, xi_rel, Q, X, R, b, xi, xi0, xi0_dot, J, params[TS_M], params[TS_MU],
                    params[TS_J2], params[TS_RE], params[TS_GG_ON] != 0.0,
                    params[TS_J2_ON] != 0.0, params[TS_GAMMA:TS_GAMMA + 6], params[TS_R],
                    params[TS_KH:TS_KH + 6], params[TS_EPS], params[TS_DELTA],
                    params[TS_UNIT], int(params[TS_SWITCHING]))
    for i in range(6):
        u_out[i] = u[i]
    return LAW_OK


@njit(cache=True)
def law_command(code, x, t, eta, xi_rel, params, state, p, u_out):
    """The command of law ``code`` (``LAW_*``) into ``u_out``; returns LAW_OK or
    LAW_DIVERGED. ``LAW_NONE`` commands zero."""
    if code == LAW_AVFTC:
        return avftc_step(eta, xi_rel, params, state, u_out)
    if code == LAW_TSMC:
        return tsmc_step(x, t, eta, xi_rel, params, p, u_out)
    for i in range(6):
        u_out[i] = 0.0
    return LAW_OK


@dataclass(frozen=True)
class BaseLaw:
    """A compiled law for the kernel: its ``name`` (a key of :data:`LAW_CODES`) and its
    packed parameter block (``LAW_PARAMS_SIZE`` floats: the ``AV_*`` / ``TS_*`` layout,
    then the initial state at ``LAW_STATE0``). The baselines build them from their gains
    (``prox_env.baselines.kernel_law``)."""

    name: str
    params: tuple

    def __post_init__(self) -> None:
        if self.name not in LAW_CODES:
            raise ValueError(f"base law must be one of {', '.join(LAW_CODES)}, got {self.name!r}")
        params = tuple(float(v) for v in self.params)
        if len(params) != LAW_PARAMS_SIZE or not all(math.isfinite(v) for v in params):
            raise ValueError(f"base law {self.name}: params must be {LAW_PARAMS_SIZE} finite "
                             f"numbers, got {len(params)}")
        object.__setattr__(self, "params", params)

    @property
    def code(self) -> int:
        return LAW_CODES[self.name]
