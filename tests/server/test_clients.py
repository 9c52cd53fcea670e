"""The C++ and the Python client against a fake server process (label server): frames and
files, stats fields, steering latency, refusal, bad --set values, timeouts and CURVE.
ctest sets FLUIDRAY_FAKE_SERVER and FLUIDRAY_CLIENT and runs this with .venv/bin/python, into which
scripts/setup installs the Python client (client/python); every wait is bounded."""
import json
import os
import re
import socket
import subprocess
import struct
import sys
import zlib

import pytest
import zmq

FAKE_SERVER = os.environ["FLUIDRAY_FAKE_SERVER"]
CLIENTS = {"cpp": [os.environ["FLUIDRAY_CLIENT"]],
           "python": [sys.executable, "-m", "fluidray_client"]}


def start_server(*args):
    p = subprocess.Popen([FAKE_SERVER, "--seconds", "60", *args], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    endpoint = p.stdout.readline().strip()
    assert endpoint.startswith("tcp://127.0.0.1:"), p.stderr.read()
    return p, endpoint


@pytest.fixture
def server():
    p, endpoint = start_server()
    yield endpoint
    p.kill()
    p.wait(10)


def run(client, *args, timeout=60):
    return subprocess.run(CLIENTS[client] + list(args), capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("client", CLIENTS)
def test_frames_files_and_stats(client, server, tmp_path):
    out, stats = tmp_path / "frames", tmp_path / "stats.json"
    r = run(client, server, "--frames", "4", "--out", str(out), "--set", "mode=ao",
            "--set", "width=200", "--set", "camera.eye=1,2,3", "--stats", str(stats), "--quiet")
    assert r.returncode == 0, r.stderr
    assert r.stdout == ""  # --quiet
    files = sorted(os.listdir(out))
    assert len(files) == 4
    assert all(re.fullmatch(r"step_\d{6}_frame_\d{6}\.jpg", f) for f in files)
    assert all((out / f).read_bytes()[:2] == b"\xff\xd8" for f in files)
    s = json.loads(stats.read_text())
    assert s["frames"] == 4
    assert s["fps"] > 0
    assert len(s["latencies_ms"]) == 3
    # Timings are reported, not bounded (no wall-clock assertions; bench_server_latency
    # measures them): the median is one of the measured latencies, and everything is positive.
    assert s["latency_ms_median"] > 0
    assert min(s["latencies_ms"]) <= s["latency_ms_median"] <= max(s["latencies_ms"])
    assert s["bytes_mean"] > 0
    assert s["first_frame_s"] > 0


def png_size_and_first_pixel(data):
    """(width, height) from the IHDR and the RGBA of pixel (0, 0) of an 8-bit RGBA PNG: row 0's
    first pixel is stored as it is under every PNG filter (its left and upper neighbours are 0)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height, depth, colour = struct.unpack(">IIBB", data[16:26])
    assert (depth, colour) == (8, 6), "not RGBA8"
    i, idat = 8, b""
    while i < len(data):
        length, kind = struct.unpack(">I4s", data[i:i + 8])
        if kind == b"IDAT":
            idat += data[i + 8:i + 8 + length]
        i += 12 + length
    rows = zlib.decompress(idat)
    return (width, height), tuple(rows[1:5])


def jpeg_size(data):
    """(width, height) from a JPEG's start-of-frame segment."""
    assert data[:2] == b"\xff\xd8"
    i = 2
    while i + 9 <= len(data):
        marker, length = data[i + 1], struct.unpack(">H", data[i + 2:i + 4])[0]
        if 0xC0 <= marker <= 0xC3:
            h, w = struct.unpack(">HH", data[i + 5:i + 9])
            return w, h
        i += 2 + length
    raise AssertionError("no JPEG start-of-frame segment")


@pytest.mark.parametrize("client", CLIENTS)
def test_frames_reflect_the_sets(client, server, tmp_path):
    """Every frame counted shows every --set: its size, encoding and mode, in the header
    (the client's frame lines) and in the image (the fake renderer paints the mode into red,
    the colormap into green and the field of view into blue: fake_target.hpp)."""
    out = tmp_path / "raw"
    r = run(client, server, "--frames", "3", "--out", str(out), "--set", "mode=ao",
            "--set", "width=200", "--set", "height=100", "--set", "colormap=coolwarm",
            "--set", "camera.fov=60", "--set", "encoding=raw")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 3 and all(re.fullmatch(r"frame \d+ step \d+ 200x100 raw 80000 bytes", l)
                                   for l in lines), r.stdout
    files = sorted(os.listdir(out))
    assert len(files) == 3
    for f in files:
        size, pixel = png_size_and_first_pixel((out / f).read_bytes())
        # ao = 2: 40 + 60 * 2; coolwarm = 1: 40 + 80 * 1 (+ 0 at x = 0); fov 60: 2 * 60.
        assert size == (200, 100) and pixel == (160, 120, 120, 255), (f, size, pixel)
    out = tmp_path / "jpeg"
    r = run(client, server, "--frames", "2", "--out", str(out), "--set", "width=120",
            "--set", "encoding=jpeg", "--set", "quality=50", "--quiet")
    assert r.returncode == 0, r.stderr
    files = sorted(os.listdir(out))
    assert len(files) == 2
    # The view is the server's: the first client's height stays.
    assert all(jpeg_size((out / f).read_bytes()) == (120, 100) for f in files)


@pytest.mark.parametrize("client", CLIENTS)
def test_reduced_frames_are_not_counted_or_written(client, tmp_path):
    p, endpoint = start_server("--reduced", "1", "--fps", "20")
    try:
        out, stats = tmp_path / "frames", tmp_path / "stats.json"
        r = run(client, endpoint, "--frames", "3", "--out", str(out), "--set", "width=64",
                "--set", "encoding=raw", "--stats", str(stats), "--quiet")
        assert r.returncode == 0, r.stderr
        files = sorted(os.listdir(out))
        assert len(files) == 3
        for f in files:  # PNG width: bytes 16..19 of the IHDR
            assert int.from_bytes((out / f).read_bytes()[16:20], "big") == 64
        s = json.loads(stats.read_text())
        assert s["frames"] == 3
        assert s["reduced_frames"] >= 1
        assert s["full_latency_ms_median"] >= s["latency_ms_median"] > 0
    finally:
        p.kill()
        p.wait(10)


@pytest.mark.parametrize("client", CLIENTS)
def test_png_and_raw_are_written_as_png(client, server, tmp_path):
    for encoding in ("png", "raw"):
        out = tmp_path / encoding
        r = run(client, server, "--out", str(out), "--set", "encoding=" + encoding, "--quiet")
        assert r.returncode == 0, r.stderr
        (f,) = os.listdir(out)
        assert f.endswith(".png")
        assert (out / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("client", CLIENTS)
def test_watching_without_steering(client, server, tmp_path):
    stats = tmp_path / "stats.json"
    r = run(client, server, "--frames", "2", "--stats", str(stats))
    assert r.returncode == 0, r.stderr
    assert len(r.stdout.splitlines()) == 2  # one line per frame
    s = json.loads(stats.read_text())
    assert s["frames"] == 2
    assert s["latency_ms_median"] is None  # nothing was steered


@pytest.mark.parametrize("client", CLIENTS)
def test_refused_when_another_client_steers(client, server):
    ctx = zmq.Context()
    holder = ctx.socket(zmq.DEALER)
    holder.linger = 0
    holder.connect(server)
    try:
        holder.send_json({"type": "hello", "protocol": 1, "seq": 1})
        holder.send_json({"type": "acquire", "seq": 2})
        for _ in range(50):
            assert holder.poll(5000), "no reply to acquire"
            m = json.loads(holder.recv_multipart()[0])
            if m.get("type") == "reply" and m.get("seq") == 2:
                assert m["error"] == 0
                break
        r = run(client, server, "--set", "mode=ao", "--timeout", "5")
        assert r.returncode == 1
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "lease" in lines[0] and "refused" in lines[0], r.stderr
        # Watching is still fine.
        assert run(client, server, "--quiet", "--timeout", "5").returncode == 0
    finally:
        holder.close()
        ctx.term()


@pytest.mark.parametrize("client", CLIENTS)
def test_bad_set_is_refused_with_the_reason(client, server):
    for bad, says in (("width=abc", "width"), ("mode=wireframe", "mode"),
                      ("colour=red", "no such parameter"), ("noequals", "KEY=VALUE")):
        r = run(client, server, "--set", bad, "--timeout", "5")
        assert r.returncode == 1, bad
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and says in lines[0], r.stderr


@pytest.mark.parametrize("client", CLIENTS)
def test_timeout_without_a_server(client):
    with socket.socket() as s:  # a free port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    r = run(client, f"tcp://127.0.0.1:{port}", "--timeout", "0.5")
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "no answer" in lines[0] and "0.5 s" in lines[0], r.stderr


def test_curve_keys_and_allow_list(tmp_path):
    keygen = CLIENTS["cpp"] + ["--keygen"]
    for name in ("server", "alice", "mallory"):
        subprocess.run(keygen + [str(tmp_path / name)], check=True, timeout=30)
    alice_pub = (tmp_path / "alice.pub").read_text().strip()
    (tmp_path / "allow.txt").write_text(f"{alice_pub} steer\n")
    p, endpoint = start_server("--curve-key", str(tmp_path / "server"),
                               "--allow-list", str(tmp_path / "allow.txt"))
    try:
        for client in CLIENTS:
            ok = run(client, endpoint, "--server-key", str(tmp_path / "server.pub"),
                     "--key", str(tmp_path / "alice"), "--set", "mode=ao", "--quiet")
            assert ok.returncode == 0, ok.stderr
            for key in ("mallory", None):  # a key not in the list; no CURVE at all
                args = ["--server-key", str(tmp_path / "server.pub"),
                        "--key", str(tmp_path / key)] if key else []
                bad = run(client, endpoint, *args, "--timeout", "0.5", "--quiet")
                assert bad.returncode == 1
                assert "no answer" in bad.stderr
    finally:
        p.kill()
        p.wait(10)


@pytest.mark.parametrize("client", CLIENTS)
def test_client_survives_a_server_restart(client, tmp_path):
    with socket.socket() as s:  # a free port for both server runs
        s.bind(("127.0.0.1", 0))
        endpoint = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    first = subprocess.Popen([FAKE_SERVER, "--endpoint", endpoint, "--seconds", "1.5",
                              "--fps", "20"], stdout=subprocess.PIPE, text=True)
    assert first.stdout.readline().strip() == endpoint
    # 20 fps for 1.5 s is at most 30 frames: the other 20 must come from the second server.
    c = subprocess.Popen(CLIENTS[client] + [endpoint, "--frames", "50", "--timeout", "20",
                                            "--quiet", "--stats", str(tmp_path / "s.json")],
                         stderr=subprocess.PIPE, text=True)
    first.wait(30)
    second = subprocess.Popen([FAKE_SERVER, "--endpoint", endpoint, "--seconds", "30",
                               "--fps", "20"], stdout=subprocess.PIPE, text=True)
    try:
        assert second.stdout.readline().strip() == endpoint
        assert c.wait(60) == 0, c.stderr.read()
        assert json.loads((tmp_path / "s.json").read_text())["frames"] == 50
    finally:
        c.kill()
        second.kill()
        second.wait(10)
