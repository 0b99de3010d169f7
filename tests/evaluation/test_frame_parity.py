"""Frame parity: evaluation frames are made like the training cache's frames (docs/interfaces.md).

A demonstration is recorded as training data is (JPEG rows at the source size); its actions are replayed
in the env that evaluation builds for the policy's ObservationSpec, and every frame evaluation would hand
the policy is compared with the frame the training cache holds for that step.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from act_iace.data.cache import EpisodeCache
from act_iace.data.episode import EpisodeReader, list_episodes
from act_iace.data.observation import ObservationSpec
from act_iace.evaluation.rollout import make_env, policy_frames

CAMS = ("cam_high", "cam_left_wrist", "cam_right_wrist")
SOURCE, POLICY = (48, 64), (24, 32)
# Per camera and step: mean |difference| <= 0.5 / 255 and the 99th percentile <= 4 / 255. Rendering the
# same state at the same size and re-encoding it gives identical frames; a frame rendered natively at
# the policy size differs on every edge (arms, cube) by far more than this.
MEAN_TOL, P99_TOL = 0.5, 4.0


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    from act_iace.recording import RecordConfig, record_episodes

    out = tmp_path_factory.mktemp("parity")
    cfg = RecordConfig(task="transfer_cube", num_episodes=1, out_dir=str(out), render_size=SOURCE,
                       cameras=list(CAMS), workers=1)  # fmt: skip
    record_episodes(cfg, progress=False)
    path = list_episodes(out)[0]
    cache = EpisodeCache.build([path], CAMS, POLICY, stride=2, workers=1)
    spec = ObservationSpec("transfer_cube", CAMS, POLICY, stride=2, source_size=cache.source_size,
                           jpeg_quality=cache.jpeg_quality)  # fmt: skip
    return path, cache, spec


def replay(path, spec: ObservationSpec) -> tuple[np.ndarray, bool]:
    """The recorded 50 Hz actions through evaluation's env; frames as the policy gets them at each kept
    (downsampled) step: ``(T // stride, N, H, W, 3)``, and whether the task succeeded."""
    with EpisodeReader(path, list(CAMS)) as ep:
        actions, seed = ep.action, int(ep.attrs["seed"])
    env = make_env(spec)
    try:
        obs, frames = env.reset(seed), []
        for t, action in enumerate(actions[: len(actions) // spec.stride * spec.stride]):
            if t % spec.stride == 0:
                frames.append(policy_frames(obs, spec))
            env.control_step(action)  # the recorder's step, one 50 Hz control step at a time
            if (t + 1) % spec.stride == 0:
                obs = env.observation()
        return np.stack(frames), bool(env.success)
    finally:
        env.close()


def _worst(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """The worst (mean, 99th percentile) |a - b| over steps and cameras, in 1/255 units."""
    d = np.abs(a.astype(np.int16) - b.astype(np.int16)).reshape(*a.shape[:2], -1)
    return float(d.mean(-1).max()), float(np.percentile(d, 99, axis=-1).max())


def test_recorded_spec_says_how_training_frames_were_made(recorded):
    _, cache, spec = recorded
    assert (spec.source_size, spec.jpeg_quality, spec.render_size) == (SOURCE, 90, SOURCE)  # recorder: q90


def test_eval_frames_match_the_training_cache_and_the_demo_succeeds(recorded):
    path, cache, spec = recorded
    frames, success = replay(path, spec)
    assert frames.shape == cache.images.shape
    mean, p99 = _worst(frames, cache.images)
    assert mean <= MEAN_TOL and p99 <= P99_TOL, (mean, p99)
    assert success and cache.episode_attrs[0]["success"]


def test_native_small_rendering_fails_parity(recorded):
    path, cache, spec = recorded
    native = dataclasses.replace(spec, source_size=None, jpeg_quality=None)  # the old evaluation frames
    frames, _ = replay(path, native)
    mean, p99 = _worst(frames, cache.images)
    assert mean > MEAN_TOL or p99 > P99_TOL, (mean, p99)
