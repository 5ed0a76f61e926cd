"""animatable: make any 3D humanoid character animation-ready — skeleton, blend weights and pose-to-rest.

    import animatable
    character = animatable.rig("hero.glb")          # or (vertices, faces), or an (N, 3) point array
    character.animate("walk").save("hero_walk.glb")
"""

from __future__ import annotations


def rig(source, skeleton: str = "standard", fingers: bool = True, keep_pose: bool = False, weights: str = "learned",
        influences: int = 4):
    """Rig a character: a file path, a `io.Mesh`/`io.Splats`, (vertices, faces) arrays or (N, 3) points, Y-up,
    facing +Z. Returns a `rigging.RiggedCharacter` with ``.save(path)``, ``.animate(motion)``, ``.heads``,
    ``.tails``, ``.weights``, ``.pose`` and ``.report``."""
    from .pipeline import rig_source
    from .rigging import RigOptions

    return rig_source(source, skeleton, RigOptions(fingers=fingers, keep_pose=keep_pose, weights=weights, influences=influences))


__all__ = ["rig"]
