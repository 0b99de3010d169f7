"""A corrupt checkpoint is refused before any rollout, naming the file, with one worker or several."""

from __future__ import annotations

import pytest

from act_iace.checksum import ChecksumError
from act_iace.evaluation.rollout import EvalSettings, evaluate


@pytest.mark.parametrize("workers", [1, 2])
def test_flipped_byte_in_the_weights_is_refused(policy_run, workers):
    weights = policy_run / "checkpoints" / "best" / "policy.safetensors"
    data = bytearray(weights.read_bytes())
    data[len(data) // 2] ^= 0x01
    weights.write_bytes(bytes(data))
    settings = EvalSettings(episodes=2, mode="ensemble", max_steps=2, workers=workers, videos=0, threads=1)
    with pytest.raises(ChecksumError, match=rf"^{weights}: content hash mismatch"):
        evaluate(policy_run, settings, log=lambda *_: None)
    assert not (policy_run / "eval" / "eval_results.json").exists()
