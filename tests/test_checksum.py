"""Content hashes of checkpoint tensor files: recorded beside them, checked on load, mismatch refused."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from act_iace.checksum import ChecksumError, file_sha256
from act_iace.data.normalize import NormStats
from act_iace.models.config import tiny_config
from act_iace.policy import CONFIG_FILE, WEIGHTS_FILE, Policy
from act_iace.training.state_io import load_state, save_state
from act_iace.user_errors import user_message


def _policy() -> Policy:
    torch.manual_seed(0)
    ones, zeros = np.ones(14, np.float32), np.zeros(14, np.float32)
    return Policy(tiny_config("act", chunk_size=4), NormStats(zeros, ones, zeros, ones))


def _flip_middle_byte(path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01
    path.write_bytes(bytes(data))


def test_policy_records_the_weights_hash_and_refuses_a_flipped_byte(tmp_path):
    _policy().save(tmp_path)
    meta = json.loads((tmp_path / CONFIG_FILE).read_text())
    assert meta["sha256"] == {WEIGHTS_FILE: file_sha256(tmp_path / WEIGHTS_FILE)}
    Policy.load(tmp_path)  # intact: loads
    _flip_middle_byte(tmp_path / WEIGHTS_FILE)
    with pytest.raises(ChecksumError, match=r"policy\.safetensors: content hash mismatch") as err:
        Policy.load(tmp_path)
    assert user_message(err.value).startswith(str(tmp_path / WEIGHTS_FILE))  # a user error: one line


def test_policy_without_a_recorded_hash_still_loads(tmp_path):
    _policy().save(tmp_path)
    meta = json.loads((tmp_path / CONFIG_FILE).read_text())
    del meta["sha256"]  # written before hashes existed
    (tmp_path / CONFIG_FILE).write_text(json.dumps(meta))
    Policy.load(tmp_path)


def test_train_state_hash_round_trip_and_mismatch(tmp_path):
    state = {"optimizer": {"w": torch.arange(64, dtype=torch.float32)}, "step": 7}
    save_state(tmp_path, "train_state", state)
    loaded = load_state(tmp_path, "train_state")
    assert set(loaded) == {"optimizer", "step"} and loaded["step"] == 7
    assert torch.equal(loaded["optimizer"]["w"], state["optimizer"]["w"])
    _flip_middle_byte(tmp_path / "train_state.safetensors")
    with pytest.raises(ChecksumError, match=r"train_state\.safetensors: content hash mismatch"):
        load_state(tmp_path, "train_state")
