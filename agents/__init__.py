"""prox_env.agents: training, evaluation and the leaderboard, policy loading, campaigns and
sweeps, and the shipped models (``models/``)."""
