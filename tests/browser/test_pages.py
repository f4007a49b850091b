#!/usr/bin/env python3
"""The web view in headless Chromium (Debian's chromium and chromedriver,
through python3-selenium) against a real chuted with two users and running
jobs. Asserts that a wrong token sees nothing, that the queue page lists
exactly the user's jobs, that a job page's P(tau_c*) plot gains data while
the job runs and keeps doing so after a daemon restart, that a job named
<script>... is shown as text, and that the sweep page and a finished job's
depth profiles draw; saves a screenshot of each page in CHUTE_SCREENSHOTS
(build/browser-screenshots). Exit status 0 when every check holds."""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select

import chute
from chute.v1 import chute_service_pb2 as pb

ROOT = Path(__file__).resolve().parents[2]
CHUTED = os.environ.get("CHUTED_BIN") or str(ROOT / "build/server/chuted")
SHOTS = Path(os.environ.get("CHUTE_SCREENSHOTS") or ROOT / "build/browser-screenshots")
USERS = {"alice": "alice-7f3c0d9e", "bob": "bob-52aa81c4"}
SCRIPT_NAME = '<script>document.title="owned"</script><img src=x onerror=alert(1)>'

failures: list[str] = []


START = time.monotonic()


def check(ok: bool, what: str) -> bool:
    print(f"{'ok  ' if ok else 'FAIL'} {time.monotonic() - START:5.1f}s {what}", flush=True)
    if not ok:
        failures.append(what)
    return ok


def eventually(pred, seconds: float = 30.0, step: float = 0.2):
    end = time.monotonic() + seconds
    while True:
        try:
            v = pred()
            if v:
                return v
        except Exception:  # noqa: BLE001 (an element not there yet)
            pass
        if time.monotonic() > end:
            return None
        time.sleep(step)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def dt_for(kn: float) -> float:
    """t_col/50: the automatic step is capped at 1e-4, which soft runs do not need."""
    return round(4.9714046737217394e-3 * (2e5 / kn) ** 0.5 / 50, 6)


def spec(name: str, sample_tau: float, equilibrate_tau: float = 20.0, kn: float = 2e4) -> dict:
    """600 spheres on an 8 x 8 base, h about 9 d, flowing at 24 degrees (a
    few seconds per 20 tau on one core)."""
    return {
        "name": name,
        "geometry": {"base_length_d": 8, "base_width_d": 8, "flowing_particles": 600, "seed": 1},
        "contact": {"model": "HOOKE", "kn_mg_per_d": kn, "restitution": 0.88},
        "angle_deg": 24,
        "run": {"equilibrate_tau": equilibrate_tau, "sample_tau": sample_tau, "dt_tau": dt_for(kn), "threads": 1},
    }


class Daemon:
    def __init__(self, data: Path, grpc_port: int, http_port: int):
        self.data, self.grpc_port, self.http_port = data, grpc_port, http_port
        self.proc = None

    def start(self):
        for f in ("chuted.addr", "http.addr"):
            (self.data / f).unlink(missing_ok=True)
        self.log = open(self.data.parent / "chuted.log", "a")
        self.proc = subprocess.Popen(
            [CHUTED, "--data-dir", str(self.data), "--listen", f"127.0.0.1:{self.grpc_port}",
             "--http-listen", f"127.0.0.1:{self.http_port}", "--token-file", str(self.data.parent / "tokens"),
             "--workers", "1", "--histogram-interval", "0.5"],
            stdin=subprocess.DEVNULL, stdout=self.log, stderr=self.log)
        if not eventually(lambda: (self.data / "http.addr").exists() and (self.data / "chuted.addr").exists(), 30):
            raise RuntimeError("chuted did not start: " + (self.data.parent / "chuted.log").read_text())

    def stop(self):
        if self.proc and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(60)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc = None


def browser() -> webdriver.Chrome:
    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium") or "/usr/bin/chromium"
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1400,1100",
              "--no-first-run", "--disable-extensions", "--disable-background-networking"):
        options.add_argument(a)
    service = Service(shutil.which("chromedriver") or "/usr/bin/chromedriver")
    return webdriver.Chrome(service=service, options=options)


def shot(driver, name: str):
    SHOTS.mkdir(parents=True, exist_ok=True)
    # The whole page, not just the window.
    height = driver.execute_script("return document.documentElement.scrollHeight")
    driver.set_window_size(1400, max(1100, min(int(height) + 40, 4000)))
    time.sleep(0.6)  # the plots redraw at most every 250 ms
    driver.save_screenshot(str(SHOTS / name))
    driver.set_window_size(1400, 1100)
    print(f"     screenshot {SHOTS / name}")


def log_in(driver, base: str, token: str):
    driver.get(base + "/")
    eventually(lambda: driver.find_element(By.ID, "login").is_displayed(), 10)
    box = driver.find_element(By.ID, "token")
    box.clear()
    box.send_keys(token)
    driver.find_element(By.CSS_SELECTOR, "#login button").click()


def listed_jobs(driver) -> set[str]:
    rows = driver.find_elements(By.CSS_SELECTOR, "table#jobs tr[data-job-id]")
    return {r.get_attribute("data-job-id") for r in rows}


def canvas_attr(driver, canvas_id: str, attr: str) -> int:
    v = driver.find_element(By.ID, canvas_id).get_attribute(f"data-{attr}")
    return int(v or 0)


def main() -> int:
    tmp = Path(tempfile.mkdtemp(prefix="chute-browser-"))
    data = tmp / "data"
    data.mkdir()
    (tmp / "tokens").write_text(
        "".join(f"{u} user {hashlib.sha256(t.encode()).hexdigest()}\n" for u, t in USERS.items()))
    daemon = Daemon(data, free_port(), free_port())
    daemon.start()
    base = f"http://127.0.0.1:{daemon.http_port}"
    grpc_addr = f"127.0.0.1:{daemon.grpc_port}"
    alice = chute.Client(grpc_addr, token=USERS["alice"])
    bob = chute.Client(grpc_addr, token=USERS["bob"])
    driver = None
    try:
        # One worker, so that the page's job is the one running: alice's
        # short sweep over kn and bob's short job first (seconds), then
        # alice's long run, and her job whose name is markup queued behind it.
        sweep = alice.sweep(spec("kn-scan", 20.0), points=[{"contact.kn_mg_per_d": kn, "run.dt_tau": dt_for(kn)}
                                                           for kn in (2e3, 2e4)])
        sweep_jobs = [j.id for j in sweep.jobs]
        bobs = bob.submit(spec("bob-secret", 0.5, equilibrate_tau=0.5))
        for j in sweep_jobs:
            check(bool(eventually(lambda: alice.job(j).state == pb.Job.SUCCEEDED, 120, 0.3)), f"sweep job {j} succeeded")
        check(bool(eventually(lambda: bob.job(bobs.id).state == pb.Job.SUCCEEDED, 60, 0.3)), "bob's job succeeded")
        flow = alice.submit(spec("alice-flow", 500.0))
        check(bool(eventually(lambda: alice.job(flow.id).state == pb.Job.RUNNING, 30)), "alice's long job runs")
        scripted = alice.submit(spec(SCRIPT_NAME, 0.5, equilibrate_tau=0.5))
        alices = set(sweep_jobs) | {flow.id, scripted.id}

        driver = browser()

        # A wrong token sees nothing.
        log_in(driver, base, "not-a-token")
        refused = eventually(lambda: "refused" in driver.find_element(By.ID, "login-error").text, 15)
        check(bool(refused), "a wrong token is refused on the page")
        text = driver.find_element(By.TAG_NAME, "body").text
        check(not any(s in text for s in ["alice-flow", "bob-secret", flow.id, bobs.id, "kn-scan"]),
              "a wrong token sees no job, owner or sweep")
        check(driver.execute_script("return sessionStorage.getItem('chute-token')") is None,
              "a refused token is not kept")
        check("not-a-token" not in driver.current_url, "the token is never in the URL")
        shot(driver, "wrong-token.png")

        # The queue: exactly alice's jobs, the sweep grouped.
        log_in(driver, base, USERS["alice"])
        got = eventually(lambda: listed_jobs(driver) if listed_jobs(driver) == alices else None, 20)
        check(got == alices, f"the queue lists exactly alice's {len(alices)} jobs (saw {sorted(listed_jobs(driver))})")
        check(bobs.id not in listed_jobs(driver) and "bob-secret" not in driver.page_source,
              "bob's job is not on alice's page")
        grouped = driver.find_elements(By.CSS_SELECTOR, f"tbody[data-sweep-id='{sweep.id}'] tr[data-job-id]")
        check({r.get_attribute("data-job-id") for r in grouped} == set(sweep_jobs), "the sweep's jobs are grouped")
        names = [c.text for c in driver.find_elements(By.CSS_SELECTOR, "td.job-name")]
        check(SCRIPT_NAME in names, "the <script> job name is shown as text in the queue")
        check(driver.execute_script("return document.querySelectorAll('main img, main script').length") == 0,
              "no markup from a job name reached the DOM")
        check(driver.title != "owned", "no script from a job name ran")
        check(driver.execute_script("return sessionStorage.getItem('chute-token')") == USERS["alice"],
              "the token is kept in sessionStorage")
        check(bool(eventually(lambda: driver.find_element(By.CSS_SELECTOR, f"tr[data-job-id='{flow.id}'] .state-RUNNING"),
                              30)), "the queue shows alice's long job RUNNING")
        shot(driver, "queue.png")

        # One running job: P(tau_c*) gains data while it runs.
        driver.get(f"{base}/jobs/{flow.id}")
        first = eventually(lambda: canvas_attr(driver, "plot-lifetimes", "contacts") or None, 60)
        check(bool(first), f"the P(tau_c*) plot has data ({first} contacts)")
        more = eventually(lambda: canvas_attr(driver, "plot-lifetimes", "contacts") > (first or 0), 60)
        check(bool(more), "the P(tau_c*) plot gains contacts while the job runs "
                          f"({first} -> {canvas_attr(driver, 'plot-lifetimes', 'contacts')})")
        drawn = driver.execute_script(
            "return Chart.getChart(document.getElementById('plot-lifetimes')).data.datasets[0].data.length")
        check(drawn > 3, f"Chart.js draws the P(tau_c*) bins ({drawn})")
        log_axes = driver.execute_script(
            "const c = Chart.getChart(document.getElementById('plot-lifetimes'));"
            "return [c.scales.x.type, c.scales.y.type]")
        check(log_axes == ["logarithmic", "logarithmic"], f"P(tau_c*) on log axes ({log_axes})")
        check(driver.find_element(By.TAG_NAME, "h1").get_attribute("data-state") == "RUNNING", "the job is RUNNING")
        check("alice-flow" in driver.find_element(By.ID, "spec").text, "the spec is shown")
        shot(driver, "job-running.png")

        # A daemon restart: the page reconnects (Last-Event-ID) and goes on.
        updates = canvas_attr(driver, "plot-lifetimes", "updates")
        daemon.stop()
        check(bool(eventually(lambda: "reconnecting" in driver.find_element(By.ID, "stream-status").text, 20)),
              "the page notices the daemon went away")
        daemon.start()
        after = eventually(lambda: canvas_attr(driver, "plot-lifetimes", "updates") > updates + 1, 90)
        check(bool(after), "after a daemon restart the plot updates again")
        check(driver.find_element(By.ID, "stream-status").text == "live", "the stream is live again")

        # The job named <script>: its title is text.
        driver.get(f"{base}/jobs/{scripted.id}")
        h1 = eventually(lambda: driver.find_element(By.TAG_NAME, "h1").text == SCRIPT_NAME, 20)
        check(bool(h1), "the job page shows the <script> name as text")
        check(driver.execute_script("return document.querySelectorAll('main img, main script').length") == 0,
              "no markup from the name on the job page")

        # Alice asking for bob's job: not found, nothing of it shown.
        driver.get(f"{base}/jobs/{bobs.id}")
        err = eventually(lambda: driver.find_element(By.CSS_SELECTOR, "main .error").text, 15)
        check(bool(err) and "bob-secret" not in driver.page_source, f"bob's job is not found for alice ({err!r})")

        # The sweep (done): its jobs, and Omega against kn.
        driver.get(f"{base}/sweeps/{sweep.id}")
        rows = eventually(lambda: len(driver.find_elements(By.CSS_SELECTOR, "#sweep-jobs tr[data-job-id]")) == 2, 20)
        check(bool(rows), "the sweep page lists its 2 jobs")
        pts = eventually(lambda: canvas_attr(driver, "plot-sweep-omega", "points") >= 2, 20)
        check(bool(pts), f"Omega(h/2) against kn has the finished points "
                         f"({canvas_attr(driver, 'plot-sweep-omega', 'points')})")
        # Against gdot tau_l at h/2: a point for each finished job whose
        # results have one (these short runs' fits may give none: 0).
        with_gdot = 0
        for j in sweep_jobs:
            req = urllib.request.Request(f"{base}/api/jobs/{j}/profiles",
                                         headers={"Authorization": f"Bearer {USERS['alice']}"})
            with urllib.request.urlopen(req, timeout=10) as r:
                g = json.load(r)["rheology"]["gdot_tau_l_mid"]
            with_gdot += bool(g and g > 0)
        Select(driver.find_element(By.ID, "sweep-x")).select_by_visible_text("γ̇τl at h/2")
        switched = eventually(lambda: driver.execute_script(
            "return Chart.getChart(document.getElementById('plot-sweep-omega')).options.scales.x.title.text")
            == "γ̇τl at h/2", 20)
        time.sleep(0.5)
        drawn = driver.execute_script(
            "return Chart.getChart(document.getElementById('plot-sweep-omega')).data.datasets[0].data.length")
        check(bool(switched) and drawn == with_gdot,
              f"Omega(h/2) against gdot tau_l: {drawn} point(s), as the results give ({with_gdot})")
        Select(driver.find_element(By.ID, "sweep-x")).select_by_index(0)
        eventually(lambda: driver.execute_script("return Chart.getChart(document.getElementById('plot-sweep-omega'))"
                                                 ".options.scales.x.title.text") == "contact.kn_mg_per_d", 20)
        shot(driver, "sweep.png")

        # A finished job: its depth profiles.
        driver.get(f"{base}/jobs/{sweep_jobs[0]}")
        prof = eventually(lambda: canvas_attr(driver, "profile-vx", "points") > 3, 30)
        check(bool(prof), "a finished job's page draws its depth profiles")
        check(bool(eventually(lambda: driver.find_element(By.ID, "stream-status").text == "finished", 20)),
              "its stream ends as finished")
        shot(driver, "job-finished.png")

        # Bob, after forgetting alice's token: exactly his job.
        driver.get(base + "/")
        eventually(lambda: driver.find_element(By.ID, "forget").is_displayed(), 10)
        driver.find_element(By.ID, "forget").click()
        box = driver.find_element(By.ID, "token")
        box.send_keys(USERS["bob"])
        driver.find_element(By.CSS_SELECTOR, "#login button").click()
        got = eventually(lambda: listed_jobs(driver) if listed_jobs(driver) == {bobs.id} else None, 20)
        check(got == {bobs.id}, f"bob's queue lists exactly his job (saw {sorted(listed_jobs(driver))})")
        check("alice-flow" not in driver.page_source, "none of alice's jobs on bob's page")
        shot(driver, "queue-bob.png")
    finally:
        if driver:
            driver.quit()
        alice.close()
        bob.close()
        daemon.stop()
        if failures:
            print((tmp / "chuted.log").read_text()[-4000:])
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"{len(failures)} failure(s)" if failures else "all checks passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
