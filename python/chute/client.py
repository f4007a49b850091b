"""chute.Client: the chuted service from Python, one method per RPC.

    c = chute.Client()                       # server, token, CA as `chute` finds them
    job = c.submit("examples/small_chute.json")
    for event in c.watch(job.id):            # resumes after a dropped connection
        print(event.seq, event.WhichOneof("kind"))
    c.fetch(job.id, into="results/small")    # SHA-256 checked
    r = chute.load("results/small")

Messages are the generated protobuf classes (chute.v1.chute_service_pb2);
specs may be given as a dict in the JSON form of the spec or a path to one.
Every call has a deadline (`timeout`, seconds); a failed call raises
ChuteError with the gRPC status code.
"""
from __future__ import annotations

import hashlib
import json
import os
import time
import uuid
from pathlib import Path
from typing import Iterable, Iterator, Mapping, Sequence

import grpc
from google.protobuf import json_format

from . import config
from .v1 import chute_service_pb2 as pb
from .v1 import chute_service_pb2_grpc as pb_grpc
from .v1 import job_spec_pb2

Job = pb.Job
TERMINAL = (pb.Job.SUCCEEDED, pb.Job.FAILED, pb.Job.CANCELLED)
# Dropped connections a watch or fetch rides out; any other code ends it.
RETRYABLE = (grpc.StatusCode.UNAVAILABLE, grpc.StatusCode.DEADLINE_EXCEEDED)


class ChuteError(Exception):
    """A call chuted refused or that failed; .code is the grpc.StatusCode."""

    def __init__(self, what: str, code: grpc.StatusCode | None, details: str):
        self.code, self.details = code, details
        super().__init__(f"{what}: {details}" + (f" ({code.name})" if code else ""))


def spec_message(spec: Mapping | str | os.PathLike | job_spec_pb2.JobSpec) -> job_spec_pb2.JobSpec:
    """A JobSpec from a dict (the JSON form, .proto field names), a JSON file, or a JobSpec."""
    if isinstance(spec, job_spec_pb2.JobSpec):
        return spec
    if isinstance(spec, (str, os.PathLike)):
        with open(spec, encoding="utf-8") as f:
            spec = json.load(f)
    try:
        return json_format.ParseDict(spec, job_spec_pb2.JobSpec())
    except json_format.ParseError as e:
        raise ValueError(f"not a job spec: {e}") from None


def _axes(grid: Mapping[str, Sequence]) -> list[pb.SweepAxis]:
    return [pb.SweepAxis(field=f, values=[v if isinstance(v, str) else repr(v) if isinstance(v, float) else str(v)
                                          for v in values]) for f, values in grid.items()]


def _text(v) -> str:
    return v if isinstance(v, str) else repr(v) if isinstance(v, float) else str(v)


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class Client:
    def __init__(self, server: str | None = None, token: str | None = None, tls_ca: str | None = None,
                 timeout: float = 10.0):
        """server "HOST:PORT", token, tls_ca (PEM file of the CA; None: plain TCP) default to
        CHUTE_SERVER, CHUTE_TOKEN, CHUTE_TLS_CA, then the config file (chute.config).
        timeout: the deadline of each unary call, seconds."""
        self.settings = config.resolve(server, token, tls_ca)
        self.timeout = timeout
        if self.settings.tls_ca:
            try:
                pem = Path(self.settings.tls_ca).read_bytes()
            except OSError as e:
                raise config.ConfigError(f"tls_ca {self.settings.tls_ca}: cannot read: {e.strerror}") from None
            if b"-----BEGIN CERTIFICATE-----" not in pem:
                raise config.ConfigError(f"tls_ca {self.settings.tls_ca}: not a PEM certificate")
            self._channel = grpc.secure_channel(self.settings.server, grpc.ssl_channel_credentials(pem))
        else:
            self._channel = grpc.insecure_channel(self.settings.server)
        self._stub = pb_grpc.ChuteServiceStub(self._channel)
        self._metadata = (("authorization", f"Bearer {self.settings.token}"),) if self.settings.token else ()

    def close(self) -> None:
        self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        return f"chute.Client(server={self.settings.server!r})"

    # -- the calls -----------------------------------------------------------

    def _call(self, name: str, request, timeout: float | None = None):
        try:
            return getattr(self._stub, name)(request, timeout=timeout or self.timeout, metadata=self._metadata)
        except grpc.RpcError as e:
            raise ChuteError(f"{name} at {self.settings.server}", e.code(), e.details()) from None

    def submit(self, spec, *, request_id: str | None = None, priority: int = 0, owner: str = "") -> pb.Job:
        """Submits one job; returns it (QUEUED). A repeated request_id returns the job it made the first time."""
        req = pb.SubmitJobRequest(request_id=request_id or uuid.uuid4().hex, spec=spec_message(spec),
                                  priority=priority, owner=owner)
        return self._call("SubmitJob", req).job

    def submit_many(self, specs: Iterable, *, priority: int = 0, owner: str = "") -> list[pb.Job]:
        """Several jobs, all or none (SubmitJobs)."""
        req = pb.SubmitJobsRequest(jobs=[pb.SubmitJobRequest(request_id=uuid.uuid4().hex, spec=spec_message(s),
                                                             priority=priority, owner=owner) for s in specs])
        return [r.job for r in self._call("SubmitJobs", req).jobs]

    def sweep(self, base, grid: Mapping[str, Sequence] | None = None, points: Sequence[Mapping] | None = None, *,
              request_id: str | None = None, priority: int = 0, owner: str = "") -> pb.Sweep:
        """A sweep (CreateSweep): the base spec and either a grid
        {"contact.kn_mg_per_d": [2e3, 2e4], "geometry.seed": ["1..4"]} (the
        first field slowest) or points [{"contact.kn_mg_per_d": 2e3, "angle_deg": 22}, ...]."""
        if (grid is None) == (points is None):
            raise ValueError("give a grid or points, not both and not neither")
        req = pb.CreateSweepRequest(request_id=request_id or uuid.uuid4().hex, base_spec=spec_message(base),
                                    priority=priority, owner=owner)
        if grid is not None:
            req.axes.extend(_axes(grid))
        else:
            fields = list(points[0]) if points else []
            for i, p in enumerate(points):
                if list(p) != fields:
                    raise ValueError(f"point {i + 1} has fields {list(p)}, point 1 has {fields}")
            req.point_fields.extend(fields)
            req.points.extend(pb.SweepPoint(values=[_text(p[f]) for f in fields]) for p in points)
        return self._call("CreateSweep", req)

    def get_sweep(self, sweep_id: str) -> pb.Sweep:
        return self._call("GetSweep", pb.GetSweepRequest(sweep_id=sweep_id))

    def sweeps(self, owner: str = "") -> list[pb.Sweep]:
        return list(self._call("ListSweeps", pb.ListSweepsRequest(owner=owner)).sweeps)

    def cancel_sweep(self, sweep_id: str) -> pb.Sweep:
        return self._call("CancelSweep", pb.CancelSweepRequest(sweep_id=sweep_id))

    def jobs(self, *, states: Sequence[int] = (), owner: str = "", sweep_id: str = "",
             page_size: int = 100) -> Iterator[pb.Job]:
        """Every job (oldest first, without specs), fetched a page at a time."""
        token = ""
        while True:
            resp = self._call("ListJobs", pb.ListJobsRequest(page_size=page_size, page_token=token, states=states,
                                                             owner=owner, sweep_id=sweep_id))
            yield from resp.jobs
            token = resp.next_page_token
            if not token:
                return

    def job(self, job_id: str) -> pb.Job:
        return self._call("GetJob", pb.GetJobRequest(job_id=job_id))

    def cancel(self, job_id: str) -> pb.Job:
        return self._call("CancelJob", pb.CancelJobRequest(job_id=job_id))

    def extend(self, job_id: str, sample_tau: float) -> pb.Job:
        """Runs a SUCCEEDED job on for sample_tau more of sampling (ExtendJob)."""
        return self._call("ExtendJob", pb.ExtendJobRequest(job_id=job_id, sample_tau=sample_tau))

    def server_status(self) -> pb.ServerStatus:
        return self._call("GetServerStatus", pb.GetServerStatusRequest())

    def watch(self, job_id: str, *, after_seq: int = 0, reconnect_for: float = 120.0,
              stream_timeout: float = 3600.0) -> Iterator[pb.JobEvent]:
        """The job's events (seq > after_seq) until its terminal state change.

        A dropped connection (chuted restarted, the network) is resumed from
        the last seq seen, so no event is lost or repeated; the watch gives
        up (ChuteError UNAVAILABLE) after `reconnect_for` seconds without
        reaching chuted. Each connection has a deadline of stream_timeout
        seconds, after which it is resumed the same way."""
        last, down_since, wait = after_seq, None, 0.2
        state = None  # the job's state as of event `last`
        while True:
            stream = self._stub.WatchJob(pb.WatchJobRequest(job_id=job_id, after_seq=last),
                                         timeout=stream_timeout, metadata=self._metadata)
            try:
                for msg in stream:
                    down_since, wait = None, 0.2
                    if msg.HasField("snapshot"):
                        if msg.snapshot.last_seq <= last:
                            state = msg.snapshot.state
                        continue
                    event = msg.event
                    if event.seq <= last:
                        continue
                    last = event.seq
                    if event.HasField("state"):
                        state = event.state.state
                    yield event
                # chuted ends a stream after the job's terminal state change. An
                # extended job's log holds an earlier one too, so the end is where
                # the stream ends with the last state seen terminal, not the first
                # terminal event.
                if state in TERMINAL:
                    return
            except grpc.RpcError as e:
                if e.code() not in RETRYABLE:
                    raise ChuteError(f"WatchJob {job_id} at {self.settings.server}", e.code(), e.details()) from None
                now = time.monotonic()
                down_since = down_since or now
                if now - down_since > reconnect_for:
                    raise ChuteError(f"WatchJob {job_id}: chuted at {self.settings.server} unreachable for "
                                     f"{reconnect_for:g} s", e.code(), e.details()) from None
            finally:
                stream.cancel()
            time.sleep(wait)
            wait = min(wait * 2, 2.0)

    def fetch(self, job_id: str, into: os.PathLike | str, *, timeout: float = 3600.0) -> dict[str, str]:
        """Writes every file of a SUCCEEDED job into `into` (created), each
        checked against its SHA-256; a file already there with the right
        checksum is left as it is. Returns {file name: "fetched" | "kept"}."""
        into = Path(into)
        into.mkdir(parents=True, exist_ok=True)
        stream = self._stub.FetchResults(pb.FetchResultsRequest(job_id=job_id), timeout=timeout,
                                         metadata=self._metadata)
        done: dict[str, str] = {}
        current = None  # (name, size, sha, handle or None (kept), hasher, part path)

        def finish():
            name, size, sha, handle, hasher, part, written = current
            if handle is None:
                done[name] = "kept"
                return
            handle.close()
            if written != size or hasher.hexdigest() != sha:
                part.unlink(missing_ok=True)
                raise ChuteError(f"FetchResults {job_id}: {name}", None,
                                 f"received {written} bytes with SHA-256 {hasher.hexdigest()}, "
                                 f"chuted announced {size} bytes with {sha}; nothing of it kept")
            os.replace(part, into / name)
            done[name] = "fetched"

        try:
            for chunk in stream:
                # A file starts with a chunk at offset 0 that names it (later
                # chunks may repeat the name).
                if chunk.file_name and (current is None or chunk.offset == 0 or chunk.file_name != current[0]):
                    if current:
                        finish()
                    name = chunk.file_name
                    if "/" in name or name in ("", ".", "..") or "\0" in name:
                        raise ChuteError(f"FetchResults {job_id}", None, f"refusing file name {name!r}")
                    target = into / name
                    if target.is_file() and target.stat().st_size == chunk.file_size and _sha256(target) == chunk.sha256_hex:
                        current = [name, chunk.file_size, chunk.sha256_hex, None, None, None, 0]
                    else:
                        part = into / f".{name}.part"
                        current = [name, chunk.file_size, chunk.sha256_hex, open(part, "wb"), hashlib.sha256(), part, 0]
                if current is None:
                    raise ChuteError(f"FetchResults {job_id}", None, "a chunk before any file name")
                if chunk.offset != current[6] and current[3] is not None:
                    raise ChuteError(f"FetchResults {job_id}: {current[0]}", None,
                                     f"chunk at offset {chunk.offset}, expected {current[6]}")
                if current[3] is None:
                    current[6] += len(chunk.data)
                elif chunk.data:
                    current[3].write(chunk.data)
                    current[4].update(chunk.data)
                    current[6] += len(chunk.data)
            if current:
                finish()
        except grpc.RpcError as e:
            raise ChuteError(f"FetchResults {job_id} at {self.settings.server}", e.code(), e.details()) from None
        finally:
            if current and current[3] is not None and not current[3].closed:
                current[3].close()
                current[5].unlink(missing_ok=True)
        return done

    def wait(self, job_id: str, **watch_args) -> pb.Job:
        """Follows the job to its end (watch) and returns it."""
        for _ in self.watch(job_id, **watch_args):
            pass
        return self.job(job_id)
