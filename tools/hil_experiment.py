"""The humanoid's debris experiment in tools/hil (issue 9, docs/humanoid.md §8).

A scenario with an [experiment] section (kind = hubo_debris) is not one run but 2·piles runs:
for each pile p the scene's [debris] seed becomes seed + p, the world is built and the debris
settled once natively (`armsim --dump-objects`, the same code and calls as the run, so the
settled pile is bit-identical), tools/hubo_targets.py picks reaches_per_pile grasp targets on it,
and the pile runs twice, [body] pelvis = fixed (the baseline) and = optimise. After the batch the
runs' ctl.json "body" results are merged into the experiment's report.json.
"""
import json
import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hubo_targets  # noqa: E402


def _sections(text):
    out, cur = {}, None
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("[") and s.endswith("]"):
            cur = s[1:-1]
            out.setdefault(cur, {})
        elif cur and "=" in s and not s.startswith(("#", ";")):
            k, v = s.split("=", 1)
            out[cur][k.strip()] = v.split(";")[0].strip()
    return out


def _strip_section(text, name):
    out, skip = [], False
    for line in text.splitlines(True):
        s = line.strip()
        if s.startswith("[") and s.endswith("]"):
            skip = s[1:-1] == name
        if not skip:
            out.append(line)
    return "".join(out)


def _set(text, section, key, value):
    """Replaces key in [section] (which must exist)."""
    out, cur, done = [], None, False
    for line in text.splitlines(True):
        s = line.strip()
        if s.startswith("[") and s.endswith("]"):
            cur = s[1:-1]
        elif cur == section and "=" in s and s.split("=", 1)[0].strip() == key and not done:
            line = "%s = %s\n" % (key, value)
            done = True
        out.append(line)
    if not done:
        raise ValueError("[%s] %s not found" % (section, key))
    return "".join(out)


def _run_like(secs, name, die):
    """hubo_reach --singular-targets' view of the run: FCC/OA's proximity margin + band (the clearance every
    link keeps from the torso), the final line's speed and the path scaling's velocity fraction, from the
    scenario's [controller_set] over its controller file, and its whole-body controller's [reach]."""
    sc = secs.get("scenario", {})
    try:
        ctl = _sections(open(sc["controller"], encoding="utf-8").read())
        body = _sections(open(secs["body"]["controller"], encoding="utf-8").read())
    except (KeyError, OSError) as e:
        die("%s: targets = singular needs [scenario] controller and [body] controller: %s" % (name, e), 2)
    cs = secs.get("controller_set", {})

    def val(sec, key):
        v = cs.get("%s.%s" % (sec, key), ctl.get(sec, {}).get(key))
        if v is None:
            die("%s: %s.%s: neither in [controller_set] nor in %s" % (name, sec, key, sc["controller"]), 2)
        return float(v)

    clearance = val("fcc_oa", "proximity_margin_m") + val("fcc_oa", "proximity_band_m")
    return ["--clearance", repr(clearance), "--approach-speed", body["reach"]["approach_speed_m_s"],
            "--velocity-frac", repr(val("limits", "velocity_frac"))]


def is_experiment(text):
    return "experiment" in _sections(text)


def expand(text, name, work, build, sim_bin, die):
    """The pile runs of an experiment scenario: a list of (run_name, scenario_text, meta)."""
    secs = _sections(text)
    ex = secs["experiment"]
    if ex.get("kind") != "hubo_debris":
        die("%s: [experiment] kind = %s: only hubo_debris is known" % (name, ex.get("kind")), 2)
    try:
        piles = int(ex["piles"])
        per = int(ex["reaches_per_pile"])
        seed = int(ex["seed"])
        standoff = float(ex["standoff_m"])
        tmin = math.radians(float(ex["tilt_min_deg"]))
        tmax = math.radians(float(ex["tilt_max_deg"]))
    except (KeyError, ValueError) as e:
        die("%s: [experiment]: %s missing or not a number" % (name, e), 2)
    kind = ex.get("targets", "grasp")
    if kind not in ("grasp", "singular"):
        die("%s: [experiment] targets = %s: grasp or singular" % (name, kind), 2)
    if not (1 <= piles <= 100 and 1 <= per <= 32):
        die("%s: [experiment] piles must be 1..100 and reaches_per_pile 1..32" % name, 2)
    scene_path = secs.get("scenario", {}).get("scene")
    if not scene_path or not os.path.isfile(scene_path):
        die("%s: [scenario] scene: no such file %s" % (name, scene_path), 2)
    scene_text = open(scene_path, encoding="utf-8").read()
    base = _strip_section(text, "experiment")
    run_like = _run_like(secs, name, die) if kind == "singular" else []
    runs = []
    for p in range(piles):
        pdir = os.path.join(work, "%s-pile%02d" % (name, p + 1))
        os.makedirs(pdir, exist_ok=True)
        sc = os.path.join(pdir, "scene.ini")
        with open(sc, "w") as fh:
            fh.write(_set(scene_text, "debris", "seed", str(seed + p)))
        ptext = _set(base, "scenario", "scene", sc)
        probe = os.path.join(pdir, "probe.ini")
        with open(probe, "w") as fh:
            fh.write(ptext)
        dump = os.path.join(pdir, "objects.json")
        r = subprocess.run([sim_bin, "--scenario", probe, "--dump-objects", dump], capture_output=True, text=True)
        if r.returncode != 0:
            die("%s pile %d: armsim --dump-objects failed: %s" % (name, p + 1, r.stderr.strip()[-300:]))
        if kind == "singular":
            # the singularity version (issue 19): targets the arm alone reaches from the nominal pelvis
            # whose reach ends near the inescapable stretch (tools/hubo_reach --singular-targets checks
            # each before the run: joint limits, measure, a kinematic arm-alone reach at the run's
            # approach speed and velocity fraction, every link clear of the torso by FCC/OA's margin +
            # band all along, computed as the controller does). Fixed before any result: the criteria
            # come from the scenario's files only.
            r = subprocess.run([os.path.join(build, "bin", "hubo_reach"), "--singular-targets", str(per), "--seed",
                                str(seed), "--pile", str(p)] + run_like, capture_output=True, text=True)
            if r.returncode != 0:
                die("%s pile %d: hubo_reach --singular-targets failed: %s" % (name, p + 1, r.stderr.strip()[-300:]))
            reach_text = r.stdout
            targets = [{"section": k, **v} for k, v in _sections(reach_text).items()]
        else:
            try:
                targets = hubo_targets.make_targets(json.load(open(dump)), seed, p, per, standoff, tmin, tmax)
            except ValueError as e:
                die("%s pile %d: %s" % (name, p + 1, e))
            reach_text = hubo_targets.sections(targets)
        with open(os.path.join(pdir, "targets.json"), "w") as fh:
            json.dump(targets, fh, indent=1)
        for mode in ("fixed", "optimise"):
            rt = _set(ptext, "body", "pelvis", mode) + "\n" + reach_text
            runs.append(("%s-pile%02d-%s" % (name, p + 1, "baseline" if mode == "fixed" else "pelvis"), rt,
                         {"pile": p + 1, "pelvis": mode, "seed": seed + p, "objects": dump, "targets": kind}))
    return runs


def _counts(reaches):
    c = {"ok": 0, "singular": 0, "failed": 0}
    for r in reaches:
        c[r["outcome"]] += 1
    return c


def aggregate(name, members, transport, out_dir):
    """The experiment's report.json from its pile runs' reports and ctl.json files."""
    by = {"fixed": [], "optimise": []}
    common = {"optimise": [], "fixed": []}
    piles = []
    for m in members:
        ctl = json.load(open(os.path.join(m["dir"], "ctl.json"))) if os.path.exists(
            os.path.join(m["dir"], "ctl.json")) else {}
        body = ctl.get("body", {})
        reaches = body.get("reaches", [])
        last = [f for f in (m["report"].get("faults") or []) if f.get("severity", 1) > 0]
        for r in reaches:
            r["pile"] = m["meta"]["pile"]
            if not r["run"] and r["reason"] == "not run":
                # the run itself ended before this reach (armctl stops on some faults, or the scenario's timeout)
                r["reason"] = "not run: the run ended first (status %s%s)" % (
                    m["report"].get("status"), "; last fault: " + last[-1].get("text", "")[:80] if last else "")
        by[m["meta"]["pelvis"]] += reaches
        common[m["meta"]["pelvis"]].append(m["report"])
        piles.append({"run": m["name"], "pile": m["meta"]["pile"], "pelvis": m["meta"]["pelvis"],
                      "status": m["report"].get("status"), "reaches": len(reaches), "counts": _counts(reaches)})
    n = len(by["optimise"])
    co, cf = _counts(by["optimise"]), _counts(by["fixed"])
    reps = common["optimise"]

    def vals(k):
        return [r[k] for r in reps if r.get(k) is not None]

    moved = [r for r in by["optimise"] if r["pelvis_moved"]]
    opt_t = [r["opt_time_us"] for r in by["optimise"] if r["pelvis_moved"] or r["opt_time_us"] > 0]
    ev = {}
    for r in reps:
        for k, v in (r.get("singularity_events") or {}).items():
            ev[k] = ev.get(k, 0) + v
    share, cyc = {}, 0
    for r in reps:
        c = r.get("cycles") or 0
        cyc += c
        for k, v in (r.get("strategy_share") or {}).items():
            share[k] = share.get(k, 0) + v * c
    rms = vals("path_rms_mm")
    rep = {
        "scenario": name,
        "run": name,
        "kind": "hubo_debris",
        "status": "completed" if all(p["status"] in ("completed",) for p in piles) else "incomplete",
        "targets": n,
        "success_rate": co["ok"] / n if n else None,
        "baseline_success_rate": cf["ok"] / len(by["fixed"]) if by["fixed"] else None,
        "outcomes": {"pelvis": co, "baseline": cf},
        "min_manipulability_mean": {k: (sum(r["min_manipulability"] for r in v) / len(v) if v else None)
                                    for k, v in (("pelvis", by["optimise"]), ("baseline", by["fixed"]))},
        "pelvis_moved": len(moved),
        "shoulder_shift_mean_m": sum(r["shoulder_shift_m"] for r in moved) / len(moved) if moved else 0.0,
        "shoulder_shift_max_m": max([r["shoulder_shift_m"] for r in moved] or [0.0]),
        "pelvis_track_max_m": max([r["pelvis_track_max_m"] for r in by["optimise"]] or [0.0]),
        "opt_time_us_mean": sum(opt_t) / len(opt_t) if opt_t else None,
        "opt_time_us_max": max(opt_t) if opt_t else None,
        # the common keys over the pelvis runs
        "path_rms_mm": math.sqrt(sum(x * x for x in rms) / len(rms)) if rms else None,
        "path_max_mm": max(vals("path_max_mm") or [0.0]) if rms else None,
        "orientation_max_deg": max(vals("orientation_max_deg")) if vals("orientation_max_deg") else None,
        "duration_s": sum(vals("duration_s")),
        "cycles": sum(vals("cycles")),
        "overruns": sum(vals("overruns")),
        "jitter_p99_us": max(vals("jitter_p99_us")) if vals("jitter_p99_us") else None,
        "max_joint_velocity_ratio": max(vals("max_joint_velocity_ratio")) if vals("max_joint_velocity_ratio") else None,
        "min_joint_limit_margin_rad": min(vals("min_joint_limit_margin_rad"))
        if vals("min_joint_limit_margin_rad") else None,
        "min_manipulability": min(vals("min_manipulability")) if vals("min_manipulability") else None,
        "singularity_events": ev,
        "strategy_share": {k: v / cyc for k, v in share.items()} if cyc else {},
        "can_bus_load": (sum(vals("can_bus_load")) / len(vals("can_bus_load"))) if vals("can_bus_load") else None,
        "can_transport": transport,
        "faults": [dict(f, run=r["run"]) for r in reps for f in (r.get("faults") or [])],
        "timing_note": reps[0].get("timing_note") if reps else None,
        "piles": piles,
        "reaches": {"pelvis": by["optimise"], "baseline": by["fixed"]},
    }
    # issue 19: what separates the claims (reaching without singularity vs reaching further)
    kind = members[0]["meta"].get("targets", "grasp") if members else "grasp"
    nb = len(by["fixed"])
    rep["result"] = "singularity" if kind == "singular" else "reach_extension"
    rep["targets_kind"] = kind
    not_run = [dict(pile=r["pile"], reach=r["reach"], pelvis=k, reason=r["reason"])
               for k, v in (("optimise", by["optimise"]), ("fixed", by["fixed"])) for r in v if not r["run"]]
    rep["targets_not_run"] = len(not_run)
    rep["not_run"] = not_run
    rep["singular_rate"] = co["singular"] / n if n else None
    rep["failed_rate"] = co["failed"] / n if n else None
    rep["baseline_singular_rate"] = cf["singular"] / nb if nb else None
    # a failed reach that came near the inescapable singularity in either attempt (cycles under the upper-arm threshold:
    # for these targets the stall at the elbow's stretch limit, which is the singularity) failed BY the
    # singularity; one that failed without coming near it (a wrist limit, a fault, a refusal) is counted
    # as not reached for another reason
    def near_fail(x):
        return x["outcome"] == "failed" and x["run"] and (
            x.get("inescapable_cycles", 0) > 0 or x.get("first_inescapable_cycles", 0) > 0)

    rep["baseline_failed_at_singularity"] = sum(1 for x in by["fixed"] if near_fail(x))
    rep["baseline_unreachable_rate"] = (sum(1 for x in by["fixed"] if x["outcome"] == "failed" and not near_fail(x))
                                        / nb if nb else None)
    rep["baseline_singular_or_failed_at_singularity_rate"] = ((cf["singular"] + rep["baseline_failed_at_singularity"])
                                                              / nb if nb else None)
    rep["recoveries"] = sum(1 for v in by.values() for r in v if r.get("fault_recovered"))
    rep["react_moves"] = sum(r.get("react_moves", 0) for r in by["optimise"])
    rep["near_cycles"] = {k: {c: sum((r.get("near_cycles") or {}).get(c, 0) for r in v)
                              for c in ("escapable", "inescapable", "any")}
                          for k, v in (("pelvis", by["optimise"]), ("baseline", by["fixed"]))}
    pt = {}
    for k, v in (("pelvis", by["optimise"]), ("baseline", by["fixed"])):
        for r in v:
            e = pt.setdefault((r["pile"], r["reach"]), {"pile": r["pile"], "reach": r["reach"]})
            e[k] = {"outcome": r["outcome"], "run": r["run"], "reason": r["reason"],
                    "min_upper_arm_m3": r["min_upper_arm_m3"], "near_cycles": r.get("near_cycles"),
                    "r_target_m": r["r_target_m"], "r_final_m": r["r_final_m"], "pelvis_moved": r["pelvis_moved"],
                    "react_moves": r.get("react_moves", 0)}
    rep["per_target"] = [pt[k] for k in sorted(pt)]
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "report.json"), "w") as fh:
        json.dump(rep, fh, indent=2)
    plot(rep, os.path.join(out_dir, "plots"))
    return rep


def plot(rep, plot_dir):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    os.makedirs(plot_dir, exist_ok=True)
    fig, ax = plt.subplots(1, 3, figsize=(14, 4.2))
    labels = ["ok", "singular", "failed"]
    xb = range(3)
    for off, key, col in ((-0.2, "baseline", "tab:gray"), (0.2, "pelvis", "tab:blue")):
        c = rep["outcomes"][key]
        ax[0].bar([x + off for x in xb], [c[l] for l in labels], 0.4, label=key, color=col)
    ax[0].set_xticks(list(xb))
    ax[0].set_xticklabels(["reached, no singularity", "through a singularity", "failed"], fontsize=8)
    ax[0].set_ylabel("targets")
    ax[0].set_title("hubo_debris (HIL): success %.2f vs baseline %.2f" %
                    (rep["success_rate"] or 0, rep["baseline_success_rate"] or 0), fontsize=9)
    ax[0].legend()
    for key, col, mk in (("baseline", "tab:gray", "x"), ("pelvis", "tab:blue", "o")):
        rs = [r for r in rep["reaches"][key] if r["run"]]  # "not run" (a fault ended its pile) has no measures
        ax[1].scatter([r["r_target_m"] for r in rs], [r["min_upper_arm_m3"] for r in rs], c=col, marker=mk, s=18,
                      label=key)
    ax[1].set_xlabel("shoulder-wrist distance of the target at the nominal pelvis (m)")
    ax[1].set_ylabel("min upper-arm measure along the reach (m³)")
    ax[1].legend(fontsize=8)
    rs = [r for r in rep["reaches"]["pelvis"] if r["pelvis_moved"]]
    ax[2].hist([r["shoulder_shift_m"] * 100 for r in rs] or [0], bins=15, color="tab:blue")
    ax[2].set_xlabel("shoulder displacement by the pelvis (cm)")
    ax[2].set_ylabel("reaches")
    ax[2].set_title("pelvis moved for %d of %d targets" % (len(rs), rep["targets"]), fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(plot_dir, "hubo_debris.png"), dpi=90)
    plt.close(fig)
