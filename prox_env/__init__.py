"""prox_env: spacecraft proximity operations on SE(3).

Importing the package registers the Gymnasium environments (the env modules
themselves load on first ``gymnasium.make``):

* ``prox_env/ProxOps-v0``: randomised episodes around the paper case;
* ``prox_env/ProxOpsPaper-v0``: the paper's fixed case (docs/model.md §6);
* ``prox_env/ProxOps-v1``, ``prox_env/ProxOpsPaper-v1``: the same with a low-pass
  filtered action path whose state is observed;
* ``prox_env/ProxOpsResidual-v1``, ``prox_env/ProxOpsResidualPaper-v1``: residual
  control on AVFTC (:mod:`prox_env.baselines.residual`).

Both have a native vector implementation (``gymnasium.make_vec``). In a process
that has not imported prox_env (e.g. a subprocess worker), use the id
``"prox_env:prox_env/ProxOps-v0"``: ``gymnasium.make`` then imports it first.
"""

import warnings

from gymnasium.envs.registration import register

from ._jit_cache import ensure_fresh_cache

ensure_fresh_cache()  # before any compiled kernel is loaded from the on-disk cache

register(
    id="prox_env/ProxOps-v0",
    entry_point="prox_env.env:ProxOpsEnv",
    vector_entry_point="prox_env.vector_env:ProxOpsVectorEnv",
)
register(
    id="prox_env/ProxOpsPaper-v0",
    entry_point="prox_env.env:ProxOpsEnv",
    vector_entry_point="prox_env.vector_env:ProxOpsVectorEnv",
    kwargs={"scenario": "paper_tf600", "randomization": None},
)
# v1: the action path is low-pass filtered (time constant 3 s) and the observation adds
# the filter state f (19 entries); the task, physics and benchmark reward are v0's.
_V1 = {"observation": "v1", "action_filter_s": 3.0}
register(
    id="prox_env/ProxOps-v1",
    entry_point="prox_env.env:ProxOpsEnv",
    vector_entry_point="prox_env.vector_env:ProxOpsVectorEnv",
    kwargs=dict(_V1),
)
register(
    id="prox_env/ProxOpsPaper-v1",
    entry_point="prox_env.env:ProxOpsEnv",
    vector_entry_point="prox_env.vector_env:ProxOpsVectorEnv",
    kwargs={"scenario": "paper_tf600", "randomization": None, **_V1},
)
# Residual control on AVFTC (the controller's command + 0.2 x the filtered action, the
# observation adding the base law's next command: 25 entries). The class composes a
# baseline's compiled law with the env; its module is in prox_env.baselines (this
# catalogue names it, the env library imports nothing from there).
register(
    id="prox_env/ProxOpsResidual-v1",
    entry_point="prox_env.baselines.residual:ResidualProxOpsEnv",
    vector_entry_point="prox_env.baselines.residual:ResidualProxOpsVectorEnv",
)
register(
    id="prox_env/ProxOpsResidualPaper-v1",
    entry_point="prox_env.baselines.residual:ResidualProxOpsEnv",
    vector_entry_point="prox_env.baselines.residual:ResidualProxOpsVectorEnv",
    kwargs={"scenario": "paper_tf600", "randomization": None},
)

# v0 and v1 are both maintained (v1 is not a fix of v0 but a different action path and
# observation): gymnasium's "v0 is out of date" notice would only mislead.
warnings.filterwarnings("ignore", message=r".*The environment prox_env/ProxOps\w*-v0 is out of "
                        r"date", category=DeprecationWarning)
