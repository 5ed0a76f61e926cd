"""The rigger network: one shared shape encoding feeds the weight decoder and the bone decoder (the reference
re-encodes the shape in five separate backbones); ``forward(batch)`` returns outputs and, with targets, losses."""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from ..geometry.dual_quaternions import dq_apply
from ..skeleton import Skeleton
from .config import ModelConfig
from .decoders import BoneQueries, WeightDecoder
from .encoder import ShapeEncoder
from .losses import joint_loss, pose_loss, prior_loss, weight_loss
from .structure import StructureAwareTransformer

# The priors average over a few bones and normalise short directions, so per entry their gradient on a joint was
# measured ~100x the joint L1's at weight 0.1 — enough to pin the thighs' heads to their tails (17 % error). At
# 0.001 the two are comparable and the L1 on bones leads.
LOSS_WEIGHTS = {"weights": 1.0, "joints": 1.0, "pose": 1.0, "prior": 0.001}


class Rigger(nn.Module):
    def __init__(self, cfg: ModelConfig, skeleton: Skeleton):
        super().__init__()
        if cfg.n_bones != skeleton.n_bones:
            raise ValueError(f"weights do not fit the skeleton: the model has {cfg.n_bones} bones, {skeleton.name} {skeleton.n_bones}")
        self.cfg, self.skeleton = cfg, skeleton
        self.trained_on: tuple[str, ...] = ()  # real characters in its training data (file stems; `load_rigger`)
        self.encoder = ShapeEncoder(cfg)
        self.weights = WeightDecoder(cfg) if cfg.weights else None
        self.bones = BoneQueries(cfg)
        self.structure = StructureAwareTransformer(cfg, skeleton.parents, skeleton.levels if cfg.parents else np.zeros(skeleton.n_bones, int))

    def extra_repr(self) -> str:
        return f"params={sum(p.numel() for p in self.parameters()) / 1e6:.1f}M, K={self.cfg.n_bones}"

    def forward(self, batch: dict, parent_noise: float = 0.0, self_feed: bool = False,
                loss_weights: dict = LOSS_WEIGHTS) -> tuple[dict, dict | None]:
        """batch: points, normals (B, N, 3), latent_idx (B, M), queries (B, Q, 3) (without them, no weights); with
        targets also query_weights (B, Q, K), heads, tails, rest_heads, rest_tails (B, K, 3), pose_to_rest (B, K, 8),
        bone_mask (B, K).

        Training feeds ground-truth parent attributes, jittered by ``parent_noise``; with ``self_feed`` the parents
        are the model's own level-by-level predictions (scheduled sampling), so training sees what inference sees.
        ``loss_weights``: each loss term's weight in the total. Without targets the bones are decoded level by level."""
        latents = self.encoder(batch["points"], batch["normals"], batch["latent_idx"])  # (B, M, C), once per shape
        decode = self.weights is not None and "queries" in batch                    # no queries: bones alone
        out = {"weight_logits": self.weights(batch["queries"], latents)} if decode else {}  # (B, Q, K)
        tokens = self.bones(latents)                                                # (B, K, C)
        if "heads" not in batch:
            out["joints"], out["pose"] = self.structure.decode(tokens)
            return out, None
        attrs = torch.cat([batch["heads"], batch["tails"], batch["pose_to_rest"]], -1)  # (B, K, 14)
        if not self.cfg.parents:                                                    # every bone from the shape alone
            attrs = torch.zeros_like(attrs)
        elif parent_noise > 0:
            attrs = attrs + parent_noise * torch.randn_like(attrs)
        if self_feed and self.cfg.parents:  # parents exactly as inference sees them: the level-by-level decode of this very shape
            joints, dq = self.structure.decode(tokens.detach())
            attrs = torch.cat([joints, dq], -1).to(attrs.dtype)
        out["joints"], out["pose"] = self.structure(tokens, attrs)
        return out, self.losses(out, batch, loss_weights)

    def losses(self, out: dict, batch: dict, loss_weights: dict = LOSS_WEIGHTS) -> dict:
        mask = batch["bone_mask"]
        joints, dq = out["joints"].float(), out["pose"]
        rest = torch.cat([dq_apply(dq, joints[..., :3]), dq_apply(dq, joints[..., 3:])], -1)  # predicted rest bones
        terms = {"joints": joint_loss(joints, batch["heads"], batch["tails"], mask),
                 "pose": pose_loss(dq, batch["pose_to_rest"], batch["heads"], batch["tails"], batch["rest_heads"],
                                   batch["rest_tails"], mask),
                 "prior": prior_loss(joints, rest, self.skeleton, mask)}
        if "weight_logits" in out:
            terms["weights"] = weight_loss(out["weight_logits"], batch["query_weights"])
        terms["total"] = sum(loss_weights[k] * v for k, v in terms.items())
        return terms


def load_rigger(path, skeleton: Skeleton) -> Rigger:
    """A Rigger rebuilt from shipped fp16 weights: the config stored beside the weights makes the exact model, and
    every key and shape is checked (a mismatch names the tensor). Loading one also keeps freed memory for reuse."""
    from .allocator import keep_freed_memory
    from .config import ModelConfig

    keep_freed_memory()
    state = torch.load(path, map_location="cpu", weights_only=False)
    model = Rigger(ModelConfig(**state["model_config"]), skeleton)
    own = model.state_dict()
    missing, extra = set(own) - set(state["model"]), set(state["model"]) - set(own)
    if missing or extra:
        raise ValueError(f"{path}: weights do not fit the model (missing {sorted(missing)[:3]}, extra {sorted(extra)[:3]})")
    for key, value in state["model"].items():
        if value.shape != own[key].shape:
            raise ValueError(f"{path}: {key} has shape {tuple(value.shape)}, the model wants {tuple(own[key].shape)}")
    model.load_state_dict({k: v.float() for k, v in state["model"].items()})
    model.trained_on = tuple(state.get("meta", {}).get("real_trained_on", ()))
    return model.eval()
