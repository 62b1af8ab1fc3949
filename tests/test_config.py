"""Scenario configuration: files, defaults, round trip, overrides, validation (the
scenario schema of prox_env.scenario.config, and the controllers' settings it carries, checked
by prox_env.baselines)."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import yaml

from prox_env.scenario.config import (ConfigError, Follower, Integration, Scenario,
                                      ScenarioNotFoundError, apply_overrides, default_scenario,
                                      load_scenario, packaged_scenarios, safe_load_yaml,
                                      scenario_from_dict)
from prox_env.baselines import (AVFTCGains, GammaSchedule, TSMCGains, check_scenario,
                                make_controller, resolved_scenario_dict)
from prox_env.scenario.derived import leader_initial_rate, relative_attitude

ROOT = Path(__file__).resolve().parents[1]
NAMES = ("paper_tf300", "paper_tf600", "paper_tf1800")
TF = {"paper_tf300": 300.0, "paper_tf600": 600.0, "paper_tf1800": 1800.0}


def _tf600_dict() -> dict:
    """Every value of the paper scenario, the controllers' settings included."""
    return resolved_scenario_dict(load_scenario("paper_tf600"))


def _build(d: dict) -> Scenario:
    """A scenario from a dict, its controller settings checked (what the CLI does)."""
    return check_scenario(scenario_from_dict(d))


def _set_path(d: dict, path: str, value) -> dict:
    *parents, leaf = path.split(".")
    node = d
    for p in parents:
        node = node[p]
    node[leaf] = value
    return d


def _key_tree(d):
    return {k: _key_tree(v) for k, v in d.items()} if isinstance(d, dict) else None


# --------------------------------------------------------------------------- files


def test_packaged_names():
    assert set(NAMES) <= set(packaged_scenarios())


def test_tf600_file_only_names_the_schema_defaults():
    # one copy of each number: the file names the scenario, the schema holds the values
    data = safe_load_yaml((ROOT / "configs" / "paper_tf600.yaml").read_text())
    assert data == {"name": "paper_tf600"}


@pytest.mark.parametrize("name", ["paper_tf300", "paper_tf1800"])
def test_variants_are_overrides_of_tf600(name):
    data = safe_load_yaml((ROOT / "configs" / f"{name}.yaml").read_text())
    assert data == {"base": "paper_tf600", "name": name, "integration": {"tf": TF[name]}}
    s = load_scenario(name)
    expected = dataclasses.replace(default_scenario(), name=name, integration=dataclasses.replace(
        default_scenario().integration, tf=TF[name]))
    assert s == expected


def test_base_chain(tmp_path):
    (tmp_path / "a.yaml").write_text("base: paper_tf300\nname: a\ndisturbance: {scale: 2.0}\n")
    (tmp_path / "b.yaml").write_text("base: a.yaml\nname: b\nintegration: {dt: 0.05}\n")
    s = load_scenario(tmp_path / "b.yaml")
    assert (s.name, s.integration.tf, s.integration.dt, s.disturbance.scale) == ("b", 300.0, 0.05, 2.0)
    (tmp_path / "loop.yaml").write_text("base: loop.yaml\nname: loop\n")
    with pytest.raises(ConfigError, match="chain loops"):
        load_scenario(tmp_path / "loop.yaml")
    (tmp_path / "bad.yaml").write_text("base: [1]\n")
    with pytest.raises(ConfigError, match="'base' must name a scenario"):
        load_scenario(tmp_path / "bad.yaml")


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("by", ["name", "repo_path", "package_path"])
def test_files_hold_spec_values(name, by):
    source = {
        "name": name,
        "repo_path": ROOT / "configs" / f"{name}.yaml",
        "package_path": str(resources.files("prox_env.configs") / f"{name}.yaml"),
    }[by]
    s = load_scenario(source)
    assert s.name == name
    # docs/model.md §1 [D1]
    assert s.constants.mu == 3.9860044e14
    assert s.constants.j2 == 1.08263e-3
    assert s.constants.r_earth == 6378e3
    # docs/model.md §6 Table 1
    o = s.leader.orbit
    assert (o.a, o.e, o.i_deg, o.raan_deg, o.argp_deg, o.nu_deg) == (26628e3, 0.7417, 63.4, 0.0, 90.0, 150.0)
    assert s.leader.mass == 60.7
    np.testing.assert_array_equal(np.asarray(s.leader.inertia), np.diag([4.85, 5.10, 4.76]))
    assert s.leader.attitude_rotvec == (0.0, 0.0, 0.0)
    assert s.leader.angular_velocity is None  # auto [D8]
    # follower, uncertainty [D3]
    assert s.follower.mass_nominal == 56.7
    np.testing.assert_array_equal(np.asarray(s.follower.inertia_nominal), np.diag([4.85, 4.76, 5.10]))
    assert s.follower.inertia_factor == 1.3
    assert s.follower.mass_factor == 1.1
    np.testing.assert_allclose(s.follower.inertia_true, 1.3 * np.diag([4.85, 4.76, 5.10]), rtol=1e-15)
    assert s.follower.mass_true == pytest.approx(1.1 * 56.7, rel=1e-15)
    # Table 2 [D10]
    ir = s.initial_relative
    assert ir.position == (500.0, 500.0, 300.0)
    assert ir.attitude_angle_deg == 120.0
    assert ir.attitude_axis == (1.0, 1.0, 1.0)
    assert ir.velocity == (3.17, 1.39, 1.89)
    assert ir.angular_velocity == (3.105e-3, 1.397e-3, 1.891e-3)
    assert s.target.position == (0.0, 5.0, 0.0)
    # limits [D9]
    assert s.actuators.torque_max == 0.01
    assert s.actuators.force_max == 5.67
    assert (s.disturbance.enabled, s.disturbance.scale, s.disturbance.phase) == (True, 1.0, 0.0)
    assert (s.perturbations.j2, s.perturbations.gravity_gradient) == (True, True)
    # integration
    assert s.integration.dt == 0.1
    assert s.integration.control_period == 0.1
    assert s.integration.tf == TF[name]
    assert s.integration.steps_per_control == 1
    assert s.integration.n_control_steps == round(TF[name] / 0.1)
    # gains: the controllers' own defaults are the paper's (the file sets none)
    assert s.controllers == {}
    t = TSMCGains()
    assert t.r == 0.95 and t.epsilon == 0.98 and t.delta == 1e-6
    assert t.gamma == (0.016,) * 6
    assert t.k_h == (1.0, 1.0, 1.0, 5.0, 5.0, 5.0)
    a = AVFTCGains()
    assert a.r == 0.95 and a.epsilon == 0.98
    assert a.gamma == (0.016,) * 6 and a.p == (0.016,) * 6
    assert a.l == (1.0, 1.0, 1.0, 5.0, 5.0, 5.0)
    assert (a.rho, a.rho1, a.rho2) == (40.0, 0.1, 0.1)
    assert (a.k1_0, a.k2_0, a.c1_0, a.c2_0) == (40.0, 50.0, 1.5e-3, 1.5e-5)
    assert a.boundary_layer == "corless_leitmann"
    assert a.adaptation_regressor == "xi"
    assert a.estimate_limit == 1e12
    assert GammaSchedule().mode == "inverse_tf"
    assert GammaSchedule().t_ref == 600.0
    # [D11]: Γ * 600 / t_f
    for c in ("avftc", "tsmc"):
        np.testing.assert_allclose(make_controller(c, s).gains.gamma, 0.016 * 600.0 / TF[name],
                                   rtol=1e-15)


def test_defaults_equal_tf600_file():
    assert default_scenario() == load_scenario("paper_tf600")
    assert Scenario() == load_scenario(ROOT / "configs" / "paper_tf600.yaml")


def test_missing_file():
    with pytest.raises(ScenarioNotFoundError, match="no_such_scenario") as info:
        load_scenario("no_such_scenario")
    assert isinstance(info.value, ConfigError)
    assert isinstance(info.value, FileNotFoundError)
    with pytest.raises(FileNotFoundError, match="nowhere"):
        load_scenario("/nowhere/x.yaml")


def test_error_names_source_file(tmp_path):
    d = _tf600_dict()
    d["follower"]["mass_nominal"] = -1.0
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(d))
    with pytest.raises(ConfigError, match=r"follower.mass_nominal must be in \[0.001, 1e\+07\]") as info:
        load_scenario(p)
    assert "bad.yaml" in str(info.value)
    p.write_text("- just\n- a list\n")
    with pytest.raises(ConfigError, match="mapping"):
        load_scenario(p)


# --------------------------------------------------------------------------- derived values


def test_derived_quantities():
    s = default_scenario()
    rate = leader_initial_rate(s, s.initial_relative.angular_velocity)
    np.testing.assert_array_equal(rate, -np.array([3.105e-3, 1.397e-3, 1.891e-3]))
    assert np.linalg.norm(rate) * 180 / math.pi == pytest.approx(0.22, abs=0.005)
    Q = relative_attitude(s.initial_relative.attitude_angle_deg, s.initial_relative.attitude_axis)
    assert math.acos((np.trace(Q) - 1) / 2) == pytest.approx(2 * math.pi / 3)
    np.testing.assert_allclose(Q @ np.ones(3), np.ones(3), atol=1e-15)  # the axis is fixed
    assert s.leader.orbit.perigee_radius == pytest.approx(26628e3 * (1 - 0.7417))
    fixed = apply_overrides(s, {"controllers.gamma_schedule.mode": "fixed", "tf": 300})
    np.testing.assert_array_equal(make_controller("avftc", fixed).gains.gamma, np.full(6, 0.016))
    assert GammaSchedule().scale(1800.0) == pytest.approx(1 / 3)
    np.testing.assert_allclose(GammaSchedule().scheduled([1, 2, 3, 4, 5, 6], 300.0), [2, 4, 6, 8, 10, 12])


def test_integration_counts_with_float_steps():
    i = Integration(dt=0.1, control_period=0.3, tf=600.0)
    assert i.steps_per_control == 3
    assert i.n_control_steps == 2000
    assert i.n_steps == 6000
    assert isinstance(i.steps_per_control, int) and isinstance(i.n_control_steps, int)


# --------------------------------------------------------------------------- round trip


def _non_default() -> Scenario:
    s = default_scenario()
    return dataclasses.replace(
        s,
        name="custom",
        leader=dataclasses.replace(s.leader, angular_velocity=(1e-3, 0, -2e-3), attitude_rotvec=(0.1, 0.2, 0.3)),
        follower=dataclasses.replace(
            s.follower, inertia_factor=((1.2, 0.9, 1.0), (0.9, 0.8, 1.1), (1.0, 1.1, 1.3)), mass_factor=0.95
        ),
        controllers={"avftc": {"boundary_layer": "literal", "adaptation_regressor": "psi"}},
    )


@pytest.mark.parametrize("make", [default_scenario, _non_default, lambda: load_scenario("paper_tf1800")])
def test_round_trip(make):
    s = make()
    d = s.to_dict()
    assert scenario_from_dict(d) == s
    assert scenario_from_dict(json.loads(json.dumps(d))) == s
    assert scenario_from_dict(yaml.safe_load(yaml.safe_dump(d))) == s
    assert scenario_from_dict(safe_load_yaml(s.to_yaml())) == s
    hash(s)  # frozen, hashable


def test_normalisation_and_replace():
    s = _non_default()
    assert s.leader.angular_velocity == (1e-3, 0.0, -2e-3)
    assert all(isinstance(x, float) for x in s.leader.angular_velocity)
    assert isinstance(s.follower.inertia_factor, tuple)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.name = "x"  # type: ignore[misc]
    with pytest.raises(ConfigError, match=r"follower.mass_nominal must be in \[0.001, 1e\+07\]"):
        dataclasses.replace(s.follower, mass_nominal=-1.0)
    with pytest.raises(ConfigError, match=r"follower.mass_nominal must be in \[0.001, 1e\+07\]"):
        Follower(mass_nominal=0.0)
    with pytest.raises(ConfigError, match="leader.orbit"):
        dataclasses.replace(s, leader=dataclasses.replace(s.leader, orbit=dataclasses.replace(s.leader.orbit, e=0.9)))
    with pytest.raises(ConfigError, match="follower must be a Follower"):
        Scenario(follower={"mass_nominal": 1.0})  # type: ignore[arg-type]


def test_partial_dict_uses_defaults():
    assert scenario_from_dict({}) == default_scenario()
    s = scenario_from_dict({"integration": {"tf": 300}})
    assert s.integration.tf == 300.0 and s.integration.dt == 0.1


# --------------------------------------------------------------------------- overrides


def test_override_dotted_mapping():
    s = load_scenario("paper_tf600", {"integration.tf": 300})
    assert s.integration.tf == 300.0
    assert s.integration.n_control_steps == 3000
    assert s.name == "paper_tf600"
    assert dataclasses.replace(s, integration=dataclasses.replace(s.integration, tf=600.0)) == default_scenario()


def test_override_cli_strings():
    s = load_scenario(
        "paper_tf600",
        [
            "integration.tf=300",
            "disturbance.enabled=false",
            "controllers.tsmc.delta=1e-8",
            "controllers.avftc.adaptation_regressor=psi",
            "leader.angular_velocity=[0.001, 0, 0]",
            "initial_relative.position=[-500, 500, 300]",
            "name=my run",
        ],
    )
    assert s.integration.tf == 300.0
    assert s.disturbance.enabled is False
    assert s.controllers["tsmc"]["delta"] == 1e-8  # '1e-8' read as a number, not a string
    assert s.controllers["avftc"]["adaptation_regressor"] == "psi"
    assert make_controller("tsmc", s).gains.delta == 1e-8
    assert s.leader.angular_velocity == (0.001, 0.0, 0.0)
    assert s.initial_relative.position == (-500.0, 500.0, 300.0)
    assert s.name == "my run"
    assert apply_overrides(s, ["leader.angular_velocity=auto"]).leader.angular_velocity is None


def test_override_aliases():
    s = load_scenario("paper_tf600", ["tf=1800", "dt=0.05", "control_period=0.2"])
    assert (s.integration.tf, s.integration.dt, s.integration.control_period) == (1800.0, 0.05, 0.2)
    assert s.integration.steps_per_control == 4
    assert s.integration.n_control_steps == 9000
    assert load_scenario("paper_tf600", {"tf": 300}) == load_scenario("paper_tf300", {"name": "paper_tf600"})


def test_override_section_merges():
    s = apply_overrides(default_scenario(), {"leader.orbit": {"e": 0.5}})
    assert s.leader.orbit.e == 0.5 and s.leader.orbit.a == 26628e3


@pytest.mark.parametrize(
    "overrides, expected",
    [
        ({"integration.tff": 1}, "integration.tff"),
        (["integration.tff=1"], "integration.tff"),
        ({"nosuch": 1}, "nosuch"),
        ({"integration.tf.x": 1}, "integration.tf.x"),
        ({"controllers.avftc.rho3": 1}, "controllers.avftc.rho3"),
        (["integration.tf"], "integration.tf"),
        (["integration.tf=[1"], "integration.tf"),
        ({"integration.tf": -5}, "integration.tf must be in [0.1, 100000]"),
        (["disturbance.enabled=maybe"], "disturbance.enabled must be true or false"),
        ("tf=300", "overrides must be"),
    ],
)
def test_override_errors(overrides, expected):
    with pytest.raises(ConfigError) as info:
        check_scenario(load_scenario("paper_tf600", overrides))
    assert expected in str(info.value)


def test_unknown_override_lists_allowed_keys():
    with pytest.raises(ConfigError) as info:
        load_scenario("paper_tf600", {"integration.tff": 1})
    msg = str(info.value)
    assert "dt" in msg and "control_period" in msg and "tf" in msg


# --------------------------------------------------------------------------- validation

_ASYM = [[4.85, 0.1, 0.0], [0.0, 4.76, 0.0], [0.0, 0.0, 5.10]]
_NOT_PD = [[4.85, 0.0, 0.0], [0.0, 4.76, 0.0], [0.0, 0.0, -5.10]]
_TRIANGLE = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]]
_SIX = [0.016] * 6

INVALID = [
    # masses
    ("follower.mass_nominal", -1.0, "follower.mass_nominal must be in [0.001, 1e+07], got -1.0"),
    ("follower.mass_nominal", 0, "follower.mass_nominal must be in [0.001, 1e+07], got 0.0"),
    ("follower.mass_nominal", float("nan"), "follower.mass_nominal must be finite"),
    ("follower.mass_nominal", float("inf"), "follower.mass_nominal must be finite"),
    ("follower.mass_nominal", "heavy", "follower.mass_nominal must be a number"),
    ("follower.mass_nominal", True, "follower.mass_nominal must be a number"),
    ("follower.mass_nominal", None, "follower.mass_nominal must be a number"),
    ("follower.mass_factor", 0.0, "follower.mass_factor must be in [0.01, 100]"),
    ("leader.mass", -60.7, "leader.mass must be in [0.001, 1e+07]"),
    ("leader.mass", float("nan"), "leader.mass must be finite"),
    # inertia: shape, symmetry, positive definite, triangle inequality
    ("follower.inertia_nominal", [[1.0, 0.0], [0.0, 1.0]], "follower.inertia_nominal must be a 3x3 matrix"),
    ("follower.inertia_nominal", [1.0, 2.0, 3.0], "follower.inertia_nominal must be a 3x3 matrix"),
    ("follower.inertia_nominal", [[1, 0, 0], [0, 1, 0], [0, 0]], "follower.inertia_nominal[2] must have exactly 3"),
    ("follower.inertia_nominal", _ASYM, "follower.inertia_nominal must be symmetric"),
    ("follower.inertia_nominal", _NOT_PD, "follower.inertia_nominal must be positive definite"),
    ("follower.inertia_nominal", _TRIANGLE, "follower.inertia_nominal violates the triangle inequality"),
    ("follower.inertia_factor", [[1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 3.0]], "triangle inequality"),
    ("follower.inertia_factor", -1.3, "follower.inertia_factor must be in [0.01, 100]"),
    ("follower.inertia_factor", [[1.3, 1, 1], [1, 0.0, 1], [1, 1, 1]], "follower.inertia_factor[1][1] must be in [0.01, 100]"),
    ("follower.inertia_factor", "big", "follower.inertia_factor must be a number"),
    ("leader.inertia", _ASYM, "leader.inertia must be symmetric"),
    ("leader.inertia", _NOT_PD, "leader.inertia must be positive definite"),
    ("leader.inertia", _TRIANGLE, "leader.inertia violates the triangle inequality"),
    ("leader.inertia", 5.0, "leader.inertia must be a 3x3 matrix"),
    # orbit
    ("leader.orbit.e", 1.0, "leader.orbit.e must be in [0, 1), got 1.0"),
    ("leader.orbit.e", 1.5, "leader.orbit.e must be in [0, 1)"),
    ("leader.orbit.e", -0.1, "leader.orbit.e must be in [0, 1)"),
    ("leader.orbit.a", -1.0, "leader.orbit.a must be in (0, 1e+10]"),
    ("leader.orbit.a", 0.0, "leader.orbit.a must be in (0, 1e+10]"),
    ("leader.orbit.a", 20000e3, "leader.orbit: perigee radius a(1-e)"),
    ("leader.orbit.e", 0.9, "must be > constants.r_earth"),
    ("leader.orbit.i_deg", 200.0, "leader.orbit.i_deg must be in [0, 180]"),
    ("constants.r_earth", 7000e3, "leader.orbit: perigee radius"),
    ("constants.mu", 0.0, "constants.mu must be in (0, 1e+17]"),
    # integration
    ("integration.dt", 0.0, "integration.dt must be in [0.0001, 10]"),
    ("integration.dt", -0.1, "integration.dt must be in [0.0001, 10]"),
    ("integration.dt", float("nan"), "integration.dt must be finite"),
    ("integration.dt", "0.1s", "integration.dt must be a number"),
    ("integration.control_period", 0.15, "integration.control_period must be a whole multiple (>= 1) of integration.dt"),
    ("integration.control_period", 0.05, "integration.control_period must be in [0.1, 10000]"),
    ("integration.control_period", 0.0, "integration.control_period must be in [0.1, 10000]"),
    ("integration.tf", 600.05, "integration.tf must be a whole multiple (>= 1) of integration.control_period"),
    ("integration.tf", 0.0, "integration.tf must be in [0.1, 100000]"),
    ("integration.tf", -600.0, "integration.tf must be in [0.1, 100000]"),
    # actuators
    ("actuators.torque_max", -0.01, "actuators.torque_max must be in (0, 1000]"),
    ("actuators.torque_max", 0.0, "actuators.torque_max must be in (0, 1000]"),
    ("actuators.force_max", -5.67, "actuators.force_max must be in (0, 100000]"),
    # disturbance / perturbations
    ("disturbance.enabled", "yes", "disturbance.enabled must be true or false"),
    ("disturbance.enabled", 1, "disturbance.enabled must be true or false"),
    ("disturbance.scale", -1.0, "disturbance.scale must be in [0, 1e+06]"),
    ("disturbance.phase", "late", "disturbance.phase must be a number"),
    ("perturbations.j2", "on", "perturbations.j2 must be true or false"),
    ("perturbations.gravity_gradient", None, "perturbations.gravity_gradient must be true or false"),
    # TSMC gains
    ("controllers.tsmc.r", 0.0, "controllers.tsmc.r must be in (0, 1), got 0.0"),
    ("controllers.tsmc.r", 1.0, "controllers.tsmc.r must be in (0, 1)"),
    ("controllers.tsmc.gamma", _SIX[:5], "controllers.tsmc.gamma must have exactly 6 entries, got 5"),
    ("controllers.tsmc.gamma", _SIX + [0.016], "controllers.tsmc.gamma must have exactly 6 entries, got 7"),
    ("controllers.tsmc.gamma", [0.016, 0.016, 0.0, 0.016, 0.016, 0.016], "controllers.tsmc.gamma[2] must be in (0, 1e+09]"),
    ("controllers.tsmc.gamma", 0.016, "controllers.tsmc.gamma must be a list of 6 numbers"),
    ("controllers.tsmc.k_h", [1, 1, 1, 5, 5, -5], "controllers.tsmc.k_h[5] must be in (0, 1e+09]"),
    ("controllers.tsmc.k_h", [1, 1, 1], "controllers.tsmc.k_h must have exactly 6 entries"),
    ("controllers.tsmc.epsilon", 0.0, "controllers.tsmc.epsilon must be in (0, 1e+09]"),
    ("controllers.tsmc.delta", 0.0, "controllers.tsmc.delta must be in (0, 1)"),
    ("controllers.tsmc.delta", -1e-6, "controllers.tsmc.delta must be in (0, 1)"),
    # AVFTC gains
    ("controllers.avftc.r", 1.5, "controllers.avftc.r must be in (0, 1)"),
    ("controllers.avftc.r", -0.5, "controllers.avftc.r must be in (0, 1)"),
    ("controllers.avftc.gamma", [0.016, -1, 0.016, 0.016, 0.016, 0.016], "controllers.avftc.gamma[1] must be in (0, 1e+09]"),
    ("controllers.avftc.gamma", _SIX[:3], "controllers.avftc.gamma must have exactly 6 entries"),
    ("controllers.avftc.p", [0.0] * 6, "controllers.avftc.p[0] must be in (0, 1e+09]"),
    ("controllers.avftc.p", _SIX * 2, "controllers.avftc.p must have exactly 6 entries, got 12"),
    ("controllers.avftc.l", [1, 1, 1, 5, 5, 0], "controllers.avftc.l[5] must be in (0, 1e+09]"),
    ("controllers.avftc.l", [1, 1, 1, 5, 5], "controllers.avftc.l must have exactly 6 entries"),
    ("controllers.avftc.rho", 1.0, "controllers.avftc.rho must be in (1, 1e+09], got 1.0"),
    ("controllers.avftc.rho", 0.5, "controllers.avftc.rho must be in (1, 1e+09]"),
    ("controllers.avftc.rho1", 0.0, "controllers.avftc.rho1 must be in (0, 1e+09]"),
    ("controllers.avftc.rho2", -0.1, "controllers.avftc.rho2 must be in (0, 1e+09]"),
    ("controllers.avftc.epsilon", 0.0, "controllers.avftc.epsilon must be in (0, 1e+09]"),
    ("controllers.avftc.k1_0", 0.0, "controllers.avftc.k1_0 must be in (0, 1e+09]"),
    ("controllers.avftc.k2_0", -50.0, "controllers.avftc.k2_0 must be in (0, 1e+09]"),
    ("controllers.avftc.c1_0", 0.0, "controllers.avftc.c1_0 must be in (0, 1e+09]"),
    ("controllers.avftc.c2_0", -1.5e-5, "controllers.avftc.c2_0 must be in (0, 1e+09]"),
    ("controllers.avftc.estimate_limit", 0.0, "controllers.avftc.estimate_limit must be in (0, 1e+300]"),
    ("controllers.avftc.rho", "forty", "controllers.avftc.rho must be a number"),
    # enums
    ("controllers.avftc.boundary_layer", "smooth", "controllers.avftc.boundary_layer must be one of 'corless_leitmann', 'literal'"),
    ("controllers.avftc.boundary_layer", 1, "controllers.avftc.boundary_layer must be one of"),
    ("controllers.avftc.adaptation_regressor", "eta", "controllers.avftc.adaptation_regressor must be one of 'xi', 'psi'"),
    ("controllers.gamma_schedule.mode", "linear", "controllers.gamma_schedule.mode must be one of 'inverse_tf', 'fixed'"),
    ("controllers.gamma_schedule.t_ref", 0.0, "controllers.gamma_schedule.t_ref must be in (0, 1e+07]"),
    # unknown keys at any level
    ("nosuch", 1, "unknown key 'nosuch' (allowed keys at top level: name, constants"),
    ("follower.mas", 1.0, "unknown key 'follower.mas' (allowed keys under 'follower': mass_nominal, inertia_nominal"),
    ("leader.orbit.w", 0.0, "unknown key 'leader.orbit.w' (allowed keys under 'leader.orbit': a, e, i_deg"),
    ("controllers.avftc.rho3", 0.1, "unknown key 'controllers.avftc.rho3'"),
    ("controllers.pid", {}, "unknown key 'controllers.pid' (allowed keys under 'controllers': tsmc, avftc, mpc, gamma_schedule)"),
    # wrong types / shapes of sections and vectors
    ("integration", 5, "integration must be a mapping"),
    ("controllers.tsmc", [1, 2], "controllers.tsmc must be a mapping"),
    ("name", 5, "name must be a non-empty string"),
    ("name", "", "name must be a non-empty string"),
    ("target.position", [0.0, 5.0], "target.position must have exactly 3 entries, got 2"),
    ("target.position", "origin", "target.position must be a list of 3 numbers"),
    ("target.position", [0.0, "five", 0.0], "target.position[1] must be a number"),
    ("initial_relative.velocity", [1.0, 2.0, 3.0, 4.0], "initial_relative.velocity must have exactly 3 entries"),
    ("initial_relative.angular_velocity", [0.0, float("inf"), 0.0], "initial_relative.angular_velocity[1] must be finite"),
    ("initial_relative.position", [500.0, 500.0], "initial_relative.position must have exactly 3 entries"),
    ("initial_relative.attitude_axis", [0.0, 0.0, 0.0], "initial_relative.attitude_axis must be a nonzero vector"),
    ("initial_relative.attitude_axis", [1.0, 1.0], "initial_relative.attitude_axis must have exactly 3 entries"),
    ("initial_relative.attitude_angle_deg", 200.0, "initial_relative.attitude_angle_deg must be in [0, 180]"),
    ("leader.attitude_rotvec", [0.0, 0.0], "leader.attitude_rotvec must have exactly 3 entries"),
    ("leader.angular_velocity", "fast", "leader.angular_velocity must be 'auto' or a list of 3 numbers"),
    ("leader.angular_velocity", [0.0, 0.0], "leader.angular_velocity must have exactly 3 entries"),
]


@pytest.mark.parametrize("path, bad, expected", INVALID, ids=[f"{p}={b!r}" for p, b, _ in INVALID])
def test_invalid_value_raises(path, bad, expected):
    d = _set_path(copy.deepcopy(_tf600_dict()), path, bad)
    with pytest.raises(ConfigError) as info:
        _build(d)
    msg = str(info.value)
    assert expected in msg
    # the message names the dotted path (cross-field checks name the section)
    assert path in msg or path.rsplit(".", 1)[0] in msg or "leader.orbit" in msg


# unknown keys are rejected earlier as unknown override paths (tested above)
_VIA_OVERRIDE = [c for c in INVALID if "unknown key" not in c[2]][::5]


@pytest.mark.parametrize("path, bad, expected", _VIA_OVERRIDE)
def test_invalid_value_via_override(path, bad, expected):
    with pytest.raises(ConfigError) as info:
        check_scenario(load_scenario("paper_tf600", {path: bad}))
    if not path.startswith("controllers"):  # the file is named where the file is read
        assert "paper_tf600.yaml with overrides" in str(info.value)
    assert expected in str(info.value)


def test_true_inertia_checked_after_factor():
    """An element-wise factor can make the true inertia asymmetric or indefinite."""
    d = _tf600_dict()
    d["follower"]["inertia_nominal"] = [[4.85, 1.0, 0.0], [1.0, 4.76, 0.0], [0.0, 0.0, 5.10]]
    assert scenario_from_dict(d).follower.inertia_true[0, 1] == pytest.approx(1.3)
    d["follower"]["inertia_factor"] = [[1.3, 1.1, 1.3], [1.3, 1.3, 1.3], [1.3, 1.3, 1.3]]
    with pytest.raises(ConfigError, match=r"follower.inertia_factor \(true inertia = .*\) must be symmetric"):
        scenario_from_dict(d)
    d["follower"]["inertia_factor"] = [[0.2, 5.0, 1.0], [5.0, 0.2, 1.0], [1.0, 1.0, 1.0]]
    with pytest.raises(ConfigError, match=r"follower.inertia_factor .* must be positive definite"):
        scenario_from_dict(d)


def test_config_error_is_value_error():
    assert issubclass(ConfigError, ValueError)


# ------------------------------------------------------------------ issue 20
def test_a_scenario_with_controller_settings_pickles_and_copies():
    import pickle
    s = load_scenario("paper_tf600", {"controllers.avftc.rho": 20.0,
                                      "controllers.avftc.l": [1, 2, 3, 4, 5, 6]})
    for twin in (pickle.loads(pickle.dumps(s)), copy.deepcopy(s), copy.copy(s)):
        assert twin == s and hash(twin) == hash(s)
        assert twin.controllers["avftc"]["l"] == (1, 2, 3, 4, 5, 6)


def test_the_disturbance_periods_are_scenario_fields():
    from prox_env.physics.dynamics import DISTURBANCE_PERIOD_FAST, DISTURBANCE_PERIOD_SLOW
    from prox_env.physics.reference import disturbance_ref
    from prox_env.scenario.derived import pack_params
    from prox_env.physics.layout import P_DIST_PERIOD_FAST, P_DIST_PERIOD_SLOW
    s = default_scenario()
    assert (s.disturbance.period_fast_s, s.disturbance.period_slow_s) == \
        (DISTURBANCE_PERIOD_FAST, DISTURBANCE_PERIOD_SLOW) == (125.0, 200.0)
    t = apply_overrides(s, {"disturbance.period_fast_s": 60.0})
    p = pack_params(t, follower_inertia=t.follower.inertia_true,
                    follower_mass=t.follower.mass_true, disturbance_phase=0.0)
    assert (p[P_DIST_PERIOD_FAST], p[P_DIST_PERIOD_SLOW]) == (60.0, 200.0)
    from prox_env.physics.dynamics import follower_wrench
    w = np.array(follower_wrench(17.0, np.zeros(6), p))
    np.testing.assert_allclose(w, t.disturbance.scale * disturbance_ref(17.0, 60.0, 200.0),
                               rtol=1e-14)
    with pytest.raises(ConfigError, match="disturbance.period_slow_s must be in"):
        apply_overrides(s, {"disturbance.period_slow_s": 0.0})
