/* SPDX-License-Identifier: MIT */
// qf-view's cube renderer: Canvas 2D, painter's algorithm, no library.
//
// A quaternion q = (w, x, y, z) (scalar first, as in the captures) rotates
// the unit cube's body frame into the tracker's frame: v' = R(q) v. The
// tracker frame is then seen through a fixed camera (a tilt that shows
// three faces at the identity) with a perspective projection. Faces are
// coloured by body axis (+x red, +y green, +z blue; the negative faces
// paler) so a sign or axis error is visible at a glance, and shaded by
// a fixed light. The matrix each cube was last drawn with is kept, and
// quatOfMatrix() turns it back into the quaternion the page reports
// (window.qfView.orientations()): what is reported is what is drawn.
"use strict";

const QfCube = (() => {
  const VERTS = [];
  for (let i = 0; i < 8; i++) VERTS.push([i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1]);
  // faces: vertex indices counter-clockwise seen from outside, body normal, fill
  const FACES = [
    { v: [1, 3, 7, 5], n: [1, 0, 0], fill: [214, 64, 58] },
    { v: [0, 4, 6, 2], n: [-1, 0, 0], fill: [240, 170, 160] },
    { v: [2, 6, 7, 3], n: [0, 1, 0], fill: [56, 160, 80] },
    { v: [0, 1, 5, 4], n: [0, -1, 0], fill: [170, 220, 170] },
    { v: [4, 5, 7, 6], n: [0, 0, 1], fill: [52, 110, 200] },
    { v: [0, 2, 3, 1], n: [0, 0, -1], fill: [165, 190, 235] },
  ];
  const EDGES = [[0, 1], [2, 3], [4, 5], [6, 7], [0, 2], [1, 3], [4, 6], [5, 7], [0, 4], [1, 5], [2, 6], [3, 7]];
  const LIGHT = normalise3([0.4, 0.7, 0.9]);
  const CAMERA_DISTANCE = 6.0;
  // fixed camera: rotate the scene 25° about x, then -35° about y
  const VIEW = mul3(rotX(25 * Math.PI / 180), rotY(-35 * Math.PI / 180));

  function normalise3(v) {
    const n = Math.hypot(v[0], v[1], v[2]);
    return [v[0] / n, v[1] / n, v[2] / n];
  }
  function rotX(a) {
    const c = Math.cos(a), s = Math.sin(a);
    return [[1, 0, 0], [0, c, -s], [0, s, c]];
  }
  function rotY(a) {
    const c = Math.cos(a), s = Math.sin(a);
    return [[c, 0, s], [0, 1, 0], [-s, 0, c]];
  }
  function mul3(a, b) {
    const r = [[0, 0, 0], [0, 0, 0], [0, 0, 0]];
    for (let i = 0; i < 3; i++)
      for (let j = 0; j < 3; j++) r[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
    return r;
  }
  function apply(m, v) {
    return [m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2]];
  }

  // rotation matrix of a quaternion (normalised first; the raw capture's are not unit)
  function matrixOfQuat(q) {
    const n = Math.hypot(q[0], q[1], q[2], q[3]);
    const w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
    return [
      [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
      [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
      [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ];
  }

  // Shepperd's method: the largest of w², x², y², z² is computed from the
  // trace first (no cancellation); w >= 0 is returned (q ~ -q)
  function quatOfMatrix(m) {
    const tr = m[0][0] + m[1][1] + m[2][2];
    let q;
    if (tr >= m[0][0] && tr >= m[1][1] && tr >= m[2][2]) {
      const s = 2 * Math.sqrt(1 + tr);
      q = [s / 4, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s];
    } else if (m[0][0] >= m[1][1] && m[0][0] >= m[2][2]) {
      const s = 2 * Math.sqrt(1 + m[0][0] - m[1][1] - m[2][2]);
      q = [(m[2][1] - m[1][2]) / s, s / 4, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s];
    } else if (m[1][1] >= m[2][2]) {
      const s = 2 * Math.sqrt(1 + m[1][1] - m[0][0] - m[2][2]);
      q = [(m[0][2] - m[2][0]) / s, (m[0][1] + m[1][0]) / s, s / 4, (m[1][2] + m[2][1]) / s];
    } else {
      const s = 2 * Math.sqrt(1 + m[2][2] - m[0][0] - m[1][1]);
      q = [(m[1][0] - m[0][1]) / s, (m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, s / 4];
    }
    return q[0] < 0 ? q.map((c) => -c) : q;
  }

  // rotation angle between two quaternions (q ~ -q), degrees
  function angleDeg(a, b) {
    const na = Math.hypot(a[0], a[1], a[2], a[3]), nb = Math.hypot(b[0], b[1], b[2], b[3]);
    const d = Math.abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]) / (na * nb);
    return 2 * Math.acos(Math.min(1, d)) * 180 / Math.PI;
  }

  class Cube {
    constructor(canvas) {
      this.canvas = canvas;
      this.matrix = matrixOfQuat([1, 0, 0, 0]);
      this.ghost = null;
    }

    // fits the backing store to the CSS size and the device pixel ratio
    resize() {
      const dpr = window.devicePixelRatio || 1;
      const w = Math.round(this.canvas.clientWidth * dpr), h = Math.round(this.canvas.clientHeight * dpr);
      if (this.canvas.width !== w || this.canvas.height !== h) {
        this.canvas.width = w;
        this.canvas.height = h;
      }
    }

    quaternion() {
      return quatOfMatrix(this.matrix);
    }

    // q: the cube's pose; ghost: a second pose drawn as a dashed wire frame (truth) or null
    draw(q, ghost, dim) {
      this.matrix = matrixOfQuat(q);
      this.ghost = ghost ? matrixOfQuat(ghost) : null;
      this.resize();
      const ctx = this.canvas.getContext("2d");
      const W = this.canvas.width, H = this.canvas.height;
      ctx.clearRect(0, 0, W, H);
      const scale = Math.min(W, H) * 1.2;
      const project = (v) => {
        const z = CAMERA_DISTANCE - v[2];
        return [W / 2 + (scale * v[0]) / z, H / 2 - (scale * v[1]) / z, z];
      };
      const model = mul3(VIEW, this.matrix);
      const view = VERTS.map((v) => apply(model, v));
      const pts = view.map(project);
      const faces = FACES.map((f) => {
        const n = apply(model, f.n);
        const c = [0, 1, 2].map((k) => f.v.reduce((acc, i) => acc + view[i][k], 0) / 4);
        // seen from the camera at (0, 0, D) if its normal points towards it
        const facing = n[0] * -c[0] + n[1] * -c[1] + n[2] * (CAMERA_DISTANCE - c[2]);
        return { f, n, facing, depth: CAMERA_DISTANCE - c[2] };
      }).filter((x) => x.facing > 0)
        .sort((a, b) => b.depth - a.depth);
      ctx.lineJoin = "round";
      for (const { f, n } of faces) {
        const light = 0.72 + 0.28 * Math.max(0, n[0] * LIGHT[0] + n[1] * LIGHT[1] + n[2] * LIGHT[2]);
        const [r, g, b] = f.fill.map((c) => Math.round(c * light));
        ctx.beginPath();
        f.v.forEach((i, k) => (k ? ctx.lineTo(pts[i][0], pts[i][1]) : ctx.moveTo(pts[i][0], pts[i][1])));
        ctx.closePath();
        ctx.fillStyle = `rgba(${r},${g},${b},${dim ? 0.45 : 1})`;
        ctx.fill();
        ctx.strokeStyle = "rgba(30,30,40,0.85)";
        ctx.lineWidth = Math.max(1, W / 300);
        ctx.stroke();
      }
      if (this.ghost) {
        const gm = mul3(VIEW, this.ghost);
        const gp = VERTS.map((v) => project(apply(gm, v)));
        ctx.save();
        ctx.setLineDash([W / 90, W / 110]);
        ctx.strokeStyle = "rgba(20,20,20,0.55)";
        ctx.lineWidth = Math.max(1, W / 320);
        ctx.beginPath();
        for (const [a, b] of EDGES) {
          ctx.moveTo(gp[a][0], gp[a][1]);
          ctx.lineTo(gp[b][0], gp[b][1]);
        }
        ctx.stroke();
        ctx.restore();
      }
    }
  }

  return { Cube, matrixOfQuat, quatOfMatrix, angleDeg };
})();
