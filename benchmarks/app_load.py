"""Load test of the web app on loopback: 20 clients upload the sample at once, poll until their rig is done, and
download the GLB; a client told "busy" (429: the bounded queue is full) waits a second and tries again.
Reports completions, errors, wall time, and the server process's peak memory before and after.

    .venv/bin/python benchmarks/app_load.py [--clients 20]      # writes benchmarks/results/app_load.md
"""

from __future__ import annotations

import argparse
import resource
import socket
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import uvicorn

from animatable.app.server import create_app
from tables import write_results

ROOT = Path(__file__).resolve().parent.parent
SAMPLE = (ROOT / "samples" / "mannequin.glb").read_bytes()


def client(base: str) -> dict:
    retries = 0
    with httpx.Client(base_url=base, timeout=120) as http:
        while True:
            res = http.post("/api/jobs", files={"file": ("hero.glb", SAMPLE)})
            if res.status_code != 429:
                break
            retries += 1
            time.sleep(1.0)
        res.raise_for_status()
        job_id = res.json()["id"]
        while (job := http.get(f"/api/jobs/{job_id}").json())["status"] not in ("done", "failed"):
            time.sleep(0.25)
        ok = job["status"] == "done" and http.get(f"/api/jobs/{job_id}/character.glb").content[:4] == b"glTF"
        return {"ok": ok, "retries": retries, "error": job.get("error")}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--clients", type=int, default=20)
    args = parser.parse_args()
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    server = uvicorn.Server(uvicorn.Config(create_app(tempfile.mkdtemp()), host="127.0.0.1", port=port, log_level="warning"))
    threading.Thread(target=server.run, daemon=True).start()
    while not server.started:
        time.sleep(0.05)
    base = f"http://127.0.0.1:{port}"
    client(base)                                                            # warm-up: loads the model once
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10
    start = time.perf_counter()
    with ThreadPoolExecutor(args.clients) as pool:
        results = list(pool.map(lambda _: client(base), range(args.clients)))
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10
    server.should_exit = True
    done = sum(r["ok"] for r in results)
    lines = ["# Web app load test", "",
             f"Machine: the project's, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/app_load.py --clients {args.clients}`. "
             "Server and clients in one process on loopback; default server settings (queue of 8 waiting jobs, one worker).", "",
             "| clients | completed | errors | told busy (429) and retried | wall time (s) | peak memory after warm-up (MB) | peak memory after the load (MB) |",
             "|---|---|---|---|---|---|---|",
             f"| {args.clients} | {done} | {args.clients - done} | {sum(r['retries'] > 0 for r in results)} | {wall:.1f} | {before:.0f} | {after:.0f} |"]
    write_results("app_load", lines)


if __name__ == "__main__":
    main()
