"""PPO with CAPS smoothness regularisation in the actor loss (Mysore et al. 2021):
``algo: ppo_caps``.

CAPS ("Regularizing Action Policies for Smooth Control with Reinforcement Learning", ICRA
2021) adds to the policy's loss a temporal and a spatial smoothness term on its
deterministic action μ (the Gaussian's mean, clipped to the action box as the env clips
it):

    L_T = ‖μ(s_t) − μ(s_{t+1})‖₂           consecutive states of one episode
    L_S = ‖μ(s) − μ(s̃)‖₂,  s̃ ~ N(s, σ²)   nearby states

and each PPO minibatch minimises

    L = L_PPO-clip + c_ent L_ent + c_vf L_vf + λ_T L_T + λ_S L_S

(SB3's PPO loss plus the two terms; the same optimiser step, so the policy gradient and
the smoothness act together rather than in turns). s_{t+1} is the rollout's next
observation of the same env (the pairs across an episode boundary are masked out; the
rollout's last step pairs with the observation after it). σ is in the units of the
(normalised) observation the policy sees. The saved model is a plain SB3 PPO model
(``saved_algo`` reads it as ``ppo``; load it with ``ppo:PATH``): the terms shape training
only.
"""

from __future__ import annotations

import numpy as np
from stable_baselines3 import PPO

#: The rollout buffer arrays that SB3's RolloutBuffer.get flattens before sampling.
_ROLLOUT_ARRAYS = ("observations", "actions", "values", "log_probs", "advantages", "returns")


class CAPSPPO(PPO):
    """SB3 PPO with the CAPS terms in its loss (module docstring). Extra arguments:

    * ``caps_temporal`` λ_T (>= 0), ``caps_spatial`` λ_S (>= 0); both 0: SB3's PPO;
    * ``caps_sigma`` σ (> 0) of the spatial perturbation (normalised observation units).
    """

    #: Arguments a resumed run takes from its config, not from the model file it resumes
    #: (SB3 rebuilds the learning-rate schedule from the saved rate on load)
    #: (``prox-env train --resume``: fine-tuning a plain PPO model with the CAPS terms).
    RESUME_FROM_CONFIG = ("learning_rate", "caps_temporal", "caps_spatial", "caps_sigma")

    def __init__(self, *args, caps_temporal: float = 0.1, caps_spatial: float = 0.5,
                 caps_sigma: float = 0.05, **kwargs):
        for name, value in (("caps_temporal", caps_temporal), ("caps_spatial", caps_spatial)):
            if not isinstance(value, (int, float)) or isinstance(value, bool) \
                    or not 0.0 <= value <= 1e6:
                raise ValueError(f"{name} must be a number in [0, 1e6], got {value!r}")
        if not isinstance(caps_sigma, (int, float)) or isinstance(caps_sigma, bool) \
                or not 0.0 < caps_sigma <= 1e3:
            raise ValueError(f"caps_sigma must be a number in (0, 1e3], got {caps_sigma!r}")
        self.caps_temporal = float(caps_temporal)
        self.caps_spatial = float(caps_spatial)
        self.caps_sigma = float(caps_sigma)
        super().__init__(*args, **kwargs)

    def mean_action(self, obs):
        """μ(s): the policy's deterministic action, clipped to the action box."""
        import torch
        policy = self.policy
        features = policy.extract_features(obs, policy.pi_features_extractor)
        latent_pi, _ = policy.mlp_extractor(features)
        return torch.clamp(policy.action_net(latent_pi), -1.0, 1.0)

    def caps_loss(self, obs, next_obs, same_episode):
        """(λ_T L_T + λ_S L_S, L_T, L_S) on a batch of states, their successors and the
        mask of successor pairs within one episode (module docstring)."""
        import torch
        mu = self.mean_action(obs)
        zero = torch.zeros((), device=mu.device)
        l_t = l_s = zero
        if self.caps_temporal > 0.0 and bool(same_episode.any()):
            d = _norm(mu - self.mean_action(next_obs))
            l_t = (d * same_episode).sum() / same_episode.sum()
        if self.caps_spatial > 0.0:
            noisy = obs + self.caps_sigma * torch.randn_like(obs)
            l_s = _norm(mu - self.mean_action(noisy)).mean()
        return self.caps_temporal * l_t + self.caps_spatial * l_s, l_t, l_s

    def _successors(self):
        """(next observation, same-episode mask) of every rollout step, flattened in the
        order SB3's RolloutBuffer flattens its arrays (env-major)."""
        buf = self.rollout_buffer
        obs = buf.observations  # (n_steps, n_envs, d): the normalised observations
        last = np.asarray(self._last_obs, dtype=obs.dtype).reshape(1, *obs.shape[1:])
        nxt = np.concatenate([obs[1:], last], axis=0)
        starts = np.concatenate([buf.episode_starts[1:],
                                 np.asarray(self._last_episode_starts,
                                            dtype=buf.episode_starts.dtype).reshape(1, -1)])
        return buf.swap_and_flatten(nxt), buf.swap_and_flatten(1.0 - starts).reshape(-1)

    def train(self) -> None:
        """SB3's PPO update (``PPO.train``) with the CAPS terms added to each minibatch's
        loss."""
        if self.caps_temporal == 0.0 and self.caps_spatial == 0.0:
            return super().train()
        import torch as th
        from stable_baselines3.common.utils import explained_variance
        from torch.nn import functional as F

        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        clip_range = self.clip_range(self._current_progress_remaining)
        clip_range_vf = (self.clip_range_vf(self._current_progress_remaining)
                         if self.clip_range_vf is not None else None)
        buf = self.rollout_buffer
        next_flat, same_flat = self._successors()
        if not buf.generator_ready:  # what RolloutBuffer.get does before its first batch
            for name in _ROLLOUT_ARRAYS:
                buf.__dict__[name] = buf.swap_and_flatten(buf.__dict__[name])
            buf.generator_ready = True
        n = buf.buffer_size * buf.n_envs
        logs = {k: [] for k in ("entropy", "pg", "value", "clip", "kl", "caps_t", "caps_s")}
        continue_training = True
        loss = None
        for epoch in range(self.n_epochs):
            approx_kl_divs = []
            perm = np.random.permutation(n)
            for start in range(0, n, self.batch_size):
                idx = perm[start:start + self.batch_size]
                data = buf._get_samples(idx)
                values, log_prob, entropy = self.policy.evaluate_actions(data.observations,
                                                                         data.actions)
                values = values.flatten()
                advantages = data.advantages
                if self.normalize_advantage and len(advantages) > 1:
                    advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
                ratio = th.exp(log_prob - data.old_log_prob)
                policy_loss = -th.min(advantages * ratio,
                                      advantages * th.clamp(ratio, 1 - clip_range,
                                                            1 + clip_range)).mean()
                logs["pg"].append(policy_loss.item())
                logs["clip"].append(th.mean((th.abs(ratio - 1) > clip_range).float()).item())
                values_pred = values if clip_range_vf is None else data.old_values + th.clamp(
                    values - data.old_values, -clip_range_vf, clip_range_vf)
                value_loss = F.mse_loss(data.returns, values_pred)
                logs["value"].append(value_loss.item())
                entropy_loss = -th.mean(-log_prob) if entropy is None else -th.mean(entropy)
                logs["entropy"].append(entropy_loss.item())
                smooth, l_t, l_s = self.caps_loss(
                    data.observations, self.policy.obs_to_tensor(next_flat[idx])[0],
                    th.as_tensor(same_flat[idx], dtype=th.float32, device=self.device))
                logs["caps_t"].append(float(l_t.detach()))
                logs["caps_s"].append(float(l_s.detach()))
                loss = (policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss
                        + smooth)
                with th.no_grad():
                    log_ratio = log_prob - data.old_log_prob
                    approx_kl = th.mean((th.exp(log_ratio) - 1) - log_ratio).cpu().numpy()
                    approx_kl_divs.append(approx_kl)
                if self.target_kl is not None and approx_kl > 1.5 * self.target_kl:
                    continue_training = False
                    break
                self.policy.optimizer.zero_grad()
                loss.backward()
                th.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
                self.policy.optimizer.step()
            logs["kl"] += approx_kl_divs
            self._n_updates += 1
            if not continue_training:
                break
        explained_var = explained_variance(buf.values.flatten(), buf.returns.flatten())
        self.logger.record("train/entropy_loss", np.mean(logs["entropy"]))
        self.logger.record("train/policy_gradient_loss", np.mean(logs["pg"]))
        self.logger.record("train/value_loss", np.mean(logs["value"]))
        self.logger.record("train/approx_kl", np.mean(logs["kl"]) if logs["kl"] else 0.0)
        self.logger.record("train/clip_fraction", np.mean(logs["clip"]))
        self.logger.record("train/caps_temporal", np.mean(logs["caps_t"]))
        self.logger.record("train/caps_spatial", np.mean(logs["caps_s"]))
        if loss is not None:
            self.logger.record("train/loss", loss.item())
        self.logger.record("train/explained_variance", explained_var)
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", th.exp(self.policy.log_std).mean().item())
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)


#: Added under the square root of the CAPS distances, so that their gradient stays finite
#: where two actions are equal (the norm itself is not differentiable there); below
#: float32's resolution of any distance the terms meet (|a| in [0, 2]), so elsewhere the
#: distance is the norm to the float.
NORM_EPS = 1e-16


def _norm(x):
    """Row-wise Euclidean norm, smoothed: sqrt(‖x‖² + ε) − sqrt(ε) with ε = :data:`NORM_EPS`
    in x's dtype (exactly 0 where x = 0, within sqrt(ε) of ‖x‖ everywhere, a gradient of
    norm ≤ 1)."""
    import torch
    eps = torch.as_tensor(NORM_EPS, dtype=x.dtype, device=x.device)
    return ((x ** 2).sum(-1) + eps).sqrt() - eps.sqrt()
