"""BVH motion capture: parse into a `Motion` (local rotations per frame, root path) and write one back."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..geometry.rotations import euler_to_matrix, matrix_to_quat, quat_to_matrix
from ..motion import Motion
from .errors import InputError
from .files import read_input_bytes, write_atomic

_ROT = {"Xrotation": "X", "Yrotation": "Y", "Zrotation": "Z"}
_POS = {"Xposition": 0, "Yposition": 1, "Zposition": 2}


def read_bvh(path: str | Path) -> Motion:
    """A Motion from a BVH file; one-line InputError for a malformed hierarchy or motion block."""
    path = Path(path)
    text = read_input_bytes(path).decode("latin-1")
    head, sep, motion = text.partition("MOTION")
    if "HIERARCHY" not in head or not sep:
        raise InputError(f"{path}: not a BVH file (no HIERARCHY/MOTION sections)")
    names, parents, offsets, channels, ends = _hierarchy(path, head.split("HIERARCHY", 1)[1].split())
    frames = re.search(r"Frames:\s*(\d+)", motion)
    frame_time = re.search(r"Frame Time:\s*([0-9.eE+-]+)", motion)
    if not frames or not frame_time:
        raise InputError(f"{path}: BVH motion block lacks 'Frames:' or 'Frame Time:'")
    body = motion[frame_time.end():]
    n_frames, n_channels = int(frames.group(1)), sum(len(c) for c in channels)
    try:
        values = np.array(body.split(), np.float64)
    except ValueError:
        raise InputError(f"{path}: BVH motion data has non-numeric values") from None
    if n_frames == 0 or len(values) < n_frames * n_channels:
        raise InputError(f"{path}: BVH has {len(values)} motion values, expected {n_frames} x {n_channels}")
    values = values[: n_frames * n_channels].reshape(n_frames, n_channels)
    if not np.isfinite(values).all():
        raise InputError(f"{path}: BVH motion has NaN or infinite values")
    J = len(names)
    rotations = np.tile(np.eye(3), (n_frames, J, 1, 1))
    positions = np.tile(offsets, (n_frames, 1, 1))
    col = 0
    for j, chans in enumerate(channels):
        block = values[:, col: col + len(chans)]
        rot_cols = [i for i, c in enumerate(chans) if c in _ROT]
        if rot_cols:
            order = "".join(_ROT[chans[i]] for i in rot_cols)
            rotations[:, j] = euler_to_matrix(np.radians(block[:, rot_cols]), order)
        for i, c in enumerate(chans):
            if c in _POS:
                positions[:, j, _POS[c]] = block[:, i]
        col += len(chans)
    fps = 1.0 / float(frame_time.group(1)) if float(frame_time.group(1)) > 0 else 30.0
    return Motion(names=tuple(names), parents=np.array(parents), offsets=np.array(offsets),
                  rotations=matrix_to_quat(rotations), translations=positions, fps=fps, end_offsets=ends, name=path.stem)


def _hierarchy(path, tokens: list[str]):
    """Joint names, parents, offsets, channel lists and End Site offsets (by parent joint) from the HIERARCHY tokens."""
    names, parents, offsets, channels, ends = [], [], [], [], {}
    stack, pending, i = [], None, 0  # stack entries: ("joint", j) or ("end", parent j)
    try:
        while i < len(tokens):
            tok = tokens[i]
            if tok in ("ROOT", "JOINT"):
                parent = next((j for kind, j in reversed(stack) if kind == "joint"), -1)
                names.append(tokens[i + 1])
                parents.append(parent)
                offsets.append([0.0, 0.0, 0.0])
                channels.append([])
                pending, i = ("joint", len(names) - 1), i + 2
            elif tok == "End":
                pending, i = ("end", stack[-1][1]), i + 2
            elif tok == "{":
                stack.append(pending)
                i += 1
            elif tok == "}":
                stack.pop()
                i += 1
            elif tok == "OFFSET":
                kind, j = stack[-1]
                off = [float(v) for v in tokens[i + 1: i + 4]]
                if kind == "end":
                    ends[j] = np.array(off)
                else:
                    offsets[j] = off
                i += 4
            elif tok == "CHANNELS":
                n = int(tokens[i + 1])
                channels[stack[-1][1]] = tokens[i + 2: i + 2 + n]
                i += 2 + n
            else:
                i += 1
    except (IndexError, ValueError, TypeError):
        raise InputError(f"{path}: malformed BVH hierarchy near token {i}") from None
    if not names or stack:
        raise InputError(f"{path}: malformed BVH hierarchy (unbalanced braces or no joints)")
    return names, parents, offsets, channels, ends


def bvh_text(motion: Motion) -> str:
    """BVH text for a motion: root with position + ZXY rotation channels, every joint with ZXY rotations."""
    lines = ["HIERARCHY"]
    children = {j: [c for c in range(len(motion.names)) if motion.parents[c] == j] for j in range(len(motion.names))}

    def emit(j, depth):
        pad = "  " * depth
        lines.append(f"{pad}{'ROOT' if motion.parents[j] < 0 else 'JOINT'} {motion.names[j]}")
        lines.append(pad + "{")
        lines.append(f"{pad}  OFFSET {' '.join(f'{v:.6f}' for v in motion.offsets[j])}")
        chans = "Xposition Yposition Zposition Zrotation Xrotation Yrotation" if motion.parents[j] < 0 else "Zrotation Xrotation Yrotation"
        lines.append(f"{pad}  CHANNELS {len(chans.split())} {chans}")
        for c in children[j]:
            emit(c, depth + 1)
        if not children[j]:
            end = motion.end_offsets.get(j, np.zeros(3))
            lines.extend([f"{pad}  End Site", f"{pad}  {{", f"{pad}    OFFSET {' '.join(f'{v:.6f}' for v in end)}", f"{pad}  }}"])
        lines.append(pad + "}")

    emit(0, 0)
    zxy = np.degrees(_matrix_to_zxy(quat_to_matrix(motion.rotations)))     # (T, J, 3)
    lines += ["MOTION", f"Frames: {motion.n_frames}", f"Frame Time: {1.0 / motion.fps:.9f}"]
    for t in range(motion.n_frames):
        row = [motion.translations[t, 0]] + [zxy[t, j] for j in range(len(motion.names))]
        lines.append(" ".join(f"{v:.5f}" for v in np.concatenate(row)))
    return "\n".join(lines) + "\n"


def _matrix_to_zxy(R: np.ndarray) -> np.ndarray:
    """Angles (..., 3) (z, x, y) with R = Rz Rx Ry."""
    x = np.arcsin(np.clip(R[..., 2, 1], -1, 1))
    z = np.arctan2(-R[..., 0, 1], R[..., 1, 1])
    y = np.arctan2(-R[..., 2, 0], R[..., 2, 2])
    return np.stack([z, x, y], -1)


def write_bvh(path: str | Path, motion: Motion) -> Path:
    return write_atomic(path, bvh_text(motion).encode())
