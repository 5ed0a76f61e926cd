"""Copy the parts of three.js the viewer imports from an npm install into the package, so the app works offline.

    python -m animatable.app.assets .cache/node/node_modules/three      (make serve / make test do this)
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

VENDOR = Path(__file__).parent / "static" / "vendor"
FILES = ["build/three.module.js", "build/three.core.js", "examples/jsm/loaders/GLTFLoader.js",
         "examples/jsm/utils/BufferGeometryUtils.js", "examples/jsm/utils/SkeletonUtils.js",
         "examples/jsm/controls/OrbitControls.js", "LICENSE"]


def have_assets() -> bool:
    return all((VENDOR / "three" / f).is_file() for f in FILES)


def copy_assets(three: Path) -> None:
    for name in FILES:
        target = VENDOR / "three" / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(three / name, target)


if __name__ == "__main__":
    copy_assets(Path(sys.argv[1]))
    print(f"copied three.js into {VENDOR}")
