import torch

from animatable.model import precision


def test_autocast_is_bf16_only_where_the_cpu_runs_it_natively(monkeypatch):
    a, b = torch.randn(4, 8), torch.randn(8, 3)
    for native, dtype in ((True, torch.bfloat16), (False, torch.float32)):
        monkeypatch.setattr(torch.cpu, "_is_amx_tile_supported", lambda: native)
        monkeypatch.setattr(torch.cpu, "_is_avx512_bf16_supported", lambda: False)
        with precision.autocast("cpu"):
            assert (a @ b).dtype == dtype
        with precision.autocast("cpu", enabled=False):
            assert (a @ b).dtype == torch.float32
