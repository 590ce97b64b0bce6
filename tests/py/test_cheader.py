# SPDX-License-Identifier: MIT
"""The typed settings constants of qf-design's and qf-tune's headers
(qfilter.cheader): compiled with cc against the library, each equals, byte
for byte, what qf_config_parse makes of the same settings text (guard folded
in, as qf_chain_init does), and the typed API run with it gives the chain's
outputs bit for bit."""
import os
import subprocess
from pathlib import Path

import pytest

from conftest import ROOT
from qfilter import cheader

BUILD = Path(os.environ.get("QF_BUILD", ROOT / "build"))

SETTINGS = [
    "none max_gap_ms=100",
    "spfir kernel=1,4,6,4,1 predict=2 trace=5",
    "spfir binomial=6 future=1 max_jump=1",
    "epfir binomial=4 unit_tolerance=0.02",
    "des alpha=0.3 tau=1 interp=lerp",
    "kalman model=ca process=0.001 measure=0.1 tau=0.5",
    "oneeuro min_cutoff=1 beta=0.5 d_cutoff=2 predict=1 trace=7 trace_weights=uniform",
    "adaptive",
    "adaptive knots=0.1,0.5,1,2 weights0=1,0.5 weights1=1,1 weights2=0.5,0.5 weights3=1,0 speed_window=1",
]

MAIN = r"""
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "qfilter/qfilter.h"
#include "typed.h"

int main(void)
{
    static qf_config c;
    static qf_chain ch;
    static qf_@F@ f;
#if QF_T_PREDICT
    static qf_predict p;
#endif
    if (qf_config_defaults(&c, QF_FILTER_NONE) || qf_config_parse(&c, TEXT, NULL)) return 1;
    if (c.family != QF_T_FAMILY || c.predict != QF_T_PREDICT) return 2;
    qf_@F@_settings parsed = c.s.@F@;
    parsed.guard = c.guard; /* what qf_chain_init does */
    if (memcmp(&parsed, &qf_t_@F@_settings, sizeof parsed)) return 3;
#if QF_T_PREDICT
    if (memcmp(&c.predictor, &qf_t_predict_settings, sizeof c.predictor)) return 4;
    if (qf_predict_init(&p, &qf_t_predict_settings)) return 5;
#endif
    if (qf_chain_init(&ch, &c) || qf_@F@_init(&f, &qf_t_@F@_settings)) return 6;
    int steps = 0;
    for (int k = 0; k < 400; k++) {
        float a = 0.004f * (float)k * (float)(k % 50) / 10.0f;
        qf_sample s = {1000 + 8333333LL * k, {cosf(a), sinf(a), 0.3f * sinf(a), 0}, {a, 0, 0},
                       QF_SAMPLE_POSITION};
        float n = sqrtf(s.q.w * s.q.w + s.q.x * s.q.x + s.q.y * s.q.y);
        s.q.w /= n, s.q.x /= n, s.q.y /= n;
        qf_pose o1, o2;
        qf_status s1 = qf_chain_step(&ch, &s, &o1);
        qf_status s2 = qf_@F@_step(&f, &s, &o2);
#if QF_T_PREDICT
        if (s2 != QF_ERR_NULL && s2 != QF_ERR_PARAM) s2 = qf_predict_step(&p, s2, &o2, &o2);
#endif
        if (s1 != s2 || memcmp(&o1, &o2, sizeof o1)) return 7;
        steps += s1 == QF_OK;
    }
    printf("%d ok steps\n", steps);
    return steps > 0 ? 0 : 8;
}
"""


@pytest.mark.skipif(not (BUILD / "libqfilter.a").exists(), reason="build/libqfilter.a not built")
@pytest.mark.parametrize("text", SETTINGS)
def test_typed_constant_is_the_parsed_settings(tmp_path, text):
    fam = text.split()[0]
    (tmp_path / "typed.h").write_text(cheader.initialisers(text, "qf_t"))
    src = tmp_path / "main.c"
    src.write_text(MAIN.replace("@F@", fam).replace("TEXT", '"' + text + '"'))
    exe = tmp_path / "main"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror",
                    "-ffp-contract=off", "-fno-math-errno", f"-I{ROOT / 'include'}",
                    f"-I{tmp_path}", str(src), str(BUILD / "libqfilter.a"), "-lm", "-o", str(exe)],
                   check=True)
    res = subprocess.run([str(exe)], capture_output=True, text=True)
    assert res.returncode == 0, (res.returncode, (tmp_path / "typed.h").read_text())
    assert int(res.stdout.split()[0]) > 100  # filtered, not only warm-up or rejects


def test_the_mirrors_know_a_changed_layout():
    # the import-time check: the ctypes qf_config has the library's size
    import ctypes as C

    assert C.sizeof(cheader.Config) == cheader.qb.lib.qf_config_sizeof()
