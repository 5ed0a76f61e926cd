"""Rig jobs for the web app: each upload gets a folder of its own under the server's work folder, a bounded queue
feeds one worker thread (the model is loaded once and jobs never run side by side), and old jobs are deleted."""

from __future__ import annotations

import queue
import shutil
import threading
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path



class Busy(Exception):
    """The queue is full; the client should try again later."""


@dataclass
class Job:
    id: str
    folder: Path
    input: Path
    options: dict
    created: float = field(default_factory=time.time)
    status: str = "queued"              # queued, running, done, failed
    stages: list = field(default_factory=list)   # [name, seconds] as they finish
    report: dict | None = None
    error: str | None = None
    splats: bool = False

    def public(self) -> dict:
        return {"id": self.id, "status": self.status, "stages": self.stages, "report": self.report,
                "error": self.error, "splats": self.splats}


class JobQueue:
    """Jobs by id, a bounded FIFO of pending ones and the worker that runs them with ``run(job)``."""

    def __init__(self, workdir: Path, run, max_pending: int = 8, ttl_s: float = 3600.0):
        self.workdir, self.run_job, self.ttl_s = Path(workdir), run, ttl_s
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.jobs: dict[str, Job] = {}
        self.pending: queue.Queue[Job] = queue.Queue(maxsize=max_pending)
        self.lock = threading.Lock()
        self.worker = threading.Thread(target=self._work, daemon=True, name="rig-worker")
        self.worker.start()

    def submit(self, data: bytes, suffix: str, options: dict) -> Job:
        self.clean()
        job_id = uuid.uuid4().hex
        folder = self.workdir / job_id
        folder.mkdir()
        path = folder / f"input{suffix}"
        path.write_bytes(data)
        job = Job(job_id, folder, path, options)
        try:
            self.pending.put_nowait(job)
        except queue.Full:
            shutil.rmtree(folder, ignore_errors=True)
            raise Busy(f"{self.pending.maxsize} jobs are already waiting; try again in a moment") from None
        with self.lock:
            self.jobs[job_id] = job
        return job

    def get(self, job_id: str) -> Job | None:
        with self.lock:
            return self.jobs.get(job_id)

    def clean(self) -> None:
        """Delete finished jobs older than the time to live (their folders too)."""
        now = time.time()
        with self.lock:
            old = [j for j in self.jobs.values() if j.status in ("done", "failed") and now - j.created > self.ttl_s]
            for job in old:
                del self.jobs[job.id]
        for job in old:
            shutil.rmtree(job.folder, ignore_errors=True)

    def _work(self) -> None:
        while True:
            job = self.pending.get()
            job.status = "running"
            try:
                self.run_job(job)
                job.status = "done"
            except Exception as err:                                            # reported to the client, not raised
                job.error, job.status = str(err) or type(err).__name__, "failed"
