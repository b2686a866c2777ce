#!/usr/bin/env python3
"""The checks of tests/system/install_example.sh on what the installed programs wrote.

  install_example_checks.py sim WORK    teleop sim --plugin: spring at its defaults equals
                                        p_d, another stiffness does not, the triangle delay
                                        and Theorem 1's verdict are in the summary
  install_example_checks.py rms WORK    prints teleop sim's spring rms tracking error (%.6f)
  install_example_checks.py run WORK    teleop run --plugin equals teleop sim within 3 %

Each prints "ok: ..." or "FAIL: ..." lines and exits 1 on any failure.
"""

import json
import math
import sys


def load(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def check_sim(w):
    s = load(w + "/sim/summary.json")
    s20 = load(w + "/sim20/summary.json")
    sc = load(w + "/sim/scenario.json")
    bad = []
    c = s["controllers"]
    if set(c) != {"p_d", "spring"}:
        bad.append("controllers %s" % sorted(c))
        return bad, ""
    for k, v in c["p_d"].items():
        if k != "wall_time_s" and v != c["spring"][k]:
            bad.append("spring %s %r != p_d %r" % (k, c["spring"][k], v))
    r = s20["controllers"]["spring"]["rms_tracking_error"]
    if not (math.isfinite(r) and abs(r - c["spring"]["rms_tracking_error"]) > 1e-3):
        bad.append("stiffness 20 gives rms %r, the default %r" % (r, c["spring"]["rms_tracking_error"]))
    st = s["stability"]["spring"]["forward"]
    if st["satisfied"] or "no bound" not in st.get("reason", "") or st["d_max"] != 0.25:
        bad.append("stability.spring.forward %r" % st)
    if sc["delay"]["forward"]["type"] != "triangle":
        bad.append("scenario delay %r" % sc["delay"])
    ok = "spring == p_d at stiffness = kb; rms %.6f (default) vs %.6f (stiffness 20)" % (
        c["spring"]["rms_tracking_error"], r)
    return bad, ok


def check_run(w):
    try:
        run = load(w + "/run/summary.json")
        lead = load(w + "/run/leader.json")
    except (OSError, ValueError) as e:
        return ["no results: %s" % e], ""
    sim = load(w + "/sim/summary.json")["controllers"]["spring"]
    bad = []
    if list(run["controllers"]) != ["spring"]:
        bad.append("controllers %s" % list(run["controllers"]))
    if lead.get("controller") != "spring":
        bad.append("leader.json controller %r" % lead.get("controller"))
    r, s = run["controllers"]["spring"]["rms_tracking_error"], sim["rms_tracking_error"]
    # The distributed run equals the batch run (docs/runtime.md); 3 %, as the paper-run test.
    if not abs(r - s) <= 0.03 * s:
        bad.append("rms_tracking_error %.6f vs teleop sim %.6f" % (r, s))
    return bad, "teleop run spring rms %.6f, teleop sim %.6f" % (r, s)


def main(argv):
    if len(argv) != 3 or argv[1] not in ("sim", "rms", "run"):
        print(__doc__, file=sys.stderr)
        return 2
    what, w = argv[1], argv[2]
    if what == "rms":
        print("%.6f" % load(w + "/sim/summary.json")["controllers"]["spring"]["rms_tracking_error"])
        return 0
    bad, ok = check_sim(w) if what == "sim" else check_run(w)
    for b in bad:
        print("FAIL: teleop %s: %s" % (what, b))
    if not bad:
        print("ok:", ok)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
