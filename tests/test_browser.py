"""The web app in a real browser (Playwright + Debian's headless Chromium): upload the sample, see 52 bones, heat
maps that change with the bone, a motion whose frames advance, a download that passes the glTF validator, and the
note a character the rig stood up gets (gone with "it stands upright in the file" ticked), and the note and the extra
joint of a character standing on a base."""

import json
import os
import shutil
import socket
import subprocess
import threading
import time
from pathlib import Path

import pytest

from conftest import assert_valid_gltf, lying_sample, sample_on_a_disc

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "tests" / "browser" / "viewer.mjs"
NODE_MODULES = ROOT / ".cache" / "node" / "node_modules"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def server(tmp_path):
    import uvicorn

    from animatable.app.assets import have_assets
    from animatable.app.server import create_app

    if not have_assets():
        pytest.skip("three.js not copied into the package (make test does it)")
    port = _free_port()
    srv = uvicorn.Server(uvicorn.Config(create_app(tmp_path / "jobs"), host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=srv.run, daemon=True)
    thread.start()
    while not srv.started:
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}/"
    srv.should_exit = True
    thread.join(10)


def test_viewer_rigs_shows_heat_maps_plays_and_downloads(server, tmp_path):
    if not (NODE_MODULES / "playwright-core").is_dir() or not Path(CHROMIUM).exists() or not shutil.which("node"):
        pytest.skip("needs node, playwright-core (make test installs it) and Debian's chromium")
    lying = lying_sample(tmp_path / "lying.glb")                              # the rig stands it up
    disc = sample_on_a_disc(tmp_path / "disc.glb")                           # the rig finds its base
    out = subprocess.run(["node", str(SCRIPT), server, str(ROOT / "samples" / "mannequin.glb"), str(tmp_path), str(lying),
                          str(disc)],
                         capture_output=True, text=True, timeout=400, env={**os.environ, "NODE_PATH": str(NODE_MODULES),
                                                                             "CHROMIUM": CHROMIUM})
    seen = json.loads(out.stdout.strip().splitlines()[-1]) if out.stdout.strip() else {}
    assert out.returncode == 0, out.stderr[-2000:]
    assert seen["errors"] == [] and seen["status"] == "done"
    assert seen["bones"] == 52 and seen["pose"] == "rest" and seen["poseToggled"] == "input"   # opens in the T-pose
    assert any(s.startswith("network") for s in seen["stages"])
    assert seen["heatLeftArm"] > 10 and seen["heatRightUpLeg"] > 10 and seen["heatLeftArm"] != seen["heatRightUpLeg"]
    assert seen["clip"] == "walk" and seen["timeMoves"] >= 5 and seen["frames"] > 5   # it plays
    assert_valid_gltf(tmp_path / "download.glb")
    stood = lambda notes: any(n.startswith("stood up") for n in notes)
    assert not stood(seen["notes"]) and stood(seen["lyingNotes"]) and not stood(seen["uprightNotes"])  # the way back
    on_base = lambda notes: any(n.startswith("its base") for n in notes)
    assert not on_base(seen["notes"]) and on_base(seen["discNotes"]) and seen["discBones"] == 53  # + its own joint
    assert (tmp_path / "screenshot.png").stat().st_size > 20_000
    shots = ROOT / "out" / "browser"
    shots.mkdir(parents=True, exist_ok=True)
    for name in ("screenshot.png", "screenshot_walk.png"):                     # kept in the test output
        shutil.copyfile(tmp_path / name, shots / name)
