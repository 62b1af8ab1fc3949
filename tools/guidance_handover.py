"""Where a guidance policy hands over: per episode, the hand-over time, ||a|| and
||nu_tilde|| there, whether it was forced (t_f - capture_lead_s) or by a rule before it
(the capture ball or the brake hand-over), and how the episode ended.

Usage (from the repository root)::

    python tools/guidance_handover.py POLICY SEED EPISODES [ENV_KWARGS_JSON] [TASK_ID]

e.g. ``python tools/guidance_handover.py guidance 2000000 30 '{"guidance":
{"capture_brake_fraction": 0.8}}'``. A controller (``mpc``) flies through the guidance
action path (``prox_env.agents.demos.controller_action``: its force until capture, zero
after), so ``mpc`` with ``{"scenario_overrides": {"controllers.mpc.arrival_lead_s": 250}}``
shows how a teacher planned to arrive earlier meets the capture condition. Prints one JSON
line per episode, then a summary line starting with ``#``. Use analysis seeds (2,000,000+).
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np


def main(argv: list[str]) -> int:
    """Fly the episodes and print their hand-over records (module docstring)."""
    import prox_env  # noqa: F401  (registers the ids)
    from prox_env.agents.demos import controller_action
    from prox_env.agents.policies import Policy
    from prox_env.task.observation import OBS_SIZE

    if len(argv) not in (3, 4, 5):
        print("usage: " + __doc__.split("\n\n")[2].strip(), file=sys.stderr)
        return 2
    spec, seed0, n = argv[0], int(argv[1]), int(argv[2])
    kwargs = json.loads(argv[3]) if len(argv) > 3 else {}
    task = argv[4] if len(argv) > 4 else "prox_env/ProxOpsGuidance-v1"
    policy = Policy.parse(spec)
    env = policy.make_env(task, kwargs)
    flown = policy.single(env)
    lead = env.unwrapped.setup.options.guidance.capture_lead_s
    phase = OBS_SIZE + 12  # the observation's phase entry
    rows, start_s = [], time.time()
    for k in range(n):
        obs, info = env.reset(seed=seed0 + k)
        tf = float(env.unwrapped.scenario.integration.tf)
        start, hand_over = True, None
        while True:
            action, _ = flown.predict(obs, episode_start=np.array([start]), deterministic=True)
            start = False
            if policy.controller is not None:
                action, _ = controller_action(env, obs, action)
            obs, _, term, trunc, info = env.step(np.asarray(action, dtype=np.float32).reshape(6))
            if hand_over is None and obs[phase] != 0.0:
                hand_over = (info["t"], info["pos_err_m"], info["vel_err_mps"])
            if term or trunc:
                break
        forced = hand_over is None or hand_over[0] >= tf - lead - 1e-6
        rows.append(dict(seed=seed0 + k, success=bool(info.get("is_success")),
                         status=info["status"], ho_t=hand_over and hand_over[0],
                         ho_pos=hand_over and hand_over[1], ho_vel=hand_over and hand_over[2],
                         forced=forced, pos=info["pos_err_m"], att=info["att_err_deg"],
                         dv=info["delta_v_mps"], minsep=info["min_separation_m"]))
        print(json.dumps(rows[-1]), flush=True)
    print(f"# {spec} {kwargs}: success {sum(r['success'] for r in rows)}/{n}, collisions "
          f"{sum(r['status'] == 'collision' for r in rows)}, handed over before the forced "
          f"time {sum(not r['forced'] for r in rows)}/{n}, median ||a(t_f)|| "
          f"{np.median([r['pos'] for r in rows]):.4g} m, ||Theta|| "
          f"{np.median([r['att'] for r in rows]):.4g} deg, dv {np.median([r['dv'] for r in rows]):.4g}"
          f" m/s, {time.time() - start_s:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
