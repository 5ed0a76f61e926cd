"""The web app's server: rig an upload through the job queue, serve its variants, refuse what it should."""

import shutil
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from starlette.testclient import TestClient

from animatable.app.jobs import Busy, JobQueue
from animatable.app.server import create_app
from animatable.io import read_character
from conftest import assert_valid_gltf, lying_sample, sample_on_a_disc

ROOT = Path(__file__).resolve().parent.parent
SAMPLE = ROOT / "samples" / "mannequin.glb"


def wait_done(client, job_id, timeout=180):
    end = time.time() + timeout
    while time.time() < end:
        job = client.get(f"/api/jobs/{job_id}").json()
        if job["status"] in ("done", "failed"):
            return job
        time.sleep(0.2)
    raise AssertionError("job did not finish")


@pytest.fixture(scope="module")
def rigged(tmp_path_factory):
    client = TestClient(create_app(tmp_path_factory.mktemp("jobs")))
    res = client.post("/api/jobs", files={"file": ("hero.glb", SAMPLE.read_bytes())}, data={"fingers": "1"})
    assert res.status_code == 202
    job = wait_done(client, res.json()["id"])
    assert job["status"] == "done", job["error"]
    return client, job


def test_upload_is_rigged_and_served(rigged, tmp_path):
    client, job = rigged
    assert [name for name, _ in job["stages"]] == ["read", "sample", "network", "stand", "weights", "unpose", "write"]
    assert len(job["report"]["bones"]) == 52 and isinstance(job["report"]["warnings"], list)
    for query, clips in (("", 0), ("?motion=walk", 1), ("?motion=walk&pose=rest", 1), ("?pose=rest", 0)):
        res = client.get(f"/api/jobs/{job['id']}/character.glb{query}")
        assert res.status_code == 200, query
        path = tmp_path / f"out{len(query)}.glb"
        path.write_bytes(res.content)
        assert_valid_gltf(path)
        assert len(read_character(path).rig.clips) == clips
    info = client.get("/api/info").json()
    assert {"walk", "idle", "wave"} <= {m["name"] for m in info["motions"]}


def test_uploaded_bvh_plays(rigged, tmp_path):
    client, job = rigged
    bvh = (ROOT / "animatable" / "motions" / "jump.bvh").read_bytes()
    res = client.post(f"/api/jobs/{job['id']}/motions", files={"file": ("my.bvh", bvh)})
    name = res.json()["name"]
    assert name == "upload-1"
    res = client.get(f"/api/jobs/{job['id']}/character.glb?motion={name}")
    assert res.status_code == 200
    (tmp_path / "m.glb").write_bytes(res.content)
    assert read_character(tmp_path / "m.glb").rig.clips[0].n_frames > 10


def test_refusals(rigged, tmp_path):
    client, job = rigged
    assert client.get("/api/jobs/0123/character.glb").status_code == 404
    assert client.get("/api/jobs/..%2F..%2Fetc%2Fpasswd").status_code == 404
    assert client.get(f"/api/jobs/{job['id']}/character.glb?motion=../../x").status_code == 400
    assert client.get(f"/api/jobs/{job['id']}/character.exe").status_code == 400
    assert client.get(f"/api/jobs/{job['id']}/character.ply").status_code == 400      # not a splat job
    assert client.post("/api/jobs", files={"file": ("x.exe", b"MZ")}).status_code == 400
    small = TestClient(create_app(tmp_path / "jobs", max_upload_mb=0.01))
    assert small.post("/api/jobs", files={"file": ("hero.glb", SAMPLE.read_bytes())}).status_code == 413
    res = client.post("/api/jobs", files={"file": ("broken.obj", b"not an obj")})
    assert wait_done(client, res.json()["id"])["status"] == "failed"
    hero = {"file": ("hero.glb", SAMPLE.read_bytes())}
    assert client.post("/api/jobs", files=hero, data={"weights": "mixed"}).status_code == 400


def test_blend_weights_from_the_form(rigged):
    """The form's blend choice reaches the rig: its weights stage runs bone heat (tenths of a second on the sample)
    where the learned weights' takes about a millisecond."""
    client, learned = rigged
    res = client.post("/api/jobs", files={"file": ("hero.glb", SAMPLE.read_bytes())}, data={"weights": "blend"})
    assert res.status_code == 202
    job = wait_done(client, res.json()["id"])
    assert job["status"] == "done", job["error"]
    assert dict(job["stages"])["weights"] > 10 * dict(learned["stages"])["weights"] + 0.02


def test_upright_from_the_form(rigged, tmp_path):
    """The form's "stands upright" box reaches the rig: a character lying on its back is stood up without it and
    rigged as it lies with it."""
    client, _ = rigged
    lying = lying_sample(tmp_path / "lying.glb")
    turned = {}
    for box in ("0", "1"):
        res = client.post("/api/jobs", files={"file": ("lying.glb", lying.read_bytes())}, data={"upright": box})
        job = wait_done(client, res.json()["id"])
        assert job["status"] == "done", job["error"]
        turned[box] = job["report"]["turned_deg"]
    assert turned == {"0": 90.0, "1": 0.0}


def test_a_base_is_told(rigged, tmp_path):
    """A character on a disc: the report the page shows counts the base's vertices (the page says it was bound to
    the hips); the plain sample has none."""
    client, _ = rigged
    counts = {}
    for name, path in (("plain", SAMPLE), ("disc", sample_on_a_disc(tmp_path / "disc.glb"))):
        job = wait_done(client, client.post("/api/jobs", files={"file": (path.name, path.read_bytes())}).json()["id"])
        assert job["status"] == "done", job["error"]
        counts[name] = job["report"]["pedestal"]
    assert counts["plain"] == 0 and counts["disc"] > 0


def test_up_axis_from_the_form(rigged, tmp_path):
    """The form's up axis reaches the rig: the lying sample is a Z-up file read as Y-up (head towards +Z), so with
    "Z" it is read standing, with no search and no turn, its bones along the file's Z; an axis the rig does not know
    is refused."""
    client, _ = rigged
    path = lying_sample(tmp_path / "lying.glb")
    lying, height = path.read_bytes(), np.ptp(read_character(path).vertices[:, 2])  # its height lies along Z
    res = client.post("/api/jobs", files={"file": ("lying.glb", lying)}, data={"up": "Z"})
    job = wait_done(client, res.json()["id"])
    assert job["status"] == "done", job["error"]
    assert job["report"]["turned_deg"] == 0                                 # read standing: no turn (90 without it)
    bones = {b["name"]: np.array(b["head"]) for b in job["report"]["bones"]}
    assert bones["mixamorig:Head"][2] > bones["mixamorig:LeftFoot"][2] + 0.6 * height  # standing along the file's Z
    bad = client.post("/api/jobs", files={"file": ("lying.glb", lying)}, data={"up": "W"})
    assert bad.status_code == 400 and "up" in bad.json()["error"]


def test_splat_upload_gets_a_viewable_mesh_and_a_rigged_ply(tmp_path):
    from test_splats import write_splat_ply

    src = read_character(SAMPLE)
    pick = np.random.default_rng(0).choice(src.n_verts, 2000, replace=False)
    ply = write_splat_ply(tmp_path / "s.ply", xyz=src.vertices[pick])
    client = TestClient(create_app(tmp_path / "jobs"))
    job = wait_done(client, client.post("/api/jobs", files={"file": ("s.ply", ply.read_bytes())}).json()["id"])
    assert job["status"] == "done" and job["splats"]
    view = client.get(f"/api/jobs/{job['id']}/character.glb?view=1&motion=idle")
    (tmp_path / "view.glb").write_bytes(view.content)
    mesh = read_character(tmp_path / "view.glb")
    assert mesh.n_verts == 6 * 2000 and len(mesh.rig.clips) == 1
    assert client.get(f"/api/jobs/{job['id']}/character.ply").status_code == 200


def test_queue_is_bounded_and_old_jobs_are_deleted(tmp_path):
    gate = threading.Event()
    jobs = JobQueue(tmp_path, lambda job: gate.wait(10), max_pending=1, ttl_s=0.0)
    first = jobs.submit(b"x", ".glb", {})
    while first.status != "running":
        time.sleep(0.01)
    jobs.submit(b"x", ".glb", {})                                                # waits in the queue
    with pytest.raises(Busy):
        jobs.submit(b"x", ".glb", {})
    gate.set()
    while first.status != "done":
        time.sleep(0.01)
    jobs.clean()
    assert not first.folder.exists() and jobs.get(first.id) is None


@pytest.mark.skipif(shutil.which("blender") is None, reason="needs Blender for FBX")
def test_fbx_download_when_blender_is_installed(rigged):
    client, job = rigged
    assert client.get("/api/info").json()["fbx"] is True
    res = client.get(f"/api/jobs/{job['id']}/character.fbx?motion=wave")
    assert res.status_code == 200 and res.content.startswith(b"Kaydara FBX Binary")
