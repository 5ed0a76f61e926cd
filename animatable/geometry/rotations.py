"""Rotation conversions on batches: matrices, unit quaternions (w, x, y, z), axis-angle, Euler angles and 6D.

Every function takes torch tensors or numpy arrays of any leading shape ``(...)`` and returns the same kind
(numpy in -> numpy out, float64 unless the input is another float type).
"""

from __future__ import annotations

import functools

import numpy as np
import torch
from torch import Tensor


def _is_float_array(a) -> bool:
    return isinstance(a, np.ndarray) and a.dtype.kind == "f"


def array_api(fn):
    """Lets a torch function take and return numpy arrays: float numpy inputs become float64 tensors, results
    numpy again; integer arrays (index arrays such as ``parents``) pass through untouched."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        if not any(_is_float_array(a) for a in (*args, *kwargs.values())):
            return fn(*args, **kwargs)
        as_torch = lambda a: torch.from_numpy(np.require(a, np.float64, ['W'])) if _is_float_array(a) else a
        out = fn(*map(as_torch, args), **{k: as_torch(v) for k, v in kwargs.items()})
        return tuple(o.numpy() for o in out) if isinstance(out, tuple) else out.numpy()

    return wrapper


@array_api
def quat_to_matrix(q: Tensor) -> Tensor:
    """Rotation matrices (..., 3, 3) from quaternions (..., 4) in (w, x, y, z) order; q need not be unit."""
    w, x, y, z = (q / q.norm(dim=-1, keepdim=True)).unbind(-1)
    rows = [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]
    return torch.stack(rows, -1).view(*q.shape[:-1], 3, 3)                  # (..., 3, 3)


@array_api
def matrix_to_quat(R: Tensor) -> Tensor:
    """Unit quaternions (..., 4), (w, x, y, z) with w >= 0, from rotation matrices (..., 3, 3)."""
    m = R.reshape(-1, 3, 3)
    t = torch.stack([1 + m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2], 1 + m[:, 0, 0] - m[:, 1, 1] - m[:, 2, 2],
                     1 - m[:, 0, 0] + m[:, 1, 1] - m[:, 2, 2], 1 - m[:, 0, 0] - m[:, 1, 1] + m[:, 2, 2]], -1)  # (B, 4)
    # Four candidate quaternions, each exact where its leading component is large; keep the best per matrix.
    cand = torch.stack([
        torch.stack([t[:, 0], m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1]], -1),
        torch.stack([m[:, 2, 1] - m[:, 1, 2], t[:, 1], m[:, 1, 0] + m[:, 0, 1], m[:, 0, 2] + m[:, 2, 0]], -1),
        torch.stack([m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] + m[:, 0, 1], t[:, 2], m[:, 2, 1] + m[:, 1, 2]], -1),
        torch.stack([m[:, 1, 0] - m[:, 0, 1], m[:, 0, 2] + m[:, 2, 0], m[:, 2, 1] + m[:, 1, 2], t[:, 3]], -1),
    ], 1)                                                                   # (B, 4 candidates, 4)
    best = t.argmax(-1)
    q = cand[torch.arange(len(m)), best]                                    # (B, 4)
    q = q / q.norm(dim=-1, keepdim=True)
    q = torch.where(q[:, :1] < 0, -q, q)
    return q.view(*R.shape[:-2], 4)


@array_api
def quat_multiply(a: Tensor, b: Tensor) -> Tensor:
    """Hamilton product a * b of quaternions (..., 4), (w, x, y, z); broadcasts."""
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                        aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw], -1)


@array_api
def quat_conjugate(q: Tensor) -> Tensor:
    """Conjugates (..., 4): the inverse rotation of unit quaternions."""
    return q * q.new_tensor([1.0, -1.0, -1.0, -1.0])


@array_api
def quat_rotate(q: Tensor, v: Tensor) -> Tensor:
    """Vectors v (..., 3) rotated by unit quaternions q (..., 4)."""
    u, w = q[..., 1:], q[..., :1]
    t = 2 * torch.cross(u, v, dim=-1)
    return v + w * t + torch.cross(u, t, dim=-1)


@array_api
def axis_angle_to_matrix(aa: Tensor) -> Tensor:
    """Rotation matrices (..., 3, 3) from axis-angle vectors (..., 3) (Rodrigues); the zero vector gives I."""
    angle = aa.norm(dim=-1, keepdim=True)                                   # (..., 1)
    half = angle / 2
    small = angle < 1e-8
    scale = torch.where(small, 0.5 - angle ** 2 / 48, torch.sin(half) / torch.where(small, torch.ones_like(angle), angle))
    return quat_to_matrix(torch.cat([torch.cos(half), aa * scale], -1))


@array_api
def matrix_to_axis_angle(R: Tensor) -> Tensor:
    """Axis-angle vectors (..., 3), angle in [0, pi], from rotation matrices (..., 3, 3)."""
    q = matrix_to_quat(R)
    sin_half = q[..., 1:].norm(dim=-1, keepdim=True)
    angle = 2 * torch.atan2(sin_half, q[..., :1])
    return q[..., 1:] * torch.where(sin_half < 1e-8, 2.0 / q[..., :1], angle / sin_half.clamp_min(1e-12))


_AXES = {"X": 0, "Y": 1, "Z": 2}


@array_api
def euler_to_matrix(angles: Tensor, order: str) -> Tensor:
    """Rotation matrices (..., 3, 3) from intrinsic Euler angles in radians (..., 3), applied in ``order``.

    ``order`` like "ZXY" means R = Rz(a0) @ Rx(a1) @ Ry(a2), the BVH convention for channels listed Z, X, Y.
    """
    R = None
    for i, axis in enumerate(order.upper()):
        aa = torch.zeros(*angles.shape[:-1], 3, dtype=angles.dtype, device=angles.device)
        aa[..., _AXES[axis]] = angles[..., i]
        Ri = axis_angle_to_matrix(aa)
        R = Ri if R is None else R @ Ri
    return R


@array_api
def matrix_to_sixd(R: Tensor) -> Tensor:
    """6D rotation features (..., 6): the first two columns of R (Zhou et al. 2019)."""
    return R[..., :, :2].transpose(-1, -2).reshape(*R.shape[:-2], 6)


@array_api
def sixd_to_matrix(d6: Tensor) -> Tensor:
    """Rotation matrices (..., 3, 3) from 6D features (..., 6) by Gram-Schmidt."""
    a, b = d6[..., :3], d6[..., 3:]
    x = a / a.norm(dim=-1, keepdim=True)
    y = b - (x * b).sum(-1, keepdim=True) * x
    y = y / y.norm(dim=-1, keepdim=True)
    return torch.stack([x, y, torch.cross(x, y, dim=-1)], -1)               # columns (..., 3, 3)


@array_api
def rotation_between(a: Tensor, b: Tensor) -> Tensor:
    """The smallest rotations (..., 3, 3) taking directions a (..., 3) onto directions b (..., 3)."""
    a = a / a.norm(dim=-1, keepdim=True)
    b = b / b.norm(dim=-1, keepdim=True)
    w = 1 + (a * b).sum(-1, keepdim=True)                                   # (..., 1), 2cos^2(theta/2)
    axis = torch.cross(a, b, dim=-1)
    # Opposite vectors: any axis orthogonal to a, turned by pi.
    ortho = torch.cross(a, torch.where(a[..., :1].abs() < 0.9, a.new_tensor([1.0, 0, 0]), a.new_tensor([0, 1.0, 0])), dim=-1)
    flip = w < 1e-9
    q = torch.where(flip, torch.cat([torch.zeros_like(w), ortho], -1), torch.cat([w, axis], -1))
    return quat_to_matrix(q)


@array_api
def nearest_rotation(A: Tensor) -> Tensor:
    """The rotation (..., 3, 3) closest to each matrix A (..., 3, 3) (polar decomposition via SVD)."""
    U, _, Vh = torch.linalg.svd(A)
    d = torch.sign(torch.det(U @ Vh))
    U = torch.cat([U[..., :2], U[..., 2:] * d[..., None, None]], -1)
    return U @ Vh


@array_api
def quat_slerp(a: Tensor, b: Tensor, t: Tensor) -> Tensor:
    """Spherical interpolation between unit quaternions a, b (..., 4) at fractions t (...,), shortest path."""
    dot = (a * b).sum(-1, keepdim=True)
    b = torch.where(dot < 0, -b, b)
    dot = dot.abs().clamp(max=1.0)
    theta = torch.acos(dot)
    t = t[..., None]
    near = theta < 1e-6
    sin = torch.sin(theta).clamp_min(1e-12)
    wa = torch.where(near, 1 - t, torch.sin((1 - t) * theta) / sin)
    wb = torch.where(near, t, torch.sin(t * theta) / sin)
    q = wa * a + wb * b
    return q / q.norm(dim=-1, keepdim=True)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A uniformly random rotation matrix (3, 3) (normalised Gaussian quaternion)."""
    q = rng.normal(size=4)
    return quat_to_matrix(q / np.linalg.norm(q))


def aligning_rotation(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """The rotation R (3, 3) that best turns the centred points src (P, 3) onto the centred dst (P, 3) in the least
    squares sense (Kabsch): R @ (src - mean) ~ dst - mean, never a reflection."""
    a, b = src - src.mean(0), dst - dst.mean(0)
    U, _, Vt = np.linalg.svd(b.T @ a)
    d = np.sign(np.linalg.det(U @ Vt))
    return U @ np.diag([1.0, 1.0, d]) @ Vt


def _quarter_turns() -> np.ndarray:
    import itertools

    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            R = np.zeros((3, 3))
            R[np.arange(3), perm] = signs
            if np.linalg.det(R) > 0:
                out.append(R)
    return np.stack(out)


QUARTER_TURNS = _quarter_turns()  # (24, 3, 3) rotations mapping the axes onto themselves (signed permutations, det +1):
                                  # every way a file can come turned (Z-up, facing -Z or +X, upside down, lying)
HALF_TURN = np.diag([-1.0, 1.0, -1.0])  # half round the up axis (+Y): facing +Z <-> facing -Z


def rotation_angle(R: np.ndarray) -> np.ndarray:
    """Angles in degrees (...) of rotations R (..., 3, 3)."""
    return np.degrees(np.arccos(np.clip((np.trace(R, axis1=-2, axis2=-1) - 1) / 2, -1, 1)))


def nearest_quarter_turn(R: np.ndarray) -> tuple[np.ndarray, float]:
    """The quarter-turn orientation (3, 3) nearest to the rotation R (3, 3), and the angle between them in degrees."""
    off = rotation_angle(QUARTER_TURNS @ R.T)                               # (24,)
    return QUARTER_TURNS[off.argmin()], float(off.min())
