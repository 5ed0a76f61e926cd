import hashlib
import struct
import subprocess
import sys

import pytest

from animatable.cli import main
from animatable.io import InputError, read_character
from animatable.io.gltf_export import write_glb

ROOT = __import__("conftest").ROOT
SAMPLE = ROOT / "samples" / "mannequin.glb"


def write(tmp_path, name, data):
    path = tmp_path / name
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


def glb_with(json_text: str) -> bytes:
    body = json_text.encode() + b" " * (-len(json_text) % 4)
    return struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(body)) + struct.pack("<II", len(body), 0x4E4F534A) + body


CASES = {
    "empty.glb": (b"", "file is empty"),
    "notes.txt": (b"hello", "unknown format .txt"),
    "truncated.glb": (SAMPLE.read_bytes()[:5000], "corrupt GLB"),
    "badjson.glb": (glb_with("{nope"), "corrupt glTF JSON"),
    "v1.glb": (struct.pack("<4sII", b"glTF", 1, 12), "version 1"),
    "meshopt.glb": (glb_with('{"asset": {"version": "2.0"}, "extensionsRequired": ["EXT_meshopt_compression"]}'), "meshopt"),
    "nofaces.obj": ("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces"),
    "nan.obj": ("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "NaN or infinite"),
    "huge.obj": ("v 0 0 0\nv 1e9 0 0\nv 0 1 0\nf 1 2 3\n", "absurd size"),
    "garbage.ply": (b"ply\nformat binary_little_endian 1.0\nelement vertex 10\nproperty float x\nend_header\n\x00", "corrupt PLY"),
    "fake.ply": (b"this is not a ply", "not a PLY"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_files_raise_one_line_input_errors(tmp_path, name):
    data, message = CASES[name]
    path = write(tmp_path, name, data)
    with pytest.raises(InputError) as err:
        read_character(path)
    text = str(err.value)
    assert message in text and str(path) in text and "\n" not in text


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_character(tmp_path / "absent.glb")
    (tmp_path / "dir.glb").mkdir()
    with pytest.raises(InputError, match="is a directory"):
        read_character(tmp_path / "dir.glb")


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "animatable.cli", *map(str, args)], capture_output=True, text=True, cwd=ROOT)


def test_cli_reports_user_errors_without_traceback(tmp_path):
    path = write(tmp_path, "truncated.glb", SAMPLE.read_bytes()[:5000])
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    result = run_cli("info", path)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr and str(path) in result.stderr
    out = tmp_path / "out.glb"
    out.write_bytes(b"previous result")
    result = run_cli("animate", path, "--motion", "walk", "-o", out)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert out.read_bytes() == b"previous result"                              # nothing half-written over it
    assert hashlib.sha256(path.read_bytes()).hexdigest() == digest             # the input is untouched


def test_cli_refuses_to_overwrite_the_input_and_bad_motions(tmp_path, capsule):
    mesh, rig = capsule
    src = write_glb(tmp_path / "rigged.glb", mesh, rig)
    before = src.read_bytes()
    assert main(["animate", str(src), "--motion", "walk", "-o", str(src)]) == 2
    assert main(["animate", str(src), "--motion", "moonwalk", "-o", str(tmp_path / "x.glb")]) == 2
    assert main(["animate", str(src), "--motion", "walk", "-o", str(tmp_path / "x.obj")]) == 2
    assert src.read_bytes() == before


def test_animating_an_unrigged_mesh_is_a_clear_error(tmp_path, capsule):
    mesh, _ = capsule
    src = write_glb(tmp_path / "plain.glb", mesh)
    with pytest.raises(InputError, match="has no skin"):
        from animatable.pipeline import animate_file
        animate_file(src, "walk", tmp_path / "out.glb")


def test_atomic_write_leaves_no_temporary_files(tmp_path, capsule):
    mesh, rig = capsule
    write_glb(tmp_path / "a.glb", mesh, rig)
    assert [p.name for p in tmp_path.iterdir()] == ["a.glb"]
    assert oct((tmp_path / "a.glb").stat().st_mode & 0o777) != "0o600"
