"""The first evaluation seed: this project's convention (DESIGN §7), not an ALOHA fact.

The ALOHA facts (control rate, cameras, state layout, native image size) are in `aloha_spec`.
"""

EVAL_SEED_START = 100_000  # first evaluation env seed; demonstrations are recorded below it (DESIGN §7)
