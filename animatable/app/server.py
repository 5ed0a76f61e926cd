"""The web app's server (Starlette): upload a character, rig it in the job queue, fetch the rigged GLB (with a
motion, at rest, as FBX, as rigged splats). Only the server's own job folders are read or written: the client names
jobs by id and motions by name, never paths."""

from __future__ import annotations

import re
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from ..io.read import INPUT_SUFFIXES
from ..skinning import WEIGHT_SOURCES
from .assets import have_assets
from .jobs import Busy, Job, JobQueue

STATIC = Path(__file__).parent / "static"
JOB_ID = re.compile(r"^[0-9a-f]{32}$")
UPLOAD_NAME = re.compile(r"^upload-\d{1,3}$")


def run_job(job: Job, models) -> None:
    """Rig one uploaded file into its job folder: character.glb (opens in the input pose), and for splats
    character.ply and view.glb (each splat as a small skinned cross, so a browser can skin it)."""
    from ..io import Splats, read_character
    from ..io.gltf_export import write_glb
    from ..rigging import RigOptions, rig_character

    start = time.perf_counter()
    character = read_character(job.input)
    job.stages.append(["read", round(time.perf_counter() - start, 3)])
    options = RigOptions(fingers=job.options["fingers"], keep_pose=job.options["keep_pose"], weights=job.options["weights"],
                         upright=job.options["upright"], up=job.options["up"])
    result = rig_character(character, models(job.options["skeleton"]), options)
    job.stages += [[k, v] for k, v in result.report["timings"].items()]
    start = time.perf_counter()
    result.save(job.folder / "character.glb")
    if isinstance(result.character, Splats):
        job.splats = True
        result.save(job.folder / "character.ply")
        mesh, weights = splat_crosses(result.character, result.rig.weights)
        write_glb(job.folder / "view.glb", mesh, replace(result.rig, weights=weights))
    job.stages.append(["write", round(time.perf_counter() - start, 3)])
    job.report = {k: result.report[k] for k in ("bones", "warnings", "regions", "confidence", "vertices", "kind", "turned_deg", "pedestal", "arms_down", "arms_raised")}


def splat_crosses(splats, weights: np.ndarray):
    """A triangle mesh with two crossed triangles per splat (6 vertices, the splat's colour and weights)."""
    from ..io import Frame, Mesh, Part

    n = splats.n_splats
    r = 0.004 * float(np.ptp(splats.positions[:, 1]) or 1.0)
    corners = r * np.array([[1, 0, 0], [-0.5, 0.87, 0], [-0.5, -0.87, 0], [0, 0, 1], [0, 0.87, -0.5], [0, -0.87, -0.5]])
    vertices = (splats.positions[:, None] + corners[None]).reshape(-1, 3)
    faces = (np.arange(n)[:, None, None] * 6 + np.array([[0, 1, 2], [3, 4, 5]])[None]).reshape(-1, 3)
    colors = None if splats.colors is None else np.repeat(np.c_[splats.colors, np.ones(n)], 6, axis=0)
    mesh = Mesh(vertices=vertices, faces=faces, parts=(Part("splats", 0, len(vertices), 0, len(faces)),),
                frame=Frame("splats", "glb"), colors=colors)
    return mesh, np.repeat(weights, 6, axis=0)


def create_app(workdir: str | Path | None = None, max_upload_mb: float = 200.0, ttl_s: float = 3600.0,
               max_pending: int = 8) -> Starlette:
    from ..predict import Predictors

    workdir = Path(workdir or tempfile.mkdtemp(prefix="animatable-jobs-"))
    models = Predictors()                                                   # the worker loads each network once
    jobs = JobQueue(workdir, lambda job: run_job(job, models), max_pending=max_pending, ttl_s=ttl_s)
    limit = int(max_upload_mb * 2**20)

    def job_or_404(request: Request) -> Job | JSONResponse:
        job_id = request.path_params["job"]
        job = jobs.get(job_id) if JOB_ID.match(job_id) else None
        return job or JSONResponse({"error": "no such job (finished jobs are deleted after a while)"}, 404)

    async def index(request):
        if not have_assets():
            return JSONResponse({"error": "the viewer's three.js is missing: run `make serve` (or make setup && "
                                 "python -m animatable.app.assets .cache/node/node_modules/three)"}, 500)
        return FileResponse(STATIC / "index.html")

    async def info(request):
        from ..data.motions import DESCRIPTIONS
        from ..eval.blender import have_blender

        return JSONResponse({"motions": [{"name": k, "description": v} for k, v in DESCRIPTIONS.items()],
                             "fbx": have_blender(), "max_upload_mb": max_upload_mb, "inputs": list(INPUT_SUFFIXES)})

    async def submit(request: Request):
        if int(request.headers.get("content-length") or 0) > limit + 2**16:
            return JSONResponse({"error": f"upload larger than {max_upload_mb:g} MB"}, 413)
        form = await request.form(max_files=1, max_fields=10, max_part_size=limit)
        upload = form.get("file")
        if upload is None or not hasattr(upload, "read"):
            return JSONResponse({"error": "no file in the upload"}, 400)
        suffix = Path(upload.filename or "").suffix.lower()
        if suffix not in INPUT_SUFFIXES:
            return JSONResponse({"error": f"cannot rig {suffix or 'files without a suffix'} (choose {' '.join(INPUT_SUFFIXES)})"}, 400)
        data = await upload.read()
        if len(data) > limit:
            return JSONResponse({"error": f"upload larger than {max_upload_mb:g} MB"}, 413)
        options = {"skeleton": form.get("skeleton", "standard"), "fingers": form.get("fingers", "1") == "1",
                   "keep_pose": form.get("keep_pose", "0") == "1", "weights": form.get("weights", "learned"),
                   "upright": form.get("upright", "0") == "1", "up": form.get("up") or None}
        if options["skeleton"] not in ("standard", "ears-tail") or options["weights"] not in WEIGHT_SOURCES \
                or options["up"] not in (None, "Y", "Z"):
            return JSONResponse({"error": "unknown skeleton, weights or up option"}, 400)
        try:
            job = jobs.submit(data, suffix, options)
        except Busy as err:
            return JSONResponse({"error": str(err)}, 429)
        return JSONResponse(job.public(), 202)

    async def status(request):
        job = job_or_404(request)
        return job if isinstance(job, JSONResponse) else JSONResponse(job.public())

    async def upload_motion(request: Request):
        job = job_or_404(request)
        if isinstance(job, JSONResponse):
            return job
        form = await request.form(max_files=1, max_fields=1, max_part_size=16 * 2**20)
        upload = form.get("file")
        if upload is None or not hasattr(upload, "read") or not (upload.filename or "").lower().endswith(".bvh"):
            return JSONResponse({"error": "send one .bvh file"}, 400)
        name = f"upload-{len(list(job.folder.glob('upload-*.bvh'))) + 1}"
        (job.folder / f"{name}.bvh").write_bytes(await upload.read())
        return JSONResponse({"name": name})

    async def character(request: Request):
        """?motion=NAME (built-in or an uploaded one), ?pose=input|rest, ?view=1 (splats: the crosses mesh)."""
        from starlette.concurrency import run_in_threadpool

        from ..data.motions import MOTIONS
        from ..io import InputError

        job = job_or_404(request)
        if isinstance(job, JSONResponse):
            return job
        if job.status != "done":
            return JSONResponse({"error": f"job is {job.status}"}, 409)
        fmt = request.path_params["fmt"]
        motion, pose = request.query_params.get("motion", ""), request.query_params.get("pose", "input")
        view = request.query_params.get("view") == "1" and job.splats
        if fmt not in ("glb", "fbx", "ply") or pose not in ("input", "rest") or (fmt == "ply" and not job.splats):
            return JSONResponse({"error": "unknown format or pose"}, 400)
        if motion and motion not in MOTIONS and not UPLOAD_NAME.match(motion):
            return JSONResponse({"error": f"unknown motion {motion!r}"}, 400)
        if fmt == "ply":
            return FileResponse(job.folder / "character.ply", filename="character.ply")
        try:
            path = await run_in_threadpool(_variant, job, "view.glb" if view else "character.glb", motion, pose, fmt)
        except InputError as err:
            return JSONResponse({"error": str(err)}, 400)
        return FileResponse(path, filename=f"character{'_' + motion if motion else ''}.{fmt}")

    routes = [Route("/", index), Route("/api/info", info), Route("/api/jobs", submit, methods=["POST"]),
              Route("/api/jobs/{job}", status), Route("/api/jobs/{job}/motions", upload_motion, methods=["POST"]),
              Route("/api/jobs/{job}/character.{fmt}", character), Mount("/static", StaticFiles(directory=STATIC))]
    app = Starlette(routes=routes)
    app.state.jobs = jobs
    return app


def _variant(job: Job, source: str, motion: str, pose: str, fmt: str) -> Path:
    """The rigged file with a motion and/or at rest, made once per job (one read, one write) and cached."""
    from ..io import read_character
    from ..pipeline import load_motion, retargeted, write_character

    path = job.folder / f"{Path(source).stem}_{motion or 'still'}_{pose}.{fmt}"
    if path.exists():
        return path
    base = job.folder / source
    mesh = read_character(base)
    rig = mesh.rig if pose == "input" else replace(mesh.rig, pose=None)
    if motion:
        spec = job.folder / f"{motion}.bvh" if motion.startswith("upload-") else motion
        rig = rig.with_clips([retargeted(load_motion(spec), rig, False, spec)])
    return write_character(path, mesh, rig)
