"""Pictures of characters and their skeletons (front and side), for people who judge rigs by looking."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def preview_png(path: str | Path, frames: list[tuple[np.ndarray, np.ndarray]], faces: np.ndarray, parents: np.ndarray,
                titles: list[str] | None = None, size: float = 2.6) -> Path:
    """A PNG with one column per frame (vertices (V, 3), joints (K, 3)), front view on top and side view below.

    Faces are drawn as a flat-shaded silhouette (painter's order), bones as green lines with red joints.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    n = len(frames)
    fig, axes = plt.subplots(2, n, figsize=(size * n, size * 2.1), squeeze=False)
    allv = np.concatenate([v for v, _ in frames])
    lo, hi = allv.min(0), allv.max(0)
    half = (hi - lo).max() / 2 * 1.05
    mid = (lo + hi) / 2
    for c, (verts, joints) in enumerate(frames):
        for r, (ax_h, ax_d) in enumerate(((0, 2), (2, 0))):  # front: x right, z toward viewer; side: z right
            ax = axes[r, c]
            sign = 1 if r == 0 else -1
            tri = verts[faces]                                              # (F, 3, 3)
            depth = tri[..., ax_d].mean(1) * sign
            order = np.argsort(depth)
            normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
            normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
            view = np.zeros(3)
            view[ax_d] = sign
            shade = 0.35 + 0.6 * np.abs(normal @ view)
            xy = np.stack([tri[..., ax_h] * (sign if r == 0 else -1), tri[..., 1]], -1)
            ax.add_collection(PolyCollection(xy[order], facecolors=np.c_[shade[order, None] * [0.85, 0.75, 0.7], np.ones(len(order))],
                                             edgecolors="none"))
            jx, jy = joints[:, ax_h] * (sign if r == 0 else -1), joints[:, 1]
            for k, p in enumerate(parents):
                if p >= 0:
                    ax.plot([jx[p], jx[k]], [jy[p], jy[k]], color="#1a9e3a", lw=1.2)
            ax.scatter(jx, jy, s=4, color="#d62728", zorder=3)
            cx = mid[ax_h] * (sign if r == 0 else -1)
            ax.set_xlim(cx - half, cx + half)
            ax.set_ylim(mid[1] - half, mid[1] + half)
            ax.set_aspect("equal")
            ax.axis("off")
        if titles:
            axes[0, c].set_title(titles[c], fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)


def sample_sheet_png(path: str | Path, samples: list[dict], parents: np.ndarray, columns: int = 8, size: float = 2.0) -> Path:
    """A contact sheet of training samples: front view of the surface samples coloured by dominant bone, with the
    posed skeleton drawn over them."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = int(np.ceil(len(samples) / columns))
    fig, axes = plt.subplots(rows, columns, figsize=(size * columns, size * 1.3 * rows), squeeze=False)
    palette = plt.get_cmap("tab20")
    for ax, s in zip(axes.ravel(), samples):
        pts, heads = s["points"], s["heads"]
        dominant = s["point_weights"].argmax(1)
        ax.scatter(pts[:, 0], pts[:, 1], s=0.3, c=palette(dominant % 20), linewidths=0)
        for k, p in enumerate(parents):
            if p >= 0:
                ax.plot(heads[[p, k], 0], heads[[p, k], 1], color="black", lw=0.6)
        ax.set_aspect("equal")
    for ax in axes.ravel():
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
