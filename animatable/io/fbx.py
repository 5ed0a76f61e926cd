"""FBX through Blender, run headless in a separate process: FBX -> GLB on input, GLB -> FBX on output."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from dataclasses import replace
from pathlib import Path

from .errors import InputError
from .files import read_input_bytes, write_atomic

INSTALL_HINT = "FBX needs Blender on the PATH (Debian/Ubuntu: apt-get install blender)"
_SHIM = """
import numpy
if not hasattr(numpy, "bool"):  # Blender 3.x add-ons use numpy.bool, gone from numpy 1.24 to 1.26
    numpy.bool = numpy.bool_
"""
_IMPORT = _SHIM + """
import bpy, sys
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.fbx(filepath=sys.argv[-2])
bpy.ops.export_scene.gltf(filepath=sys.argv[-1], export_format="GLB")
"""
_EXPORT = _SHIM + """
import bpy, sys
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=sys.argv[-2])
bpy.ops.export_scene.fbx(filepath=sys.argv[-1], add_leaf_bones=False, bake_anim=True, path_mode="COPY", embed_textures=True)
"""


def blender() -> str | None:
    """Path of the Blender executable, or None when it is not installed."""
    return shutil.which("blender")


def _run_blender(script: str, src: Path, dst: Path, name: Path, timeout: float = 600) -> None:
    """Run a conversion script on src -> dst; errors name the user's file ``name``."""
    exe = blender()
    if exe is None:
        raise InputError(f"{name}: {INSTALL_HINT}")
    cmd = [exe, "-b", "--factory-startup", "--python-expr", script, "--", str(src), str(dst)]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if result.returncode != 0 or not dst.exists():
        last = (result.stderr or result.stdout).strip().splitlines()[-1:] or ["no output"]
        raise InputError(f"{name}: Blender could not convert it ({last[0].strip()[:150]})")


def read_fbx(path: Path):
    """A Mesh from an FBX file, converted to GLB by Blender first."""
    from .gltf import read_gltf

    read_input_bytes(path)  # the same checks as every other input before starting Blender
    with tempfile.TemporaryDirectory() as tmp:
        glb = Path(tmp) / "converted.glb"
        _run_blender(_IMPORT, path, glb, path)
        mesh = read_gltf(glb, glb.read_bytes())
    return replace(mesh, frame=replace(mesh.frame, path=str(path), format="fbx"))


def glb_to_fbx(glb: Path, fbx: Path) -> Path:
    """Convert a GLB we wrote into FBX (textures embedded, animations baked), written atomically."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.fbx"
        _run_blender(_EXPORT, glb, out, fbx)
        return write_atomic(fbx, out.read_bytes())
