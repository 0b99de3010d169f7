"""bf16 where the device has bf16 units, fp32 otherwise; the choice is reported."""

from __future__ import annotations

import torch

from act_iace.training import precision
from act_iace.training.precision import cpu_bf16_flags, cpu_name, training_precision

AMX = "processor\t: 0\nflags\t\t: fpu sse avx512f avx512_bf16 amx_bf16 amx_tile\n"
EPYC = "processor\t: 0\nflags\t\t: fpu sse avx2 avx512f\n"


def test_cpu_bf16_flags_read_cpuinfo() -> None:
    assert cpu_bf16_flags(AMX) == ["amx_bf16", "avx512_bf16"]
    assert cpu_bf16_flags(EPYC) == []
    assert cpu_bf16_flags("") == []


def test_cpu_name_says_the_model_and_its_bf16_units() -> None:
    amx = AMX.replace("flags", "model name\t: Intel(R) Xeon(R) Platinum 8481C CPU @ 2.70GHz\nflags")
    assert cpu_name(amx) == "Intel(R) Xeon(R) Platinum 8481C CPU @ 2.70GHz, amx_bf16 avx512_bf16"
    assert cpu_name("model name\t: AMD EPYC\n" + EPYC) == "AMD EPYC, no bf16 units"
    assert cpu_name(EPYC) is None


def test_training_precision_falls_back_to_fp32_without_bf16_units(monkeypatch) -> None:
    cpu = torch.device("cpu")
    monkeypatch.setattr(precision, "cpu_bf16_flags", lambda: ["amx_bf16"])
    assert training_precision(cpu, amp=True) == "bf16"
    assert training_precision(cpu, amp=False) == "fp32"
    monkeypatch.setattr(precision, "cpu_bf16_flags", lambda: [])
    assert training_precision(cpu, amp=True) == "fp32"
    assert training_precision(torch.device("cuda"), amp=True) == "bf16"


def test_bf16_autocast_runs_a_linear_in_bf16_on_cpu() -> None:
    layer = torch.nn.Linear(4, 3)
    with precision.autocast(torch.device("cpu"), "bf16"):
        assert layer(torch.randn(2, 4)).dtype == torch.bfloat16
    with precision.autocast(torch.device("cpu"), "fp32"):
        assert layer(torch.randn(2, 4)).dtype == torch.float32
