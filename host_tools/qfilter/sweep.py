# SPDX-License-Identifier: MIT
"""Parameter sweeps of every filter family like thesis §5.2, on both cores.

Families (labels as in the thesis's figures; the C library does the filtering):

* ``PFIR-sym``: spfir with the designed symmetric kernel + the predictor,
  uniform trace weights; predicted steps × trace length (fig 5.4 left).
* ``PFIR-asym``: spfir with the designed truncated asymmetric kernel (order 6 →
  first 5 taps) + the predictor, binomial trace weights (fig 5.4 right).
* ``EPFIR-sym``: the same as PFIR-sym on quaternion components (epfir); each
  row also carries the RMS angle between the two outputs (fig 5.9).
* ``PDES``: des (slerp) α × τ (fig 5.5).
* ``KF-A`` / ``KF+A``: kalman cv / ca, process × measure (fig 5.6).
* ``PKF-A``: kalman cv (process 1e-3, measure 0.1) + the predictor, predicted
  steps × trace (fig 5.7).
* ``1€``: oneeuro min_cutoff × β; ``P1€``: the 1€ filter + the predictor (what a
  1€ user would add to get lag ≤ 0).

Coarse grids by default; ``full=True`` gives the thesis's grids.
"""

from __future__ import annotations

import json
import multiprocessing as mp
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from . import fir_design as qd
from . import metrics as qm

PKF_PROCESS, PKF_MEASURE = 1e-3, 0.1

# which benchmark row (build/bench/bench.json "filter") prices each family
COST_ROW = {"PFIR-sym": "spfir predict=2 trace=5", "PFIR-asym": "spfir predict=2 trace=5",
            "EPFIR-sym": "epfir", "PDES": "des", "KF-A": "kalman", "KF+A": "kalman model=ca",
            "PKF-A": "kalman", "1€": "oneeuro", "P1€": "oneeuro", "none": "none"}


@dataclass
class Job:
    condition: str
    family: str
    p1_name: str
    p1: float
    p2_name: str
    p2: float
    settings: str
    extra: Optional[str] = None  # spherical counterpart of a Euclidean job


def _fmt(v) -> str:
    return f"{v:.6g}"


def _kernel_text(taps) -> str:
    return ",".join(f"{v:.9g}" for v in taps)


def grid(condition: str, kernels: dict, full: bool = False) -> List[Job]:
    """The jobs of one condition; `kernels` from a qf-design Design."""
    if full:
        steps = list(np.arange(0, 3.01, 0.5))
        traces = list(range(5, 51, 5))
        alphas = list(np.round(np.arange(0.1, 0.401, 0.05), 3))
        taus = list(np.arange(0, 3.01, 0.5))
        procs = list(np.geomspace(3e-4, 2e-2, 7))
        meas = list(np.geomspace(1e-2, 1, 7))
        cutoffs = list(np.geomspace(0.1, 10, 7))
        betas = [0.0] + list(np.geomspace(0.1, 100, 7))
        p1e = [(c, b, s) for c in (0.3, 1, 3) for b in (1, 3, 10, 30) for s in (0.5, 1, 1.5, 2)]
    else:
        steps = [0, 1, 2, 3]
        traces = [5, 10, 20, 40]
        alphas = [0.1, 0.2, 0.3, 0.4]
        taus = [0, 1, 2, 3]
        procs = list(np.geomspace(3e-4, 2e-2, 4))
        meas = list(np.geomspace(1e-2, 1, 4))
        cutoffs = [0.3, 1, 3, 10]
        betas = [0, 0.3, 3, 30]
        p1e = [(c, b, s) for c in (0.3, 1, 3) for b in (3, 30) for s in (1, 2)]
    sym = "kernel=" + _kernel_text(kernels["constrained"]["taps"])
    asym = ("kernel=" + _kernel_text(kernels["asymmetric"]["taps"])
            + f" future={kernels['asymmetric']['future']}")
    jobs = []

    def pred(s, n, weights):
        return "" if s == 0 else f" predict={_fmt(s)} trace={n} trace_weights={weights}"

    for s in steps:
        for n in traces:
            jobs.append(Job(condition, "PFIR-sym", "predict", s, "trace", n,
                            f"spfir {sym}" + pred(s, n, "uniform")))
            jobs.append(Job(condition, "PFIR-asym", "predict", s, "trace", n,
                            f"spfir {asym}" + pred(s, n, "binomial")))
            jobs.append(Job(condition, "EPFIR-sym", "predict", s, "trace", n,
                            f"epfir {sym}" + pred(s, n, "uniform"),
                            extra=f"spfir {sym}" + pred(s, n, "uniform")))
            jobs.append(Job(condition, "PKF-A", "predict", s, "trace", n,
                            f"kalman model=cv process={PKF_PROCESS} measure={PKF_MEASURE}"
                            + pred(s, n, "uniform")))
    for a in alphas:
        for t in taus:
            jobs.append(Job(condition, "PDES", "alpha", a, "tau", t,
                            f"des alpha={_fmt(a)} tau={_fmt(t)} interp=slerp"))
    for model, fam in (("cv", "KF-A"), ("ca", "KF+A")):
        for pr in procs:
            for me in meas:
                jobs.append(Job(condition, fam, "process", pr, "measure", me,
                                f"kalman model={model} process={_fmt(pr)} measure={_fmt(me)}"))
    for c in cutoffs:
        for b in betas:
            jobs.append(Job(condition, "1€", "min_cutoff", c, "beta", b,
                            f"oneeuro min_cutoff={_fmt(c)} beta={_fmt(b)}"))
    for c, b, s in p1e:
        jobs.append(Job(condition, "P1€", "min_cutoff", c, "beta", b,
                        f"oneeuro min_cutoff={_fmt(c)} beta={_fmt(b)} predict={_fmt(s)} trace=5"))
    jobs.append(Job(condition, "none", "-", 0, "-", 0, "none"))
    return jobs


# ---- workers -----------------------------------------------------------------------
_CONDITIONS: Dict[str, dict] = {}
_EVALUATORS: Dict[str, qm.Evaluator] = {}


def _init(conditions: Dict[str, dict]) -> None:
    global _CONDITIONS
    _CONDITIONS = conditions
    _EVALUATORS.clear()


def _evaluator(name: str) -> qm.Evaluator:
    if name not in _EVALUATORS:
        c = _CONDITIONS[name]
        _EVALUATORS[name] = qm.Evaluator(c["t_ns"], c["q"], qd.Constraints.from_dict(
            c["constraints"]), c["segment"], c.get("truth"), with_oracle=True)
    return _EVALUATORS[name]


def _run(job: Job) -> dict:
    ev = _evaluator(job.condition)
    st, qo = qm.run_chain(job.settings, ev.t_ns, ev.q)
    row = {"condition": job.condition, "family": job.family, "p1_name": job.p1_name,
           "p1": float(job.p1), "p2_name": job.p2_name, "p2": float(job.p2),
           "settings": job.settings}
    row.update(ev.metrics(st, qo))
    if job.extra:
        st2, qs = qm.run_chain(job.extra, ev.t_ns, ev.q)
        ok = (st == qm.STATUS_OK) & (st2 == qm.STATUS_OK) & ev.valid
        row["sph_eucl_diff_deg"] = qm.rms_deg(qo, qs, ok)
        row["sph_overshoot_deg"] = qm.rms_deg(qs, np.nan_to_num(ev.ideal), ok & ev.ideal_ok)
    return row


def run(jobs: Sequence[Job], conditions: Dict[str, dict], workers: int = 2,
        progress: bool = True) -> List[dict]:
    """All jobs on `workers` processes (a tqdm bar per sweep)."""
    from tqdm import tqdm

    rows = []
    if workers <= 1:
        _init(conditions)
        for j in tqdm(jobs, disable=not progress, desc="sweep", unit="run"):
            rows.append(_run(j))
        return rows
    ctx = mp.get_context("fork")
    with ctx.Pool(workers, initializer=_init, initargs=(conditions,)) as pool:
        # chunks of one condition keep each worker's evaluator cache warm
        for r in tqdm(pool.imap(_run, jobs, chunksize=4), total=len(jobs),
                      disable=not progress, desc="sweep", unit="run"):
            rows.append(r)
    return rows


def load_costs(bench_json: Path) -> Dict[str, float]:
    """family label -> ns/sample from build/bench/bench.json ({} if absent)."""
    if not bench_json.is_file():
        return {}
    rows = {r["filter"]: r for r in json.loads(bench_json.read_text()).get("filters", [])}
    return {fam: rows[name]["ns_per_sample"] for fam, name in COST_ROW.items() if name in rows}
