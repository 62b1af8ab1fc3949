"""Change the reward weights or a scenario field, and see what it does.

Every env argument is a knob: ``reward_weights`` (the fields of
``prox_env.task.scoring.RewardWeights``), ``scenario_overrides`` (any dotted path of the
scenario schema: ``prox-env scenario`` prints them all, commented), ``control_period``,
``randomization``, ... The same policy is flown on each variant from the same seed, so
the differences are the knob's alone.

    python examples/reward_and_scenario.py

Reward weights change the score, never the flight (AVFTC does not read the reward);
scenario fields change the flight. PROX_ENV_EXAMPLE_BUDGET=tiny flies two of the
variants (what CI runs).
"""

import os

import gymnasium as gym

import prox_env  # noqa: F401 (registers the ids)
from prox_env.baselines import make_controller
from prox_env.envs.policy_adapter import ControllerPolicy
from prox_env.task.scoring import RewardWeights

TINY = os.environ.get("PROX_ENV_EXAMPLE_BUDGET") == "tiny"

VARIANTS = {
    "default": {},
    # effort weighted 10x: the same flight, a lower return (the reward terms are in info)
    "effort weight 1.0": {"reward_weights": {"effort": 1.0}},
    # the Eq. 68-69 disturbance three times stronger
    "disturbance x3": {"scenario_overrides": {"disturbance.scale": 3.0}},
    # weaker thrusters: half the force limit
    "force limit 2.835 N": {"scenario_overrides": {"actuators.force_max": 2.835}},
    # the controller acts every 2 s instead of every 1 s
    "control period 2 s": {"control_period": 2.0},
}


def fly(env_kwargs: dict, controller: str = "avftc") -> dict:
    """One paper-case episode of ``controller``: its return, the effort part of it and
    the final indices."""
    env = gym.make("prox_env/ProxOpsPaper-v0", **env_kwargs)
    policy = ControllerPolicy(make_controller(controller, env.unwrapped.scenario), env)
    obs, info = env.reset(seed=0)
    total = effort = 0.0
    terminated = truncated = False
    while not (terminated or truncated):
        action, _ = policy.predict(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        effort += info["reward_effort"]  # each reward term is in info; they sum to reward
    env.close()
    return {"return": total, "effort part": effort, **info["metrics"]}


def main() -> None:
    w = RewardWeights()  # the benchmark reward's weights
    print("default weights:", {k: getattr(w, k) for k in ("position", "attitude", "velocity",
                                                          "angular_velocity", "effort")})
    names = list(VARIANTS)[:2] if TINY else list(VARIANTS)
    print(f"\n{'variant':<22} {'return':>9} {'effort part':>12} {'‖a(t_f)‖ m':>11} "
          f"{'‖Θ̃(t_f)‖ deg':>13} {'Δv m/s':>8}")
    for name in names:
        r = fly(VARIANTS[name])
        print(f"{name:<22} {r['return']:9.2f} {r['effort part']:12.2f} {r['pos_err_m']:11.4f} "
              f"{r['att_err_deg']:13.4f} {r['delta_v_mps']:8.2f}")


if __name__ == "__main__":
    main()
