"""prox_env: spacecraft proximity operations on SE(3).

Importing the package registers the Gymnasium environments (the env modules
themselves load on first ``gymnasium.make``):

* ``prox_env/ProxOps-v0``: randomised episodes around the paper case;
* ``prox_env/ProxOpsPaper-v0``: the paper's fixed case (docs/model.md §6).

Both have a native vector implementation (``gymnasium.make_vec``). In a process
that has not imported prox_env (e.g. a subprocess worker), use the id
``"prox_env:prox_env/ProxOps-v0"``: ``gymnasium.make`` then imports it first.
"""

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
