"""Evaluation: rollouts in sim, run-directory loading, statistics and the results table.

Light on import: the table and loader do not pull in torch or MuJoCo; ``rollout`` and ``attention`` do.
"""
