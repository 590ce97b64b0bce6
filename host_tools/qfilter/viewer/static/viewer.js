/* SPDX-License-Identifier: MIT */
// qf-view's player: loads /api/session, draws the three cubes at the current
// time (the last sample at or before it: filters output at sample times, so
// nothing is interpolated), the statuses and the strip charts. Live mode
// reads poses from /api/live (Server-Sent Events) instead.
"use strict";

(() => {
  const STREAMS = ["raw", "filtered", "predicted"];
  const COLORS = {
    raw: "#7f8793", filtered: "#e07b00", predicted: "#7b3fb5",
    "filtered ↔ raw": "#e07b00", "predicted ↔ raw": "#7b3fb5", "predicted ↔ filtered": "#1f9e9e",
    "raw ↔ truth": "#7f8793", "filtered ↔ truth": "#e07b00", "predicted ↔ truth": "#7b3fb5",
  };
  const STATUS_COLORS = { warmup: "#c98a00", reject: "#c0392b", reset: "#2f6fc0", dropout: "#c0392b" };
  const CHART_SPAN_S = 10;
  const LIVE_KEEP_S = 30;
  const TIME_EPS_S = 1e-7; // sample times are ns / 1e9: a seek to a sample's time must land on it

  const $ = (id) => document.getElementById(id);
  const cubes = {};
  STREAMS.forEach((s) => (cubes[s] = new QfCube.Cube($("cube-" + s))));

  const state = {
    mode: null, session: null, time: 0, index: 0, playing: false, speed: 1, lastFrame: 0,
    live: null, ghost: true,
  };

  function statusClass(s) {
    if (!s) return "";
    if (s === "ok") return "ok";
    if (s === "warmup") return "warmup";
    if (s.startsWith("reset")) return "reset";
    if (s.startsWith("reject") || s === "dropout" || s.startsWith("err")) return "reject";
    return "";
  }

  // last index i with t[i] <= time (0 before the first sample)
  function indexAt(t, time) {
    let lo = 0, hi = t.length - 1;
    if (time < t[0]) return 0;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (t[mid] <= time + TIME_EPS_S) lo = mid;
      else hi = mid - 1;
    }
    return lo;
  }

  // ---- strip chart -----------------------------------------------------------
  function niceCeil(v) {
    if (!(v > 0)) return 1;
    const e = Math.pow(10, Math.floor(Math.log10(v)));
    for (const m of [1, 2, 2.5, 5, 10]) if (v <= m * e) return m * e;
    return 10 * e;
  }

  // series: [{label, t: [...], v: [...], now}]; statusRows: [{label, t, status}] or []
  function drawChart(canvas, series, left, right, tNow, statusRows) {
    const dpr = window.devicePixelRatio || 1;
    const W = Math.round(canvas.clientWidth * dpr), H = Math.round(canvas.clientHeight * dpr);
    if (canvas.width !== W || canvas.height !== H) { canvas.width = W; canvas.height = H; }
    const ctx = canvas.getContext("2d");
    ctx.clearRect(0, 0, W, H);
    const font = 11 * dpr;
    ctx.font = `${font}px "DejaVu Sans", sans-serif`;
    const rowH = 6 * dpr;
    const padL = 40 * dpr, padR = 16 * dpr, padT = 20 * dpr;
    const padB = 22 * dpr + statusRows.length * (rowH + 3 * dpr);
    const pw = W - padL - padR, ph = H - padT - padB;
    const x = (t) => padL + ((t - left) / (right - left)) * pw;
    let vmax = 0;
    for (const s of series) {
      for (let i = 0; i < s.t.length; i++) {
        if (s.t[i] >= left && s.t[i] <= right && s.v[i] !== null && s.v[i] > vmax) vmax = s.v[i];
      }
    }
    vmax = niceCeil(Math.max(vmax, 0.2));
    const y = (v) => padT + ph - (v / vmax) * ph;
    // grid and axes
    ctx.strokeStyle = "#e3e7ee"; ctx.fillStyle = "#5d6675"; ctx.lineWidth = dpr;
    ctx.textAlign = "right"; ctx.textBaseline = "middle";
    for (let k = 0; k <= 4; k++) {
      const v = (vmax * k) / 4;
      ctx.beginPath(); ctx.moveTo(padL, y(v)); ctx.lineTo(padL + pw, y(v)); ctx.stroke();
      ctx.fillText(v.toFixed(vmax < 2 ? 2 : 1), padL - 4 * dpr, y(v));
    }
    ctx.textAlign = "center"; ctx.textBaseline = "top";
    const step = niceCeil((right - left) / 6);
    for (let t = Math.ceil(left / step) * step; t <= right; t += step) {
      ctx.beginPath(); ctx.moveTo(x(t), padT); ctx.lineTo(x(t), padT + ph); ctx.stroke();
      ctx.fillText(t.toFixed(step < 1 ? 1 : 0) + " s", x(t), H - 14 * dpr);
    }
    // series
    ctx.save();
    ctx.beginPath(); ctx.rect(padL, padT, pw, ph); ctx.clip();
    ctx.lineWidth = 1.4 * dpr;
    for (const s of series) {
      ctx.strokeStyle = COLORS[s.label] || "#333";
      ctx.beginPath();
      let pen = false;
      for (let i = 0; i < s.t.length; i++) {
        if (s.t[i] < left - 1 || s.t[i] > right + 1 || s.v[i] === null) { pen = false; continue; }
        if (pen) ctx.lineTo(x(s.t[i]), y(s.v[i]));
        else { ctx.moveTo(x(s.t[i]), y(s.v[i])); pen = true; }
      }
      ctx.stroke();
    }
    ctx.restore();
    // status rows: a tick for every sample that is not "ok"
    statusRows.forEach((row, r) => {
      const top = padT + ph + 7 * dpr + r * (rowH + 3 * dpr);
      ctx.fillStyle = "#eef1f5"; ctx.fillRect(padL, top, pw, rowH);
      for (let i = 0; i < row.t.length; i++) {
        if (row.t[i] < left || row.t[i] > right) continue;
        const c = STATUS_COLORS[statusClass(row.status[i])] || STATUS_COLORS[row.status[i]];
        if (!c) continue;
        const x1 = row.t[i + 1] !== undefined ? x(Math.min(row.t[i + 1], right)) : x(row.t[i]) + dpr;
        ctx.fillStyle = c; ctx.fillRect(x(row.t[i]), top, Math.max(dpr, x1 - x(row.t[i])), rowH);
      }
      ctx.fillStyle = "#5d6675"; ctx.textAlign = "right"; ctx.textBaseline = "middle";
      ctx.font = `${8 * dpr}px "DejaVu Sans", sans-serif`;
      ctx.fillText(row.label, padL - 4 * dpr, top + rowH / 2);
      ctx.font = `${font}px "DejaVu Sans", sans-serif`;
    });
    // cursor
    ctx.strokeStyle = "#1d2430"; ctx.lineWidth = dpr;
    ctx.beginPath(); ctx.moveTo(x(tNow), padT); ctx.lineTo(x(tNow), padT + ph); ctx.stroke();
    // legend with the values at the cursor
    ctx.textAlign = "left"; ctx.textBaseline = "top";
    let lx = padL + 4 * dpr;
    for (const s of series) {
      const val = s.now === null || s.now === undefined ? "–" : s.now.toFixed(2) + "°";
      const text = `${s.label}  ${val}`;
      ctx.fillStyle = COLORS[s.label] || "#333";
      ctx.fillRect(lx, 5 * dpr, 14 * dpr, 3 * dpr);
      ctx.fillStyle = "#1d2430";
      ctx.fillText(text, lx + 18 * dpr, 1 * dpr);
      lx += ctx.measureText(text).width + 34 * dpr;
    }
  }

  // ---- replay mode -----------------------------------------------------------
  function chartWindow(t0, t1, now) {
    const span = Math.min(CHART_SPAN_S, t1 - t0 || 1);
    let left = now - 0.8 * span;
    left = Math.max(t0, Math.min(left, t1 - span));
    return [left, left + span];
  }

  function render() {
    const s = state.session;
    if (!s) return;
    const i = (state.index = indexAt(s.t, state.time));
    const truth = state.ghost && s.truth ? s.truth[i] : null;
    for (const st of s.streams) {
      cubes[st.name].draw(st.q[i], truth, false);
      const el = $("status-" + st.name);
      el.textContent = st.status[i];
      el.className = "status " + statusClass(st.status[i]);
    }
    const t0 = s.t[0], t1 = s.t[s.t.length - 1];
    $("clock").textContent = `t = ${state.time.toFixed(3)} s   sample ${i + 1}/${s.t.length}`;
    $("scrubber").value = String(Math.round(((state.time - t0) / (t1 - t0 || 1)) * 1000));
    const [left, right] = chartWindow(t0, t1, state.time);
    const between = [], against = [];
    for (const [label, v] of Object.entries(s.errors)) {
      const item = { label, t: s.t, v, now: v[i] };
      (label.endsWith("truth") ? against : between).push(item);
    }
    const rows = s.streams.map((st) => ({ label: st.name.slice(0, 4), t: s.t, status: st.status }));
    drawChart($("chart-streams"), between, left, right, state.time, rows);
    if (s.truth) drawChart($("chart-truth"), against, left, right, state.time, []);
  }

  function describe(s) {
    const t0 = s.t[0], t1 = s.t[s.t.length - 1];
    $("source").textContent =
      `${s.capture} · device ${s.device} · ${s.t.length} samples, ${t0.toFixed(3)}–${t1.toFixed(3)} s`;
    for (const st of s.streams) {
      if (st.name !== "raw") $("args-" + st.name).textContent = "qf-replay " + st.args.join(" ");
    }
    $("truth-note").textContent = s.truth_note ? "· " + s.truth_note : "";
    // without a truth the chart of the streams takes the whole width
    $("chart-truth-box").style.display = s.truth ? "" : "none";
    document.querySelector(".controls .ghost").style.display = s.truth ? "" : "none";
    document.querySelector(".charts").style.gridTemplateColumns = s.truth ? "1fr 1fr" : "1fr";
    if (!s.truth) $("source").textContent += " · " + s.truth_note;
    $("replay-args").value = (s.replay_args || []).map((a) => (/[\s"']/.test(a) ? JSON.stringify(a) : a)).join(" ");
  }

  function setSession(s) {
    state.session = s;
    describe(s);
    const t0 = s.t[0], t1 = s.t[s.t.length - 1];
    state.time = Math.min(Math.max(state.time, t0), t1);
    render();
  }

  function seek(t) {
    const s = state.session;
    if (!s) return -1;
    state.time = Math.min(Math.max(t, s.t[0]), s.t[s.t.length - 1]);
    render();
    return state.index;
  }

  function frame(now) {
    if (!state.playing) return;
    const dt = state.lastFrame ? (now - state.lastFrame) / 1000 : 0;
    state.lastFrame = now;
    const s = state.session;
    if (s) {
      const t1 = s.t[s.t.length - 1];
      state.time = Math.min(state.time + dt * state.speed, t1);
      render();
      if (state.time >= t1) { pause(); return; }
    }
    requestAnimationFrame(frame);
  }

  function play() {
    if (state.playing) return;
    if (state.session && state.time >= state.session.t[state.session.t.length - 1]) {
      state.time = state.session.t[0]; // at the end: play from the start
    }
    state.playing = true;
    state.lastFrame = 0;
    $("play").textContent = "Pause";
    requestAnimationFrame(frame);
  }

  function pause() {
    state.playing = false;
    $("play").textContent = "Play";
  }

  async function applySettings(args) {
    $("settings-error").textContent = "";
    const res = await fetch("/api/session", { method: "POST", body: JSON.stringify({ args }) });
    const doc = await res.json();
    if (!res.ok) { $("settings-error").textContent = doc.error; return false; }
    setSession(doc);
    return true;
  }

  // ---- live mode -------------------------------------------------------------
  function startLive(info) {
    document.body.classList.add("live");
    $("source").textContent = `live: poses from ${info.endpoint} ` +
      "(qfilter wire frames, or text rows [stream,]t,qw,qx,qy,qz[,status])";
    $("chart-truth-box").style.display = "none";
    document.querySelector(".charts").style.gridTemplateColumns = "1fr";
    for (const st of STREAMS) $("args-" + st).textContent = "waiting for poses…";
    const live = (state.live = { latest: {}, count: 0, series: {} });
    const pairs = [["filtered", "raw"], ["predicted", "raw"], ["predicted", "filtered"]];
    for (const [a, b] of pairs) live.series[`${a} ↔ ${b}`] = { t: [], v: [] };
    const events = new EventSource("/api/live");
    events.onmessage = (msg) => {
      const pose = JSON.parse(msg.data);
      live.latest[pose.stream] = pose;
      live.count++;
      for (const [a, b] of pairs) {
        if (pose.stream !== a || !live.latest[b]) continue;
        const s = live.series[`${a} ↔ ${b}`];
        s.t.push(pose.t); s.v.push(QfCube.angleDeg(pose.q, live.latest[b].q));
        while (s.t.length && s.t[0] < pose.t - LIVE_KEEP_S) { s.t.shift(); s.v.shift(); }
      }
      if (!state.playing) return; // paused: keep receiving, freeze the display
      state.time = pose.t;
      renderLive();
    };
    state.playing = true;
    $("play").textContent = "Pause";
  }

  function renderLive() {
    const live = state.live;
    for (const name of STREAMS) {
      const pose = live.latest[name];
      if (!pose) continue;
      cubes[name].draw(pose.q, null, false);
      const el = $("status-" + name);
      el.textContent = pose.status;
      el.className = "status " + statusClass(pose.status);
      $("args-" + name).textContent = `t = ${pose.t.toFixed(3)} s`;
    }
    $("clock").textContent = `t = ${state.time.toFixed(3)} s   ${live.count} poses`;
    const series = Object.entries(live.series).filter(([, s]) => s.t.length)
      .map(([label, s]) => ({ label, t: s.t, v: s.v, now: s.v[s.v.length - 1] }));
    drawChart($("chart-streams"), series, state.time - CHART_SPAN_S, state.time, state.time, []);
  }

  // ---- wiring ------------------------------------------------------------------
  $("play").addEventListener("click", () => {
    if (state.mode === "live") {
      state.playing = !state.playing;
      $("play").textContent = state.playing ? "Pause" : "Play";
      return;
    }
    state.playing ? pause() : play();
  });
  $("speed").addEventListener("change", (e) => (state.speed = parseFloat(e.target.value)));
  $("scrubber").addEventListener("input", (e) => {
    const s = state.session;
    if (!s) return;
    const t0 = s.t[0], t1 = s.t[s.t.length - 1];
    seek(t0 + (parseFloat(e.target.value) / 1000) * (t1 - t0));
  });
  $("ghost").addEventListener("change", (e) => { state.ghost = e.target.checked; render(); });
  $("apply").addEventListener("click", () => applySettings($("replay-args").value));
  $("replay-args").addEventListener("keydown", (e) => { if (e.key === "Enter") applySettings(e.target.value); });
  document.addEventListener("keydown", (e) => {
    // a focused control (text field, scrubber, button, select) handles its own keys
    if (["INPUT", "BUTTON", "SELECT"].includes(e.target.tagName)) return;
    const s = state.session;
    if (e.key === " ") { e.preventDefault(); $("play").click(); }
    else if (s && e.key === "ArrowRight") seek(s.t[Math.min(state.index + 1, s.t.length - 1)]);
    else if (s && e.key === "ArrowLeft") seek(s.t[Math.max(state.index - 1, 0)]);
  });
  window.addEventListener("resize", () => (state.mode === "live" ? renderLive() : render()));

  // for scripts and the end-to-end test (tests/py/test_viewer.py)
  window.qfView = {
    ready: false,
    error: null,
    mode: () => state.mode,
    // the quaternion (w, x, y, z; w >= 0) each cube is drawn with, from its drawing matrix
    orientations: () => Object.fromEntries(STREAMS.map((s) => [s, cubes[s].quaternion()])),
    statuses: () => Object.fromEntries(STREAMS.map((s) => [s, $("status-" + s).textContent])),
    seek, play, pause,
    playing: () => state.playing,
    time: () => state.time,
    index: () => state.index,
    setSpeed: (x) => {
      state.speed = x;
      const option = [...$("speed").options].find((o) => parseFloat(o.value) === x);
      if (option) $("speed").value = option.value;
    },
    applySettings,
    liveCount: () => (state.live ? state.live.count : 0),
  };

  fetch("/api/session").then((r) => r.json()).then((doc) => {
    state.mode = doc.mode;
    if (doc.mode === "live") startLive(doc);
    else { state.time = doc.t[0]; setSession(doc); }
    window.qfView.ready = true;
  }).catch((err) => {
    window.qfView.error = String(err);
    $("source").textContent = "could not load the session: " + err;
  });
})();
