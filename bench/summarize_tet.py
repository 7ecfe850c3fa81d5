#!/usr/bin/env python3
"""Summarises bench/tet_acceptance.sh: one row per model (tets, quality, volume agreement, time)
and one per simulation run, as a Markdown table on stdout and in OUT/summary.md."""
import json
import os
import sys

out = sys.argv[1] if len(sys.argv) > 1 else "bench/results/tet"
rows = []
for line in open(os.path.join(out, "runs.tsv")):
    name, model, code, seconds = line.rstrip("\n").split("\t")
    row = {"name": name, "model": model, "exit": int(code), "seconds": float(seconds)}
    path = os.path.join(out, name + ".json")
    if os.path.exists(path):
        r = json.load(open(path))
        t = r.get("total", {}).get("tetrahedralization", {}).get("total")
        if t:
            row.update(parts=t["parts"], tets=t["tetrahedra"], points=t["points"],
                       min_dih=t["min_dihedral_degrees"], max_dih=t["max_dihedral_degrees"],
                       re_p95=t["radius_edge_ratio"]["p95"], re_max=t["radius_edge_ratio"]["max"],
                       vol=t["volume_relative_difference"], nonpos=t["non_positive_tets"],
                       tet_s=r["timings"].get("tetrahedralize", 0.0))
    rows.append(row)

lines = ["| model | exit | parts | tets | dihedral min..max | radius-edge p95 / max | tet vs surface volume | tet s | s per 10k tets | convert s |",
         "|---|---|---|---|---|---|---|---|---|---|"]
ok = 0
for r in rows:
    if "tets" in r:
        ok += r["exit"] == 0 and r["vol"] < 1e-6 and r["nonpos"] == 0
        lines.append("| {name} | {exit} | {parts} | {tets} | {min_dih:.1f}..{max_dih:.1f} | {re_p95:.2f} / {re_max:.1f} | {vol:.1e} | {tet_s:.2f} | {per:.3f} | {seconds:.0f} |".format(
            per=r["tet_s"] / max(r["tets"], 1) * 1e4, **r))
    else:
        lines.append("| {name} | {exit} | - | - | - | - | - | - | - | {seconds:.0f} |".format(**r))
lines.append("")
lines.append("{} of {} models tetrahedralized with the tet/surface volume within 1e-6.".format(ok, len(rows)))
lines.append("")
sims = sorted(f for f in os.listdir(out) if f.startswith("sim_") and f.endswith(".json"))
if sims:
    lines += ["| simulation | tets | steps | ready | min volume ratio | max inverted | s per step | s per step per 10k tets |",
              "|---|---|---|---|---|---|---|---|"]
    for f in sims:
        s = json.load(open(os.path.join(out, f)))
        lines.append("| {} | {} | {} | {} | {:.3f} | {} | {:.3f} | {:.3f} |".format(
            f[4:-5], s["tets"], s["steps_run"], s["simulation_ready"], s["min_volume_ratio"], s["max_inverted_tets"],
            s["seconds_per_step"], s["seconds_per_step"] / s["tets"] * 1e4))
text = "\n".join(lines) + "\n"
open(os.path.join(out, "summary.md"), "w").write(text)
print(text)
