"""The turn classifier: a shape encoder with a pooled head naming which of the 24 quarter turns
(`geometry.rotations.QUARTER_TURNS`) a character was turned by from standing up facing +Z. The rig reads it as a
facing cue (`orientation.faced`): its log-odds of "as it stands" against "turned half round"."""

from __future__ import annotations

import torch
from torch import nn

from ..geometry.rotations import QUARTER_TURNS
from .config import ModelConfig
from .encoder import ShapeEncoder


class TurnHead(nn.Module):
    """Pooled shape latents (B, M, C) -> logits (B, 24) over QUARTER_TURNS: the turn that was applied."""

    def __init__(self, dim: int):
        super().__init__()
        self.norm = nn.LayerNorm(2 * dim)
        self.mlp = nn.Sequential(nn.Linear(2 * dim, 256), nn.GELU(), nn.Linear(256, len(QUARTER_TURNS)))

    def forward(self, latents: torch.Tensor) -> torch.Tensor:
        pooled = torch.cat([latents.mean(1), latents.amax(1)], -1).float()     # (B, 2C)
        return self.mlp(self.norm(pooled))


class TurnClassifier(nn.Module):
    """Unit-frame samples (B, N, 3), normals (B, N, 3), latent indices (B, M) -> logits (B, 24)."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.cfg = cfg
        self.encoder = ShapeEncoder(cfg)
        self.head = TurnHead(cfg.dim)

    def forward(self, points: torch.Tensor, normals: torch.Tensor, latent_idx: torch.Tensor) -> torch.Tensor:
        return self.head(self.encoder(points, normals, latent_idx))


def load_turns(path) -> TurnClassifier:
    """A TurnClassifier rebuilt from shipped weights (`train.export_weights`'s format) (fp32, eval mode); a file that does not fit says so."""
    state = torch.load(path, map_location="cpu", weights_only=False)
    model = TurnClassifier(ModelConfig(**state["model_config"]))
    try:
        model.load_state_dict({k: v.float() for k, v in state["model"].items()})
    except RuntimeError as err:
        raise ValueError(f"{path}: weights do not fit the turn classifier ({str(err).splitlines()[0]})") from None
    return model.eval()
