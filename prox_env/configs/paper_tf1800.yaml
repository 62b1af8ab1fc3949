# Paper scenario (Lee, Vukovich, Gui 2017, Section 5, Tables 1-2), SPEC section 6.
# Every value is written out; nothing relies on the code defaults.
# Units are SI (m, s, kg, N, N*m, rad) unless a key says _deg.
# [Dn] marks a choice SPEC.md makes where the paper is silent or garbled.
# Floats use the YAML 1.1 form (1.5e-03, not 1.5e-3) so plain yaml.safe_load
# reads them as numbers.
# The three paper_tf*.yaml files differ only in `name` and `integration.tf`;
# configs/ and prox_env/configs/ hold byte-identical copies.

name: paper_tf1800

constants:                      # [D1]
  mu: 3.9860044e+14             # m^3/s^2, Earth gravitational parameter (398600.44 km^3/s^2)
  j2: 1.08263e-03               # -, Earth J2 zonal coefficient
  r_earth: 6378000.0            # m, Earth equatorial radius (6378 km)

leader:
  orbit:                        # Table 1 (Molniya), elements at t = 0
    a: 26628000.0               # m, semi-major axis (26628 km)
    e: 0.7417                   # -, eccentricity
    i_deg: 63.4                 # deg, inclination
    raan_deg: 0.0               # deg, right ascension of the ascending node
    argp_deg: 90.0              # deg, argument of perigee
    nu_deg: 150.0               # deg, true anomaly
  mass: 60.7                    # kg, leader mass m0
  inertia:                      # kg*m^2, leader inertia J0 (body axes)
    - [4.85, 0.0, 0.0]
    - [0.0, 5.10, 0.0]
    - [0.0, 0.0, 4.76]
  attitude_rotvec: [0.0, 0.0, 0.0]  # rad, R0(0) = exp([rotvec]x) = I  [D8]
  angular_velocity: auto        # rad/s (leader axes) or auto: Omega0(0) = -Q(0) w~(0), follower starts non-rotating  [D8]

follower:
  mass_nominal: 56.7            # kg, nominal mass m (model-based controllers)
  inertia_nominal:              # kg*m^2, nominal inertia J (body axes)
    - [4.85, 0.0, 0.0]
    - [0.0, 4.76, 0.0]
    - [0.0, 0.0, 5.10]
  inertia_factor: 1.3           # -, J_true = factor * J_nom element-wise (scalar or 3x3)  [D3]
  mass_factor: 1.1              # -, m_true = factor * m_nom  [D3]

initial_relative:               # Table 2
  position: [500.0, 500.0, 300.0]     # m, X(0) in leader axes (all positive)  [D10]
  attitude_angle_deg: 120.0           # deg, principal angle of Q(0)
  attitude_axis: [1.0, 1.0, 1.0]      # -, axis of Q(0) (normalised when used)  [D10]
  velocity: [3.17, 1.39, 1.89]        # m/s, Xdot(0) = Q nu~(0) in leader axes  [D10]
  angular_velocity: [3.105e-03, 1.397e-03, 1.891e-03]  # rad/s, Q w~(0) in leader axes  [D10]

target:
  position: [0.0, 5.0, 0.0]     # m, desired relative position p_f in leader axes

actuators:                      # per-axis saturation, Eq. 44
  torque_max: 0.01              # N*m per axis  [D9]
  force_max: 5.67               # N per axis (0.1 m/s^2 * 56.7 kg)

disturbance:                    # Eq. 68-69 on the follower  [D2]
  enabled: true
  scale: 1.0                    # -, multiplier on Eq. 68-69
  phase: 0.0                    # s, applied disturbance is d(t + phase)

perturbations:
  j2: true                      # include a_J2 (Eq. 7)
  gravity_gradient: true        # include Eq. 5-6 second-order terms (false: point mass only)

integration:
  dt: 0.1                       # s, RK4 step
  control_period: 0.1           # s, zero-order hold; whole multiple of dt
  tf: 1800.0                    # s, final time t_f; whole multiple of control_period

controllers:
  tsmc:                         # Eq. 35, 37
    r: 0.95                     # -, sliding exponent (19/20), 0 < r < 1
    gamma: [0.016, 0.016, 0.016, 0.016, 0.016, 0.016]  # 1/s, Gamma diagonal (scheduled, see gamma_schedule)
    k_h: [1.0, 1.0, 1.0, 5.0, 5.0, 5.0]                # N*m, N, K_H diagonal
    epsilon: 0.98               # -, boundary layer of sat(s, eps)
    delta: 1.0e-06              # -, guard max(|eta~_i|, delta) in |eta~_i|^(r-1)  [D4]
  avftc:                        # Eq. 53-55, 64
    r: 0.95                     # -, sliding / sig exponent (19/20), 0 < r < 1
    gamma: [0.016, 0.016, 0.016, 0.016, 0.016, 0.016]  # 1/s, Gamma diagonal (scheduled, see gamma_schedule)
    p: [0.016, 0.016, 0.016, 0.016, 0.016, 0.016]      # P diagonal
    l: [1.0, 1.0, 1.0, 5.0, 5.0, 5.0]                  # L diagonal
    rho: 40.0                   # -, rho (> 1)
    rho1: 0.1                   # -, adaptation rate of k1
    rho2: 0.1                   # -, adaptation rate of k2
    epsilon: 0.98               # -, boundary layer of u_s (Eq. 64)
    k1_0: 40.0                  # -, initial estimate k1(0)
    k2_0: 50.0                  # -, initial estimate k2(0)
    c1_0: 1.5e-03               # -, initial estimate c1(0)
    c2_0: 1.5e-05               # -, initial estimate c2(0)
    boundary_layer: corless_leitmann   # corless_leitmann | literal  [D5]
    adaptation_regressor: xi           # xi (as printed) | psi  [D6]
    estimate_limit: 1.0e+12     # -, estimate above this or non-finite = failure (Euler at control period [D7])
  gamma_schedule:               # [D11]
    mode: inverse_tf            # inverse_tf: Gamma := Gamma * t_ref / t_f | fixed
    t_ref: 600.0                # s, flight time at which the configured Gamma applies
