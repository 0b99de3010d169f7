"""Random-shift augmentation: each image is its border-replicated, shifted self."""

from __future__ import annotations

import pytest
import torch
import torch.nn.functional as F

from act_iace.data.augment import random_shift


def _reference(image: torch.Tensor, dy: int, dx: int, pad: int) -> torch.Tensor:
    """Pad by replicating the border, then crop at offset (pad + dy, pad + dx): DrQ's definition."""
    h, w = image.shape[-2:]
    padded = F.pad(image[None].float(), (pad, pad, pad, pad), mode="replicate")[0]
    return padded[:, pad + dy : pad + dy + h, pad + dx : pad + dx + w].to(image.dtype)


def test_random_shift_is_a_replicate_padded_crop_per_image() -> None:
    torch.manual_seed(0)
    images = torch.randint(0, 256, (3, 2, 3, 9, 11), dtype=torch.uint8)
    pad = 3
    gen = torch.Generator().manual_seed(7)
    out = random_shift(images, pad, generator=gen)
    assert out.shape == images.shape and out.dtype == torch.uint8
    assert out.permute(0, 1, 3, 4, 2).is_contiguous()  # channels-last, as the loader's batches
    shifts = torch.randint(-pad, pad + 1, (6, 2), generator=torch.Generator().manual_seed(7))
    flat_in, flat_out = images.reshape(6, 3, 9, 11), out.reshape(6, 3, 9, 11)
    for m, (dy, dx) in enumerate(shifts.tolist()):
        torch.testing.assert_close(flat_out[m], _reference(flat_in[m], dy, dx, pad), rtol=0, atol=0)
    assert len({tuple(s) for s in shifts.tolist()}) > 1  # the images got different shifts


def test_random_shift_covers_every_offset_and_zero_pad_is_identity() -> None:
    image = torch.arange(7 * 7, dtype=torch.float32).view(1, 1, 1, 7, 7).expand(400, 1, 1, 7, 7)
    out = random_shift(image, 2, generator=torch.Generator().manual_seed(0))
    # the centre pixel (3, 3) lands on rows 1..5 and columns 1..5: all 25 offsets occur
    centre = {tuple(x) for x in (out[:, 0, 0] == 24).nonzero()[:, 1:].tolist()}
    assert centre == {(r, c) for r in range(1, 6) for c in range(1, 6)}
    assert random_shift(image, 0) is image
    with pytest.raises(ValueError, match="pad must be >= 0"):
        random_shift(image, -1)
