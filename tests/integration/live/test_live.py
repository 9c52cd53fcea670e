"""The live service end to end (label integration): the mock solver under mpirun serving on
127.0.0.1 while clients watch, stall, steer and command it, and --async against the synchronous
mode. ctest sets FLUIDRAY_MPIRUN, FLUIDRAY_MOCK_SOLVER and FLUIDRAY_CLIENT and runs this file
with .venv/bin/python, where scripts/setup installed the Python client (fluidray_client). Every wait is bounded; timings are printed as figures, never asserted against
wall-clock limits (only the async ratio has a loose bound)."""
import json
import os
import re
import signal
import socket
import statistics
import struct
import subprocess
import sys
import threading
import time

import pytest
import zmq

MPIRUN = os.environ["FLUIDRAY_MPIRUN"].split()
SOLVER = os.environ["FLUIDRAY_MOCK_SOLVER"]
CLIENT = [os.environ["FLUIDRAY_CLIENT"]]
# fluidray-client's stdout is a pipe here, fully buffered: line buffering lets a test read each
# frame line as it comes (and keeps them when the client is killed).
# fluidray-client flushes a line per frame, so its output can be read while it runs (stdbuf
# would preload a library before an ASan build's runtime, which ASan refuses).
CLIENT_LINES = CLIENT
PYCLIENT = [sys.executable, "-m", "fluidray_client"]
ANY_PORT = "tcp://127.0.0.1:*"
# Small and quick: ~3400 particles, 160x90 frames, one thread per rank (two ranks share the
# machine's two cores with the clients).
SMALL = ["--particles", "4000", "--width", "160", "--height", "90", "--threads", "1"]
DONE = re.compile(r"done, (\d+) steps( \(stopped by a client\))?, mean solver step ([\d.]+) s"
                  r".*, (\d+) visualisation failure\(s\), blocked_s median ([\d.]+) s"
                  r".*, (\d+) frame\(s\) skipped")


def figure(name, value):
    """A measured figure, printed for the log (pytest runs with -s)."""
    print(f"figure: {name} = {value}", flush=True)


class Solver:
    """The mock solver under mpirun; its output is read on threads so that a test can wait for
    a line while the run goes on."""

    def __init__(self, ranks, *args):
        self.args = [str(a) for a in args]
        self.p = subprocess.Popen(MPIRUN + ["-np", str(ranks), SOLVER, *self.args],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                  start_new_session=True)
        self.out, self.err = [], []
        self.changed = threading.Condition()
        self.readers = [threading.Thread(target=self._read, args=(s, l), daemon=True)
                        for s, l in ((self.p.stdout, self.out), (self.p.stderr, self.err))]
        for r in self.readers:
            r.start()

    def _read(self, stream, lines):
        for line in stream:
            with self.changed:
                lines.append(line.rstrip("\n"))
                self.changed.notify_all()
        with self.changed:
            self.changed.notify_all()

    def log(self):
        return "\n".join(["-- stdout"] + self.out + ["-- stderr"] + self.err)

    def wait_for(self, pattern, timeout=60):
        """The first stdout line matching `pattern`, waiting at most `timeout` s for it."""
        rx, deadline = re.compile(pattern), time.monotonic() + timeout
        with self.changed:
            while True:
                for line in self.out:
                    m = rx.search(line)
                    if m:
                        return m
                left = deadline - time.monotonic()
                if left <= 0 or (self.p.poll() is not None and
                                 not any(r.is_alive() for r in self.readers)):
                    raise AssertionError(f"no line /{pattern}/ from the solver\n{self.log()}")
                self.changed.wait(min(left, 0.5))

    def endpoint(self):
        return self.wait_for(r"^serving on (tcp://127\.0\.0\.1:\d+)$").group(1)

    def finish(self, timeout=120):
        """Exit status and the parsed done line."""
        rc = self.p.wait(timeout)
        for r in self.readers:
            r.join(10)
        m = next((DONE.search(line) for line in self.out if DONE.search(line)), None)
        assert m, f"no done line\n{self.log()}"
        return rc, {"steps": int(m.group(1)), "stopped": bool(m.group(2)),
                    "solver_step_s": float(m.group(3)), "failures": int(m.group(4)),
                    "blocked_s": float(m.group(5)), "skipped": int(m.group(6))}

    def kill(self):
        if self.p.poll() is None:
            os.killpg(self.p.pid, signal.SIGKILL)
            self.p.wait(10)


@pytest.fixture
def solvers():
    """Starts solvers and kills whatever still runs at the end of the test."""
    started = []

    def start(ranks, *args):
        started.append(Solver(ranks, *args))
        return started[-1]

    yield start
    for s in started:
        s.kill()


@pytest.fixture
def clients():
    """Starts client processes (stdout and stderr piped) and kills those left at the end."""
    started = []

    def start(command, *args):
        started.append(subprocess.Popen(command + [str(a) for a in args], stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE, text=True))
        return started[-1]

    yield start
    for p in started:
        if p.poll() is None:
            p.kill()
            p.wait(10)


def run_client(command, *args, timeout=60):
    return subprocess.run(command + [str(a) for a in args], capture_output=True, text=True,
                          timeout=timeout)


def stall(client):
    """Lets a client receive its first frame, then stops it (SIGSTOP) with its socket open."""
    line = client.stdout.readline()  # the client prints one line per frame; bounded by --timeout
    assert line.startswith("frame "), client.stderr.read()
    client.send_signal(signal.SIGSTOP)


def image_size(encoding, data):
    """(width, height) of an encoded frame: the PNG header, the JPEG start-of-frame segment."""
    if encoding == "png":
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        return struct.unpack(">II", data[16:24])
    if encoding == "jpeg":
        i = 2
        while i + 9 <= len(data):
            marker, length = data[i + 1], struct.unpack(">H", data[i + 2:i + 4])[0]
            if 0xC0 <= marker <= 0xC3:
                h, w = struct.unpack(">HH", data[i + 5:i + 9])
                return w, h
            i += 2 + length
        raise AssertionError("no JPEG start-of-frame segment")
    raise AssertionError(f"unexpected encoding {encoding}")


# How often a Peer sends something (the server's heartbeat_s is 1 s, its timeout_s 5 s).
HEARTBEAT_S = 0.5


class Peer:
    """A protocol client inside the test (docs/PROTOCOL.md), so that the test sees every reply
    and frame header: one credit at a time, a `ready` after each frame. It keeps itself alive
    as a real client does: a ping at least every HEARTBEAT_S, from the test's own calls while
    they wait and from a thread while the test does something else (runs a client process,
    waits for one), so that no load on the machine lets the server time it out and release its
    lease in the middle of a test. The socket is only ever used under `lock`."""

    def __init__(self, endpoint):
        self.context = zmq.Context()
        self.socket = self.context.socket(zmq.DEALER)
        self.socket.linger = 0
        self.socket.connect(endpoint)
        self.seq, self.frames = 0, []  # frames received: (header, image)
        self.lock = threading.RLock()
        self.last_sent = time.monotonic()
        self.stopped = threading.Event()
        self.beat = threading.Thread(target=self._heartbeat, daemon=True)
        self.beat.start()

    def _heartbeat(self):
        while not self.stopped.wait(HEARTBEAT_S / 2):
            with self.lock:
                if not self.stopped.is_set() and time.monotonic() - self.last_sent >= HEARTBEAT_S:
                    self.send("ping")

    def close(self):
        self.stopped.set()
        self.beat.join(10)
        self.send("bye")
        self.socket.close()
        self.context.term()

    def send(self, kind, **fields):
        with self.lock:
            self.seq += 1
            self.socket.send_json({"type": kind, "seq": self.seq, **fields})
            self.last_sent = time.monotonic()
            return self.seq

    def _receive(self, deadline):
        """One message within the deadline: a reply (returned) or a frame (recorded, answered
        with `ready`, returned)."""
        while time.monotonic() < deadline:
            if time.monotonic() - self.last_sent >= HEARTBEAT_S:
                self.send("ping")
            if self.socket.poll(200):
                parts = self.socket.recv_multipart()
                header = json.loads(parts[0])
                if header.get("type") == "frame":
                    self.frames.append((header, parts[1]))
                    self.send("ready")
                return header
        return None

    def request(self, kind, timeout=20, **fields):
        with self.lock:
            seq, deadline = self.send(kind, **fields), time.monotonic() + timeout
            while (m := self._receive(deadline)) is not None:
                if m.get("type") == "reply" and m.get("seq") == seq:
                    return m
        raise AssertionError(f"no reply to {kind} within {timeout} s")

    def frame(self, accept=lambda h: True, timeout=30, max_frames=200):
        """The first frame from now on whose header `accept`s."""
        with self.lock:
            deadline, seen = time.monotonic() + timeout, len(self.frames)
            while len(self.frames) - seen < max_frames:
                m = self._receive(deadline)
                if m is None:
                    break
                if m.get("type") == "frame" and accept(m):
                    return m, self.frames[-1][1]
        raise AssertionError(f"no accepted frame within {timeout} s "
                             f"({len(self.frames) - seen} frames seen)")


def joined(endpoint, steer=False):
    peer = Peer(endpoint)
    assert peer.request("hello", protocol=1)["error"] == 0
    if steer:
        r = peer.request("acquire")
        assert r["error"] == 0, r
    return peer


def test_three_clients_steer_watch_stall(solvers, clients, tmp_path):
    """One client stalled with SIGSTOP, one watching, one steering, on a 2-rank solver: the
    watcher gets every frame it asks for, a steering change shows in the next frames' header
    and image, a second steerer is refused, clients come and go. The run is long enough for
    any machine; a stop ends it (the next test runs one to its last step beside a stalled
    client)."""
    solver = solvers(2, *SMALL, "--steps", 5000, "--every", 4, "--step-delay", 0.02, "--quiet",
                     "--serve", ANY_PORT)
    ep = solver.endpoint()

    stalled = clients(CLIENT_LINES, ep, "--frames", 100000, "--timeout", 60)
    stall(stalled)
    watcher = clients(PYCLIENT, ep, "--frames", 12, "--timeout", 30, "--quiet",
                      "--stats", tmp_path / "watcher.json")

    steerer = joined(ep, steer=True)
    r = steerer.request("set", params={"mode": "ao", "width": 320})
    assert r["error"] == 0 and sorted(r["changed"]) == ["mode", "width"], r
    view_seq, received = r["view_seq"], len(steerer.frames)
    steerer.frame(lambda h: h["view_seq"] >= view_seq and not h["reduced"])
    after = steerer.frames[received:]
    # Frames already on their way when the change was made may still show the old view: one
    # in flight for this client (its credit) and one published meanwhile (measured: 0-1).
    late = sum(1 for h, _ in after if h["view_seq"] < view_seq)
    figure("frames after the set reply without the change", late)
    assert late <= 2 and all(h["view_seq"] < view_seq for h, _ in after[:late])
    # Then the change, in the header and the image: first the fast reduced frame (each side
    # halved, the default reduced_scale 2) unless the full one won the race, then the full one.
    changed = after[late:]
    assert [h["reduced"] for h, _ in changed] in ([False], [True, False]), [h for h, _ in after]
    for h, image in changed:
        assert h["mode"] == "ao" and h["width"] == (160 if h["reduced"] else 320)
        assert image_size(h["encoding"], image) == (h["width"], h["height"])
    # Every later frame keeps the change.
    for _ in range(2):
        h, image = steerer.frame()
        assert h["view_seq"] >= view_seq and h["mode"] == "ao" and h["width"] == 320
    # No frame of an older view ever follows one of a newer view: frames of steps started
    # before the change are not sent once the change was shown (the engine counts them).
    seqs = [h["view_seq"] for h, _ in steerer.frames]
    assert seqs == sorted(seqs), seqs
    figure("stale frames dropped by the engine", steerer.request("stats")["engine"]["stale_dropped"])

    # A second steerer is refused while the lease is held: raw, and through the C++ client.
    other = joined(ep)
    r = other.request("acquire")
    assert (r["error"], r["code"]) == (5, "lease_taken"), r
    other.close()
    refused = run_client(CLIENT, ep, "--set", "mode=opaque", "--timeout", 10)
    lines = refused.stderr.strip().splitlines()
    assert refused.returncode == 1 and len(lines) == 1 and "lease" in lines[0], refused.stderr

    assert watcher.wait(60) == 0, watcher.stderr.read()
    stats = json.loads((tmp_path / "watcher.json").read_text())
    assert stats["frames"] == 12
    figure("watcher fps beside a stalled client", round(stats["fps"], 2))

    # Clients come and go: the stalled one is killed, a new one watches; the steerer leaves
    # (bye frees the lease) and a new one steers.
    stalled.kill()
    stalled.wait(10)
    assert run_client(CLIENT, ep, "--frames", 2, "--timeout", 30, "--quiet").returncode == 0
    steerer.close()
    out = tmp_path / "steered"
    again = run_client(PYCLIENT, ep, "--set", "width=200", "--set", "encoding=png", "--out", out,
                       "--frames", 2, "--timeout", 30, "--quiet")
    assert again.returncode == 0, again.stderr
    # The reduced frame (100 wide) is neither counted nor written: both files are full size.
    widths = [image_size("png", f.read_bytes())[0] for f in out.iterdir()]
    assert widths == [200, 200], widths

    stopper = joined(ep, steer=True)
    assert stopper.request("solver", command="stop")["error"] == 0
    rc, done = solver.finish()
    assert rc == 0, solver.log()
    assert done["stopped"] and done["steps"] < 5000 and done["failures"] == 0
    stopper.close()


def watched_run(solvers, clients, stalled):
    """A 2-rank run with one watcher and, if `stalled`, a client stopped after its first frame.
    The solver runs until the watcher has had 12 frames and a client then stops it, so clients
    that start slowly on a loaded machine cannot find the run over (bounded: 5000 steps, the
    clients' 60 s timeouts). Returns the done line and the frames the watcher got."""
    solver = solvers(2, *SMALL, "--steps", 5000, "--every", 6, "--step-delay", 0.01, "--quiet",
                     "--serve", ANY_PORT)
    ep = solver.endpoint()
    if stalled:
        stall(clients(PYCLIENT, ep, "--frames", 100000, "--timeout", 60))
    watcher = clients(CLIENT_LINES, ep, "--frames", 12, "--timeout", 60)
    assert watcher.wait(120) == 0, watcher.stderr.read()
    frames = sum(1 for line in watcher.stdout if line.startswith("frame "))
    stopper = joined(ep, steer=True)
    assert stopper.request("solver", command="stop")["error"] == 0
    rc, done = solver.finish()
    stopper.close()
    assert rc == 0 and done["stopped"] and done["failures"] == 0, solver.log()
    return done, frames


def test_stalled_client_does_not_slow_the_solver(solvers, clients):
    """The same run with and without a stalled client: the watcher receives all its frames
    beside the stalled one. The step time ratio is a reported figure."""
    alone, frames_alone = watched_run(solvers, clients, stalled=False)
    beside, frames_beside = watched_run(solvers, clients, stalled=True)
    assert frames_alone == 12 and frames_beside == 12
    ratio = beside["solver_step_s"] / alone["solver_step_s"]
    figure("solver step with a stalled client / without", round(ratio, 3))
    # A stalled client costs the solver nothing: measured (with / without) 1.06-1.44 with two
    # busy loops beside the other builds (load 10-13), i.e. without / with 0.69-0.94. The bound
    # is generous (the two runs follow each other on a shared, loaded machine); a stalled
    # client that held the solver would make it seconds per step (the clients' 60 s timeouts).
    assert alone["solver_step_s"] / beside["solver_step_s"] >= 0.5, (alone, beside)
    figure("blocked_s median with a stalled client / without", round(
        beside["blocked_s"] / max(alone["blocked_s"], 1e-9), 3))


def test_solver_commands(solvers):
    """pause, set, resume and stop reach the solver through the server: a paused solver stays at
    its step while the view is still steered, gravity changes and is declared anew, stop ends
    the run early with status 0."""
    solver = solvers(2, *SMALL, "--steps", 5000, "--every", 5, "--step-delay", 0.005, "--quiet",
                     "--serve", ANY_PORT)
    peer = joined(solver.endpoint(), steer=True)
    (gravity,) = [p for p in peer.request("list")["solver_parameters"] if p["name"] == "gravity"]
    assert (gravity["min"], gravity["max"], gravity["value"]) == (0, 20, 9.81)

    # A frame first: the re-render needs a model, and none is made before a client watches; a
    # pause before the first frame after joining (seen under load in CI) leaves nothing to render.
    peer.frame()
    assert peer.request("solver", command="pause")["error"] == 0
    paused_at = int(solver.wait_for(r"^solver command \d+ at step (\d+): pause$").group(1))
    # Paused: the view is still steered (the cached model is rendered again), the step stays.
    r = peer.request("set", params={"width": 240})
    h, _ = peer.frame(lambda h: h["view_seq"] >= r["view_seq"] and not h["reduced"])
    assert h["width"] == 240 and h["step"] <= paused_at, h

    r = peer.request("solver", command="set", name="gravity", value=25)
    assert (r["error"], r["code"]) == (3, "invalid_value"), r  # outside the declared range
    assert peer.request("solver", command="set", name="gravity", value=2.5)["error"] == 0
    solver.wait_for(rf"^solver command \d+ at step {paused_at}: set gravity 9\.81 -> 2\.5 m/s\^2$")
    assert peer.request("solver", command="resume")["error"] == 0
    solver.wait_for(rf"^solver command \d+ at step {paused_at}: resume$")
    peer.frame(lambda h: h["step"] > paused_at)  # running again
    (gravity,) = [p for p in peer.request("list")["solver_parameters"] if p["name"] == "gravity"]
    assert gravity["value"] == 2.5

    assert peer.request("solver", command="stop")["error"] == 0
    stopped_at = int(solver.wait_for(r"^solver command \d+ at step (\d+): stop$").group(1))
    rc, done = solver.finish()
    assert rc == 0, solver.log()
    assert done["stopped"] and done["steps"] == stopped_at and paused_at < stopped_at < 5000
    peer.close()


def blocked_figures(solvers, tmp_path, mode):
    out = tmp_path / mode
    solver = solvers(2, *SMALL, "--steps", 60, "--every", 5, "--quiet", "--out", out,
                     *(["--async"] if mode == "async" else []))
    rc, done = solver.finish()
    assert rc == 0 and done["steps"] == 60 and done["failures"] == 0, solver.log()
    lines = [json.loads(line) for line in (out / "stats.jsonl").read_text().splitlines()]
    assert lines and all(isinstance(s["blocked_s"], float) for s in lines)
    assert all(s["async"] == (mode == "async") for s in lines)
    work = statistics.median(s["preprocess_s"]["total"] + s["render_s"] for s in lines)
    return statistics.median(s["blocked_s"] for s in lines), work, done, len(lines)


def test_async_blocks_less(solvers, tmp_path):
    """Every stats line carries blocked_s; asynchronous, the solver is blocked for a small part
    of the frame's preprocess + render."""
    sync_blocked, sync_work, _, _ = blocked_figures(solvers, tmp_path, "sync")
    async_blocked, async_work, done, frames = blocked_figures(solvers, tmp_path, "async")
    figure("blocked_s median sync / async (s)", f"{sync_blocked:.4f} / {async_blocked:.4f}")
    figure("async blocked_s median / median (preprocess + render)",
           round(async_blocked / async_work, 3))
    figure("sync blocked_s median / median (preprocess + render)",
           round(sync_blocked / sync_work, 3))
    figure("async frames written / skipped", f"{frames} / {done['skipped']}")
    # The target is 0.2 (measured 0.07-0.11); the bound is loose because the copy
    # competes with the background frame for two cores on a loaded machine.
    assert async_blocked < 0.5 * async_work


def test_curve_keys(solvers, tmp_path):
    """--serve-keys: a listed client key is served, another key gets no answer."""
    for name in ("server", "alice", "mallory"):
        subprocess.run(CLIENT + ["--keygen", str(tmp_path / name)], check=True, timeout=30)
    (tmp_path / "allow").write_text((tmp_path / "alice.pub").read_text().strip() + " steer\n")
    solver = solvers(1, *SMALL, "--steps", 5000, "--every", 5, "--step-delay", 0.005, "--quiet",
                     "--serve", ANY_PORT, "--serve-keys", tmp_path / "server", tmp_path / "allow")
    ep = solver.endpoint()
    for command in (CLIENT, PYCLIENT):
        keys = ["--server-key", tmp_path / "server.pub", "--key"]
        ok = run_client(command, ep, *keys, tmp_path / "alice", "--set", "mode=shadows",
                        "--timeout", 30, "--quiet")
        assert ok.returncode == 0, ok.stderr
        bad = run_client(command, ep, *keys, tmp_path / "mallory", "--timeout", 1, "--quiet")
        assert bad.returncode == 1 and "no answer" in bad.stderr, bad.stderr


def test_port_in_use_is_a_clear_error(solvers):
    """A server that cannot bind ends the run on every rank with status 1 and fluidray's
    reason, not a crash or a hang."""
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        solver = solvers(2, *SMALL, "--steps", 5, "--serve", f"tcp://127.0.0.1:{port}")
        assert solver.p.wait(60) == 1, solver.log()
    for r in solver.readers:
        r.join(10)
    assert any("fluidray_context_create failed" in line for line in solver.err), solver.log()
    assert not any(line.startswith("serving on") for line in solver.out)
