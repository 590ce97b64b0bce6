# SPDX-License-Identifier: MIT
"""qf-view's local web server (stdlib http.server; no internet needed).

Routes:
  GET  /                  the page (static/index.html)
  GET  /static/NAME       the page's files (static/: HTML, CSS, the Canvas-2D
                          cube renderer, the player)
  GET  /api/session       replay mode: the session as JSON (t, the three
                          streams' quaternions and statuses, the truth, the
                          angular-error series); live mode: {"mode": "live"}
  POST /api/session       body {"args": "qf-replay options"}: replays the same
                          capture with new settings; 400 {"error": ...} if
                          qf-replay refuses them
  GET  /api/live          live mode: Server-Sent Events, one pose a message
  GET  /api/live/latest   live mode: the last pose of each stream, relay stats
"""

from __future__ import annotations

import json
import queue
import shlex
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Callable, Optional

from .live import LIVE_STREAMS, LiveRelay
from .session import SessionError

STATIC = Path(__file__).resolve().parent / "static"
CONTENT_TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
                 ".css": "text/css; charset=utf-8", ".png": "image/png",
                 ".svg": "image/svg+xml"}
SSE_KEEPALIVE_S = 10.0
MAX_BODY = 1 << 20  # a POST body: settings text, never megabytes


class ViewerState:
    """What the handlers serve; rebuilt under a lock when the page sends settings."""

    def __init__(self, build: Optional[Callable] = None, relay: Optional[LiveRelay] = None,
                 live_spec: str = ""):
        self._build = build  # args (list of str) -> Session
        self.relay = relay
        self.live_spec = live_spec
        self._lock = threading.Lock()
        self._json: bytes = b""
        self.args = []

    def load(self, args) -> bytes:
        session = self._build(list(args))
        doc = session.to_json()
        doc["replay_args"] = list(args)
        body = json.dumps(doc, separators=(",", ":")).encode()
        with self._lock:
            self._json = body
            self.args = list(args)
        return body

    def session_json(self) -> bytes:
        if self.relay is not None:
            host, port = self.relay.address[:2]
            return json.dumps({"mode": "live", "endpoint": f"udp:{host}:{port}",
                               "streams": list(LIVE_STREAMS)}).encode()
        with self._lock:
            return self._json


def make_handler(state: ViewerState):
    class Handler(BaseHTTPRequestHandler):
        server_version = "qf-view"

        def log_message(self, fmt, *args):  # quiet: the page polls nothing, but SSE reconnects
            pass

        def _send(self, code, body: bytes, ctype="application/json"):
            self.send_response(code)
            self.send_header("Content-Type", ctype)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(body)

        def _error(self, code, message):
            self._send(code, json.dumps({"error": message}).encode())

        def do_GET(self):
            path = self.path.split("?", 1)[0]
            if path in ("/", "/index.html"):
                return self._static("index.html")
            if path.startswith("/static/"):
                return self._static(path[len("/static/"):])
            if path == "/api/session":
                return self._send(HTTPStatus.OK, state.session_json())
            if path == "/api/live/latest" and state.relay is not None:
                return self._send(HTTPStatus.OK, state.relay.snapshot().encode())
            if path == "/api/live" and state.relay is not None:
                return self._events()
            return self._error(HTTPStatus.NOT_FOUND, f"no such path {path}")

        def do_POST(self):
            if self.path != "/api/session" or state.relay is not None:
                return self._error(HTTPStatus.NOT_FOUND, "POST only to /api/session in replay mode")
            try:
                length = int(self.headers.get("Content-Length") or 0)
                if not 0 <= length <= MAX_BODY:
                    raise ValueError(f"Content-Length {length} (0..{MAX_BODY})")
                doc = json.loads(self.rfile.read(length) or b"{}")
                if not isinstance(doc, dict) or not isinstance(doc.get("args", ""), str):
                    raise ValueError('the body must be {"args": "qf-replay options"}')
                args = shlex.split(doc.get("args", ""))
                body = state.load(args)
            except (ValueError, RecursionError) as err:  # RecursionError: '[[[[...' JSON
                return self._error(HTTPStatus.BAD_REQUEST, f"bad request: {err}")
            except SessionError as err:
                return self._error(HTTPStatus.BAD_REQUEST, str(err))
            return self._send(HTTPStatus.OK, body)

        def _static(self, name):
            # only files that exist directly in static/ (no path traversal)
            target = STATIC / name
            if "/" in name or "\\" in name or name.startswith(".") or not target.is_file():
                return self._error(HTTPStatus.NOT_FOUND, f"no such file {name}")
            ctype = CONTENT_TYPES.get(target.suffix, "application/octet-stream")
            return self._send(HTTPStatus.OK, target.read_bytes(), ctype)

        def _events(self):
            self.send_response(HTTPStatus.OK)
            self.send_header("Content-Type", "text/event-stream")
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            q = state.relay.subscribe()
            try:
                for pose in state.relay.latest.values():  # the page starts from the current poses
                    self.wfile.write(f"data: {json.dumps(pose)}\n\n".encode())
                self.wfile.flush()
                while True:
                    try:
                        pose = q.get(timeout=SSE_KEEPALIVE_S)
                        self.wfile.write(f"data: {json.dumps(pose)}\n\n".encode())
                    except queue.Empty:
                        self.wfile.write(b": keepalive\n\n")
                    self.wfile.flush()
            except (BrokenPipeError, ConnectionResetError, OSError):
                pass
            finally:
                state.relay.unsubscribe(q)

    return Handler


def serve(state: ViewerState, host: str, port: int, ready: Optional[Callable] = None):
    httpd = ThreadingHTTPServer((host, port), make_handler(state))
    httpd.daemon_threads = True
    if ready:
        ready(httpd.server_address)
    try:
        httpd.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        httpd.server_close()
        if state.relay is not None:
            state.relay.stop()
