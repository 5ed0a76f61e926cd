"""Geometric blend weights for a given skeleton (no learning): bone heat on meshes, point clouds and splats."""

WEIGHT_SOURCES = ("learned", "heat", "blend")  # `animatable rig --weights`: the network's, bone heat's on the predicted
# skeleton, or their mean (benchmarks/validate_real.py scores all three)


def blended(learned, heat):
    """(V, K) "blend" weights: the mean of the network's and bone heat's (V, K) on the same skeleton."""
    return 0.5 * (learned + heat)
