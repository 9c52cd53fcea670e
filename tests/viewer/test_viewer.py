"""The live web viewer (client/python/fluidray_client/viewer.py, client/web/) in front of the
fake server (label viewer): headless Chromium's screenshot shows the frame, a mode change shows
in the next frame's header and on the page, bad HTTP input gets 4xx, SIGTERM/SIGINT end it.
ctest sets FLUIDRAY_FAKE_SERVER, FLUIDRAY_CHROMIUM and FLUIDRAY_VIEWER_OUT and runs this with
.venv/bin/python, into which scripts/setup installs the Python client (client/python)."""
import http.client
import json
import os
import selectors
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time
import zlib

import numpy as np
import pytest
import zmq

from cdp import Browser

FAKE_SERVER = os.environ["FLUIDRAY_FAKE_SERVER"]
CHROMIUM = os.environ.get("FLUIDRAY_CHROMIUM", "")
OUT = os.environ.get("FLUIDRAY_VIEWER_OUT", tempfile.gettempdir())
MODES = ["opaque", "shadows", "ao", "transparent"]
COLORMAPS = ["viridis", "coolwarm", "greyscale"]


def first_line(p, timeout=30.0):
    """The first stdout line of a child, waiting at most `timeout` seconds."""
    with selectors.DefaultSelector() as sel:
        sel.register(p.stdout, selectors.EVENT_READ)
        assert sel.select(timeout), "no output from " + " ".join(p.args)
    return p.stdout.readline().strip()


def start_viewer(endpoint, *args):
    p = subprocess.Popen([sys.executable, "-m", "fluidray_client.viewer", endpoint,
                          "--port", "0", *args], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    line = first_line(p)
    assert line.startswith("fluidray viewer: http://127.0.0.1:"), line + p.stderr.read()
    port = int(line.split()[2].rsplit(":", 1)[1].rstrip("/"))
    return p, port


class Viewer:
    def __init__(self, port):
        self.port = port

    def call(self, method, path, body=None, headers=None, timeout=30):
        c = http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)
        try:
            c.request(method, path, body, headers or {})
            r = c.getresponse()
            return r.status, dict(r.getheaders()), r.read()
        finally:
            c.close()

    def post(self, request):
        status, _, body = self.call("POST", "/request", json.dumps(request),
                                    {"Content-Type": "application/json"})
        assert status == 200, body
        return json.loads(body)

    def status(self):
        return json.loads(self.call("GET", "/status")[2])

    def frame_after(self, view_seq, tries=100):
        """The header of the first frame with view_seq >= view_seq (each try waits <= 2 s)."""
        serial = 0
        for _ in range(tries):
            status, headers, _ = self.call("GET", f"/frame?after={serial}")
            if status == 200:
                header = json.loads(headers["X-Fluidray-Frame"])
                serial = int(headers["X-Fluidray-Serial"])
                if header["view_seq"] >= view_seq:
                    return header
        raise AssertionError(f"no frame with view_seq >= {view_seq}")


def start_server():
    p = subprocess.Popen([FAKE_SERVER, "--seconds", "240"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    endpoint = first_line(p)
    assert endpoint.startswith("tcp://127.0.0.1:"), p.stderr.read()
    return p, endpoint


@pytest.fixture(scope="module")
def server():
    p, endpoint = start_server()
    yield endpoint
    p.kill()
    p.wait(10)


@pytest.fixture(scope="module")
def viewer(server):
    p, port = start_viewer(server)
    v = Viewer(port)
    for _ in range(100):  # 10 s at most for the first frame
        if v.status()["serial"] > 0:
            break
        time.sleep(0.1)
    else:
        raise AssertionError("the viewer got no frame")
    yield v
    p.send_signal(signal.SIGTERM)
    assert p.wait(10) == 0, p.stderr.read()


def read_png(path):
    """An 8-bit RGB or RGBA, non-interlaced PNG (what Chromium writes) as an (h, w, 3) array."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat = 8, b""
    while pos < len(data):
        n, tag = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if tag == b"IHDR":
            w, h, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
            assert depth == 8 and colour in (2, 6) and interlace == 0, (depth, colour)
        elif tag == b"IDAT":
            idat += body
        pos += 12 + n
    bpp = 3 if colour == 2 else 4
    stride = w * bpp
    raw = zlib.decompress(idat)
    out = np.zeros((h, stride), np.uint8)
    prev = np.zeros(stride, np.int32)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = np.frombuffer(raw, np.uint8, stride, y * (stride + 1) + 1).astype(np.int32)
        if f == 0:
            cur = line
        elif f == 2:
            cur = (line + prev) & 255
        elif f == 1:  # Sub: a running sum per channel
            cur = np.cumsum(line.reshape(w, bpp), axis=0).reshape(stride) & 255
        else:  # Average, Paeth: sequential
            cur, up = list(line), prev.tolist()
            for x in range(stride):
                a = cur[x - bpp] if x >= bpp else 0
                c = up[x - bpp] if x >= bpp else 0
                if f == 3:
                    cur[x] = (cur[x] + ((a + up[x]) >> 1)) & 255
                else:
                    p = a + up[x] - c
                    pa, pb, pc = abs(p - a), abs(p - up[x]), abs(p - c)
                    pred = a if pa <= pb and pa <= pc else (up[x] if pb <= pc else c)
                    cur[x] = (cur[x] + pred) & 255
            cur = np.array(cur, np.int32)
        out[y] = cur
        prev = cur
    return out.reshape(h, w, bpp)[:, :, :3]


def screenshot(port, name):
    assert CHROMIUM, "chromium not found when configuring (scripts/setup installs it)"
    os.makedirs(OUT, exist_ok=True)
    path = os.path.join(OUT, name)
    if os.path.exists(path):
        os.remove(path)
    with tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as profile:
        p = subprocess.Popen([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
                              "--disable-quic", "--no-first-run",
                              "--disable-background-networking", "--disable-component-update",
                              "--disable-sync", "--user-data-dir=" + profile,
                              "--window-size=1024,768", "--virtual-time-budget=3000",
                              "--screenshot=" + path, f"http://127.0.0.1:{port}/"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             start_new_session=True)
        try:
            _, stderr = p.communicate(timeout=120)
        finally:
            try:  # its helper processes too, which may outlive it briefly
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait(30)
    assert p.returncode == 0 and os.path.exists(path), stderr[-2000:]
    return read_png(path)


def fake_colour(header):
    """The fake renderer's pixel colour for a frame (tests/server/fake_target.hpp)."""
    return np.array([40 + 60 * MODES.index(header["mode"]),
                     40 + 80 * COLORMAPS.index(header["colormap"]),
                     min(255.0, header["camera"]["fov"] * 2.0)])


def frame_region(image, header):
    """Bounding box and count of the pixels with the fake renderer's colour."""
    # The green channel carries a gradient of 16 levels across the image; JPEG adds a few.
    c = fake_colour(header)
    d = np.abs(image.astype(int) - c)
    match = (d[:, :, 0] <= 12) & (d[:, :, 1] <= 28) & (d[:, :, 2] <= 12)
    ys, xs = np.nonzero(match)
    if len(xs) == 0:
        return 0, None
    return len(xs), (xs.min(), ys.min(), xs.max() + 1, ys.max() + 1)


def assert_page_shows(image, header):
    count, box = frame_region(image, header)
    assert box is not None, "the frame's colour is not on the page"
    x0, y0, x1, y1 = box
    # Measured: a 793x446 region (16:9 of the 160x90 frame), every pixel matching.
    assert x1 - x0 > 500 and y1 - y0 > 280, box
    assert abs((x1 - x0) / (y1 - y0) - header["width"] / header["height"]) < 0.05, box
    assert count > 0.95 * (x1 - x0) * (y1 - y0), (count, box)


def test_page_shows_the_frame_and_a_mode_change(viewer):
    reply = viewer.post({"type": "set", "params": {"mode": "opaque"}})
    assert reply["error"] == 0, reply
    header = viewer.frame_after(reply["view_seq"])
    assert header["mode"] == "opaque"
    assert_page_shows(screenshot(viewer.port, "viewer_opaque.png"), header)

    reply = viewer.post({"type": "set", "params": {"mode": "ao"}})
    assert reply["error"] == 0 and reply["changed"] == ["mode"], reply
    header = viewer.frame_after(reply["view_seq"])
    assert header["mode"] == "ao"
    image = screenshot(viewer.port, "viewer_ao.png")
    assert_page_shows(image, header)
    assert frame_region(image, dict(header, mode="opaque"))[0] == 0  # the old colour is gone
    s = viewer.status()
    assert s["steering"] and s["mode"] == "ao"
    # The latency is reported (measured ~25 ms), not bounded: no wall-clock assertions in tests.
    assert s["latency_ms"] is not None and s["latency_ms"] > 0
    assert s["fps"] > 0


def test_orbit_zoom_and_colour_by(viewer):
    listed = viewer.post({"type": "list"})
    assert listed["error"] == 0 and listed["attributes"] == ["speed", "kind"]
    before = viewer.frame_after(0)["camera"]
    reply = viewer.post({"type": "set", "params": {"orbit": [30, 0], "zoom": 2,
                                                   "color_by": "speed"}})
    assert reply["error"] == 0, reply
    header = viewer.frame_after(reply["view_seq"])
    assert header["color_by"] == "speed" and not header["camera_auto"]
    dist = lambda cam: np.linalg.norm(np.subtract(cam["eye"], cam["target"]))
    assert dist(header["camera"]) == pytest.approx(dist(before) / 2, rel=1e-6)
    bad = viewer.post({"type": "set", "params": {"mode": "wireframe"}})
    assert bad["error"] == 3 and bad["code"] == "invalid_value" and "mode" in bad["message"]
    reply = viewer.post({"type": "set", "params": {"camera": "auto", "color_by": "none"}})
    assert reply["error"] == 0, reply


def azimuth_and_height(camera):
    """Azimuth about +y (the fake camera's up) in degrees, and the eye's height over the target."""
    d = np.subtract(camera["eye"], camera["target"])
    return np.degrees(np.arctan2(d[0], d[2])), d[1], np.linalg.norm(d)


def wait_for_camera(viewer, check, tries=200):
    """The first frame header whose camera passes `check` (frames come every 20 ms)."""
    header = None
    for _ in range(tries):
        header = viewer.frame_after(0)
        if check(azimuth_and_height(header["camera"])):
            return header
    raise AssertionError(f"the camera never got there: {header and header['camera']}")


def test_mouse_drag_orbits_wheel_zooms_selectors_steer(viewer):
    assert CHROMIUM, "chromium not found when configuring (scripts/setup installs it)"
    reply = viewer.post({"type": "set", "params": {"camera": "auto", "mode": "opaque"}})
    assert reply["error"] == 0, reply
    az0, y0, dist0 = azimuth_and_height(viewer.frame_after(reply["view_seq"])["camera"])
    with tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as profile:
        b = Browser(CHROMIUM, f"http://127.0.0.1:{viewer.port}/", profile)
        try:
            for _ in range(300):  # 30 s at most for the page's first frame
                if b.evaluate("typeof serial !== 'undefined' && serial > 0"):
                    break
                time.sleep(0.1)
            else:
                raise AssertionError("the page drew no frame")
            box = b.evaluate("JSON.stringify(document.getElementById('frame')"
                             ".getBoundingClientRect())")
            box = json.loads(box)
            x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
            # Drag 100 px right: 0.4 degrees per pixel of azimuth, in whatever pieces it goes.
            b.mouse("mousePressed", x, y, button="left", buttons=1, clickCount=1)
            for step in range(1, 11):
                b.mouse("mouseMoved", x + 10 * step, y, button="left", buttons=1)
            b.mouse("mouseReleased", x + 100, y, button="left", buttons=0, clickCount=1)
            turned = lambda c: abs(abs((c[0] - az0 + 180) % 360 - 180) - 40) < 0.01
            h = wait_for_camera(viewer, turned)
            assert not h["camera_auto"]
            _, y1, dist1 = azimuth_and_height(h["camera"])
            assert y1 == pytest.approx(y0, abs=1e-6) and dist1 == pytest.approx(dist0, rel=1e-6)
            # One wheel notch towards the screen: the distance is divided by exp(0.15).
            b.mouse("mouseWheel", x, y, deltaX=0, deltaY=-100)
            wait_for_camera(viewer, lambda c: abs(c[2] - dist0 / np.exp(0.15)) < 1e-4 * dist0)
            # The selectors: colour-by holds the server's attributes; a change steers.
            options = b.evaluate("[...document.getElementById('color_by').options]"
                                 ".map(o => o.value)")
            assert options == ["none", "speed", "kind"]
            b.evaluate("(() => { const s = document.getElementById('mode'); s.value = 'shadows';"
                       " s.dispatchEvent(new Event('change')); })()")
            for _ in range(200):
                if viewer.frame_after(0)["mode"] == "shadows":
                    break
            else:
                raise AssertionError("the mode selector did not steer")
            for _ in range(100):  # the reply is shown once the POST returns
                text = b.evaluate("document.getElementById('message').textContent")
                if text == "set mode: ok":
                    break
                time.sleep(0.1)
            else:
                raise AssertionError(f"the page shows '{text}', not the mode's reply")
        finally:
            b.close()
    assert viewer.post({"type": "set", "params": {"camera": "auto", "mode": "opaque"}})[
        "error"] == 0


def test_snapshot_is_served_as_png(viewer):
    reply = viewer.post({"type": "snapshot"})
    assert reply["error"] == 0, reply
    status, headers, body = viewer.call("GET", reply["snapshot"])
    assert status == 200 and headers["Content-Type"] == "image/png"
    assert body[:8] == b"\x89PNG\r\n\x1a\n"
    assert viewer.call("GET", "/snapshot/999999.png")[0] == 404


def test_raw_and_png_frames_are_drawn(viewer):
    for encoding in ("raw", "png"):
        reply = viewer.post({"type": "set", "params": {"encoding": encoding}})
        assert reply["error"] == 0, reply
        header = viewer.frame_after(reply["view_seq"])
        assert header["encoding"] == encoding
        assert_page_shows(screenshot(viewer.port, f"viewer_{encoding}.png"), header)
    assert viewer.post({"type": "set", "params": {"encoding": "jpeg"}})["error"] == 0


def test_bad_http_input_gets_4xx(viewer):
    json_type = {"Content-Type": "application/json"}
    cases = [
        ("GET", "/nothing", None, {}, 404),
        ("GET", "/frame?after=abc", None, {}, 400),
        ("GET", "/frame?after=-1", None, {}, 400),
        ("GET", "/snapshot/../../etc/passwd.png", None, {}, 404),
        ("PUT", "/request", "{}", json_type, 405),
        ("OPTIONS", "/request", None, {}, 405),
        ("POST", "/elsewhere", "{}", json_type, 404),
        ("POST", "/request", '{"type": "list"}', {"Content-Type": "text/plain"}, 415),
        ("POST", "/request", "not json", json_type, 400),
        ("POST", "/request", "[1, 2]", json_type, 400),
        ("POST", "/request", '{"type": 7}', json_type, 400),
        ("POST", "/request", '{"type": "bye"}', json_type, 400),
        ("POST", "/request", '{"type": "hello", "protocol": 1}', json_type, 400),
        ("POST", "/request", "x" * 70000, json_type, 413),
        ("GET", "/status", None, {"Host": "attacker.example:80"}, 403),
    ]
    for method, path, body, headers, expected in cases:
        status, _, reply = viewer.call(method, path, body, headers)
        assert status == expected, (method, path, status, reply)
        if status != 404 or path.startswith("/nothing"):
            assert json.loads(reply)["message"], (method, path)
    for raw, expected in ((b"GARBAGE / HTTP/1.1\r\n\r\n", b" 405 "),
                          (b"\x00\xff junk HTTP/9\r\n\r\n", b" 400 "),
                          (b"GET /" + b"a" * 70000 + b" HTTP/1.1\r\n\r\n", b" 414 ")):
        with socket.create_connection(("127.0.0.1", viewer.port), timeout=10) as s:
            s.sendall(raw)
            line = s.recv(100).split(b"\r\n")[0]
            assert line.startswith(b"HTTP/1.") and expected in line, (raw[:20], line)
    status, _, body = viewer.call("GET", "/status")
    assert status == 200 and json.loads(body)["joined"]  # the viewer lives


def test_lease_taken_is_shown_with_the_reason():
    server_process, server = start_server()  # its own: the module's viewer holds a lease
    ctx = zmq.Context()
    holder = ctx.socket(zmq.DEALER)
    holder.linger = 0
    holder.connect(server)
    p, port = start_viewer(server)
    try:
        holder.send_json({"type": "hello", "protocol": 1, "seq": 1})
        holder.send_json({"type": "acquire", "seq": 2})
        for _ in range(50):
            assert holder.poll(5000), "no reply to acquire"
            m = json.loads(holder.recv_multipart()[0])
            if m.get("type") == "reply" and m.get("seq") == 2:
                assert m["error"] == 0
                break
        reply = Viewer(port).post({"type": "set", "params": {"mode": "shadows"}})
        assert reply["error"] == 5 and reply["code"] == "lease_taken", reply
        assert reply["request"] == "set" and reply["message"]
    finally:
        holder.close()
        ctx.term()
        p.send_signal(signal.SIGINT)
        assert p.wait(10) == 0, p.stderr.read()
        server_process.kill()
        server_process.wait(10)


def test_viewer_without_a_server_says_so_and_exits_on_sigterm():
    with socket.socket() as s:  # a free port nobody listens on
        s.bind(("127.0.0.1", 0))
        endpoint = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    p, port = start_viewer(endpoint, "--timeout", "0.5")
    try:
        v = Viewer(port)
        assert not v.status()["joined"]
        reply = v.post({"type": "list"})
        assert reply["error"] == -1 and reply["code"] == "timeout", reply
        assert v.call("GET", "/frame?after=0")[0] == 204  # no frame within 2 s
    finally:
        p.send_signal(signal.SIGTERM)
        assert p.wait(10) == 0, p.stderr.read()


def test_bad_command_lines_exit_1():
    for args in (["tcp://127.0.0.1:1", "--port", "70000"], ["tcp://127.0.0.1:1", "--timeout", "0"],
                 ["not-an-endpoint"]):
        r = subprocess.run([sys.executable, "-m", "fluidray_client.viewer", *args],
                           capture_output=True, text=True, timeout=30)
        assert r.returncode == 1, args
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("fluidray_client.viewer: "), r.stderr


def test_viewer_survives_a_server_restart():
    with socket.socket() as s:  # a free port for both server runs
        s.bind(("127.0.0.1", 0))
        endpoint = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    first = subprocess.Popen([FAKE_SERVER, "--endpoint", endpoint, "--seconds", "1.5"],
                             stdout=subprocess.PIPE, text=True)
    assert first_line(first) == endpoint
    p, port = start_viewer(endpoint, "--timeout", "1")
    second = None
    try:
        v = Viewer(port)
        v.frame_after(0)
        assert v.post({"type": "set", "params": {"mode": "ao"}})["error"] == 0
        first.wait(30)
        serial = v.status()["serial"]
        second = subprocess.Popen([FAKE_SERVER, "--endpoint", endpoint, "--seconds", "60"],
                                  stdout=subprocess.PIPE, text=True)
        assert first_line(second) == endpoint
        for _ in range(100):  # joins again within a few heartbeats; 20 s at most
            s = v.status()
            if s["joined"] and s["serial"] > serial:
                break
            time.sleep(0.2)
        else:
            raise AssertionError(f"no frame from the restarted server: {s}")
        assert not s["steering"]  # the new server knows no lease; the next set takes it
        reply = v.post({"type": "set", "params": {"mode": "shadows"}})
        assert reply["error"] == 0, reply
        assert v.frame_after(reply["view_seq"])["mode"] == "shadows"
    finally:
        p.send_signal(signal.SIGTERM)
        assert p.wait(10) == 0, p.stderr.read()
        first.kill()
        if second:
            second.kill()
            second.wait(10)
