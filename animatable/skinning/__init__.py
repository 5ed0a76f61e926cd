"""Geometric blend weights for a given skeleton (no learning): bone heat on meshes, point clouds and splats."""
