#!/usr/bin/python3
"""Turn hubo_reach's summary.json into the flat benchmark fragment make bench merges.

usage: bench_fragment.py SUMMARY.json OUT.json
"""
import json
import sys

s = json.load(open(sys.argv[1]))
frag = {
    "hubo_reach_targets": s["targets"],
    "hubo_success_rate": s["success_rate"],
    "hubo_baseline_success_rate": s["baseline_success_rate"],
    "hubo_pelvis_opt_us_mean": s["pelvis"]["mean_opt_time_us"],
    "hubo_pelvis_opt_us_max": s["pelvis"]["max_opt_time_us"],
    "hubo_shoulder_shift_m_mean": s["pelvis"]["mean_shoulder_shift_m"],
    "hubo_min_manipulability_mean": s["pelvis"]["mean_min_manipulability"],
    "hubo_baseline_min_manipulability_mean": s["baseline"]["mean_min_manipulability"],
}
json.dump(frag, open(sys.argv[2], "w"), indent=2)
