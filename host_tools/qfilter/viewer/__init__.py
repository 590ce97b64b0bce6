# SPDX-License-Identifier: MIT
"""qf-view: watch the filters work (the thesis's MoVis, §3.2).

    qf-view [VIEW OPTIONS] CAPTURE [QF-REPLAY OPTIONS]   # play a capture
    qf-view --live udp:[HOST:]PORT [--device N]          # poses arriving over UDP
    qf-view --export DIR CAPTURE [QF-REPLAY OPTIONS]     # PNG frames + GIF (matplotlib)

Replay mode serves a local page (http://127.0.0.1:8765/ by default) that
plays the capture as three cubes side by side: raw, filtered, filtered +
predicted (see session.py for what each stream is), with play/pause,
speed, a time scrubber, each stream's status and strip charts of the
angular error between the streams and against the ground truth
(``X.truth.csv`` beside ``X.pss``). QF-REPLAY OPTIONS are build/qf-replay's
(``--filter``, ``--config FILE``, ``--kernel``, ``--predict``, ``--set``,
``--device``, ...; docs/captures.md); the page can change them too.

The page exposes ``window.qfView`` for scripts and tests:
``orientations()`` (the quaternion each cube is drawn with), ``seek(t)``,
``time()``, ``play()``, ``pause()``, ``setSpeed(x)``, ``statuses()``.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

from .. import usable
from .session import VALUE_OPTIONS, SessionError, build_session

ROOT = Path(__file__).resolve().parents[3]
VIEW_OPTIONS = {"--host", "--port", "--build", "--live", "--export", "--start", "--duration",
                "--fps", "--format-out"}
VIEW_FLAGS = {"-h", "--help", "--version"}

HELP = """usage: qf-view [VIEW OPTIONS] CAPTURE [QF-REPLAY OPTIONS]
       qf-view --live udp:[HOST:]PORT [--device N]
       qf-view --export DIR CAPTURE [QF-REPLAY OPTIONS]
Plays a capture as three cubes (raw, filtered, filtered + predicted) in the
browser, or poses arriving over UDP, or writes PNG frames and a GIF.

view options:
  --host HOST           address to serve on (default 127.0.0.1)
  --port PORT           port to serve on (default 8765; 0: any free port)
  --build DIR           where qf-replay is (default: the wheel's own, else
                        $QF_BUILD or build/ of the checkout)
  --live udp:[HOST:]PORT  show the poses the bridge sends (--out udp:...)
  --export DIR          write PNG frames + a movie to DIR and exit
  --start S             export: first second (default: a moving stretch)
  --duration S          export: seconds (default 6)
  --fps F               export: frames per second (default 10)
  --format-out gif|mp4|none  export: the movie (default gif; none: frames only)
  --version             print the version and exit
  -h, --help            this text
qf-replay options (build/qf-replay --help; docs/captures.md):
  --device N|auto       device (default auto: the first device that moves more
                        than 5 deg within the first 512 records, else 0)
  --filter NAME, --config FILE, --format auto|pss|csv|candump, --set KEY=VALUE
  --KEY VALUE           any settings key (--predict 2, --kernel 1,2,1, ...)
Every option is also written NAME=VALUE or --NAME=VALUE ('-' and '_' alike):
predict=2 is --predict 2. Without predict the third cube predicts 2 samples.
"""


MAX_EXPORT_FRAMES = 3000  # --duration × --fps: 5 min at 10 fps


class UsageError(SystemExit):
    """A bad option (exit 2); main() prints the message as one line."""

    def __init__(self, message: str):
        super().__init__(2)
        self.message = message

    def __str__(self) -> str:
        return self.message


def _number(view: dict, opt: str, default: str) -> float:
    text = view.get(opt, default)
    try:
        return float(text)
    except ValueError:
        raise UsageError(f"qf-view: {opt} must be a number, not {text!r}") from None


def export_options(view: dict) -> dict:
    """--start/--duration/--fps/--format-out of --export, checked (UsageError)."""
    start = _number(view, "--start", "nan")
    duration = _number(view, "--duration", "6")
    fps = _number(view, "--fps", "10")
    movie = view.get("--format-out", "gif")
    if math.isinf(start):
        raise UsageError("qf-view: --start must be a finite time (s)")
    if not (math.isfinite(duration) and duration > 0 and math.isfinite(fps) and fps > 0):
        raise UsageError("qf-view: --duration and --fps must be finite and > 0")
    if duration * fps > MAX_EXPORT_FRAMES:
        raise UsageError(f"qf-view: --duration × --fps is more than {MAX_EXPORT_FRAMES} frames")
    if movie not in ("gif", "mp4", "none"):
        raise UsageError("qf-view: --format-out must be gif, mp4 or none")
    problem = usable.output_dir_problem(Path(view["--export"]))
    if problem:
        raise UsageError(f"qf-view: --export: {problem}")
    return dict(start=start, duration=duration, fps=fps, movie=movie)


def default_build() -> Path:
    return Path(os.environ.get("QF_BUILD") or ROOT / "build")


def split_argv(argv):
    """(view options dict, capture or None, qf-replay args); SystemExit(2) on a bad one.
    Hand-split rather than argparse: qf-replay values such as '-0.5' or
    'max_jump=1' must pass through untouched and in order."""
    from ..options import OptionError, normalize, version_text

    try:
        argv = normalize(argv, VIEW_OPTIONS | VALUE_OPTIONS, ("--help", "--version"))
    except OptionError as err:
        raise SystemExit(f"qf-view: {err} (qf-view --help)")
    view = {}
    capture = None
    replay = []
    i = 0
    while i < len(argv):
        arg = argv[i]
        if arg in VIEW_FLAGS:
            print(version_text("qf-view") if arg == "--version" else HELP)
            raise SystemExit(0)
        if arg in VIEW_OPTIONS or arg in VALUE_OPTIONS:
            if i + 1 >= len(argv):
                raise UsageError(f"qf-view: option {arg} needs a value")
            if arg in VIEW_OPTIONS:
                view[arg] = argv[i + 1]
            else:
                replay += [arg, argv[i + 1]]
            i += 2
            continue
        if arg.startswith("--"):
            raise UsageError(f"qf-view: unknown option {arg!r} (qf-view --help)")
        if capture is not None:
            raise UsageError(f"qf-view: more than one capture ({capture}, {arg})")
        capture = arg
        i += 1
    return view, capture, replay


def main(argv=None) -> int:
    try:
        return _main(argv)
    except UsageError as err:
        print(err.message, file=sys.stderr)
        return 2


def _main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    view, capture, replay_args = split_argv(argv)
    if "--build" in view:
        replay = Path(view["--build"]) / "qf-replay"
    else:  # the wheel's own qf-replay, else the checkout's build/ ($QF_BUILD)
        from .._tools import BIN

        replay = BIN / "qf-replay"
        if not replay.is_file():
            replay = default_build() / "qf-replay"
    host = view.get("--host", "127.0.0.1")
    try:
        port = int(view.get("--port", "8765"))
    except ValueError:
        raise UsageError("qf-view: --port must be an integer")
    if not 0 <= port <= 65535:
        raise UsageError(f"qf-view: --port must be 0..65535, not {port}")

    from . import server

    if "--live" in view:
        device = None
        if len(replay_args) == 2 and replay_args[0] == "--device":
            try:
                device = None if replay_args[1] == "auto" else int(replay_args[1])
            except ValueError:
                raise UsageError("qf-view: --device must be an integer or auto")
        elif capture is not None or replay_args:
            raise UsageError("qf-view: --live takes no capture and no qf-replay options but --device")
        from .live import LiveRelay, parse_endpoint
        try:
            udp_host, udp_port = parse_endpoint(view["--live"])
            relay = LiveRelay(udp_host, udp_port, device).start()
        except ValueError as err:
            raise UsageError(f"qf-view: {err}")
        except OSError as err:
            raise SystemExit(f"qf-view: {err}")
        state = server.ViewerState(relay=relay, live_spec=view["--live"])
        listen = "udp:%s:%d" % relay.address[:2]
    else:
        if capture is None:
            raise UsageError("qf-view: no capture given (qf-view --help)")
        capture_path = Path(capture)

        def build_fn(args):
            return build_session(replay, capture_path, args)

        if "--export" in view:
            from .export import export
            options = export_options(view)
            try:
                session = build_fn(replay_args)
                files = export(session, Path(view["--export"]), **options)
            except (SessionError, ValueError, OSError) as err:
                raise SystemExit(f"qf-view: {err}")
            for f in files:
                print(f)
            return 0
        state = server.ViewerState(build=build_fn)
        try:
            state.load(replay_args)
        except SessionError as err:
            raise SystemExit(f"qf-view: {err}")
        listen = ""

    def ready(address):
        h, p = address[:2]
        extra = f" (live: {listen})" if listen else ""
        print(f"qf-view: serving http://{h}:{p}/{extra}", flush=True)

    try:
        server.serve(state, host, port, ready)
    except OSError as err:
        raise SystemExit(f"qf-view: {host}:{port}: {err.strerror}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
