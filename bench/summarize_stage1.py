#!/usr/bin/env python3
"""Summarises bench/results/stage1/*.json (written by stage1_acceptance.sh) as a Markdown table."""
import json
import os
import sys

out = sys.argv[1] if len(sys.argv) > 1 else "bench/results/stage1"
rows = [line.rstrip("\n").split("\t") for line in open(os.path.join(out, "runs.tsv"))]
print("| model | exit | s | MB | parts | tris | bnd | nm e/v | SI | x-part | TetGen | max dist %diag | RSD max | "
      "mean dist %diag | angles>=25 | <10 | min angle |")
print("|" + "---|" * 17)
for name, model, code, seconds, rss in rows:
    path = os.path.join(out, name + ".json")
    if not os.path.exists(path):
        print(f"| {name} | {code} | {seconds} | {int(rss) // 1024 if rss.isdigit() else '?'} | no report |" + " |" * 12)
        continue
    r = json.load(open(path))
    parts = r["parts"]
    v = [p["verification"] for p in parts]
    q = [p["quality"] for p in parts]
    d = r["total"]["distance_to_source"]["result_to_source"]
    tris = sum(x["triangles"] for x in v)
    angles25 = sum(x["fraction_angles_at_least_25_degrees"] * x["triangles"] for x in q) / max(tris, 1)
    print(f"| {name} | {code} | {float(seconds):.1f} | {int(rss) // 1024} | {len(parts)} | {tris} | "
          f"{sum(x['boundary_edges'] for x in v)} | {sum(x['non_manifold_edges'] for x in v)}/"
          f"{sum(x['non_manifold_vertices'] for x in v)} | {sum(x['self_intersecting_pairs'] for x in v)} | "
          f"{r['total']['intersecting_pairs_between_parts']} | "
          f"{sum(1 for x in v if x.get('tetgen', {}).get('accepted'))}/{len(v)} | "
          f"{100 * d['max_fraction_of_bbox_diagonal']:.3f} | {d['rsd_max']:.3f} | "
          f"{100 * d['mean_fraction_of_bbox_diagonal']:.4f} | {100 * angles25:.2f}% | "
          f"{sum(x['angles_below_10_degrees'] for x in q)} | {min(x['min_angle_degrees'] for x in q):.1f} |")
