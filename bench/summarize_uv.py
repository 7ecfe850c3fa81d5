#!/usr/bin/env python3
"""Prints the UV fidelity table of bench/uv_compare.sh from its --report files."""
import glob, json, os, sys

folder = sys.argv[1] if len(sys.argv) > 1 else "build/uv_compare"
rows = []
for path in sorted(glob.glob(os.path.join(folder, "*.json"))):
    name, mode = os.path.basename(path)[:-5].rsplit("_", 1)
    with open(path) as f:
        r = json.load(f)
    total = r.get("total", {})
    fid = total.get("uv_fidelity")
    uv_seconds = sum(p.get("uv", {}).get("seconds", 0) for p in r.get("parts", []))
    ready = total.get("simulation_ready")
    if not fid:
        rows.append((name, mode, None, ready, uv_seconds, r.get("timings", {}).get("total", 0)))
        continue
    rows.append((name, mode, fid, ready, uv_seconds, r["timings"]["total"]))


def acceptance(t, ready):
    """Issue 4's acceptance for cut on the transferred surface: what fails, or "met"."""
    x = t["texels"]
    fails = [name for name, failed in (("broken", t["broken_faces"] > 0), ("p99", x["p99"] > 0.5), ("max", x["max"] > 2.0),
                                       ("density", t["density_ratio"]["inside_percent"] < 99.9),
                                       ("flipped", t["flipped_faces"] > 0), ("not ready", not ready)) if failed]
    return ",".join(fails) if fails else "met"


print(f"{'model':32} {'mode':8} {'faces':>7} {'p50':>6} {'p99':>7} {'max':>7} {'broken%':>8} {'dens%':>7} {'flip':>5}"
      f" {'new faces':>9} {'ready':>5} {'uv s':>6} {'total s':>7}  acceptance (cut)")
for name, mode, fid, ready, uv_s, total_s in rows:
    if fid is None:
        print(f"{name:32} {mode:8} {'(no UV figures)':>40} {str(ready):>5} {uv_s:6.2f} {total_s:7.1f}")
        continue
    t = fid["transferred"]
    x = t["texels"]
    print(f"{name:32} {mode:8} {t['faces']:7d} {x['p50']:6.2f} {x['p99']:7.2f} {x['max']:7.1f} {t['broken_faces_percent']:8.3f}"
          f" {t['density_ratio']['inside_percent']:7.2f} {t['flipped_faces']:5d} {fid['created_surface']['faces']:9d}"
          f" {str(ready):>5} {uv_s:6.2f} {total_s:7.1f}  {acceptance(t, ready) if mode == 'cut' else ''}")
