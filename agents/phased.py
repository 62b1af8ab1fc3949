"""A guidance agent of two networks: one flies the approach, a residual agent the capture.

The guidance env (``prox_env/ProxOpsGuidance-v1``) flies, after capture, the residual law
of ``ProxOpsResidual-v1``: the base law plus ``action_scale`` × the filtered action. An
agent trained on that env (the shipped ``residual``) can therefore fly the capture phase of
a guidance episode as it flies its own: it sees the first entries of the guidance
observation (its own 25 of the 31; the guidance env appends the phase, the time left, t_f
and the leader's rate), and its action means there what it means in its env.

A run or model folder with a ``capture/`` subfolder (a shipped agent's policy files and
``env_spec.json``: ``python -m prox_env.agents.ship RUN DEST --final --capture
agents/models/residual``) is such a pair: :class:`PhasedPolicy` gives the approach
network's action while the observation's phase entry is 0 and the capture network's from
the first step it is 1 (the env's capture is for good). :func:`check_capture_agent`
refuses a capture agent trained on another action path or observation, with one line.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: The observation entry of the guidance env that says the capture phase has begun
#: (:class:`~prox_env.envs.env_setup.GuidanceOptions`; 1 from capture on).
PHASE_ENTRY = "phase clip=2"
#: The subfolder of a guidance agent's folder that holds its capture agent.
CAPTURE_FOLDER = "capture"
#: Entries of :func:`~prox_env.agents.demos.interface_of` that are the task's timing (the
#: control period and the RK4 step), not the action path: a capture agent flies a task at
#: another control period (the robustness variants "control period 0.5 s" / "2 s") as the
#: same agent flies it alone (``prox-env robustness --policy residual``: the task's period,
#: the agent's action path), so :func:`check_capture_agent` does not compare them.
TASK_TIMING_KEYS = ("control_period", "dt")


def _interface_of_spec(record: dict, name: str) -> dict:
    """:func:`~prox_env.agents.demos.interface_of` of the env an env_spec.json record
    names (its id and interface arguments). The record is untrusted input: its id must be
    a registered prox_env id (:func:`~prox_env.agents.envs.check_task_id`; a
    ``module:Env`` id would import a module) and only the interface keys
    (:data:`~prox_env.agents.envs.INTERFACE_KEYS`) and ``control_period`` are passed on."""
    import gymnasium as gym

    import prox_env  # noqa: F401  (registers the ids)

    from .demos import interface_of
    from .envs import INTERFACE_KEYS, check_task_id
    env_id = check_task_id(record.get("env_id"), f"capture agent {name}: env_spec.json env_id")
    interface, env_kwargs = record.get("interface") or {}, record.get("env_kwargs") or {}
    if not isinstance(interface, dict) or not isinstance(env_kwargs, dict):
        raise ValueError(f"capture agent {name}: env_spec.json's interface and env_kwargs "
                         "must be mappings")
    kwargs = {k: v for k, v in interface.items() if k in INTERFACE_KEYS}
    if "control_period" in env_kwargs:
        kwargs["control_period"] = env_kwargs["control_period"]
    env = gym.make(env_id, **kwargs)
    try:
        return interface_of(env.unwrapped.setup)
    finally:
        env.close()


def check_capture_agent(name: str, own_layout: list[str], own_interface: dict,
                        layout: list[str], interface: dict) -> tuple[int, int]:
    """(observation entries the capture agent sees, index of the phase entry), or a
    ValueError naming ``name``: the env's observation ``layout`` must hold the phase entry
    and start with the capture agent's ``own_layout``, and the env's ``interface``
    (:func:`~prox_env.agents.demos.interface_of`) must be the capture agent's
    (``own_interface``) in every option but ``guidance`` and the task's timing
    (:data:`TASK_TIMING_KEYS`)."""
    if PHASE_ENTRY not in layout:
        raise ValueError(f"capture agent {name}: the env has no capture phase in its "
                         f"observation (a guidance env's '{PHASE_ENTRY}')")
    own = list(own_layout or [])
    if not own or layout[:len(own)] != own:
        raise ValueError(f"capture agent {name}: its observation layout ({len(own)} entries) "
                         f"is not the first entries of the env's")
    diff = [k for k in interface if k != "guidance" and k not in TASK_TIMING_KEYS
            and interface[k] != own_interface.get(k)]
    if diff:
        raise ValueError(f"capture agent {name}: trained on another action path: "
                         + ", ".join(f"{k} {own_interface.get(k)!r} (this env: "
                                     f"{interface[k]!r})" for k in diff))
    return len(own), layout.index(PHASE_ENTRY)


class PhasedPolicy:
    """The approach network's action until capture, the capture network's from then on
    (module docstring); SB3's ``predict`` on one observation or a batch."""

    def __init__(self, approach, capture, capture_entries: int, phase_index: int,
                 name: str = ""):
        self.approach, self.capture, self.name = approach, capture, name
        self.capture_entries, self.phase_index = int(capture_entries), int(phase_index)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """Each row's action from the network of its phase."""
        obs = np.asarray(observation, dtype=np.float32)
        single = obs.ndim == 1
        batch = obs[None, :] if single else obs
        action = np.array(self.approach.predict(batch, deterministic=deterministic)[0],
                          dtype=np.float32)
        captured = batch[:, self.phase_index] > 0.5
        if captured.any():
            action[captured] = self.capture.predict(batch[captured][:, :self.capture_entries],
                                                    deterministic=deterministic)[0]
        return (action[0] if single else action), state


def capture_folder(model_path) -> Path | None:
    """The ``capture/`` folder of a model folder (or beside a model file), if it holds a
    capture agent."""
    path = Path(model_path)
    sub = (path if path.is_dir() else path.parent) / CAPTURE_FOLDER
    return sub if (sub / "policy.json").is_file() else None


def load_capture_agent(folder, env, name: str):
    """(the capture agent of ``folder`` as an :class:`~prox_env.agents.policies.SB3Policy`,
    the observation entries it sees, the index of the phase entry), checked against
    ``env`` (a single env or a native vector env) by :func:`check_capture_agent`."""
    from prox_env.files import read_json

    from .demos import interface_of
    from .envs import _prox_env_of, observation_layout_of
    from .policies import SB3Policy, load_model, saved_algo
    folder = Path(folder)
    record = read_json(folder / "env_spec.json")
    if not isinstance(record, dict) or not isinstance(record.get("env_id"), str):
        raise ValueError(f"capture agent {folder}: its env_spec.json names no env id")
    entries, phase = check_capture_agent(str(folder), record.get("observation_layout"),
                                         _interface_of_spec(record, str(folder)),
                                         observation_layout_of(env),
                                         interface_of(_prox_env_of(env).setup))
    algo = saved_algo(folder / "policy.json")
    model, stats = load_model(algo, folder)
    return SB3Policy(model, stats, name=f"{name} (capture)"), entries, phase


def phased_or_plain(policy, model_path, env, name: str):
    """``policy`` (an :class:`~prox_env.agents.policies.SB3Policy`) itself, or, when its
    folder holds a capture agent, the :class:`PhasedPolicy` of the two (checked against
    ``env``, the env it flies: a single env or a native vector env)."""
    folder = capture_folder(model_path)
    if folder is None:
        return policy
    capture, entries, phase = load_capture_agent(folder, env, name)
    return PhasedPolicy(policy, capture, entries, phase, name=name)
