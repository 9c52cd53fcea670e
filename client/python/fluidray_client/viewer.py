"""python3 -m fluidray_client.viewer ENDPOINT: a live web viewer of a fluidray frame server.
One thread keeps a Session (session.py) open and the newest frame; a local HTTP server gives a
browser that frame, the status and a JSON steering endpoint (docs/VIEWER.md)."""
import argparse
import collections
import json
import os
import queue
import signal
import sys
import threading
import time
import urllib.parse
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import zmq

from .session import HELLO_FIRST, Failure, Session, prog_name

NOT_STEERER = 4
# Requests the page may send through POST /request; hello, ready, ping and bye are the
# viewer's own business. The steering ones take the lease first.
STEERING = ("set", "pause_view", "resume_view", "snapshot", "solver")
FORWARDED = STEERING + ("list", "stats", "acquire", "release")
MAX_BODY = 64 * 1024         # bytes, as the server's own message limit
FRAME_WAIT_S = 2.0           # longest a GET /frame waits for a newer frame
FPS_WINDOW_S = 2.0           # fps is counted over the frames of this many seconds
SNAPSHOTS_KEPT = 4
# The page, client/web: fluidray_client/web links to it (a wheel holds a copy, pyproject.toml).
WEB_DIR = Path(__file__).resolve().parent / "web"
STATIC = {"/": ("index.html", "text/html; charset=utf-8"),
          "/index.html": ("index.html", "text/html; charset=utf-8"),
          "/viewer.js": ("viewer.js", "text/javascript; charset=utf-8"),
          "/style.css": ("style.css", "text/css; charset=utf-8")}
IMAGE_TYPES = {"jpeg": "image/jpeg", "png": "image/png", "raw": "application/octet-stream"}
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1")


class Job:
    """One request from the page, waiting for the server's reply (and snapshot image)."""

    def __init__(self, request):
        self.request, self.reply, self.done = request, None, threading.Event()
        self.sent = None      # when the request left, for the steering latency
        self.retried = False  # re-sent once after the lease was lost

    def finish(self, reply):
        self.reply = reply
        self.done.set()


class ViewerSession(Session):
    """A Session that runs until stopped: it keeps the newest frame, pings, joins again when
    forgotten, and forwards the page's requests, taking the lease before a steering one."""

    def __init__(self, endpoint, timeout, server_key=None, key=None):
        super().__init__(endpoint, frames=1, timeout=timeout, quiet=True,
                         server_key=server_key, key=key)
        self.inbox = queue.Queue(maxsize=64)
        self.wake_r, self.wake_w = os.pipe()  # lets an HTTP thread wake the zmq poll
        os.set_blocking(self.wake_r, False)
        self.pending = {}          # seq -> Job
        self.awaiting_lease = []   # steering Jobs sent once "acquire" is answered
        self.acquire_seq, self.acquire_sent = None, 0.0
        self.snapshot_jobs, self.snapshot_parts = {}, {}
        self.snapshots = collections.OrderedDict()  # seq -> (header, png bytes)
        self.frame_cond = threading.Condition()
        self.serial = 0            # frames received by this viewer (survives server restarts)
        self.newest = None         # (header, image)
        self.frame_times = collections.deque(maxlen=512)
        self.watch = []            # (view_seq, sent) of acknowledged sets not yet seen
        self.latency_ms = None
        self.steering = False
        self.client_number = None
        self.may_steer = None
        self.hello_sent = 0.0
        self.last_heard = None
        self.failure = None

    # The HTTP side (any thread).

    def submit(self, request, wait_s):
        """Forwards a request and returns the server's reply, or None after wait_s."""
        job = Job(request)
        try:
            self.inbox.put_nowait(job)
        except queue.Full:
            return {"error": -1, "code": "busy", "message": "viewer busy: too many requests"}
        os.write(self.wake_w, b"x")
        return job.reply if job.done.wait(wait_s) else None

    def wait_frame(self, after, stop, wait_s=FRAME_WAIT_S):
        """The newest frame once its serial exceeds `after`, or None after wait_s."""
        with self.frame_cond:
            self.frame_cond.wait_for(lambda: self.serial > after or stop.is_set(), wait_s)
            return (self.serial, *self.newest) if self.serial > after else None

    def status(self):
        with self.frame_cond:
            h = self.newest[0] if self.newest else {}
            now = time.monotonic()
            recent = [t for t in self.frame_times if now - t <= FPS_WINDOW_S]
            fps = (len(recent) - 1) / (recent[-1] - recent[0]) if len(recent) > 1 and \
                recent[-1] > recent[0] else 0.0
            return {"endpoint": self.endpoint, "joined": self.welcomed,
                    "client": self.client_number, "may_steer": self.may_steer,
                    "steering": self.steering, "serial": self.serial,
                    "frame_id": h.get("frame_id"), "step": h.get("step"),
                    "time": h.get("time"), "view_seq": h.get("view_seq"),
                    "mode": h.get("mode"), "color_by": h.get("color_by"),
                    "width": h.get("width"), "height": h.get("height"),
                    "encoding": h.get("encoding"), "dropped": h.get("dropped"),
                    "fps": round(fps, 2), "latency_ms": self.latency_ms,
                    "silent_s": None if self.last_heard is None else
                    round(now - self.last_heard, 2)}

    # The session thread: the only one that touches the socket.

    def serve(self, stop):
        """Runs until `stop` is set; an unexpected error is kept in self.failure."""
        try:
            self.loop(stop)
        except Exception as e:  # noqa: BLE001 -- reported by main(), which then exits 1
            self.failure = f"session thread: {type(e).__name__}: {e}"
            stop.set()

    def loop(self, stop):
        poller = zmq.Poller()
        poller.register(self.socket, zmq.POLLIN)
        poller.register(self.wake_r, zmq.POLLIN)
        self.send_hello()
        self.hello_sent = time.monotonic()
        while not stop.is_set():
            now = time.monotonic()
            if now - self.last_sent > self.heartbeat:
                self.send({"type": "ping"})
            self.expire(now)
            events = dict(poller.poll(int(min(self.heartbeat, 0.25) * 1000) + 1))
            if self.wake_r in events:
                try:
                    os.read(self.wake_r, 4096)
                except BlockingIOError:
                    pass
            self.take_jobs()
            for _ in range(64):  # what has arrived, bounded so that jobs and pings keep up
                if not self.socket.poll(0):
                    break
                self.receive(self.socket.recv_multipart())

    def send(self, message):
        """False when the socket's queue is full (the server has been away a long time)."""
        try:
            super().send(message)
        except zmq.Again:
            self.kinds.pop(self.seq, None)
            self.last_sent = time.monotonic()
            return False
        if message["type"] == "ready":  # never answered: keep Session.kinds from growing
            del self.kinds[self.seq]
        return True

    def take_jobs(self):
        for _ in range(self.inbox.maxsize):
            try:
                job = self.inbox.get_nowait()
            except queue.Empty:
                return
            if job.request["type"] in STEERING and not self.steering:
                self.wait_for_lease(job)
            else:
                self.forward(job)

    def wait_for_lease(self, job):
        self.awaiting_lease.append(job)
        if self.acquire_seq is None:
            if self.send({"type": "acquire"}):
                self.acquire_seq, self.acquire_sent = self.seq, self.last_sent
            else:
                self.on_acquired({"request": "acquire", "error": -1, "code": "unsent",
                                  "message": f"{self.endpoint} has not taken messages "
                                             "for a while"})

    def forward(self, job):
        message = {k: v for k, v in job.request.items() if k != "seq"}
        if not self.send(message):
            job.finish({"request": message["type"], "error": -1, "code": "unsent",
                        "message": f"{self.endpoint} has not taken messages for a while"})
            return
        job.sent = self.last_sent
        self.pending[self.seq] = job

    def expire(self, now):
        """Jobs unanswered for `timeout` seconds are answered by the viewer, so none waits."""
        late = {"error": -1, "code": "timeout",
                "message": f"no reply from {self.endpoint} within {self.timeout:g} s"}
        for seq, job in list(self.pending.items()):
            if now - job.sent > self.timeout:
                del self.pending[seq]
                job.finish(dict(late, request=job.request["type"]))
        for seq, (job, r) in list(self.snapshot_jobs.items()):
            if now - job.sent > self.timeout:  # the reply came, the image did not
                del self.snapshot_jobs[seq]
                job.finish(dict(late, request="snapshot"))
        if self.acquire_seq is not None and now - self.acquire_sent > self.timeout:
            self.on_acquired(dict(late, request="acquire"))

    def receive(self, parts):
        try:
            header = json.loads(parts[0])
        except ValueError:
            return
        if not isinstance(header, dict):
            return
        self.last_heard = time.monotonic()
        kind = header.get("type")
        if kind == "reply":
            self.on_reply(header)
        elif kind == "frame" and len(parts) >= 2:
            self.on_frame(header, parts)
        elif kind == "snapshot" and len(parts) >= 2:
            self.on_snapshot(header, parts[1])

    def on_reply(self, r):
        seq = r.get("seq")
        kind = self.kinds.pop(seq, r.get("request", ""))
        error = r.get("error", -1)
        if error == HELLO_FIRST:  # forgotten (timeout or restart): join again, lease lost
            self.steering = False
            if self.welcomed or time.monotonic() - self.hello_sent > 1.0:
                self.send_hello()
                self.hello_sent = self.last_sent
        if kind == "hello":
            if error == 0:
                self.welcomed, self.steering = True, False
                self.heartbeat = max(0.05, float(r.get("heartbeat_s", 1.0)))
                self.client_number, self.may_steer = r.get("client"), r.get("may_steer")
            return
        if seq == self.acquire_seq:
            self.on_acquired(r)
            return
        job = self.pending.pop(seq, None)
        if job is None:
            return
        if error == NOT_STEERER and not job.retried:  # the lease timed out: take it again
            job.retried, self.steering = True, False
            self.wait_for_lease(job)
            return
        if error == 0:
            self.on_success(kind, r, job, seq)
            if kind == "snapshot":
                return
        job.finish(r)

    def on_acquired(self, r):
        self.acquire_seq = None
        jobs, self.awaiting_lease = self.awaiting_lease, []
        if r.get("error") == 0:
            self.steering = True
            for job in jobs:
                self.forward(job)
        else:  # lease taken, forbidden...: every waiting request gets that reason
            for job in jobs:
                job.finish(dict(r, request=job.request["type"]))

    def on_success(self, kind, r, job, seq):
        if kind == "acquire":
            self.steering = True
        elif kind == "release":
            self.steering = False
        elif kind == "set":
            self.watch.append((r.get("view_seq", 0), job.sent))
        elif kind == "snapshot":
            if seq in self.snapshot_parts:  # the image came before the reply
                self.finish_snapshot(job, r, seq, *self.snapshot_parts.pop(seq))
            else:
                self.snapshot_jobs[seq] = (job, r)

    def on_snapshot(self, header, png):
        seq = header.get("seq")
        if seq in self.snapshot_jobs:
            job, r = self.snapshot_jobs.pop(seq)
            self.finish_snapshot(job, r, seq, header, png)
        elif len(self.snapshot_parts) < SNAPSHOTS_KEPT:
            self.snapshot_parts[seq] = (header, png)

    def finish_snapshot(self, job, r, seq, header, png):
        with self.frame_cond:
            self.snapshots[seq] = (header, png)
            while len(self.snapshots) > SNAPSHOTS_KEPT:
                self.snapshots.popitem(last=False)
        job.finish(dict(r, snapshot=f"/snapshot/{seq}.png"))

    def on_frame(self, h, parts):
        self.send({"type": "ready"})
        now = time.monotonic()
        view_seq = h.get("view_seq", 0)
        seen = [(v, t) for v, t in self.watch if view_seq >= v]
        if seen:
            self.latency_ms = round((now - seen[-1][1]) * 1000.0, 1)
            self.watch = [(v, t) for v, t in self.watch if view_seq < v]
        with self.frame_cond:
            self.serial += 1
            self.newest = (h, parts[1])
            self.frame_times.append(now)
            self.frame_cond.notify_all()

    def close(self):
        super().close()
        os.close(self.wake_r)
        os.close(self.wake_w)


class Handler(BaseHTTPRequestHandler):
    """GET /, /viewer.js, /style.css, /status, /frame?after=N, /snapshot/SEQ.png;
    POST /request with a JSON request. Anything else is a 4xx and the viewer carries on."""
    protocol_version = "HTTP/1.1"
    default_request_version = "HTTP/1.0"  # so that even a garbled request gets a status line
    timeout = 10  # seconds a connection may take to send its request
    server_version = "fluidray-viewer"

    def log_message(self, format, *args):
        if self.server.verbose:
            super().log_message(format, *args)

    def reply(self, code, body, content_type="application/json", headers=()):
        if isinstance(body, (dict, list)):
            body = (json.dumps(body) + "\n").encode()
        self.send_response(code)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        for k, v in headers:
            self.send_header(k, v)
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def refuse(self, code, message):
        self.reply(code, {"error": -1, "code": "http_%d" % code, "message": message})

    def host_ok(self):
        """Bound to loopback, only loopback names may be in Host (no DNS rebinding)."""
        if not self.server.loopback:
            return True
        host = urllib.parse.urlsplit("//" + self.headers.get("Host", "")).hostname
        return host in LOOPBACK_NAMES

    def do_GET(self):
        if not self.host_ok():
            return self.refuse(403, "Host must name this machine (127.0.0.1 or localhost)")
        url = urllib.parse.urlsplit(self.path)
        viewer = self.server.viewer
        if url.path in STATIC:
            name, content_type = STATIC[url.path]
            return self.reply(200, self.server.static[name], content_type)
        if url.path == "/status":
            return self.reply(200, viewer.status())
        if url.path == "/frame":
            return self.get_frame(url.query)
        if url.path.startswith("/snapshot/") and url.path.endswith(".png"):
            return self.get_snapshot(url.path[len("/snapshot/"):-len(".png")])
        self.refuse(404, f"no such page: {url.path}")

    do_HEAD = do_GET

    def get_frame(self, query):
        try:
            q = urllib.parse.parse_qs(query, strict_parsing=bool(query))
            after = int(q.get("after", ["0"])[0])
            if after < 0:
                raise ValueError
        except ValueError:
            return self.refuse(400, "after must be an integer frame serial")
        got = self.server.viewer.wait_frame(after, self.server.stop)
        if got is None:
            return self.reply(204, b"", "text/plain")
        serial, header, image = got
        self.reply(200, image, IMAGE_TYPES.get(header.get("encoding"), "application/octet-stream"),
                   [("X-Fluidray-Serial", str(serial)), ("X-Fluidray-Frame", json.dumps(header)),
                    ("X-Fluidray-Status", json.dumps(self.server.viewer.status()))])

    def get_snapshot(self, seq):
        viewer = self.server.viewer
        with viewer.frame_cond:
            shot = viewer.snapshots.get(int(seq)) if seq.isdigit() else None
        if shot is None:
            return self.refuse(404, f"no snapshot {seq} (the viewer keeps the last "
                                    f"{SNAPSHOTS_KEPT})")
        h, png = shot
        name = "fluidray_step_%06d_frame_%06d.png" % (h.get("step", 0), h.get("frame_id", 0))
        self.reply(200, png, "image/png",
                   [("Content-Disposition", f'attachment; filename="{name}"')])

    def do_POST(self):
        if not self.host_ok():
            return self.refuse(403, "Host must name this machine (127.0.0.1 or localhost)")
        if urllib.parse.urlsplit(self.path).path != "/request":
            return self.refuse(404, f"no such endpoint: {self.path}")
        # application/json makes a cross-origin page ask first (CORS), which nothing answers.
        if self.headers.get_content_type() != "application/json":
            return self.refuse(415, "the body must be application/json")
        length = self.headers.get("Content-Length")
        if length is None:
            return self.refuse(411, "Content-Length required")
        if not length.isdigit():
            return self.refuse(400, "bad Content-Length")
        if int(length) > MAX_BODY:
            self.close_connection = True  # the body is not read
            return self.refuse(413, f"request larger than {MAX_BODY} bytes")
        try:
            request = json.loads(self.rfile.read(int(length)))
        except ValueError:
            return self.refuse(400, "the body is not JSON")
        if not isinstance(request, dict) or not isinstance(request.get("type"), str):
            return self.refuse(400, 'expected a JSON object with a string "type"')
        if request["type"] not in FORWARDED:
            return self.refuse(400, f"request type '{request['type']}' is not forwarded; "
                                    f"one of: {', '.join(FORWARDED)}")
        reply = self.server.viewer.submit(request, self.server.wait_s)
        if reply is None:
            return self.refuse(504, "the viewer got no reply in time")
        self.reply(200, reply)

    def send_error(self, code, message=None, explain=None):
        # http.server answers a method it has no do_X for with 501; to a client that is a 4xx.
        if code == 501:
            code, message = 405, f"method {self.command} not allowed"
        super().send_error(code, message, explain)

    def refuse_method(self):
        self.refuse(405, f"method {self.command} not allowed")

    do_PUT = do_DELETE = do_PATCH = do_OPTIONS = refuse_method


class ViewerHTTPServer(ThreadingHTTPServer):
    daemon_threads = True
    block_on_close = False

    def __init__(self, address, viewer, stop, wait_s, verbose=False):
        super().__init__(address, Handler)
        self.viewer, self.stop, self.wait_s, self.verbose = viewer, stop, wait_s, verbose
        self.loopback = address[0] in LOOPBACK_NAMES
        self.static = {}
        for name, _ in STATIC.values():
            self.static[name] = (WEB_DIR / name).read_bytes()


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        print(f"fluidray_client.viewer: {message}", file=sys.stderr)
        sys.exit(1)


def main(argv=None):
    p = _Parser(prog=prog_name("fluidray_client.viewer"),
                description="serve a live web view of a fluidray frame server")
    p.add_argument("endpoint", help="server endpoint, e.g. tcp://127.0.0.1:5560")
    p.add_argument("--port", type=int, default=8060, help="HTTP port (0: any free one)")
    p.add_argument("--host", default="127.0.0.1",
                   help="HTTP interface (default 127.0.0.1; anything else lets others steer)")
    p.add_argument("--timeout", type=float, default=5.0,
                   help="seconds to wait for the server's reply to a request")
    p.add_argument("--server-key", help="CURVE: the server's public key file")
    p.add_argument("--key", help="CURVE: this client's secret key file")
    p.add_argument("--verbose", action="store_true", help="log every HTTP request")
    a = p.parse_args(argv)
    if a.timeout <= 0 or not 0 <= a.port <= 65535:
        print("fluidray_client.viewer: --timeout must be > 0 and --port in [0, 65535]",
              file=sys.stderr)
        return 1
    stop = threading.Event()
    try:
        viewer = ViewerSession(a.endpoint, a.timeout, a.server_key, a.key)
    except Failure as e:
        print(f"fluidray_client.viewer: {e}", file=sys.stderr)
        return 1
    try:
        httpd = ViewerHTTPServer((a.host, a.port), viewer, stop, a.timeout + 1.0, a.verbose)
    except OSError as e:
        print(f"fluidray_client.viewer: cannot serve {a.host}:{a.port}: {e.strerror or e}",
              file=sys.stderr)
        viewer.close()
        return 1
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, lambda *_: stop.set())
    session = threading.Thread(target=viewer.serve, args=(stop,), name="session")
    web = threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.2},
                           name="http")
    session.start()
    web.start()
    host = f"[{a.host}]" if ":" in a.host else a.host
    print(f"fluidray viewer: http://{host}:{httpd.server_address[1]}/ "
          f"(frames from {a.endpoint})", flush=True)
    while not stop.wait(1.0):  # signals arrive on this thread; wake each second to see them
        if not session.is_alive():
            break
    stop.set()
    with viewer.frame_cond:
        viewer.frame_cond.notify_all()  # frees any GET /frame waiting for a frame
    httpd.shutdown()
    httpd.server_close()
    session.join(10)
    viewer.close()
    if viewer.failure:
        print(f"fluidray_client.viewer: {viewer.failure}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
