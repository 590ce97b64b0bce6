# SPDX-License-Identifier: MIT
"""``qf-view --export DIR``: the viewer's picture as files, for reports.

Renders, with matplotlib (Agg, no display), the page's layout: the three
cubes (raw, filtered, filtered + predicted; the same camera, colours and
shading as static/cube.js, ground truth as a dashed outline) above a strip
chart of the angular errors (against the truth when the capture has one,
else between the streams) with a cursor at the frame's time. Writes
``DIR/frame_NNNN.png`` (one a frame), ``DIR/qf-view.gif`` (matplotlib's
PillowWriter; ``--format-out mp4`` writes ``qf-view.mp4`` with FFMpegWriter
if ffmpeg is installed) and ``DIR/qf-view.png`` (the middle frame: a still
for a report).

Frames are taken every 1/fps seconds of capture time over
[start, start + duration]; without --start the window is centred on the
largest filtered-to-raw angle (a fast turn: where the lag shows).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import List

import numpy as np

from .. import quat as Q
from .. import usable
from .session import STREAMS, Session

# as static/cube.js
CAMERA_DISTANCE = 6.0
LIGHT = np.array([0.4, 0.7, 0.9]) / np.linalg.norm([0.4, 0.7, 0.9])
FACES = [  # vertex indices (bit 0: x, bit 1: y, bit 2: z), body normal, fill
    ((1, 3, 7, 5), (1, 0, 0), (214, 64, 58)), ((0, 4, 6, 2), (-1, 0, 0), (240, 170, 160)),
    ((2, 6, 7, 3), (0, 1, 0), (56, 160, 80)), ((0, 1, 5, 4), (0, -1, 0), (170, 220, 170)),
    ((4, 5, 7, 6), (0, 0, 1), (52, 110, 200)), ((0, 2, 3, 1), (0, 0, -1), (165, 190, 235)),
]
EDGES = [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)]
VERTS = np.array([[1 if i & 1 else -1, 1 if i & 2 else -1, 1 if i & 4 else -1] for i in range(8)], float)
COLORS = {"raw": "#7f8793", "filtered": "#e07b00", "predicted": "#7b3fb5",
          "filtered ↔ raw": "#e07b00", "predicted ↔ raw": "#7b3fb5",
          "predicted ↔ filtered": "#1f9e9e", "raw ↔ truth": "#7f8793",
          "filtered ↔ truth": "#e07b00", "predicted ↔ truth": "#7b3fb5"}
TITLES = {"raw": "raw", "filtered": "filtered", "predicted": "filtered + predicted"}


def _rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


VIEW = _rot_x(math.radians(25)) @ _rot_y(math.radians(-35))


def matrix_of_quat(q) -> np.ndarray:
    """The rotation matrix of q, normalised first (the page's cubes take any length)."""
    return Q.to_matrix(np.asarray(q, float) / np.linalg.norm(q))


def _project(v):
    z = CAMERA_DISTANCE - v[:, 2]
    return np.stack([v[:, 0] / z, v[:, 1] / z], axis=1)


def draw_cube(ax, q, ghost=None):
    """The cube of static/cube.js on a plain matplotlib axes (painter's algorithm)."""
    from matplotlib.patches import Polygon

    ax.clear()
    ax.set_xlim(-0.42, 0.42)
    ax.set_ylim(-0.42, 0.42)
    ax.set_aspect("equal")
    ax.axis("off")
    model = VIEW @ matrix_of_quat(q)
    view = VERTS @ model.T
    pts = _project(view)
    faces = []
    for idx, normal, fill in FACES:
        n = model @ np.array(normal, float)
        c = view[list(idx)].mean(axis=0)
        if n @ (np.array([0, 0, CAMERA_DISTANCE]) - c) > 0:
            faces.append((CAMERA_DISTANCE - c[2], idx, n, fill))
    for _, idx, n, fill in sorted(faces, key=lambda f: -f[0]):
        light = 0.72 + 0.28 * max(0.0, float(n @ LIGHT))
        color = tuple(min(1.0, ch * light / 255) for ch in fill)
        ax.add_patch(Polygon(pts[list(idx)], closed=True, facecolor=color,
                             edgecolor=(0.12, 0.12, 0.16), linewidth=1.0))
    if ghost is not None:
        gp = _project(VERTS @ (VIEW @ matrix_of_quat(ghost)).T)
        for a, b in EDGES:
            ax.plot(*zip(gp[a], gp[b]), color=(0.1, 0.1, 0.1, 0.55), linestyle=(0, (3, 3)),
                    linewidth=0.9)


def _default_start(session: Session, duration: float) -> float:
    t = session.t
    e = session.errors()["filtered ↔ raw"]
    centre = t[int(np.nanargmax(e))] if np.any(np.isfinite(e)) else t[0]
    return float(min(max(centre - duration / 2, t[0]), max(t[-1] - duration, t[0])))


def export(session: Session, outdir: Path, start: float = float("nan"), duration: float = 6.0,
           fps: float = 10.0, movie: str = "gif") -> List[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation

    if not (duration > 0 and fps > 0):
        raise ValueError("--duration and --fps must be > 0")
    if movie not in ("gif", "mp4", "none"):
        raise ValueError("--format-out must be gif, mp4 or none")
    if len(session.t) == 0:
        raise ValueError(f"{session.capture}: no records")
    if math.isnan(start):
        start = _default_start(session, duration)
    if not math.isfinite(start):
        raise ValueError("--start must be a finite time (s)")
    t = session.t
    n_frames = max(1, int(round(duration * fps)) + 1)
    times = start + np.arange(n_frames) / fps
    times = times[(times >= t[0] - 1e-9) & (times <= t[-1] + 1e-9)]
    if len(times) == 0:
        raise ValueError(f"--start {start:g} s, --duration {duration:g} s: no frame within the "
                         f"capture ({t[0]:.3f} .. {t[-1]:.3f} s)")
    if movie == "mp4" and not animation.FFMpegWriter.isAvailable():
        raise ValueError("--format-out mp4 needs ffmpeg (apt-get install ffmpeg); gif works without")
    usable.make_output_dir(outdir)
    for old in outdir.glob("frame_*.png"):
        old.unlink()
    errors = session.errors()
    if session.truth is not None:
        chart = {k: v for k, v in errors.items() if k.endswith("truth")}
        chart_title = "angular error against ground truth (°)"
    else:
        chart = {k: v for k, v in errors.items() if not k.endswith("truth")}
        chart_title = "angular error between the streams (°)"

    fig = plt.figure(figsize=(9.6, 5.4), dpi=100)
    grid = fig.add_gridspec(2, 3, height_ratios=[1.25, 1], hspace=0.25, wspace=0.05,
                            left=0.07, right=0.98, top=0.87, bottom=0.09)
    cube_axes = [fig.add_subplot(grid[0, k]) for k in range(3)]
    chart_ax = fig.add_subplot(grid[1, :])
    lo = max(t[0], start - 2.0)
    hi = min(t[-1], start + duration + 2.0)
    window = (t >= lo) & (t <= hi)
    for label, v in chart.items():
        chart_ax.plot(t[window], v[window], color=COLORS[label], linewidth=1.2, label=label)
    chart_ax.set_xlim(lo, hi if hi > lo else lo + 1.0)  # one sample: a 1 s wide chart
    chart_ax.set_ylim(bottom=0)
    chart_ax.set_xlabel("t (s)")
    chart_ax.set_title(chart_title, fontsize=10, loc="left")
    chart_ax.grid(True, color="#e3e7ee")
    chart_ax.legend(loc="upper right", fontsize=8, ncol=3, frameon=False)
    cursor = chart_ax.axvline(times[0], color="#1d2430", linewidth=1.0)
    suptitle = fig.suptitle("", x=0.07, y=0.975, ha="left", fontsize=10)
    filtered_args = " ".join(session.stream("filtered").args)
    predicted_args = session.stream("predicted").args
    filtered_pairs = set(zip(session.stream("filtered").args[::2], session.stream("filtered").args[1::2]))
    extra = [f"{o} {v}" for o, v in zip(predicted_args[::2], predicted_args[1::2])
             if (o, v) not in filtered_pairs and o != "--config"]
    titles = dict(TITLES, predicted=f"{TITLES['predicted']} ({' '.join(extra)})" if extra
                  else TITLES["predicted"])

    files: List[Path] = []
    writer = None
    movie_path = None
    if movie == "gif":
        writer = animation.PillowWriter(fps=fps)
        movie_path = outdir / "qf-view.gif"
    elif movie == "mp4":
        writer = animation.FFMpegWriter(fps=fps)
        movie_path = outdir / "qf-view.mp4"

    def render(time):
        i = int(np.searchsorted(t, time + 1e-7, side="right") - 1)
        i = max(i, 0)
        ghost = session.truth[i] if session.truth is not None else None
        for ax, name in zip(cube_axes, STREAMS):
            st = session.stream(name)
            draw_cube(ax, st.q[i], ghost)
            ax.set_title(f"{titles[name]}   [{st.status[i]}]", fontsize=10)
        cursor.set_xdata([time, time])
        suptitle.set_text(f"{session.capture.name} · device {session.device} · "
                          f"qf-replay {filtered_args} · t = {time:.3f} s")

    def frames():
        for k, time in enumerate(times):
            render(time)
            path = outdir / f"frame_{k:04d}.png"
            fig.savefig(path, dpi=100)
            files.append(path)
            yield

    if writer is not None:
        with writer.saving(fig, str(movie_path), dpi=100):
            for _ in frames():
                writer.grab_frame()
    else:
        for _ in frames():
            pass
    render(times[len(times) // 2])
    still = outdir / "qf-view.png"
    fig.savefig(still, dpi=100)
    plt.close(fig)
    return files + ([movie_path] if movie_path else []) + [still]
