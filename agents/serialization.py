"""Model files as plain data: loading a model never runs code that came with it.

A Python pickle is a program: unpickling a file runs whatever it says (``os.system``
included). Stable-Baselines3 stores several entries of a model zip's ``data`` member as
cloudpickle blobs (``:serialized:``), and VecNormalize statistics and replay buffers as
whole pickles. Users evaluate models they downloaded, so this module reads every model
file as data:

* **The policy format** (what ``prox-env train`` writes beside ``model.zip`` and what the
  shipped agents are): ``policy.safetensors`` (the policy network's tensors, safetensors:
  a header of names, shapes and dtypes and the raw numbers, nothing executable),
  ``policy.json`` (the algorithm, the policy class, its constructor arguments and the
  observation and action spaces, as JSON: classes by name, from a fixed list), and
  ``vecnormalize.json`` (the observation / return normalisation statistics as numbers).
  :func:`load_policy` rebuilds the policy from them: no pickle, no ``torch.load``.
* **SB3 model zips** (``model.zip``, checkpoints, foreign models): :func:`load_sb3_zip`
  reads ``data`` as JSON first and hands SB3 a plain replacement for EVERY ``:serialized:``
  entry (``custom_objects``: SB3 then never unpickles that key), built from plain data:
  the spaces from the env or the entry's readable fields, the policy class and its
  keyword arguments from fixed lists, schedules as constants (the caller gives the
  training values when it resumes). A zip with an entry that cannot be rebuilt so is
  refused with one line naming the entry. The tensors (``policy.pth``, optimisers,
  ``pytorch_variables.pth``) are loaded by SB3 with ``torch.load(weights_only=True)``,
  which refuses any pickled object that is not a tensor or a container of tensors.
* **VecNormalize ``.pkl`` files** (runs of earlier versions, rl-zoo runs):
  :func:`load_stats` unpickles them with a restricted unpickler that builds only the
  classes a VecNormalize pickle holds (:data:`PICKLE_ALLOWED`: VecNormalize,
  RunningMeanStd, numpy arrays and dtypes, gymnasium's Box and numpy's generator state);
  any other global (``os.system``, ``builtins.eval``, ...) is refused with one line, before
  it is called.
* **Replay buffers** are written as ``.npz`` (numpy arrays, read with
  ``allow_pickle=False``): :func:`save_replay_buffer` / :func:`load_replay_buffer`. A
  pickled buffer (``replay_buffer.pkl``, SB3's format) is refused.

``--trust-pickle`` (:func:`allow_pickle`; the environment variable
:data:`TRUST_PICKLE_ENV`, so campaign workers inherit it) lets SB3 unpickle what it
would and VecNormalize / replay-buffer pickles load unrestricted: only for files the user
made or trusts. Bare ``.pkl`` model files are refused either way (not a format prox-env
reads).
"""

from __future__ import annotations

import io
import json
import os
import pickle
import re
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from prox_env import files

#: Set to "1" by ``--trust-pickle``: this process and its workers may unpickle model files.
TRUST_PICKLE_ENV = "PROX_ENV_TRUST_PICKLE"
#: The policy format's files.
POLICY_WEIGHTS = "policy.safetensors"
POLICY_RECORD = "policy.json"
#: The format tag of policy.json.
POLICY_FORMAT = "prox_env.policy/1"
#: The statistics file of a model (the JSON twin of VecNormalize's ``vecnormalize.pkl``).
STATS_SUFFIX = ".json"
#: Largest policy.json / statistics JSON read (bytes).
MAX_RECORD_BYTES = 1 << 20
#: Largest ``data`` member of an SB3 zip read (bytes).
MAX_ZIP_DATA_BYTES = 16 << 20
#: Largest observation (entries) a model record may declare.
MAX_OBS_ENTRIES = 100_000
#: The ``(module, name)`` globals a VecNormalize pickle may build (and nothing else).
PICKLE_ALLOWED = frozenset({
    ("stable_baselines3.common.vec_env.vec_normalize", "VecNormalize"),
    ("stable_baselines3.common.running_mean_std", "RunningMeanStd"),
    ("numpy._core.multiarray", "_reconstruct"), ("numpy.core.multiarray", "_reconstruct"),
    ("numpy._core.multiarray", "scalar"), ("numpy.core.multiarray", "scalar"),
    ("numpy", "ndarray"), ("numpy", "dtype"),
    ("gymnasium.spaces.box", "Box"),
    ("numpy.random._pickle", "__generator_ctor"),
    ("numpy.random._pickle", "__bit_generator_ctor"),
    ("numpy.random._pickle", "__randomstate_ctor"),
    ("numpy.random.bit_generator", "__pyx_unpickle_SeedSequence"),
    ("numpy.random.bit_generator", "SeedSequence"),
    ("numpy.random._pcg64", "PCG64"), ("numpy.random._mt19937", "MT19937"),
    ("collections", "OrderedDict"),
})
#: ``data`` entries of an SB3 zip replaced by None on load: run-time state that SB3 rebuilds
#: at the next ``learn`` (the last observation, the episode-info deques) or from plain data
#: (the buffer classes: None means the algorithm's default).
RESET_ON_LOAD = ("_last_obs", "_last_episode_starts", "_last_original_obs", "ep_info_buffer",
                 "ep_success_buffer", "rollout_buffer_class", "replay_buffer_class")


class UnsafeModelFile(ValueError):
    """A model file that holds Python pickles prox-env will not run, or that is not a model
    file; the message names the file and what in it."""


def allow_pickle(flag: bool = True) -> None:
    """``--trust-pickle``: let this process (and the worker processes it starts, which
    inherit the environment) unpickle model files."""
    if flag:
        os.environ[TRUST_PICKLE_ENV] = "1"
    else:
        os.environ.pop(TRUST_PICKLE_ENV, None)


def pickle_allowed() -> bool:
    """Whether ``--trust-pickle`` was given (:func:`allow_pickle`)."""
    return os.environ.get(TRUST_PICKLE_ENV) == "1"


def _refuse(what: str) -> UnsafeModelFile:
    return UnsafeModelFile(f"{what}; loading it would run code it holds: refused (pass "
                           f"--trust-pickle to load it anyway, only for a file you trust)")


# --------------------------------------------------------------------------------------
# Normalisation statistics
# --------------------------------------------------------------------------------------


@dataclass
class NormStats:
    """VecNormalize's statistics as plain numbers, with its ``normalize_obs`` (the same
    arithmetic, so a policy sees exactly what it saw in training)."""

    obs_mean: np.ndarray
    obs_var: np.ndarray
    obs_count: float
    ret_mean: float
    ret_var: float
    ret_count: float
    clip_obs: float
    clip_reward: float
    epsilon: float
    gamma: float
    norm_obs: bool
    norm_reward: bool

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        """VecNormalize's ``normalize_obs``: clip((obs - mean) / sqrt(var + eps)) as float32."""
        if not self.norm_obs:
            return obs
        return np.clip((obs - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon),
                       -self.clip_obs, self.clip_obs).astype(np.float32)

    @classmethod
    def from_vecnormalize(cls, vn) -> "NormStats":
        """The statistics of a VecNormalize (or an object with its attributes)."""
        return cls(obs_mean=np.asarray(vn.obs_rms.mean, dtype=np.float64).copy(),
                   obs_var=np.asarray(vn.obs_rms.var, dtype=np.float64).copy(),
                   obs_count=float(vn.obs_rms.count),
                   ret_mean=float(np.asarray(vn.ret_rms.mean).reshape(-1)[0]),
                   ret_var=float(np.asarray(vn.ret_rms.var).reshape(-1)[0]),
                   ret_count=float(vn.ret_rms.count), clip_obs=float(vn.clip_obs),
                   clip_reward=float(vn.clip_reward), epsilon=float(vn.epsilon),
                   gamma=float(vn.gamma), norm_obs=bool(vn.norm_obs),
                   norm_reward=bool(vn.norm_reward))

    def apply_to(self, vn) -> None:
        """Set a VecNormalize's running statistics to these (resuming a training)."""
        if np.shape(vn.obs_rms.mean) != self.obs_mean.shape:
            raise UnsafeModelFile(f"the statistics are of {self.obs_mean.shape[0]} observation "
                                  f"entries, the env has {np.shape(vn.obs_rms.mean)}")
        vn.obs_rms.mean, vn.obs_rms.var = self.obs_mean.copy(), self.obs_var.copy()
        vn.obs_rms.count = self.obs_count
        vn.ret_rms.mean = np.array(self.ret_mean, dtype=np.float64)
        vn.ret_rms.var = np.array(self.ret_var, dtype=np.float64)
        vn.ret_rms.count = self.ret_count

    def to_json(self) -> dict:
        """Plain data (what ``vecnormalize.json`` holds)."""
        return {"format": "prox_env.vecnormalize/1", "obs_mean": self.obs_mean.tolist(),
                "obs_var": self.obs_var.tolist(), "obs_count": self.obs_count,
                "ret_mean": self.ret_mean, "ret_var": self.ret_var, "ret_count": self.ret_count,
                "clip_obs": self.clip_obs, "clip_reward": self.clip_reward,
                "epsilon": self.epsilon, "gamma": self.gamma, "norm_obs": self.norm_obs,
                "norm_reward": self.norm_reward}

    @classmethod
    def from_json(cls, data: Any, source: str) -> "NormStats":
        """Validated statistics from :meth:`to_json`'s data (a ValueError names ``source``
        and the field)."""
        if not isinstance(data, dict) or data.get("format") != "prox_env.vecnormalize/1":
            raise UnsafeModelFile(f"{source}: not a prox_env statistics file")

        def number(key, lo=None):
            v = data.get(key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) \
                    or (lo is not None and v < lo):
                raise UnsafeModelFile(f"{source}: {key} must be a finite number"
                                      f"{'' if lo is None else f' >= {lo:g}'}, got "
                                      f"{files.shown(v)}")
            return float(v)

        def vector(key):
            v = data.get(key)
            if not isinstance(v, list) or not 0 < len(v) <= MAX_OBS_ENTRIES or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
                raise UnsafeModelFile(f"{source}: {key} must be a list of numbers")
            a = np.asarray(v, dtype=np.float64)
            if not np.all(np.isfinite(a)):
                raise UnsafeModelFile(f"{source}: {key} must be finite")
            return a

        flags = {}
        for key in ("norm_obs", "norm_reward"):
            if not isinstance(data.get(key), bool):
                raise UnsafeModelFile(f"{source}: {key} must be true or false")
            flags[key] = data[key]
        stats = cls(obs_mean=vector("obs_mean"), obs_var=vector("obs_var"),
                    obs_count=number("obs_count", 0.0), ret_mean=number("ret_mean"),
                    ret_var=number("ret_var", 0.0), ret_count=number("ret_count", 0.0),
                    clip_obs=number("clip_obs", 0.0), clip_reward=number("clip_reward", 0.0),
                    epsilon=number("epsilon", 0.0), gamma=number("gamma", 0.0), **flags)
        if stats.obs_var.shape != stats.obs_mean.shape or np.any(stats.obs_var < 0):
            raise UnsafeModelFile(f"{source}: obs_var must be as long as obs_mean, every "
                                  f"entry >= 0")
        return stats


def stats_json_path(pkl_path) -> Path:
    """The JSON statistics file beside a ``*.pkl`` one (same stem)."""
    p = Path(pkl_path)
    return p.with_suffix(STATS_SUFFIX)


def save_stats(vecnormalize, path) -> Path:
    """Write a VecNormalize's statistics as JSON (atomically)."""
    return files.write_json(path, NormStats.from_vecnormalize(vecnormalize).to_json())


class _RestrictedUnpickler(pickle.Unpickler):
    """Builds only the globals of :data:`PICKLE_ALLOWED`."""

    def __init__(self, fh, source: str):
        super().__init__(fh)
        self.source = source

    def find_class(self, module, name):
        if (module, name) not in PICKLE_ALLOWED:
            raise _refuse(f"{self.source}: a pickle that builds {module}.{name}, which no "
                          f"VecNormalize statistics file holds")
        return super().find_class(module, name)


def load_stats(path) -> NormStats:
    """The statistics of ``path``: a ``.json`` file of :func:`save_stats`, or a
    VecNormalize ``.pkl`` read with the restricted unpickler (unrestricted with
    ``--trust-pickle``); errors name the file."""
    path = Path(path)
    source = str(path)
    if path.suffix == STATS_SUFFIX:
        return NormStats.from_json(files.read_json(path, max_bytes=MAX_RECORD_BYTES), source)
    data = files.read_bounded(path, source, max_bytes=64 << 20)
    try:
        if pickle_allowed():
            obj = pickle.loads(data)  # noqa: S301 (--trust-pickle)
        else:
            obj = _RestrictedUnpickler(io.BytesIO(data), source).load()
    except UnsafeModelFile:
        raise
    except Exception as exc:  # noqa: BLE001 (a corrupt pickle raises anything)
        raise UnsafeModelFile(f"{source}: not a VecNormalize statistics file "
                              f"({type(exc).__name__})") from None
    from stable_baselines3.common.vec_env import VecNormalize
    if not isinstance(obj, VecNormalize):
        raise UnsafeModelFile(f"{source}: not a VecNormalize statistics file (it holds a "
                              f"{type(obj).__name__})")
    try:
        return NormStats.from_vecnormalize(obj)
    except (AttributeError, TypeError, ValueError) as exc:
        raise UnsafeModelFile(f"{source}: not a complete VecNormalize statistics file "
                              f"({type(exc).__name__})") from None


def find_stats(folder, stem: str = "vecnormalize") -> Path | None:
    """The statistics file ``<stem>.json`` (preferred) or ``<stem>.pkl`` in ``folder``."""
    for suffix in (STATS_SUFFIX, ".pkl"):
        path = Path(folder) / f"{stem}{suffix}"
        if path.is_file():
            return path
    return None


# --------------------------------------------------------------------------------------
# Plain descriptions of spaces and classes
# --------------------------------------------------------------------------------------


def _box_to_json(space) -> dict:
    from gymnasium import spaces
    if not isinstance(space, spaces.Box):
        raise UnsafeModelFile(f"only Box spaces are stored, got {type(space).__name__}")

    def enc(a):
        return [x if np.isfinite(x) else ("inf" if x > 0 else "-inf") for x in
                np.asarray(a, dtype=np.float64).ravel().tolist()]
    return {"type": "Box", "shape": list(space.shape), "dtype": str(space.dtype),
            "low": enc(space.low), "high": enc(space.high)}


def _box_from_json(data: Any, source: str):
    from gymnasium import spaces
    if not isinstance(data, dict) or data.get("type") != "Box":
        raise UnsafeModelFile(f"{source}: a space must be {{type: Box, shape, dtype, low, high}}")
    shape = data.get("shape")
    if not isinstance(shape, list) or not all(isinstance(n, int) and n > 0 for n in shape) \
            or int(np.prod(shape)) > MAX_OBS_ENTRIES:
        raise UnsafeModelFile(f"{source}: space shape must be a list of positive integers "
                              f"(at most {MAX_OBS_ENTRIES} entries), got {files.shown(shape)}")
    dtype = data.get("dtype")
    if dtype not in ("float32", "float64"):
        raise UnsafeModelFile(f"{source}: space dtype must be float32 or float64, got "
                              f"{files.shown(dtype)}")

    def dec(key):
        v = data.get(key)
        if not isinstance(v, list) or len(v) != int(np.prod(shape)):
            raise UnsafeModelFile(f"{source}: space {key} must list {int(np.prod(shape))} numbers")
        out = []
        for x in v:
            if x in ("inf", "-inf"):
                out.append(float(x))
            elif isinstance(x, (int, float)) and not isinstance(x, bool) and np.isfinite(x):
                out.append(float(x))
            else:
                raise UnsafeModelFile(f"{source}: space {key} holds {files.shown(x)}")
        return np.asarray(out, dtype=dtype).reshape(shape)
    return spaces.Box(low=dec("low"), high=dec("high"), shape=tuple(shape), dtype=dtype)


def _activation(name: str, source: str):
    import torch.nn
    from torch.nn.modules import activation
    if name not in activation.__all__:
        raise UnsafeModelFile(f"{source}: activation_fn {files.shown(name)} is not a torch.nn "
                              f"activation")
    return getattr(torch.nn, name)


def _optimizer(name: str, source: str):
    import torch.optim
    cls = getattr(torch.optim, name, None) if isinstance(name, str) else None
    if not (isinstance(cls, type) and issubclass(cls, torch.optim.Optimizer)):
        raise UnsafeModelFile(f"{source}: optimizer_class {files.shown(name)} is not a "
                              f"torch.optim optimizer")
    return cls


_EXTRACTORS = ("FlattenExtractor",)


def _extractor(name: str, source: str):
    if name not in _EXTRACTORS:
        raise UnsafeModelFile(f"{source}: features_extractor_class {files.shown(name)} is not "
                              f"one of {', '.join(_EXTRACTORS)}")
    from stable_baselines3.common import torch_layers
    return getattr(torch_layers, name)


#: policy keyword arguments that hold a class: (how it is named, how it is rebuilt).
_CLASS_KWARGS = {"activation_fn": _activation, "optimizer_class": _optimizer,
                 "features_extractor_class": _extractor}


def _plain(value: Any) -> bool:
    if value is None or isinstance(value, (bool, int, float, str)):
        return not isinstance(value, float) or np.isfinite(value)
    if isinstance(value, (list, tuple)):
        return all(_plain(v) for v in value)
    if isinstance(value, dict):
        return all(isinstance(k, str) and _plain(v) for k, v in value.items())
    return False


def _policy_classes(algo_cls) -> dict[str, type]:
    """{qualified name: class} of an algorithm's policies (its ``policy_aliases``)."""
    return {f"{c.__module__}.{c.__qualname__}": c for c in algo_cls.policy_aliases.values()}


def policy_kwargs_to_json(kwargs: dict, source: str = "policy") -> dict:
    """A policy's constructor keyword arguments as plain data (classes by name)."""
    out = {}
    for key, value in kwargs.items():
        if key in ("observation_space", "action_space", "lr_schedule"):
            continue
        if key in _CLASS_KWARGS:
            out[key] = value.__name__
        elif _plain(value):
            out[key] = list(value) if isinstance(value, tuple) else value
        else:
            raise UnsafeModelFile(f"{source}: policy argument {key} = {files.shown(value)} is "
                                  f"not plain data")
    return out


def policy_kwargs_from_json(data: Any, source: str) -> dict:
    """:func:`policy_kwargs_to_json` reversed (classes from the fixed lists)."""
    if not isinstance(data, dict):
        raise UnsafeModelFile(f"{source}: policy_kwargs must be a mapping")
    out = {}
    for key, value in data.items():
        if key in _CLASS_KWARGS:
            out[key] = _CLASS_KWARGS[key](value, source)
        elif _plain(value):
            out[key] = value
        else:
            raise UnsafeModelFile(f"{source}: policy_kwargs.{key} is not plain data")
    return out


# --------------------------------------------------------------------------------------
# The policy format
# --------------------------------------------------------------------------------------


def save_policy(model, folder, *, algo: str, normalization: str | None,
                extra: dict | None = None) -> Path:
    """Write ``model``'s policy in the policy format into ``folder`` (``policy.safetensors``
    and ``policy.json``, atomically); ``normalization``: the name of its statistics file
    beside it (None: trained without). Returns the record's path."""
    from safetensors.torch import save_file
    folder = Path(folder)
    policy = model.policy
    state = {k: v.detach().cpu().clone().contiguous() for k, v in policy.state_dict().items()}
    with files.atomic_path(folder / POLICY_WEIGHTS) as tmp:
        save_file(state, str(tmp), metadata={"format": POLICY_FORMAT})
    params = policy._get_constructor_parameters()  # what SB3's policy.save() records
    cls = type(policy)
    record = {"format": POLICY_FORMAT, "algo": algo,
              "policy_class": f"{cls.__module__}.{cls.__qualname__}",
              "policy_kwargs": policy_kwargs_to_json(params, "policy"),
              "observation_space": _box_to_json(policy.observation_space),
              "action_space": _box_to_json(policy.action_space),
              "normalization": normalization, "weights": POLICY_WEIGHTS,
              "num_timesteps": int(getattr(model, "num_timesteps", 0)),
              **(extra or {})}
    return files.write_json(folder / POLICY_RECORD, record)


def read_policy_record(path) -> dict:
    """A policy.json, bounded and checked for its format tag (errors name the file)."""
    data = files.read_json(path, max_bytes=MAX_RECORD_BYTES)
    if not isinstance(data, dict) or data.get("format") != POLICY_FORMAT:
        raise UnsafeModelFile(f"{path}: not a prox_env policy record (format "
                              f"{POLICY_FORMAT})")
    return data


def load_policy(record_path, *, algo: str | None = None):
    """(policy, NormStats or None) from a policy.json and the files it names; no pickle is
    read (the weights by safetensors). ``algo``: the algorithm the caller expects."""
    import torch
    from safetensors.torch import load_file

    from .config import ALGOS, algo_class
    record_path = Path(record_path)
    source = str(record_path)
    record = read_policy_record(record_path)
    saved = record.get("algo")
    if saved not in ALGOS:
        raise UnsafeModelFile(f"{source}: algo must be one of {', '.join(ALGOS)}, got "
                              f"{files.shown(saved)}")
    if algo is not None and saved != algo:
        raise UnsafeModelFile(f"{source} is a {saved.upper()} model, not {algo.upper()}: use "
                              f"--policy {saved}:{record_path.parent}")
    classes = _policy_classes(algo_class(saved))
    policy_cls = classes.get(record.get("policy_class"))
    if policy_cls is None:
        raise UnsafeModelFile(f"{source}: policy_class {files.shown(record.get('policy_class'))} "
                              f"is not a {saved.upper()} policy ({', '.join(sorted(classes))})")
    kwargs = policy_kwargs_from_json(record.get("policy_kwargs"), source)
    obs_space = _box_from_json(record.get("observation_space"), source)
    act_space = _box_from_json(record.get("action_space"), source)
    weights = record.get("weights")
    if weights != POLICY_WEIGHTS:
        raise UnsafeModelFile(f"{source}: weights must be {POLICY_WEIGHTS!r}")
    weights_path = record_path.parent / weights
    if not weights_path.is_file():
        raise UnsafeModelFile(f"{source}: its weights {weights_path} are missing")
    try:
        policy = policy_cls(obs_space, act_space, lambda _: 0.0, **kwargs)
    except TypeError as exc:
        raise UnsafeModelFile(f"{source}: policy_kwargs do not fit {policy_cls.__name__}: "
                              f"{exc}") from None
    try:
        state = load_file(str(weights_path), device="cpu")
    except Exception as exc:  # noqa: BLE001 (safetensors raises its own errors)
        raise UnsafeModelFile(f"{weights_path}: not a safetensors file ({type(exc).__name__}: "
                              f"{files.shown(str(exc))})") from None
    try:
        policy.load_state_dict(state, strict=True)
    except RuntimeError as exc:
        raise UnsafeModelFile(f"{weights_path}: its tensors do not fit the policy of {source} "
                              f"({files.shown(' '.join(str(exc).split()), 200)})") from None
    policy.set_training_mode(False)
    policy.to(torch.device("cpu"))
    stats = None
    norm = record.get("normalization")
    if norm is not None:
        if not isinstance(norm, str) or "/" in norm or norm.startswith("."):
            raise UnsafeModelFile(f"{source}: normalization must name a file beside it")
        stats_path = record_path.parent / norm
        if not stats_path.is_file():
            raise UnsafeModelFile(f"{source} says the model was trained with observation "
                                  f"normalisation, but its statistics {stats_path} are "
                                  f"missing: refusing to run it without")
        stats = load_stats(stats_path)
        if stats.obs_mean.shape != obs_space.shape:
            raise UnsafeModelFile(f"{stats_path}: statistics of {stats.obs_mean.shape} "
                                  f"entries, the policy observes {obs_space.shape}")
    return policy, stats


# --------------------------------------------------------------------------------------
# SB3 model zips without unpickling
# --------------------------------------------------------------------------------------

_CLASS_REPR = re.compile(r"<class '([\w.]+)'>")
_CONSTANT = re.compile(r"ConstantSchedule\(val=([-+0-9.eE]+)\)")
_NUMBER = r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)"
_SCHEDULE_REPR = re.compile(
    rf"(?:FloatSchedule\()?(?:ConstantSchedule\(val={_NUMBER}\)|LinearSchedule\(start={_NUMBER}, "
    rf"end={_NUMBER}, end_fraction={_NUMBER}\))\)?")
#: SB3's schedule classes, rebuilt from their readable fields (plain numbers).
_SCHEDULES = ("ConstantSchedule", "LinearSchedule", "FloatSchedule")


def zip_data(path) -> dict:
    """The ``data`` member of an SB3 zip, parsed as JSON (bounded); errors name the file."""
    source = str(path)
    try:
        with zipfile.ZipFile(path) as zf:
            info = zf.getinfo("data")
            if info.file_size > MAX_ZIP_DATA_BYTES:
                raise UnsafeModelFile(f"{source}: its data member is {info.file_size:,} bytes, "
                                      f"more than {MAX_ZIP_DATA_BYTES:,}")
            blob = zf.read("data")
    except KeyError:
        raise UnsafeModelFile(f"{source}: not an SB3 model zip (no data member)") from None
    except (OSError, zipfile.BadZipFile) as exc:
        raise UnsafeModelFile(f"{source}: not an SB3 model zip ({type(exc).__name__}: "
                              f"{files.shown(str(exc))})") from None
    data = files.loads_json(blob, f"{source}:data", max_bytes=MAX_ZIP_DATA_BYTES)
    if not isinstance(data, dict):
        raise UnsafeModelFile(f"{source}: its data member is not a mapping")
    return data


def serialized_keys(data: dict) -> list[str]:
    """The entries of an SB3 ``data`` mapping stored as cloudpickle blobs."""
    return [k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v]


def _readable_box(entry: dict, source: str, key: str):
    """A Box from the readable fields SB3 writes beside a pickled space."""
    from gymnasium import spaces
    if _CLASS_REPR.fullmatch(str(entry.get(":type:"))) is None or \
            "gymnasium.spaces.box.Box" not in str(entry.get(":type:")):
        raise _refuse(f"{source}: data[{key!r}] is a pickled {files.shown(entry.get(':type:'))} "
                      f"that cannot be rebuilt from plain data")

    def floats(text):
        body = str(text).replace("[", " ").replace("]", " ").split()
        if "..." in body:
            raise _refuse(f"{source}: data[{key!r}] is too large to rebuild from its fields")
        return np.asarray([float(x) for x in body], dtype=np.float64)
    try:
        shape = tuple(json.loads(str(entry["_shape"]).replace("(", "[").replace(")", "]")
                                 .replace(",]", "]")))
        dtype = str(entry["dtype"])
        low, high = floats(entry["low"]), floats(entry["high"])
        if dtype not in ("float32", "float64") or low.size != int(np.prod(shape)):
            raise ValueError
        return spaces.Box(low=low.reshape(shape).astype(dtype),
                          high=high.reshape(shape).astype(dtype), dtype=dtype)
    except (KeyError, ValueError, TypeError):
        raise _refuse(f"{source}: data[{key!r}] cannot be rebuilt from its readable "
                      f"fields") from None


def _readable_policy_class(entry: dict, algo_cls, source: str):
    classes = list(algo_cls.policy_aliases.values())
    module, doc = entry.get("__module__"), entry.get("__doc__")
    found = [c for c in classes if c.__module__ == module and c.__dict__.get("__doc__") == doc]
    if len(found) != 1:
        raise _refuse(f"{source}: data['policy_class'] is not one of {algo_cls.__name__}'s "
                      f"policies")
    return found[0]


def _readable_policy_kwargs(entry: dict, source: str) -> dict:
    out = {}
    for key, value in entry.items():
        if key in (":type:", ":serialized:"):
            continue
        if key in _CLASS_KWARGS:
            match = _CLASS_REPR.fullmatch(str(value))
            if match is None:
                raise _refuse(f"{source}: data['policy_kwargs'][{key!r}] cannot be rebuilt")
            out[key] = _CLASS_KWARGS[key](match[1].rsplit(".", 1)[-1], source)
        elif _plain(value) and not (isinstance(value, str) and value.startswith("<")):
            out[key] = value
        else:
            raise _refuse(f"{source}: data['policy_kwargs'][{key!r}] = {files.shown(value)} "
                          f"cannot be rebuilt from plain data")
    return out


def _readable_schedule(entry: dict):
    """An SB3 schedule (ConstantSchedule, LinearSchedule, FloatSchedule of either) rebuilt
    from the readable fields SB3 writes beside the pickle, or None if the entry is not one."""
    from stable_baselines3.common import utils
    match = _CLASS_REPR.fullmatch(str(entry.get(":type:")))
    if match is None or not match[1].startswith("stable_baselines3.common.utils.") \
            or match[1].rsplit(".", 1)[-1] not in _SCHEDULES:
        return None
    kind = match[1].rsplit(".", 1)[-1]
    if kind == "FloatSchedule":
        text = str(entry.get("value_schedule"))
    elif kind == "ConstantSchedule":
        text = f"ConstantSchedule(val={entry.get('val')})"
    else:
        text = (f"LinearSchedule(start={entry.get('start')}, end={entry.get('end')}, "
                f"end_fraction={entry.get('end_fraction')})")
    found = _SCHEDULE_REPR.fullmatch(text)
    if found is None:
        return None
    if found[1] is not None:
        inner = utils.ConstantSchedule(float(found[1]))
    else:
        inner = utils.LinearSchedule(float(found[2]), float(found[3]), float(found[4]))
    return utils.FloatSchedule(inner) if kind == "FloatSchedule" else inner


def _constant(entry: dict, default: float) -> float:
    match = _CONSTANT.search(json.dumps(entry))
    return float(match[1]) if match else default


def plain_custom_objects(data: dict, algo_cls, source: str, *, env=None,
                         known: dict | None = None) -> dict:
    """A plain replacement for every ``:serialized:`` entry of ``data`` (module docstring):
    ``known`` first (what the caller knows, e.g. a resumed run's configuration), then the
    env's spaces, the readable fields, constants; an entry that cannot be rebuilt raises
    :class:`UnsafeModelFile` naming it."""
    from stable_baselines3.common.utils import ConstantSchedule
    known = dict(known or {})
    out = {}
    for key in serialized_keys(data):
        entry = data[key]
        if key in known:
            out[key] = known[key]
        elif key in RESET_ON_LOAD:
            out[key] = None
        elif key in ("observation_space", "action_space"):
            try:  # the model's own record first; the env's (single) space if unreadable
                out[key] = _readable_box(entry, source, key)
            except UnsafeModelFile:
                if env is None:
                    raise
                out[key] = getattr(env, f"single_{key}", getattr(env, key))
        elif key == "policy_class":
            out[key] = _readable_policy_class(entry, algo_cls, source)
        elif key == "policy_kwargs":
            out[key] = _readable_policy_kwargs(entry, source)
        elif _readable_schedule(entry) is not None:  # a schedule (rl-zoo stores rates so)
            out[key] = _readable_schedule(entry)
        elif key in ("lr_schedule", "clip_range", "clip_range_vf"):
            # evaluation never reads them; a resumed run passes its own (``known``)
            out[key] = ConstantSchedule(_constant(entry, 0.0 if key == "lr_schedule" else 0.2))
        elif key == "train_freq":
            out[key] = 1
        else:
            raise _refuse(f"{source}: data[{key!r}] is a pickled Python object "
                          f"({files.shown(entry.get(':type:'))}) that cannot be rebuilt from "
                          f"plain data")
    return out


def load_sb3_zip(algo_cls, path, *, env=None, spaces_from=None, known: dict | None = None,
                 **load_kwargs):
    """``algo_cls.load(path, env=env, ...)`` without unpickling anything (module
    docstring); ``spaces_from``: an env whose spaces stand in for unreadable recorded ones;
    ``known``: replacements the caller knows; ``--trust-pickle``: SB3's own load. Errors
    name the file."""
    source = str(path)
    if pickle_allowed():
        custom = dict(known or {})
    else:
        data = zip_data(path)
        custom = plain_custom_objects(data, algo_cls, source, env=spaces_from or env,
                                      known=known)
    try:
        return algo_cls.load(str(path), env=env, custom_objects=custom, **load_kwargs)
    except pickle.UnpicklingError as exc:  # torch's weights_only refusal
        raise _refuse(f"{source}: a tensor file in it holds pickled objects "
                      f"({files.shown(' '.join(str(exc).split()), 160)})") from None


# --------------------------------------------------------------------------------------
# Replay buffers
# --------------------------------------------------------------------------------------

_BUFFER_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones",
                  "timeouts")


def save_replay_buffer(model, path) -> Path:
    """An off-policy model's replay buffer as ``.npz`` (arrays only; atomically)."""
    buf = model.replay_buffer
    arrays = {k: getattr(buf, k) for k in _BUFFER_ARRAYS
              if isinstance(getattr(buf, k, None), np.ndarray)}
    meta = np.asarray(json.dumps({"pos": int(buf.pos), "full": bool(buf.full),
                                  "buffer_size": int(buf.buffer_size), "n_envs": int(buf.n_envs),
                                  "optimize_memory_usage": bool(buf.optimize_memory_usage),
                                  "handle_timeout_termination":
                                      bool(buf.handle_timeout_termination)}))
    with files.atomic_write(path) as fh:
        np.savez(fh, __meta__=meta, **arrays)
    return Path(path)


def load_replay_buffer(model, path) -> None:
    """Fill ``model``'s replay buffer from ``path``: an ``.npz`` of
    :func:`save_replay_buffer` (``allow_pickle=False``), or with ``--trust-pickle`` SB3's
    pickle; shapes are checked against the model's buffer."""
    path = Path(path)
    if path.suffix != ".npz":
        if not pickle_allowed():
            raise _refuse(f"{path}: a pickled replay buffer")
        model.load_replay_buffer(str(path))
        return
    buf = model.replay_buffer
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["__meta__"]))
            arrays = {k: data[k] for k in _BUFFER_ARRAYS if k in data.files}
    except (OSError, ValueError, KeyError, zipfile.BadZipFile) as exc:
        raise UnsafeModelFile(f"{path}: not a replay buffer file ({type(exc).__name__})") from None
    if meta.get("n_envs") != buf.n_envs or meta.get("buffer_size") != buf.buffer_size:
        raise UnsafeModelFile(f"{path} holds a buffer of {meta.get('buffer_size')} x "
                              f"{meta.get('n_envs')} envs; this run's is {buf.buffer_size} x "
                              f"{buf.n_envs}")
    for key, value in arrays.items():
        target = getattr(buf, key, None)
        if not isinstance(target, np.ndarray) or target.shape != value.shape:
            raise UnsafeModelFile(f"{path}: {key} has shape {value.shape}, this run's buffer "
                                  f"{getattr(target, 'shape', None)}")
        setattr(buf, key, value.astype(target.dtype, copy=False))
    pos = meta.get("pos")
    if not isinstance(pos, int) or not 0 <= pos <= buf.buffer_size:
        raise UnsafeModelFile(f"{path}: pos {files.shown(pos)} out of range")
    buf.pos, buf.full = pos, bool(meta.get("full"))
