"""fluidray_client: watch and steer a fluidray frame server (docs/PROTOCOL.md) from Python.

Run it as ``fluidray-client-py ENDPOINT [--frames N] [--timeout S] [--out DIR] [--set KEY=VALUE]...
[--stats FILE] [--quiet]`` (the console script; ``python3 -m fluidray_client`` is the same), or use
:class:`Session` in a program.
"""
from .session import PROTOCOL_VERSION, Failure, Session, main, write_png

__all__ = ["PROTOCOL_VERSION", "Failure", "Session", "main", "write_png"]
