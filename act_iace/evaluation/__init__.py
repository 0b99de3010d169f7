"""Evaluation of a trained policy in simulation: rollouts (``rollout``), checkpoint selection
(``checkpoints``), videos and latency, and diagnostics of a policy (``attention``, ``sensitivity``,
``consistency``). What is done with the results files they write (tables, statistics, the paper's claims)
is `act_iace.analysis`, which needs neither torch nor MuJoCo.
"""
