"""chute.Client against a real chuted on a free loopback port with a temporary
data directory: submit, watch to completion through a daemon restart (the
iterator resumes with no gap and no repeat of seq), fetch with checksums,
load; the RPCs other work implements only where this chuted answers them."""
from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import time
from pathlib import Path

import grpc
import pytest

import chute
from chute.client import ChuteError
from chute.config import ConfigError, read_config, resolve
from conftest import tiny_spec


class Chuted:
    def __init__(self, binary: Path, data_dir: Path):
        self.binary, self.data_dir, self.address, self.proc = binary, data_dir, "127.0.0.1:0", None

    def start(self):
        addr_file = self.data_dir / "chuted.addr"
        addr_file.unlink(missing_ok=True)
        self.log = open(self.data_dir.parent / "chuted.log", "ab")
        self.proc = subprocess.Popen([str(self.binary), "--listen", self.address, "--data-dir", str(self.data_dir),
                                      "--insecure-no-auth", "--progress-interval", "0.2"],
                                     stdout=self.log, stderr=self.log)
        deadline = time.monotonic() + 30
        while not addr_file.exists() or not addr_file.read_text().strip():
            assert self.proc.poll() is None, "chuted exited: " + (self.data_dir.parent / "chuted.log").read_text()
            assert time.monotonic() < deadline, "chuted did not write chuted.addr"
            time.sleep(0.05)
        self.address = addr_file.read_text().strip()  # the same port on a restart

    def kill(self):
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(timeout=30)

    def stop(self):
        if self.proc and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


@pytest.fixture
def chuted(chuted_bin, tmp_path):
    d = Chuted(chuted_bin, tmp_path / "data")
    d.data_dir.mkdir()
    d.start()
    yield d
    d.stop()


@pytest.fixture
def client(chuted, monkeypatch, tmp_path):
    # Not the user's own config file or variables.
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    for v in ("CHUTE_SERVER", "CHUTE_TOKEN", "CHUTE_TLS_CA"):
        monkeypatch.delenv(v, raising=False)
    c = chute.Client(server=chuted.address, timeout=10)
    yield c
    c.close()


def slow_spec():
    """Long enough (tens of seconds) that the daemon can be killed mid-run."""
    s = tiny_spec(2e3, 3, name="watched")
    s["run"]["equilibrate_tau"] = 60
    s["run"]["sample_tau"] = 40
    return s


def test_submit_watch_through_a_restart_fetch_load(chuted, client, tmp_path):
    job = client.submit(slow_spec(), request_id="py-1")
    assert job.id and job.name == "watched"
    assert client.submit(slow_spec(), request_id="py-1").id == job.id  # the request id is idempotent
    assert client.job(job.id).spec.contact.kn_mg_per_d == 2e3
    assert [j.id for j in client.jobs()] == [job.id]

    seqs, killed, restarted = [], False, False
    for event in client.watch(job.id):
        seqs.append(event.seq)
        if not killed and event.HasField("progress") and event.progress.step > 0:
            chuted.kill()  # mid-run: the watch must ride it out
            killed = True
            time.sleep(1.0)
            chuted.start()  # same data dir, same port
            restarted = True
    assert killed and restarted
    assert seqs == list(range(1, len(seqs) + 1)), "a gap or a repeat in seq"
    final = client.job(job.id)
    assert final.state == chute.client.Job.SUCCEEDED, final.reason
    assert seqs[-1] == final.last_seq

    into = tmp_path / "fetched"
    done = client.fetch(job.id, into=into)
    assert done["results.h5"] == "fetched" and done["spec.json"] == "fetched"
    r = chute.load(into)
    assert r.spec["name"] == "watched" and r.attrs["interrupted"] == 0
    assert r.profiles.z.size > 0 and r.contacts.attrs["count"] > 0

    # A second fetch keeps what is there; a damaged file is fetched again.
    before = (into / "results.h5").stat().st_mtime_ns
    assert set(client.fetch(job.id, into=into).values()) == {"kept"}
    assert (into / "results.h5").stat().st_mtime_ns == before
    (into / "spec.json").write_text("{}")
    again = client.fetch(job.id, into=into)
    assert again["spec.json"] == "fetched" and again["results.h5"] == "kept"
    assert chute.load(into).spec["name"] == "watched"
    assert not list(into.glob(".*.part"))


def test_errors_carry_the_status(client):
    with pytest.raises(ChuteError) as e:
        client.job("no-such-job")
    assert e.value.code == grpc.StatusCode.NOT_FOUND
    bad = tiny_spec(2e3, 1)
    bad["contact"]["restitution"] = 1.5
    with pytest.raises(ChuteError) as e:
        client.submit(bad)
    assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT and "restitution" in str(e.value)
    with pytest.raises(ValueError, match="no_such_field"):
        client.submit({"no_such_field": 1})


def test_cancel(client):
    s = slow_spec()
    s["run"]["sample_tau"] = 1000
    job = client.submit(s)
    cancelled = client.cancel(job.id)
    assert cancelled.state == chute.client.Job.CANCELLED or client.wait(job.id).state == chute.client.Job.CANCELLED
    events = list(client.watch(job.id))  # a finished job's watch ends
    assert events[-1].state.state == chute.client.Job.CANCELLED


def test_a_dead_server_is_a_deadline_not_a_hang(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path))
    import socket
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    c = chute.Client(server=f"127.0.0.1:{port}", timeout=1)
    t = time.monotonic()
    with pytest.raises(ChuteError) as e:
        c.job("x")
    assert e.value.code in (grpc.StatusCode.UNAVAILABLE, grpc.StatusCode.DEADLINE_EXCEEDED)
    assert time.monotonic() - t < 10
    with pytest.raises(ChuteError):
        list(c.watch("x", reconnect_for=1))
    assert time.monotonic() - t < 20


def call_or_skip(fn, *args, **kw):
    try:
        return fn(*args, **kw)
    except ChuteError as e:
        if e.code == grpc.StatusCode.UNIMPLEMENTED:
            pytest.skip(f"this chuted does not implement {fn.__name__} yet (UNIMPLEMENTED)")
        raise


def test_submit_many(client):
    jobs = call_or_skip(client.submit_many, [tiny_spec(2e3, 1), tiny_spec(2e3, 2)])
    assert len(jobs) == 2 and jobs[0].id != jobs[1].id
    for j in jobs:
        client.cancel(j.id)


def test_sweep(client):
    sw = call_or_skip(client.sweep, tiny_spec(2e3, 1), grid={"contact.kn_mg_per_d": [2e3, 2e4],
                                                            "geometry.seed": ["1..2"]})
    assert sw.id.startswith("sw-") and len(sw.jobs) == 4
    assert {j.sweep_id for j in client.jobs(sweep_id=sw.id)} == {sw.id}
    assert client.get_sweep(sw.id).id == sw.id
    client.cancel_sweep(sw.id)


def test_extend(client):
    job = client.submit(tiny_spec(2e3, 1))
    assert client.wait(job.id).state == chute.client.Job.SUCCEEDED
    extended = call_or_skip(client.extend, job.id, 5.0)
    assert extended.state in (chute.client.Job.QUEUED, chute.client.Job.RUNNING)
    assert client.wait(job.id).state == chute.client.Job.SUCCEEDED


def test_config_file_and_variables(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path))
    for v in ("CHUTE_SERVER", "CHUTE_TOKEN", "CHUTE_TLS_CA"):
        monkeypatch.delenv(v, raising=False)
    cfg = tmp_path / "chute" / "config"
    cfg.parent.mkdir()
    cfg.write_text("# mine\nserver = 127.0.0.1:6000\ntoken = abc\ntls_ca = ca.pem\n")
    cfg.chmod(0o644)
    with pytest.raises(ConfigError, match="chmod 600"):
        read_config()
    cfg.chmod(0o600)
    assert read_config() == {"server": "127.0.0.1:6000", "token": "abc", "tls_ca": str(tmp_path / "chute/ca.pem")}
    monkeypatch.setenv("CHUTE_SERVER", "localhost:7000")
    monkeypatch.setenv("CHUTE_TLS_CA", "")
    s = resolve(tls_ca="")
    assert (s.server, s.token, s.tls_ca) == ("localhost:7000", "abc", "")
    with pytest.raises(ConfigError, match="plain TCP"):
        resolve(server="example.org:50551", tls_ca="")
    cfg.write_text("colour = blue\n")
    with pytest.raises(ConfigError, match=r"config:1: unknown key 'colour'"):
        read_config()
