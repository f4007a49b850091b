#!/usr/bin/env python3
"""What watching costs a job: 50 browsers streaming a running job's page
(chuted --http-listen, GET /api/jobs/ID/watch from the first event, as the
job page does) against none, in alternating windows on one running job.
Prints the job's steps/s in each window and the median overhead
1 - rate(50 viewers) / rate(none) over the pairs.

  bench/http_viewers.py [--chuted build/server/chuted] [--viewers 50]
                        [--pairs 5] [--window 8] [--particles 600]

The viewers are raw sockets in this one process that read and discard the
stream (a browser elsewhere costs this machine nothing), so what is
measured is the daemon's side: the in-process WatchJob calls, the JSON and
the HTTP writes. Besides steps/s (noisy on a shared machine) it prints the
daemon's CPU outside the job's thread, read from /proc: the cost in cores,
which a machine busy with other work would take from the job. Needs build/python on PYTHONPATH (the chute package)."""
from __future__ import annotations

import argparse
import os
import selectors
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "build/python"))
import chute  # noqa: E402
from chute.v1 import chute_service_pb2 as pb  # noqa: E402


def wait_for(pred, seconds: float):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        v = pred()
        if v:
            return v
        time.sleep(0.1)
    raise RuntimeError("timed out")


TICK = os.sysconf("SC_CLK_TCK")


def thread_cpu(pid: int) -> dict[int, float]:
    """CPU seconds (user + system) of each of the process's threads."""
    out = {}
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            fields = (task / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue  # a thread that ended
        out[int(task.name)] = (int(fields[11]) + int(fields[12])) / TICK
    return out


class Window:
    """The job's steps per wall second, and the daemon's CPU (in cores)
    outside the job's own thread (the busiest one), over one window."""

    def __init__(self, client, job_id: str, pid: int):
        self.client, self.job_id, self.pid = client, job_id, pid

    def __enter__(self):
        self.s0 = self.client.job(self.job_id).live.progress.step
        self.c0 = thread_cpu(self.pid)
        self.t0 = time.monotonic()
        return self

    def __exit__(self, *exc):
        wall = time.monotonic() - self.t0
        c1 = thread_cpu(self.pid)
        self.rate = (self.client.job(self.job_id).live.progress.step - self.s0) / wall
        used = {t: c1[t] - self.c0.get(t, 0.0) for t in c1}
        job_thread = max(used, key=used.get)
        self.job_cores = used[job_thread] / wall
        self.other_cores = (sum(used.values()) - used[job_thread]) / wall


class Viewers:
    def __init__(self, port: int, job_id: str, n: int):
        self.sel = selectors.DefaultSelector()
        self.bytes = 0
        request = f"GET /api/jobs/{job_id}/watch HTTP/1.1\r\nHost: localhost\r\n\r\n".encode()
        for _ in range(n):
            s = socket.create_connection(("127.0.0.1", port))
            s.sendall(request)
            s.setblocking(False)
            self.sel.register(s, selectors.EVENT_READ)

    def pump(self, seconds: float):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            for key, _ in self.sel.select(timeout=0.2):
                try:
                    data = key.fileobj.recv(65536)
                except BlockingIOError:
                    continue
                self.bytes += len(data)

    def close(self):
        for key in list(self.sel.get_map().values()):
            self.sel.unregister(key.fileobj)
            key.fileobj.close()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--chuted", default=str(ROOT / "build/server/chuted"))
    ap.add_argument("--viewers", type=int, default=50)
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--window", type=float, default=8.0, help="seconds per measurement")
    ap.add_argument("--particles", type=int, default=600)
    a = ap.parse_args()

    tmp = Path(tempfile.mkdtemp(prefix="chute-http-bench-"))
    log = open(tmp / "chuted.log", "w")
    daemon = subprocess.Popen([a.chuted, "--data-dir", str(tmp / "data"), "--listen", "127.0.0.1:0",
                               "--insecure-no-auth", "--http-listen", "127.0.0.1:0", "--workers", "1"],
                              stdin=subprocess.DEVNULL, stdout=log, stderr=log)
    try:
        wait_for(lambda: (tmp / "data/http.addr").exists() and (tmp / "data/chuted.addr").exists(), 30)
        grpc_addr = (tmp / "data/chuted.addr").read_text().strip()
        http_port = int((tmp / "data/http.addr").read_text().strip().rsplit(":", 1)[1])
        client = chute.Client(grpc_addr)
        kn = 2e4
        spec = {"name": "viewers-bench",
                "geometry": {"base_length_d": 10, "base_width_d": 10, "flowing_particles": a.particles, "seed": 1},
                "contact": {"kn_mg_per_d": kn, "restitution": 0.88}, "angle_deg": 24,
                "run": {"equilibrate_tau": 5, "sample_tau": 1e5, "threads": 1,
                        "dt_tau": round(4.9714046737217394e-3 * (2e5 / kn) ** 0.5 / 50, 6)}}
        job = client.submit(spec)
        wait_for(lambda: client.job(job.id).state == pb.Job.RUNNING, 60)
        time.sleep(3)  # past the start-up
        print(f"job {job.id}: {a.particles} spheres, 1 thread; {a.viewers} viewers; {a.pairs} pairs of "
              f"{a.window:g} s windows (none, then {a.viewers})", flush=True)
        overheads, serving = [], []
        for i in range(a.pairs):
            with Window(client, job.id, daemon.pid) as alone:
                time.sleep(a.window)
            v = Viewers(http_port, job.id, a.viewers)
            v.pump(1.0)  # the replay of the events so far, then the live ones
            with Window(client, job.id, daemon.pid) as watched:
                v.pump(a.window)
            got = v.bytes
            v.close()
            overheads.append(1 - watched.rate / alone.rate)
            serving.append(watched.other_cores - alone.other_cores)
            print(f"pair {i + 1}: {alone.rate:7.0f} steps/s alone, {watched.rate:7.0f} watched "
                  f"({100 * overheads[-1]:+5.1f} %); daemon outside the job's thread "
                  f"{alone.other_cores:.3f} -> {watched.other_cores:.3f} cores; the job's thread "
                  f"{alone.job_cores:.2f} -> {watched.job_cores:.2f} cores; viewers read {got / 1e6:.1f} MB",
                  flush=True)
        print(f"median steps/s overhead of {a.viewers} viewers: {100 * statistics.median(overheads):+.1f} %")
        print(f"median CPU the daemon spends serving them: {statistics.median(serving):.3f} cores "
              f"({100 * statistics.median(serving):.1f} % of the job's one core)")
        client.cancel(job.id)
        client.close()
    finally:
        daemon.terminate()
        daemon.wait(60)
    return 0


if __name__ == "__main__":
    sys.exit(main())
