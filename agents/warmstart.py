"""Warm start of a policy from demonstrations (Minari datasets of ``prox-env demos``).

The config's ``warm_start`` section (:class:`~prox_env.agents.config.AgentConfig`)::

    warm_start:
      datasets: [demos/prox_env/ProxOpsGuidance-v1/avftc-v0]   # dataset folders
      epochs: 20            # passes over the demonstrations
      batch_size: 1024
      learning_rate: 1.0e-3
      value: true           # PPO: also fit the value function to the demos' returns
      log_std: -3.0         # then set the exploration log std (null: leave it)
      capture_expert: residual   # guidance env: an agent labels the capture phase

Before the first training step :func:`warm_start` (1) feeds every demonstration
observation into the training env's observation normalisation (so the statistics start
from the states the policy will see first), (2) behaviour-clones the actor: for PPO the
Gaussian mean is regressed on the demonstrated action (MSE); for SAC / TQC / RLPD the
squashed mean action likewise; the target is the expert's label where a dataset has one
(``prox-env demos --expert``: DAgger), else the action flown; (3) for PPO with ``value:
true``, regresses the value head on the discounted return of the demonstrations with the
algorithm's γ (truncated at the episode's end: the observation holds the time left, so the
end is part of the state); (4) with ``log_std``, sets the exploration noise (PPO's log std,
SAC's log-std head) to that value, so that a cloned policy does not start exploring with
the initial noise (SAC's log-std head gives σ ≈ 1). With ``capture_expert`` (the guidance
env), the targets of the states in the capture phase are that agent's actions instead
(:func:`capture_expert_labels`: a residual agent on the same residual law), so one network
flies the approach as the demonstrations do and the capture as the residual agent does. The demonstrations must have been
recorded on the training env's action space, observation layout and control period
(checked); their rewards are replayed on the training env's reward weights
(:func:`~prox_env.agents.demos.demo_transitions`), so the value targets are the training
reward's whatever reward the demos were recorded with.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: The keys of ``warm_start`` and their defaults.
WARM_START_DEFAULTS = {"datasets": None, "epochs": 20, "batch_size": 1024,
                       "learning_rate": 1e-3, "value": True, "log_std": None,
                       "capture_expert": None}

#: Range of ``warm_start.log_std``, the exploration log standard deviation set after cloning.
LOG_STD_RANGE = (-20.0, 2.0)


def check_warm_start(spec: dict) -> None:
    """Validate a ``warm_start`` mapping (keys, types, ranges), naming the bad key."""
    from .config import AgentConfigError
    if not isinstance(spec, dict):
        raise AgentConfigError(f"warm_start must be a mapping, got {spec!r}")
    unknown = sorted(set(spec) - set(WARM_START_DEFAULTS))
    if unknown:
        raise AgentConfigError(f"warm_start: unknown key(s) {', '.join(unknown)}; allowed: "
                               f"{', '.join(WARM_START_DEFAULTS)}")
    ds = spec.get("datasets")
    if not isinstance(ds, list) or not ds or not all(isinstance(d, str) and d for d in ds):
        raise AgentConfigError(f"warm_start.datasets must be a non-empty list of dataset "
                               f"folders, got {ds!r}")
    for key, lo, hi in (("epochs", 0, 10_000), ("batch_size", 1, 1_000_000)):
        v = spec.get(key, WARM_START_DEFAULTS[key])
        if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
            raise AgentConfigError(f"warm_start.{key} must be an integer in [{lo}, {hi}], "
                                   f"got {v!r}")
    lr = spec.get("learning_rate", WARM_START_DEFAULTS["learning_rate"])
    if not isinstance(lr, (int, float)) or isinstance(lr, bool) or not 0.0 < lr <= 1.0:
        raise AgentConfigError(f"warm_start.learning_rate must be in (0, 1], got {lr!r}")
    ls = spec.get("log_std")
    if ls is not None and (not isinstance(ls, (int, float)) or isinstance(ls, bool)
                           or not LOG_STD_RANGE[0] <= ls <= LOG_STD_RANGE[1]):
        raise AgentConfigError(f"warm_start.log_std must be null or a number in "
                               f"[{LOG_STD_RANGE[0]:g}, {LOG_STD_RANGE[1]:g}], got {ls!r}")
    ce = spec.get("capture_expert")
    if ce is not None and (not isinstance(ce, str) or not ce.strip()):
        raise AgentConfigError(f"warm_start.capture_expert must be null or a policy spec (a "
                               f"shipped agent's name or ALGO:PATH), got {ce!r}")
    if spec.get("value", True) not in (True, False):
        raise AgentConfigError(f"warm_start.value must be true or false, got {spec['value']!r}")


def demo_arrays(datasets, gamma: float, setup=None, observation_shape=None):
    """(observations (N, d), target actions (N, 6), discounted returns (N,), episodes,
    metadata) of every step of the datasets (the observation before each action). The
    target action is the expert's label where a dataset has one (DAgger, ``prox-env demos
    --expert``), else the action flown; with ``setup`` (the training env's) the rewards
    are replayed on its reward (:func:`~prox_env.agents.demos.demo_transitions`)."""
    from .demos import demo_transitions, load_demos
    tr = demo_transitions(datasets, setup, observation_shape=observation_shape)
    ret = np.empty(len(tr), dtype=float)
    acc = 0.0
    for t in range(len(tr) - 1, -1, -1):  # truncated at each episode's end
        acc = float(tr.rewards[t]) + (0.0 if tr.dones[t] else gamma * acc)
        ret[t] = acc
    meta = [dict(load_demos(Path(p)).storage.metadata) for p in datasets]
    return tr.observations, tr.expert_actions, ret, tr.episodes, meta


def capture_expert_labels(spec: str, train_env, obs: np.ndarray):
    """(targets, mask): the actions of the agent ``spec`` (a shipped agent's name or
    ALGO:PATH) on the observations ``obs`` of the guidance training env that lie in the
    capture phase (``mask``: their rows), for ``warm_start.capture_expert``.

    After capture the guidance env flies the residual law of ``ProxOpsResidual-v1`` (base
    law + ``action_scale`` × the filtered action), so an agent trained on that env can label
    those states: it must have been trained on the same action path (every interface
    option but ``guidance`` equal: :func:`~prox_env.agents.demos.interface_of`) and on an
    observation layout that is the first entries of the training env's (the residual
    env's 25 of the guidance env's 31); it sees those entries. Anything else is refused
    with one line."""
    import gymnasium as gym

    from .demos import interface_of, training_env_setup
    from .envs import observation_layout_of
    from .phased import check_capture_agent
    from .policies import Policy
    expert = Policy.parse(spec)
    if not expert.is_agent:
        raise ValueError(f"capture_expert {spec}: not a trained agent (a controller's action "
                         f"is not a residual)")
    layout = observation_layout_of(train_env)
    env = gym.make(expert.env_id, **(expert.interface or {}))
    try:
        entries, phase = check_capture_agent(spec, observation_layout_of(env),
                                             interface_of(env.unwrapped.setup), layout,
                                             interface_of(training_env_setup(train_env)))
        mask = obs[:, phase] > 0.5
        policy = expert.single(env)
        targets = np.empty((int(mask.sum()), 6), dtype=np.float32)
        rows = obs[mask][:, :entries]
        for i in range(0, len(rows), 4096):
            targets[i:i + 4096] = policy.predict(rows[i:i + 4096], deterministic=True)[0]
    finally:
        env.close()
    return targets, mask


def _set_log_std(policy, value: float) -> None:
    """Make the policy's exploration log standard deviation ``value`` in every state: PPO's
    state-independent ``log_std``; SAC's state-dependent head (weights 0, bias ``value``)."""
    import torch
    with torch.no_grad():
        if hasattr(policy, "value_net"):
            policy.log_std.fill_(value)
        else:
            head = policy.actor.log_std
            head.weight.zero_()
            head.bias.fill_(value)


def _normalized(train_env, obs: np.ndarray) -> np.ndarray:
    from stable_baselines3.common.vec_env import VecNormalize
    if isinstance(train_env, VecNormalize) and train_env.norm_obs:
        train_env.obs_rms.update(obs)
        return train_env.normalize_obs(obs).astype(np.float32)
    return obs


def warm_start(model, train_env, spec: dict, *, seed: int = 0, log=print) -> dict:
    """Behaviour-clone ``model``'s actor (and PPO's value) on the demonstrations of
    ``spec`` (module docstring); returns a summary (losses before / after, samples)."""
    import torch
    spec = {**WARM_START_DEFAULTS, **spec}
    gamma = float(getattr(model, "gamma", 0.99))
    from .demos import training_env_setup
    try:
        setup = training_env_setup(train_env)
    except ValueError:  # not a prox_env env: the recorded rewards
        setup = None
    try:
        obs, act, ret, episodes, _ = demo_arrays(spec["datasets"], gamma, setup,
                                                 observation_shape=model.observation_space.shape)
    except ValueError as exc:
        raise ValueError(f"warm_start: {exc}") from None
    relabelled = 0
    if spec["capture_expert"]:
        try:
            targets, mask = capture_expert_labels(spec["capture_expert"], train_env, obs)
        except ValueError as exc:
            raise ValueError(f"warm_start: {exc}") from None
        act = np.array(act, dtype=np.float32)
        act[mask] = targets
        relabelled = int(mask.sum())
    x = torch.as_tensor(_normalized(train_env, obs))
    y = torch.as_tensor(np.clip(act, -1.0, 1.0))
    g = torch.as_tensor(ret, dtype=torch.float32)
    policy = model.policy
    is_ppo = hasattr(policy, "value_net")

    def predict(batch):
        if is_ppo:
            features = policy.extract_features(batch, policy.pi_features_extractor)
            latent_pi, latent_vf = policy.mlp_extractor(features)
            return policy.action_net(latent_pi), policy.value_net(latent_vf).squeeze(-1)
        mean, _, _ = policy.actor.get_action_dist_params(batch)
        return torch.tanh(mean), None

    params = list(policy.parameters()) if is_ppo else list(policy.actor.parameters())
    opt = torch.optim.Adam(params, lr=float(spec["learning_rate"]))
    scale = float(g.abs().mean().clamp(min=1.0))  # the value loss in units of the returns
    gen = torch.Generator().manual_seed(seed)
    fit_value = is_ppo and bool(spec["value"])

    def losses():
        with torch.no_grad():
            mean, value = predict(x)
            out = {"action_mse": float(((mean - y) ** 2).mean())}
            if fit_value:
                out["value_rmse"] = float(((value - g) ** 2).mean().sqrt())
            return out

    before = losses()
    n, bs = len(x), int(spec["batch_size"])
    for _ in range(int(spec["epochs"])):
        perm = torch.randperm(n, generator=gen)
        for i in range(0, n, bs):
            idx = perm[i:i + bs]
            mean, value = predict(x[idx])
            loss = ((mean - y[idx]) ** 2).mean()
            if fit_value:
                loss = loss + (((value - g[idx]) / scale) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
    after = losses()
    if spec["log_std"] is not None:
        _set_log_std(policy, float(spec["log_std"]))
    summary = {"samples": n, "episodes": episodes, "before": before, "after": after,
               "datasets": list(spec["datasets"]), "log_std": spec["log_std"]}
    if spec["capture_expert"]:
        summary.update(capture_expert=spec["capture_expert"], capture_relabelled=relabelled)
    log(f"warm start: {episodes} demonstration episodes ({n:,} steps"
        + (f", {relabelled:,} after capture labelled by {spec['capture_expert']}"
           if spec["capture_expert"] else "") + "); action MSE "
        f"{before['action_mse']:.4g} -> {after['action_mse']:.4g}"
        + (f", value RMSE {before['value_rmse']:.4g} -> {after['value_rmse']:.4g}"
           if fit_value else ""))
    return summary


# --------------------------------------------------------------------------------------
# Behaviour cloning alone, as a run folder that prox-env train --resume continues
# --------------------------------------------------------------------------------------


def clone(config, out, *, force: bool = False, log=print):
    """Build the model of ``config`` (an agent config path or packaged name) as ``prox-env
    train`` would, warm-start it from the config's ``warm_start`` section and save it in
    ``out`` as a run folder at 0 steps, each file written atomically: ``model.zip``, the
    policy files (``policy.safetensors``, ``policy.json``: what ``evaluate`` loads),
    ``vecnormalize.json`` (and ``.pkl``), ``config.yaml``, ``env_spec.json``,
    ``training.json`` (with the warm start's losses and wall time).
    ``prox-env evaluate --policy ALGO:OUT`` scores it, ``prox-env demos --policy ALGO:OUT
    --expert mpc`` labels its states (DAgger), ``prox-env train --resume OUT --out NEW``
    trains on from it."""
    import time

    import torch
    import yaml

    from prox_env import files

    from .config import algo_class, load_agent_config, resolve_policy_kwargs
    from .envs import env_spec_record, make_training_env
    from .train import _seed_everything, prepare_out, save_model_files, with_progress_discount
    start = time.perf_counter()
    cfg = load_agent_config(config)
    if cfg.warm_start is None:
        from .config import AgentConfigError
        raise AgentConfigError(f"{config}: no warm_start section to clone from")
    cfg = with_progress_discount(cfg)
    out, _ = prepare_out(cfg.algo, out, force=force)
    torch.set_num_threads(cfg.torch_threads)
    _seed_everything(cfg.seed)
    env = make_training_env(cfg)
    try:
        model = algo_class(cfg.algo)(cfg.policy, env,
                                     policy_kwargs=resolve_policy_kwargs(cfg.policy_kwargs),
                                     seed=cfg.seed, device="cpu", **cfg.hyperparams)
        summary = warm_start(model, env, cfg.warm_start, seed=cfg.seed, log=log)
        wall = time.perf_counter() - start
        files.write_text(out / "config.yaml", yaml.safe_dump(cfg.to_zoo(), sort_keys=False))
        files.write_json(out / "env_spec.json", env_spec_record(cfg.env_id, cfg.env_kwargs))
        # main's run-folder format: model.zip, vecnormalize.json (+ .pkl for SB3 / rl-zoo)
        # and the policy files (policy.safetensors + policy.json) that evaluate loads
        save_model_files(model, env, out, "model.zip", "vecnormalize", cfg.algo, policy=True)
        info = {"algo": cfg.algo, "timesteps": 0, "wall_time_s": 0.0, "segments": [],
                "demonstration_warm_start": {**summary, "wall_time_s": wall},
                "cloned_by": "prox_env.agents.warmstart"}
        files.write_json(out / "training.json", info)
    finally:
        env.close()
    return out


def main(argv=None) -> int:
    """``python -m prox_env.agents.warmstart --config NAME_OR_PATH --out DIR [--force]``."""
    import argparse
    parser = argparse.ArgumentParser(
        description="behaviour cloning of an agent config's warm_start, saved as a run folder")
    parser.add_argument("--config", required=True, help="agent config (path or packaged name)")
    parser.add_argument("--out", required=True, help="new or empty run folder")
    parser.add_argument("--force", action="store_true", help="delete a previous run in --out")
    args = parser.parse_args(argv)
    print(f"cloned into {clone(args.config, args.out, force=args.force)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
