"""Which arithmetic a training step runs in: bf16 autocast where the device has bf16 units, else fp32.

`train.amp=true` asks for bf16 autocast. On CUDA it is used as is. On a CPU it is used only when the CPU
has bf16 matrix or vector units (Intel AMX `amx_bf16`, or `avx512_bf16`): there oneDNN runs bf16
convolutions and matmuls several times faster than fp32; without them autocast would emulate bf16 and be
slower, so such a CPU trains in fp32 and the run records that it did (`run.json` "precision").
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import torch

BF16_CPU_FLAGS = ("amx_bf16", "avx512_bf16")


def _cpuinfo(text: str | None) -> str:
    """`text`, or this machine's /proc/cpuinfo ("" where there is none)."""
    if text is not None:
        return text
    path = Path("/proc/cpuinfo")
    return path.read_text() if path.is_file() else ""


def cpu_bf16_flags(cpuinfo: str | None = None) -> list[str]:
    """The bf16 feature flags of this CPU (from /proc/cpuinfo, or the text given), in BF16_CPU_FLAGS order."""
    cpuinfo = _cpuinfo(cpuinfo)
    flags: set[str] = set()
    for line in cpuinfo.splitlines():
        if line.startswith("flags"):
            flags.update(line.split(":", 1)[1].split())
            break
    return [f for f in BF16_CPU_FLAGS if f in flags]


def cpu_name(cpuinfo: str | None = None) -> str | None:
    """The CPU's model name and its bf16 flags (from /proc/cpuinfo, or the text given), e.g.
    "AMD EPYC, no bf16 units" or "Intel(R) Xeon(R) Platinum 8481C, amx_bf16 avx512_bf16"; None if unknown."""
    cpuinfo = _cpuinfo(cpuinfo)
    for line in cpuinfo.splitlines():
        if line.startswith("model name"):
            flags = cpu_bf16_flags(cpuinfo)
            return f"{line.split(':', 1)[1].strip()}, {' '.join(flags) if flags else 'no bf16 units'}"
    return None


def training_precision(device: torch.device, amp: bool) -> str:
    """ "bf16" or "fp32": what a step on `device` runs in when `train.amp` is `amp`."""
    if not amp:
        return "fp32"
    if device.type == "cuda":
        return "bf16"
    if device.type == "cpu" and cpu_bf16_flags():
        return "bf16"
    return "fp32"


def autocast(device: torch.device, precision: str) -> contextlib.AbstractContextManager:
    """The context a forward pass runs under for `precision` ("bf16" | "fp32")."""
    if precision == "bf16":
        return torch.autocast(device.type, dtype=torch.bfloat16)
    return contextlib.nullcontext()
