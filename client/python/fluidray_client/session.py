"""One client session over a DEALER socket, as fluidray-client runs it: hello, the steering
lease and each --set in order, then frames with one credit at a time (a "ready" after each),
pings while idle and a fresh hello when the server has forgotten us."""
import argparse
import json
import os
import struct
import sys
import time
import zlib

import numpy as np
import zmq

PROTOCOL_VERSION = 1
HELLO_FIRST = 6  # error code: the server does not know this client


class Failure(Exception):
    """Ends the session with one line on stderr and exit code 1."""


def write_png(path, rgba):
    """Writes an (h, w, 4) uint8 array as an RGBA8 PNG (zlib only, no imaging library)."""
    h, w, _ = rgba.shape
    rows = np.concatenate([np.zeros((h, 1), np.uint8), rgba.reshape(h, w * 4)], axis=1)

    def chunk(tag, data):
        body = tag + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(rows.tobytes(), 1)) + chunk(b"IEND", b""))
    with open(path, "wb") as f:
        f.write(png)


class Session:
    """A connection to one server; run() receives `frames` frames reflecting every set."""

    def __init__(self, endpoint, frames=1, timeout=10.0, out=None, sets=(), quiet=False,
                 server_key=None, key=None):
        self.endpoint, self.frames, self.timeout = endpoint, frames, timeout
        self.out, self.quiet = out, quiet
        self.sets = []
        for s in sets:
            k, eq, v = s.partition("=")
            if not eq or not k:
                raise Failure(f"--set '{s}': expected KEY=VALUE")
            self.sets.append({"key": k, "value": v, "sent": None, "view_seq": None,
                              "latency": None, "full_latency": None})
        self.context = zmq.Context()
        self.socket = self.context.socket(zmq.DEALER)
        self.socket.linger = 200
        if server_key or key:
            if not (server_key and key):
                raise Failure("CURVE needs both --server-key and --key")
            secret = _read_key(key)
            self.socket.curve_serverkey = _read_key(server_key).encode()
            self.socket.curve_secretkey = secret.encode()
            self.socket.curve_publickey = zmq.curve_public(secret.encode())
        try:
            self.socket.connect(endpoint)
        except zmq.ZMQError as e:
            raise Failure(f"cannot connect to '{endpoint}': {e}") from None
        self.seq, self.kinds, self.set_of_seq = 0, {}, {}
        self.welcomed, self.heartbeat = False, 1.0
        self.counted, self.bytes, self.dropped, self.reduced = 0, 0, 0, 0
        self.start = self.first_frame = self.last_frame = self.last_sent = None

    def close(self):
        """Says bye (also after a failure, so that a lease is freed at once) and closes."""
        if self.welcomed:
            try:
                self.send({"type": "bye"})
            except zmq.ZMQError:
                pass
        self.socket.close()
        self.context.term()

    def send(self, message):
        self.seq += 1
        message["seq"] = self.seq
        self.kinds[self.seq] = message["type"]
        self.socket.send(json.dumps(message).encode(), zmq.DONTWAIT)
        self.last_sent = time.monotonic()

    def send_hello(self):
        self.welcomed = False
        self.send({"type": "hello", "protocol": PROTOCOL_VERSION, "client": "fluidray_client"})

    def run(self):
        self.start = time.monotonic()
        self.send_hello()
        progress = time.monotonic()
        while self.counted < self.frames:
            now = time.monotonic()
            if now - progress > self.timeout:
                raise Failure(self.timeout_message())
            if now - self.last_sent > self.heartbeat:
                self.send({"type": "ping"})
            wait = min(self.heartbeat, self.timeout)
            if not self.socket.poll(int(wait * 1000) + 1):
                continue
            parts = self.socket.recv_multipart()
            try:
                header = json.loads(parts[0])
            except ValueError:
                continue
            if not isinstance(header, dict):
                continue
            if header.get("type") == "reply":
                if self.on_reply(header):
                    progress = time.monotonic()
            elif header.get("type") == "frame":
                progress = time.monotonic()
                self.on_frame(header, parts)

    def on_reply(self, r):
        seq = r.get("seq")
        kind = self.kinds.get(seq, r.get("request", ""))
        error = r.get("error", -1)
        if error == HELLO_FIRST:
            if self.welcomed:  # the server forgot us (timeout or restart): join again
                self.send_hello()
            return False
        if error != 0:
            if kind in ("hello", "acquire", "set"):
                raise Failure(f"refused by {self.endpoint} ({kind}): "
                              f"{r.get('message') or 'error %s' % error}")
            return False
        if kind == "hello":
            self.welcomed = True
            self.heartbeat = max(0.05, float(r.get("heartbeat_s", 1.0)))
            if self.sets:
                self.send({"type": "acquire"})
        elif kind == "acquire":
            for i, s in enumerate(self.sets):
                if s["view_seq"] is None:
                    self.send({"type": "set", "params": {s["key"]: s["value"]}})
                    s["sent"] = self.last_sent
                    self.set_of_seq[self.seq] = i
        elif kind == "set" and seq in self.set_of_seq:
            self.sets[self.set_of_seq[seq]]["view_seq"] = r.get("view_seq", 0)
        return True

    def on_frame(self, h, parts):
        """Frames count once every set is acknowledged and reflected in them. A reduced frame
        (the fast preview after a change) gives the latency but is neither counted nor
        written: the full-size frame of the same view follows."""
        self.send({"type": "ready"})
        now = time.monotonic()
        view_seq = h.get("view_seq", 0)
        reduced = h.get("reduced", False) is True
        reflected = True
        for s in self.sets:
            if s["view_seq"] is None or view_seq < s["view_seq"]:
                reflected = False
                continue
            if s["latency"] is None:
                s["latency"] = now - s["sent"]
            if not reduced and s["full_latency"] is None:
                s["full_latency"] = now - s["sent"]
        if not reflected or len(parts) < 2:
            return
        if reduced:
            self.reduced += 1
            return
        if self.counted == 0:
            self.first_frame = now
        self.last_frame = now
        self.counted += 1
        self.bytes += len(parts[1])
        self.dropped = h.get("dropped", 0)
        if self.out:
            self.write_frame(h, parts[1])
        if not self.quiet:
            print(f"frame {h.get('frame_id')} step {h.get('step')} {h.get('width')}x"
                  f"{h.get('height')} {h.get('encoding')} {len(parts[1])} bytes", flush=True)

    def write_frame(self, h, image):
        os.makedirs(self.out, exist_ok=True)
        encoding = h.get("encoding")
        name = "step_%06d_frame_%06d.%s" % (h.get("step", 0), h.get("frame_id", 0),
                                            "jpg" if encoding == "jpeg" else "png")
        path = os.path.join(self.out, name)
        if encoding == "raw":  # written as PNG so that every file is an image
            w, hh = h["width"], h["height"]
            if len(image) != 4 * w * hh:
                raise Failure("raw frame of the wrong size")
            write_png(path, np.frombuffer(image, np.uint8).reshape(hh, w, 4))
        else:
            with open(path, "wb") as f:
                f.write(image)

    def timeout_message(self):
        if not self.welcomed:
            return f"no answer from {self.endpoint} within {self.timeout:g} s"
        return (f"received {self.counted} of {self.frames} frames from {self.endpoint} "
                f"(none within {self.timeout:g} s)")

    def latencies_ms(self, which):
        """The sorted latencies in ms of `which` ("latency", "full_latency") and their median."""
        lat = sorted(s[which] * 1000.0 for s in self.sets if s[which] is not None)
        if not lat:
            return lat, None
        n = len(lat)
        return lat, (lat[n // 2] if n % 2 else 0.5 * (lat[n // 2 - 1] + lat[n // 2]))

    def stats(self):
        lat, median = self.latencies_ms("latency")
        span = (self.last_frame - self.first_frame) if self.counted else 0.0
        return {"endpoint": self.endpoint, "frames": self.counted,
                "fps": (self.counted - 1) / span if self.counted > 1 and span > 0 else 0.0,
                "latency_ms_median": median, "latencies_ms": lat,
                "full_latency_ms_median": self.latencies_ms("full_latency")[1],
                "reduced_frames": self.reduced,
                "bytes_mean": self.bytes / self.counted if self.counted else 0.0,
                "first_frame_s": (self.first_frame - self.start) if self.counted else None,
                "dropped": self.dropped}


def _read_key(path):
    """One 40-character Z85 key; blank lines and '#' comments skipped (server/curve.hpp)."""
    try:
        with open(path) as f:
            keys = [ln.strip() for ln in f if ln.strip() and not ln.strip().startswith("#")]
    except OSError as e:
        raise Failure(f"cannot read key file '{path}': {e.strerror}") from None
    if len(keys) != 1 or len(keys[0]) != 40:
        raise Failure(f"key file '{path}': expected one 40-character Z85 key")
    return keys[0]


def prog_name(module):
    """The name the user typed: the console script's (fluidray-client-py, fluidray-viewer), or
    "python3 -m MODULE" when run as a module."""
    name = os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else ""
    return f"python3 -m {module}" if name in ("", "-c", "__main__.py") or name.endswith(".py") else name


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        print(f"fluidray_client: {message}", file=sys.stderr)
        sys.exit(1)


def main(argv=None):
    p = _Parser(prog=prog_name("fluidray_client"),
                description="watch and steer a fluidray frame server")
    p.add_argument("endpoint", help="server endpoint, e.g. tcp://127.0.0.1:5560")
    p.add_argument("--frames", type=int, default=1, help="frames to receive (default 1)")
    p.add_argument("--timeout", type=float, default=10.0,
                   help="seconds to wait for an answer or a frame")
    p.add_argument("--out", help="write each frame into this folder")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="steer (e.g. mode=ao, camera.eye=1,2,3); applied in order")
    p.add_argument("--stats", help="write session stats as JSON")
    p.add_argument("--quiet", action="store_true", help="no line per frame")
    p.add_argument("--server-key", help="CURVE: the server's public key file")
    p.add_argument("--key", help="CURVE: this client's secret key file")
    a = p.parse_args(argv)
    if a.frames < 1 or a.timeout <= 0:
        print("fluidray_client: --frames must be >= 1 and --timeout > 0", file=sys.stderr)
        return 1
    session = None
    try:
        session = Session(a.endpoint, a.frames, a.timeout, a.out, a.set, a.quiet,
                          a.server_key, a.key)
        session.run()
        if a.stats:
            with open(a.stats, "w") as f:
                json.dump(session.stats(), f, indent=2)
                f.write("\n")
        return 0
    except Failure as e:
        print(f"fluidray_client: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"fluidray_client: {e}", file=sys.stderr)
        return 1
    finally:
        if session:
            session.close()
