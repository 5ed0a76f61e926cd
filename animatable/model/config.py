"""Model configuration as one small dataclass, presets as data."""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class ModelConfig:
    dim: int = 256            # C, width of every token
    n_heads: int = 8
    n_enc_layers: int = 4     # self-attention layers over the shape latents
    n_bone_layers: int = 2    # masked causal layers of the structure-aware transformer
    n_latents: int = 256      # M, FPS-subsampled latents
    n_points: int = 8192      # N, surface samples fed to the encoder
    n_bones: int = 52         # K
    n_freqs: int = 8          # Fourier frequencies per axis of the positional encoding
    weights: bool = True      # decode blend weights (the coarse stage predicts bones only)
    parents: bool = True      # bones see their parents' attributes (structure-aware, level by level); the coarse
                              # stage predicts every bone at once from the shape: a parent's pose-to-rest rotation
                              # would hand the children the very orientation it has to learn to read
    frame: float = 1.0        # inputs are shrunk by this factor inside the unit frame (they fill [-1/frame, 1/frame]):
                              # real characters, bare of the synthetic data's props, read best a little smaller
    hand_points: int = 0      # hierarchical sampling (§3.3): surface samples added about each hand, where a first
                              # reading of the N uniform ones put it (`data.batches.hand_balls`); 0: one reading
    hand_latents: int = 0     # latents FPS'd among each hand's samples, on top of the M

    def __post_init__(self):
        if self.frame <= 0:
            raise ValueError(f"frame={self.frame} must be positive (the unit frame's shrink)")
        if (self.hand_points > 0) != (self.hand_latents > 0) or not 0 <= self.hand_latents <= self.hand_points:
            raise ValueError(f"hand_points={self.hand_points} and hand_latents={self.hand_latents}: both zero, or "
                             "0 < hand_latents <= hand_points")
        if self.dim % self.n_heads:
            raise ValueError(f"dim={self.dim} is not divisible by n_heads={self.n_heads}")

    def to_dict(self) -> dict:
        return asdict(self)


PRESETS = {
    "tiny": ModelConfig(dim=64, n_heads=4, n_enc_layers=1, n_bone_layers=1, n_latents=64, n_points=1024),
    "cpu": ModelConfig(dim=192, n_heads=6, n_enc_layers=4, n_bone_layers=2, n_latents=256, n_points=4096),
    "coarse": ModelConfig(dim=128, n_heads=4, n_enc_layers=3, n_bone_layers=1, n_latents=128, n_points=2048, weights=False,
                          parents=False),
    "base": ModelConfig(),
    "paper": ModelConfig(dim=512, n_heads=8, n_enc_layers=8, n_bone_layers=4, n_latents=512, n_points=32768),
}
