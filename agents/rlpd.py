"""Off-policy learning from demonstrations: ``algo: rlpd``, SAC with a demonstration buffer.

RLPD (Ball, Smith, Kostrikov & Levine 2023, "Efficient Online Reinforcement Learning with
Offline Data") on Stable-Baselines3's SAC, plus the warm start of
:mod:`.warmstart` (behaviour-cloned actor) that the previous round's SAC lacked:

* **symmetric sampling**: every batch draws ``demo_ratio`` of its transitions from a fixed
  demonstration buffer (Minari datasets of ``prox-env demos``, replayed on the training
  env so that their rewards are the training reward: :func:`demo_transitions`) and the
  rest from the online replay buffer (:class:`DemoMixReplayBuffer`);
* **LayerNorm critics** (``critic_layer_norm``, a policy keyword): a LayerNorm after each
  hidden linear layer of every Q network, which bounds the Q extrapolation to actions the
  data do not hold;
* **several critic updates per environment step** (SB3's ``gradient_steps`` per
  ``train_freq``) and an ensemble of ``n_critics`` Q networks whose target takes the
  minimum over a random subset of ``critic_subset`` of them (REDQ's target; None: the
  minimum over all, SB3's SAC);
* beyond RLPD: ``offline_steps`` critic updates on the demonstrations alone before the
  first environment step and ``actor_delay_steps`` gradient steps during which the actor
  and the entropy coefficient stay fixed, so that a warm-started actor is first evaluated,
  then improved, instead of being pulled by a random critic; an optional behaviour-cloning
  term ``bc_weight`` · ‖tanh μ(s) − a_demo‖² on the batch's demonstration half in the actor
  loss (0: pure RLPD; ``a_demo`` the expert's label where a DAgger dataset has one, else
  the action flown); and ``random_warmup`` false (the default): the actor acts from the
  first step (SB3 takes uniformly random actions until ``learning_starts``).

The demonstrations are loaded when training starts (not when a model is loaded for
evaluation). They are not in the saved replay buffer: ``replay_buffer.npz``
(``save_replay_buffer``) holds the online transitions only, and a resumed run reads the
demonstrations again from ``demo_datasets`` when its training starts
(:meth:`RLPD.load_demonstrations`), so those dataset folders must still be there. A model
zip read as plain data gets its :class:`DemoMixReplayBuffer` back from its
``replay_buffer_kwargs`` (``_setup_model``).
The saved model is an SB3 SAC zip whose policy class is :class:`RLPDPolicy`
(``--policy rlpd:PATH`` loads it).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import gymnasium as gym
import numpy as np
from stable_baselines3 import SAC
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.policies import ContinuousCritic
from stable_baselines3.common.torch_layers import create_mlp
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.sac.policies import SACPolicy
from torch import nn

from .demos import Transitions, demo_transitions, training_env_setup


class LayerNormCritic(ContinuousCritic):
    """SB3's ContinuousCritic with a LayerNorm after every hidden linear layer (RLPD)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        features_dim = kwargs["features_dim"]
        action_dim = int(np.prod(self.action_space.shape))
        net_arch, activation_fn = kwargs["net_arch"], kwargs.get("activation_fn", nn.ReLU)
        self.q_networks = []
        for idx in range(self.n_critics):
            q_net = nn.Sequential(*create_mlp(features_dim + action_dim, 1, net_arch,
                                              activation_fn, post_linear_modules=[nn.LayerNorm]))
            self.add_module(f"qf{idx}", q_net)  # replaces the plain network of that name
            self.q_networks.append(q_net)


class RLPDPolicy(SACPolicy):
    """SAC's policy with LayerNorm critics (``critic_layer_norm``, default true)."""

    def __init__(self, *args, critic_layer_norm: bool = True, **kwargs):
        self.critic_layer_norm = bool(critic_layer_norm)
        super().__init__(*args, **kwargs)

    def make_critic(self, features_extractor=None) -> ContinuousCritic:
        """The critic: :class:`LayerNormCritic` when ``critic_layer_norm``, else SB3's."""
        if not self.critic_layer_norm:
            return super().make_critic(features_extractor)
        critic_kwargs = self._update_features_extractor(self.critic_kwargs, features_extractor)
        return LayerNormCritic(**critic_kwargs).to(self.device)

    def _get_constructor_parameters(self) -> dict:
        data = super()._get_constructor_parameters()
        data["critic_layer_norm"] = self.critic_layer_norm
        return data


class DemoMixReplayBuffer(ReplayBuffer):
    """SB3's ReplayBuffer of online transitions plus a fixed demonstration buffer:
    :meth:`sample` draws ``round(demo_ratio * batch_size)`` transitions from the
    demonstrations (uniformly, with replacement) and the rest from the online buffer
    (all from the demonstrations while the online buffer is empty). The demonstration
    rows come first in the batch; :attr:`last_demo_count` says how many."""

    def __init__(self, *args, demo_ratio: float = 0.5, **kwargs):
        super().__init__(*args, **kwargs)
        if not isinstance(demo_ratio, (int, float)) or isinstance(demo_ratio, bool) \
                or not 0.0 <= demo_ratio <= 1.0:
            raise ValueError(f"demo_ratio must be a number in [0, 1], got {demo_ratio!r}")
        self.demo_ratio = float(demo_ratio)
        self.demo: Transitions | None = None
        self.last_demo_count = 0
        #: The expert's labels of the last batch's demonstration rows (DAgger datasets: the
        #: expert's action where the flown one was the learner's; else the action flown).
        self.last_demo_expert = None

    def set_demonstrations(self, demo: Transitions) -> None:
        """Hold ``demo`` (its observation and action shapes must be the buffer's)."""
        if demo.observations.shape[1:] != self.obs_shape:
            raise ValueError(f"demonstrations: observation shape {demo.observations.shape[1:]}, "
                             f"the buffer's {self.obs_shape}")
        if demo.actions.shape[1:] != (self.action_dim,):
            raise ValueError(f"demonstrations: action shape {demo.actions.shape[1:]}, "
                             f"the buffer's ({self.action_dim},)")
        self.demo = demo

    def online_size(self) -> int:
        """Transitions in the online buffer."""
        return self.size() * self.n_envs

    def sample(self, batch_size: int, env=None) -> ReplayBufferSamples:
        """A mixed batch (class docstring)."""
        if self.demo is None or len(self.demo) == 0 or self.demo_ratio == 0.0:
            self.last_demo_count = 0
            return super().sample(batch_size, env=env)
        n_demo = batch_size if self.size() == 0 else int(round(self.demo_ratio * batch_size))
        parts = []
        if n_demo:
            parts.append(self._demo_samples(np.random.randint(0, len(self.demo), n_demo), env))
        if batch_size - n_demo:
            parts.append(super().sample(batch_size - n_demo, env=env))
        self.last_demo_count = n_demo
        if len(parts) == 1:
            return parts[0]
        import torch as th
        return ReplayBufferSamples(*(th.cat([getattr(p, f) for p in parts])
                                     if getattr(parts[0], f) is not None else None
                                     for f in ReplayBufferSamples._fields))

    def _demo_samples(self, idx: np.ndarray, env) -> ReplayBufferSamples:
        d = self.demo
        dones = d.dones[idx] * (1.0 - d.timeouts[idx]) if self.handle_timeout_termination \
            else d.dones[idx]
        data = (self._normalize_obs(d.observations[idx], env), d.actions[idx],
                self._normalize_obs(d.next_observations[idx], env), dones.reshape(-1, 1),
                self._normalize_reward(d.rewards[idx].reshape(-1, 1), env))
        fields = tuple(map(self.to_torch, data))
        self.last_demo_expert = self.to_torch(d.expert_actions[idx])
        if len(ReplayBufferSamples._fields) > len(fields):  # SB3's n-step "discounts": None
            fields = fields + (None,) * (len(ReplayBufferSamples._fields) - len(fields))
        return ReplayBufferSamples(*fields)


class RLPD(SAC):
    """SAC with a demonstration buffer (module docstring). Arguments beyond SAC's:

    * ``demo_datasets``: Minari dataset folders (None or empty: plain SAC's buffer);
    * ``demo_ratio`` in [0, 1]: the fraction of each batch drawn from them (RLPD: 0.5);
    * ``critic_subset``: critics the target's minimum is taken over, drawn at random from
      the ``n_critics`` at each update (None: all of them);
    * ``offline_steps`` >= 0: critic updates on the demonstrations before the first
      environment step;
    * ``actor_delay_steps`` >= 0: gradient steps (offline ones included) before the actor and
      the entropy coefficient are first updated;
    * ``bc_weight`` >= 0: weight of the behaviour-cloning term on the demonstration half;
    * ``random_warmup``: SB3's uniformly random actions before ``learning_starts``
      (false: the actor acts from the first step);
    * ``demo_handover`` (:data:`DEMO_HANDOVERS`, capture-option envs only): "recorded"
      replays each demonstration on the env it was recorded on, its hand-over rule
      included; "training" replays it with the training env's hand-over rule (its
      ``guidance`` options: e.g. v1 recordings as ``ProxOpsGuidance-v2``'s brake hand-over
      gives them), so that the demonstration half holds transitions of the MDP trained
      on. The dynamics before a hand-over are the same, and the replay's observation check
      (:func:`option_demo_transitions`) refuses a recording they do not reproduce.
    """

    policy_aliases = {**SAC.policy_aliases, "MlpPolicy": RLPDPolicy}

    def __init__(self, policy, env, *, demo_datasets: list | None = None,
                 demo_ratio: float = 0.5, critic_subset: int | None = None,
                 offline_steps: int = 0, actor_delay_steps: int = 0, bc_weight: float = 0.0,
                 random_warmup: bool = False, demo_handover: str = "recorded", **kwargs):
        if demo_datasets is not None and (not isinstance(demo_datasets, (list, tuple)) or not all(
                isinstance(d, str) and d for d in demo_datasets)):
            raise ValueError(f"demo_datasets must be a list of dataset folders, got "
                             f"{demo_datasets!r}")
        for name, value in (("offline_steps", offline_steps),
                            ("actor_delay_steps", actor_delay_steps)):
            if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value <= 10**8:
                raise ValueError(f"{name} must be an integer in [0, 1e8], got {value!r}")
        if critic_subset is not None and (not isinstance(critic_subset, int)
                                          or isinstance(critic_subset, bool) or critic_subset < 1):
            raise ValueError(f"critic_subset must be an integer >= 1 or null, got "
                             f"{critic_subset!r}")
        if not isinstance(bc_weight, (int, float)) or isinstance(bc_weight, bool) \
                or not 0.0 <= bc_weight <= 1e6:
            raise ValueError(f"bc_weight must be a number in [0, 1e6], got {bc_weight!r}")
        if random_warmup not in (True, False):
            raise ValueError(f"random_warmup must be true or false, got {random_warmup!r}")
        if demo_handover not in DEMO_HANDOVERS:
            raise ValueError(f"demo_handover must be one of {', '.join(DEMO_HANDOVERS)}, got "
                             f"{demo_handover!r}")
        self.demo_handover = demo_handover
        self.demo_datasets = list(demo_datasets or [])
        self.demo_ratio = demo_ratio
        self.critic_subset = critic_subset
        self.offline_steps = offline_steps
        self.actor_delay_steps = actor_delay_steps
        self.bc_weight = float(bc_weight)
        self.random_warmup = random_warmup
        if self.demo_datasets:
            kwargs.setdefault("replay_buffer_class", DemoMixReplayBuffer)
            rb_kwargs = dict(kwargs.get("replay_buffer_kwargs") or {})
            rb_kwargs.setdefault("demo_ratio", demo_ratio)
            kwargs["replay_buffer_kwargs"] = rb_kwargs
        super().__init__(policy, env, **kwargs)
        n_critics = self.policy_kwargs.get("n_critics", 2)
        if critic_subset is not None and critic_subset > n_critics:
            raise ValueError(f"critic_subset ({critic_subset}) must be <= n_critics "
                             f"({n_critics})")

    def _setup_model(self) -> None:
        # A model zip read as plain data (prox_env.agents.serialization.load_sb3_zip) has
        # its pickled replay_buffer_class reset to None; its replay_buffer_kwargs (plain
        # data) still say whether it mixed in demonstrations (demo_ratio): rebuild the
        # class from them, else SB3's ReplayBuffer is handed demo_ratio and the load fails.
        if self.replay_buffer_class is None and "demo_ratio" in (self.replay_buffer_kwargs
                                                                 or {}):
            self.replay_buffer_class = DemoMixReplayBuffer
        super()._setup_model()

    # ------------------------------------------------------------------ demonstrations
    def load_demonstrations(self) -> Transitions | None:
        """Fill the replay buffer's demonstration part from ``demo_datasets`` (rewards of
        the training env's reward weights), unless it holds them already; on a
        :class:`CaptureOption` env, as that env gives them (:func:`option_demo_transitions`)."""
        buffer = self.replay_buffer
        if not self.demo_datasets or not isinstance(buffer, DemoMixReplayBuffer):
            return None
        if buffer.demo is not None:
            return buffer.demo
        option = capture_option_of(self.env)
        if option is not None:  # the approach's transitions, the capture as one option step
            demo = option_demo_transitions(self.demo_datasets, training_env_setup(self.env),
                                           option[0], option[1],
                                           observation_shape=self.observation_space.shape,
                                           handover=self.demo_handover)
        else:
            demo = demo_transitions(self.demo_datasets, training_env_setup(self.env),
                                    observation_shape=self.observation_space.shape)
        buffer.set_demonstrations(demo)
        if self.verbose:
            print(f"RLPD: {demo.episodes} demonstration episodes ({len(demo):,} transitions)")
        return demo

    def _setup_learn(self, total_timesteps, callback=None, reset_num_timesteps=True,
                     tb_log_name="run", progress_bar=False):
        out = super()._setup_learn(total_timesteps, callback, reset_num_timesteps, tb_log_name,
                                   progress_bar)
        self.load_demonstrations()
        if self.offline_steps and self._n_updates == 0:
            self.train(gradient_steps=self.offline_steps, batch_size=self.batch_size)
        return out

    def _sample_action(self, learning_starts, action_noise=None, n_envs=1):
        if self.random_warmup:
            return super()._sample_action(learning_starts, action_noise, n_envs)
        return super()._sample_action(0, action_noise, n_envs)  # the actor acts at once

    # ------------------------------------------------------------------ the update
    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """SAC's update (SB3's ``SAC.train``) with the critic subset, the actor delay and
        the behaviour-cloning term (class docstring)."""
        import torch as th
        from stable_baselines3.common.utils import polyak_update
        from torch.nn import functional as F

        self.policy.set_training_mode(True)
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        if self.ent_coef_optimizer is not None:
            optimizers += [self.ent_coef_optimizer]
        self._update_learning_rate(optimizers)
        ent_coef_losses, ent_coefs, actor_losses, critic_losses, bc_losses = [], [], [], [], []
        buffer = self.replay_buffer
        for gradient_step in range(gradient_steps):
            replay_data = buffer.sample(batch_size, env=self._vec_normalize_env)
            n_demo = getattr(buffer, "last_demo_count", 0)
            discounts = replay_data.discounts if getattr(replay_data, "discounts", None) \
                is not None else self.gamma
            update_actor = self._n_updates + gradient_step >= self.actor_delay_steps
            if self.use_sde:
                self.actor.reset_noise()
            actions_pi, log_prob = self.actor.action_log_prob(replay_data.observations)
            log_prob = log_prob.reshape(-1, 1)
            ent_coef_loss = None
            if self.ent_coef_optimizer is not None and self.log_ent_coef is not None:
                ent_coef = th.exp(self.log_ent_coef.detach())
                ent_coef_loss = -(self.log_ent_coef
                                  * (log_prob + self.target_entropy).detach()).mean()
                ent_coef_losses.append(ent_coef_loss.item())
            else:
                ent_coef = self.ent_coef_tensor
            ent_coefs.append(ent_coef.item())
            if update_actor and ent_coef_loss is not None:
                self.ent_coef_optimizer.zero_grad()
                ent_coef_loss.backward()
                self.ent_coef_optimizer.step()

            with th.no_grad():
                next_actions, next_log_prob = self.actor.action_log_prob(
                    replay_data.next_observations)
                next_q = th.cat(self.critic_target(replay_data.next_observations, next_actions),
                                dim=1)
                if self.critic_subset is not None and self.critic_subset < next_q.shape[1]:
                    pick = th.randperm(next_q.shape[1])[:self.critic_subset]
                    next_q = next_q[:, pick]
                next_q, _ = th.min(next_q, dim=1, keepdim=True)
                next_q = next_q - ent_coef * next_log_prob.reshape(-1, 1)
                target_q = replay_data.rewards + (1 - replay_data.dones) * discounts * next_q
            current_q = self.critic(replay_data.observations, replay_data.actions)
            critic_loss = 0.5 * sum(F.mse_loss(q, target_q) for q in current_q)
            critic_losses.append(critic_loss.item())
            self.critic.optimizer.zero_grad()
            critic_loss.backward()
            self.critic.optimizer.step()

            if update_actor:
                q_pi = th.cat(self.critic(replay_data.observations, actions_pi), dim=1)
                min_q_pi, _ = th.min(q_pi, dim=1, keepdim=True)
                actor_loss = (ent_coef * log_prob - min_q_pi).mean()
                if self.bc_weight > 0.0 and n_demo > 0:
                    mean, _, _ = self.actor.get_action_dist_params(
                        replay_data.observations[:n_demo])
                    target = getattr(buffer, "last_demo_expert", None)
                    if target is None or len(target) != n_demo:
                        target = replay_data.actions[:n_demo]
                    bc = ((th.tanh(mean) - target) ** 2).sum(-1).mean()
                    bc_losses.append(bc.item())
                    actor_loss = actor_loss + self.bc_weight * bc
                actor_losses.append(actor_loss.item())
                self.actor.optimizer.zero_grad()
                actor_loss.backward()
                self.actor.optimizer.step()
            if gradient_step % self.target_update_interval == 0:
                polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
                polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/ent_coef", np.mean(ent_coefs))
        self.logger.record("train/critic_loss", np.mean(critic_losses))
        if actor_losses:
            self.logger.record("train/actor_loss", np.mean(actor_losses))
        if bc_losses:
            self.logger.record("train/bc_loss", np.mean(bc_losses))
        if ent_coef_losses:
            self.logger.record("train/ent_coef_loss", np.mean(ent_coef_losses))


# ---------------------------------------------------------------------------------------
# The capture phase as an option: the policy flies the approach, a capture agent the rest
# ---------------------------------------------------------------------------------------

#: Observation value above which the guidance env's phase entry says capture has begun
#: (the entry is 0 in the approach and 1 from capture on; :mod:`.phased`).
PHASE_THRESHOLD = 0.5


def capture_agent_folder(spec: str):
    """The folder of a capture agent: ``spec`` itself if it is a folder with a
    ``policy.json``, else the shipped agent of that name (``agents/models/<spec>``);
    a ValueError naming ``spec`` otherwise."""
    from pathlib import Path

    from .policies import SHIPPED_MODELS
    for folder in (Path(spec), SHIPPED_MODELS / str(spec)):
        if (folder / "policy.json").is_file():
            return folder
    raise ValueError(f"capture_option {spec!r}: no agent folder (a folder with policy.json, "
                     f"or a shipped agent's name)")


class CaptureOption(gym.Wrapper):
    """A guidance env whose capture phase is one option (semi-MDP) step.

    The wrapped env's step that enters the capture phase (its observation's phase entry
    turns 1) does not return: the capture agent (``capture``, a residual agent on the
    env's residual law, :func:`~prox_env.agents.phased.load_capture_agent`) flies the
    env from there to the episode's end inside that step, and the step returns the
    episode's last observation, the return ``r_0 + discount r_1 + discount² r_2 + ...``
    of the rest of the episode (``r_0`` the step's own reward) and ``terminated``
    (the episode has ended: nothing follows, so no bootstrap), with ``info`` of the last
    inner step plus ``option_steps`` (the steps the capture agent flew). Steps before
    the capture are the env's. With ``discount`` the learner's γ the critic learns the
    value of the hand-over state under the capture agent; with 1 the return is the
    episode's (evaluation). A Monitor inside the wrapper records the undiscounted
    episode and every step."""

    def __init__(self, env, capture, capture_entries: int, phase_index: int,
                 discount: float, folder: str = ""):
        super().__init__(env)
        if not 0.0 < float(discount) <= 1.0:
            raise ValueError(f"capture option: discount must be in (0, 1], got {discount!r}")
        self.capture, self.capture_entries = capture, int(capture_entries)
        self.phase_index, self.discount = int(phase_index), float(discount)
        self.capture_folder = str(folder)

    def step(self, action):
        """The env's step, or from the capture on the option step (class docstring)."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated or truncated or obs[self.phase_index] <= PHASE_THRESHOLD:
            return obs, reward, terminated, truncated, info
        total, weight, steps = float(reward), 1.0, 0
        while not (terminated or truncated):
            act, _ = self.capture.predict(obs[:self.capture_entries], deterministic=True)
            obs, reward, terminated, truncated, info = self.env.step(act)
            weight *= self.discount
            total += weight * float(reward)
            steps += 1
        info = {**info, "option_steps": steps}
        return obs, total, True, False, info


def wrap_capture_option(env, spec: str, discount: float):
    """``env`` (a guidance env, possibly under a Monitor) in a :class:`CaptureOption`
    with the capture agent of ``spec`` (:func:`capture_agent_folder`)."""
    from .phased import load_capture_agent
    folder = capture_agent_folder(spec)
    capture, entries, phase = load_capture_agent(folder, env, str(folder))
    return CaptureOption(env, capture, entries, phase, discount, folder=str(folder))


def capture_option_of(venv):
    """(capture agent folder, discount) of a VecEnv stack over CaptureOption envs, or None."""
    try:
        if not venv.env_is_wrapped(CaptureOption)[0]:
            return None
        return venv.get_attr("capture_folder")[0], float(venv.get_attr("discount")[0])
    except (AttributeError, IndexError, TypeError):
        return None


#: Which hand-over rule a capture-option replay of the demonstrations uses (RLPD's
#: ``demo_handover``): the recording env's or the training env's.
DEMO_HANDOVERS = ("recorded", "training")


def option_demo_transitions(datasets, setup, capture_spec: str, discount: float, *,
                            observation_shape=None, handover: str = "recorded") -> Transitions:
    """The approach transitions of the Minari ``datasets`` as a :class:`CaptureOption`
    env of the training reward gives them: each episode's actions are replayed from its
    seed on the env it was recorded on (with ``setup``'s reward weights, which must have
    the training env's interface) until the step that reaches capture; that step is the
    option step (the capture agent of ``capture_spec`` flies the rest, its return
    discounted by ``discount``), and the recorded actions after it are not used; the
    expert labels of a DAgger dataset are kept (``expert_actions``). ``handover``
    "training": the replay env takes ``setup``'s guidance options (its hand-over rule)
    instead of the recorded ones. A replay whose observations differ from the recorded
    ones raises ValueError."""
    from .demos import (EXPERT_ACTION_KEY, REPLAY_OBS_TOLERANCE, DemoError, episode_seed,
                        load_demos, recorded_env, replay_env)
    obs, nxt, act, rew, done, expert, episodes = [], [], [], [], [], [], 0
    for path in datasets:
        ds = load_demos(Path(path))
        env_id, kwargs, first_seed = recorded_env(ds, path)
        if handover == "training":
            kwargs = {**kwargs, "guidance": dataclasses.asdict(setup.options.guidance)}
        env = replay_env(env_id, kwargs, setup, path,
                         wrap=lambda e: wrap_capture_option(e, capture_spec, discount))
        try:
            for ep in ds.iterate_episodes():
                o_rec = np.asarray(ep.observations, dtype=np.float32)
                a_rec = np.clip(np.asarray(ep.actions, dtype=np.float32), -1.0, 1.0)
                if observation_shape is not None and \
                        tuple(o_rec.shape[1:]) != tuple(observation_shape):
                    raise DemoError(f"{path}: observations of shape {o_rec.shape[1:]}, the "
                                    f"training env's {tuple(observation_shape)}")
                seed = episode_seed(ds, ep, first_seed)
                label = ep.infos.get(EXPERT_ACTION_KEY)
                labels = (np.clip(np.asarray(label, dtype=np.float32), -1.0, 1.0)
                          if label is not None else a_rec)
                o, _ = env.reset(seed=seed)
                for k, a in enumerate(a_rec):
                    if np.max(np.abs(o - o_rec[k])) > REPLAY_OBS_TOLERANCE:
                        raise ValueError(f"{path}: episode {ep.id} (seed {seed}) replays to "
                                         f"another observation at step {k}")
                    o2, r, term, trunc, _ = env.step(a)
                    obs.append(o)
                    act.append(a)
                    expert.append(labels[k])
                    rew.append(r)
                    nxt.append(o2)
                    done.append(float(term or trunc))
                    o = o2
                    if term or trunc:
                        break
                episodes += 1
        finally:
            env.close()
    n = len(rew)
    observations = np.asarray(obs, dtype=np.float32)
    actions = np.asarray(act, dtype=np.float32)
    return Transitions(observations, np.asarray(nxt, dtype=np.float32), actions,
                       np.asarray(rew, dtype=np.float32), np.asarray(done, dtype=np.float32),
                       np.zeros(n, dtype=np.float32), np.asarray(expert, dtype=np.float32),
                       episodes)


def init_actor_from(model, train_env, source) -> dict:
    """Start ``model`` (SAC / RLPD) from the actor of the run or model folder ``source``
    (its ``model.zip``, same actor layout) and its observation statistics
    (``vecnormalize.json``, applied to ``train_env`` when it normalises); the critics stay
    as built. Returns what was copied (for training.json)."""
    from stable_baselines3.common.vec_env import VecNormalize

    from .serialization import load_sb3_zip, load_stats
    folder = Path(source)
    zip_path = folder / "model.zip"
    if not zip_path.is_file():
        raise ValueError(f"init_actor {source}: no model.zip there")
    src = load_sb3_zip(type(model), zip_path, device="cpu")
    mine, theirs = model.actor.state_dict(), src.actor.state_dict()
    if set(mine) != set(theirs) or any(mine[k].shape != theirs[k].shape for k in mine):
        raise ValueError(f"init_actor {source}: its actor's layout is not this model's")
    model.actor.load_state_dict(theirs)
    stats_path = folder / "vecnormalize.json"
    if isinstance(train_env, VecNormalize) and train_env.norm_obs:
        if not stats_path.is_file():
            raise ValueError(f"init_actor {source}: no vecnormalize.json for the actor's "
                             "observation statistics")
        load_stats(stats_path).apply_to(train_env)
    return {"init_actor": str(folder), "observation_statistics": stats_path.is_file()}
