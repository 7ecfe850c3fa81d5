#!/usr/bin/env python3
"""Summary of bench/run_all.sh: reads the raw runs in OUT and writes RESULTS/summary.md,
RESULTS/summary.json and the scaling plots (matplotlib, Debian python3-matplotlib).

    bench/summarize_all.py OUT RESULTS [README.md]

With README.md, the text between its how-it-compares markers is replaced by the generated section.
"""
import glob
import json
import math
import os
import re
import sys

OUT, RESULTS = sys.argv[1], sys.argv[2]


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def time_file(path):
    """Exit code, wall seconds and peak resident MiB from /usr/bin/time -v output."""
    out = {"exit": None, "seconds": None, "peak_mib": None}
    try:
        text = open(path).read()
    except OSError:
        return out
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", text)
    if m:
        out["peak_mib"] = int(m.group(1)) / 1024
    m = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", text)
    if m:
        s = 0.0
        for part in m.group(1).split(":"):
            s = s * 60 + float(part)
        out["seconds"] = s
    m = re.search(r"exit_code: (\d+)", text)
    if m:
        out["exit"] = int(m.group(1))
    return out


def get(d, *keys, default=None):
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return default
        d = d[k]
    return d


def surface_figures(report):
    """The figures every tool is compared by, from a convert --report or a check --report."""
    if not report:
        return None
    parts = report.get("parts", [])
    total = report.get("total", {})
    v = [p.get("verification", {}) for p in parts]
    q = [p.get("quality", {}) for p in parts]
    fid = total.get("uv_fidelity")
    angles25 = [x.get("fraction_angles_at_least_25_degrees") for x in q if x.get("fraction_angles_at_least_25_degrees") is not None]
    tris = [x.get("triangles", 0) for x in q]
    return {
        "triangles": total.get("triangles"),
        "parts": len(parts),
        "boundary_edges": sum(x.get("boundary_edges", 0) for x in v),
        "non_manifold": sum(x.get("non_manifold_edges", 0) + x.get("non_manifold_vertices", 0) for x in v),
        "self_intersecting_pairs": sum(x.get("self_intersecting_pairs", 0) for x in v),
        "intersecting_pairs_between_parts": total.get("intersecting_pairs_between_parts", 0),
        "tetgen_ok": all(get(x, "tetgen", "accepted", default=False) for x in v) if v else False,
        "simulation_ready": bool(total.get("simulation_ready")),
        "distance_max_percent": 100 * get(total, "distance_to_source", "result_to_source", "max_fraction_of_bbox_diagonal", default=float("nan")),
        "distance_mean_percent": 100 * get(total, "distance_to_source", "result_to_source", "mean_fraction_of_bbox_diagonal", default=float("nan")),
        "rsd_max": get(total, "distance_to_source", "result_to_source", "rsd_max"),
        "min_angle": min((x.get("min_angle_degrees", 180) for x in q), default=None),
        "angles_at_least_25_percent": 100 * sum(a * t for a, t in zip(angles25, tris)) / max(sum(tris), 1) if angles25 else None,
        "uv": uv_figures(fid),
    }


def uv_figures(fid):
    if not fid:
        return None
    t = fid["transferred"]
    return {"p99": t["texels"]["p99"], "max": t["texels"]["max"], "broken_percent": t["broken_faces_percent"],
            "density_inside_percent": t["density_ratio"]["inside_percent"], "faces": t["faces"]}


def inspect_figures(j):
    if not j:
        return None
    t = j["total"]
    return {"triangles": t.get("triangles"), "parts": t.get("parts"), "boundary_edges": t.get("boundary_edges"),
            "non_manifold": t.get("non_manifold_edges", 0) + t.get("non_manifold_vertices", 0),
            "self_intersecting_pairs": t.get("self_intersecting_pairs"),
            "intersecting_pairs_between_parts": t.get("intersecting_pairs_with_other_parts"),
            "inconsistent_edges": t.get("inconsistently_oriented_edges"), "degenerate": t.get("degenerate_triangles"),
            "uv_islands": get(t, "uv", "islands"), "faces_without_uv": get(t, "uv", "faces_without_uv")}


names = sorted({os.path.basename(p)[: -len(".inspect.json")] for p in glob.glob(os.path.join(OUT, "*.inspect.json"))})
models = []
for name in names:
    m = {"name": name, "inspect": inspect_figures(load(os.path.join(OUT, name + ".inspect.json")))}
    report = load(os.path.join(OUT, name + ".simready.json"))
    m["simready"] = surface_figures(report)
    m["simready_run"] = time_file(os.path.join(OUT, name + ".simready.time"))
    if report:
        m["timings"] = report.get("timings", {})
        t = m["timings"]
        # The conversion itself, without the measuring (distance to the source) simready adds.
        m["algorithm_seconds"] = t.get("total", 0) - t.get("distance", 0)
        comp = get(report, "total", "uv_comparison", default={})
        m["uv_modes"] = {"cut": m["simready"]["uv"], "island": uv_figures(comp.get("island")), "nearest": uv_figures(comp.get("nearest"))}
    high = load(os.path.join(OUT, name + ".high.json"))
    if high:
        m["high"] = surface_figures(high)
        m["high_run"] = time_file(os.path.join(OUT, name + ".high.time"))
        m["high"]["resolution"] = get(high, "options", "resolution")
    for peer in ("cgal", "blender"):
        run = time_file(os.path.join(OUT, f"{name}.{peer}.time"))
        if run["exit"] is None:
            continue
        tool = load(os.path.join(OUT, f"{name}.{peer}.json"))
        entry = {"run": run, "tool": tool, "algorithm_seconds": (tool or {}).get("seconds"),
                 "check": surface_figures(load(os.path.join(OUT, f"{name}.{peer}.check.json")))}
        m[peer] = entry
    models.append(m)


def scaling(kind, values):
    rows = []
    for v in values:
        r = load(os.path.join(OUT, f"scaling.{kind}{v}.json"))
        run = time_file(os.path.join(OUT, f"scaling.{kind}{v}.time"))
        if not r:
            continue
        rows.append({kind: v, "input_triangles": sum(p.get("source_triangles", 0) for p in r.get("parts", [])),
                     "output_triangles": get(r, "total", "triangles"), "seconds": get(r, "timings", "total"),
                     "wall_seconds": run["seconds"], "peak_mib": run["peak_mib"], "timings": r.get("timings", {}),
                     "voxels": sum(p.get("active_voxels", 0) for p in r.get("parts", []))})
    return rows


def fit(xs, ys):
    """Exponent a of y ~ c x^a by least squares in log-log."""
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys) if x and y and x > 0 and y > 0]
    if len(pts) < 2:
        return None
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx if sxx > 0 else None


res_rows = scaling("res", [128, 256, 512])
input_rows = scaling("input", [0, 1, 2, 3, 4])
fits = {
    "seconds_vs_resolution": fit([r["res"] for r in res_rows], [r["seconds"] for r in res_rows]),
    "peak_memory_vs_resolution": fit([r["res"] for r in res_rows], [r["peak_mib"] for r in res_rows]),
    "seconds_vs_input_triangles": fit([r["input_triangles"] for r in input_rows], [r["seconds"] for r in input_rows]),
    "peak_memory_vs_input_triangles": fit([r["input_triangles"] for r in input_rows], [r["peak_mib"] for r in input_rows]),
    # Between the two largest inputs, where the fixed costs no longer hide the growth.
    "seconds_vs_input_triangles_largest": fit([r["input_triangles"] for r in input_rows[-2:]], [r["seconds"] for r in input_rows[-2:]]),
    "peak_memory_vs_input_triangles_largest": fit([r["input_triangles"] for r in input_rows[-2:]], [r["peak_mib"] for r in input_rows[-2:]]),
}

machine = {}
try:
    for line in open(os.path.join(OUT, "machine.txt")):
        k, _, v = line.partition(":")
        machine[k.strip()] = v.strip()
except OSError:
    pass

os.makedirs(RESULTS, exist_ok=True)
summary = {"machine": machine, "models": models, "scaling": {"resolution": res_rows, "input": input_rows, "fits": fits}}
with open(os.path.join(RESULTS, "summary.json"), "w") as f:
    json.dump(summary, f, indent=1, default=str)

plots = []
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for rows, key, label, fname in ((res_rows, "res", "voxels along the longest side", "scaling_resolution.png"),
                                    (input_rows, "input_triangles", "input triangles", "scaling_input.png")):
        if len(rows) < 2:
            continue
        xs = [r[key] for r in rows]
        fig, ax1 = plt.subplots(figsize=(6, 4), dpi=110)
        ax1.loglog(xs, [r["seconds"] for r in rows], "o-", color="tab:blue", label="time (s)")
        ax1.set_xlabel(label)
        ax1.set_ylabel("convert time (s)", color="tab:blue")
        ax2 = ax1.twinx()
        ax2.loglog(xs, [r["peak_mib"] for r in rows], "s--", color="tab:red", label="peak memory (MiB)")
        ax2.set_ylabel("peak memory (MiB)", color="tab:red")
        ax1.set_title("simready convert on %s" % os.path.basename(machine.get("scaling_model", "spot")))
        fig.tight_layout()
        fig.savefig(os.path.join(RESULTS, fname))
        plt.close(fig)
        plots.append(fname)
except ImportError:
    print("summarize_all: matplotlib missing (apt-get install python3-matplotlib): no plots", file=sys.stderr)


def f(x, fmt="{:.2f}", none="–"):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return none
    return fmt.format(x)


def yes(x):
    return "yes" if x else "**no**"


lines = ["# simready benchmark summary", "",
         "Produced by `bench/run_all.sh` (raw runs in `%s`); machine: %s; %s; %s; simready %s; Blender: %s." %
         (OUT, machine.get("machine", "?"), machine.get("os", "?"), machine.get("date", "?"), machine.get("simready", "?"),
          machine.get("blender", "?")), "",
         "## simready at default settings (`convert --uv-compare`)", "",
         "Input defects from `simready inspect` (boundary edges / non-manifold edges+vertices / self-intersecting pairs / "
         "pairs between parts); output checks per part, all parts together; distance result→source as % of the bbox "
         "diagonal and RSD; UV broken faces % (>4 texels) for the three transfers on the same surface.", "",
         "| model | input tris | input defects | output tris | ready | open / non-manifold / SI / between | TetGen | dist max % | dist mean % | RSD max | min angle | ≥25° % | UV p99 cut | UV max cut | broken % cut | island | nearest | s | peak MiB |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
for m in models:
    i, s, run = m["inspect"] or {}, m["simready"], m["simready_run"]
    defects = "%s / %s / %s / %s" % (i.get("boundary_edges"), i.get("non_manifold"), i.get("self_intersecting_pairs"),
                                     i.get("intersecting_pairs_between_parts"))
    if not s:
        lines.append("| %s | %s | %s | exit %s | **no** | | | | | | | | | | | | | %s | %s |" % (
            m["name"], i.get("triangles"), defects, run["exit"], f(run["seconds"], "{:.0f}"), f(run["peak_mib"], "{:.0f}")))
        continue
    modes = m.get("uv_modes", {})
    uv = s["uv"] or {}
    lines.append("| %s | %s | %s | %s | %s | %d / %d / %d / %d | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
        m["name"], i.get("triangles"), defects, s["triangles"], yes(s["simulation_ready"]), s["boundary_edges"], s["non_manifold"],
        s["self_intersecting_pairs"], s["intersecting_pairs_between_parts"], yes(s["tetgen_ok"]), f(s["distance_max_percent"], "{:.3f}"),
        f(s["distance_mean_percent"], "{:.4f}"), f(s["rsd_max"], "{:.3f}"), f(s["min_angle"], "{:.1f}"),
        f(s["angles_at_least_25_percent"], "{:.2f}"), f(uv.get("p99")), f(uv.get("max"), "{:.1f}"), f(uv.get("broken_percent")),
        f((modes.get("island") or {}).get("broken_percent")), f((modes.get("nearest") or {}).get("broken_percent")),
        f(run["seconds"], "{:.0f}"), f(run["peak_mib"], "{:.0f}")))

stages = ["prepare", "voxelize", "csg", "isosurface", "remesh", "verify", "tetgen", "uv_transfer", "distance", "total"]
lines += ["", "## Time per stage (s)", "", "| model | " + " | ".join(stages) + " |", "|---" * (len(stages) + 1) + "|"]
for m in models:
    t = m.get("timings") or {}
    lines.append("| %s | %s |" % (m["name"], " | ".join(f(t.get(k), "{:.1f}") for k in stages)))

high = [m for m in models if m.get("high")]
if high:
    lines += ["", "## High resolution", "", "| model | resolution | output tris | ready | dist max % | RSD max | min angle | ≥25° % | UV broken % | s | peak MiB |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for m in high:
        h, run = m["high"], m["high_run"]
        lines.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            m["name"], h.get("resolution"), h["triangles"], yes(h["simulation_ready"]), f(h["distance_max_percent"], "{:.3f}"),
            f(h["rsd_max"], "{:.3f}"), f(h["min_angle"], "{:.1f}"), f(h["angles_at_least_25_percent"], "{:.2f}"),
            f((h["uv"] or {}).get("broken_percent")), f(run["seconds"], "{:.0f}"), f(run["peak_mib"], "{:.0f}")))

lines += ["", "## Peers on the same input, measured by `simready check`", "",
          "CGAL 5.5: `alpha_wrap_3` (alpha 2 voxels, offset 0.5 voxel, voxel = part's longest side / 256) + "
          "`isotropic_remeshing` to simready's default edge length, 10 iterations (`bench/peer_cgal_alpha_wrap.cpp`; no UVs). "
          "Blender: voxel remesh at the same voxel size + Data Transfer of UVs, nearest face interpolated (`bench/peer_blender.py`). "
          "Time: wall clock of the whole run (s), and of the algorithm alone (alg s: simready's conversion without its distance "
          "measurement; Blender's remesh + transfer without start-up and file I/O; CGAL's wrap + remesh). "
          "Ratios are peer / simready (time on the algorithm alone). \"exit N\": the tool failed on that input (its log is in the "
          "raw runs; Debian's Blender 3.4 reads no OFF, which `peer_blender.py` loads itself, and its glTF importer fails on "
          "Debian 12's NumPy).", "",
          "| model | tool | ready | SI pairs | between parts | TetGen | dist max % | min angle | UV p99 | UV broken % | s | alg s | time ratio | dist ratio | broken ratio |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
for m in models:
    s, run = m["simready"], m["simready_run"]
    if not s:
        continue
    uv = s["uv"] or {}
    lines.append("| %s | simready | %s | %d | %d | %s | %s | %s | %s | %s | %s | %s | 1 | 1 | 1 |" % (
        m["name"], yes(s["simulation_ready"]), s["self_intersecting_pairs"], s["intersecting_pairs_between_parts"], yes(s["tetgen_ok"]),
        f(s["distance_max_percent"], "{:.3f}"), f(s["min_angle"], "{:.1f}"), f(uv.get("p99")), f(uv.get("broken_percent")),
        f(run["seconds"], "{:.0f}"), f(m.get("algorithm_seconds"), "{:.1f}")))
    for peer, label in (("cgal", "CGAL alpha wrap"), ("blender", "Blender 3.4")):
        e = m.get(peer)
        if not e:
            continue
        c, prun = e["check"], e["run"]
        if not c or prun["exit"] != 0:
            lines.append("| %s | %s | exit %s | | | | | | | | %s | | | | |" % (m["name"], label, prun["exit"], f(prun["seconds"], "{:.0f}")))
            continue
        puv = c["uv"] or {}
        ratio = lambda a, b: f(a / b, "{:.2f}") if a is not None and b not in (None, 0) and not math.isnan(a) and not math.isnan(b) else "–"
        lines.append("| %s | %s | %s | %d | %d | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            m["name"], label, yes(c["simulation_ready"]), c["self_intersecting_pairs"], c["intersecting_pairs_between_parts"],
            yes(c["tetgen_ok"]), f(c["distance_max_percent"], "{:.3f}"), f(c["min_angle"], "{:.1f}"), f(puv.get("p99")),
            f(puv.get("broken_percent")), f(prun["seconds"], "{:.0f}"), f(e["algorithm_seconds"], "{:.1f}"),
            ratio(e["algorithm_seconds"], m.get("algorithm_seconds")),
            ratio(c["distance_max_percent"], s["distance_max_percent"]), ratio(puv.get("broken_percent"), uv.get("broken_percent"))))

lines += ["", "## Scaling", ""]
if res_rows:
    lines += ["| resolution | voxels | output tris | s | peak MiB |", "|---|---|---|---|---|"]
    lines += ["| %d | %d | %s | %s | %s |" % (r["res"], r["voxels"], r["output_triangles"], f(r["seconds"], "{:.1f}"), f(r["peak_mib"], "{:.0f}"))
              for r in res_rows]
    lines += ["", "Time grows as resolution^%s, peak memory as resolution^%s (least squares in log-log)." % (
        f(fits["seconds_vs_resolution"]), f(fits["peak_memory_vs_resolution"])), ""]
if input_rows:
    lines += ["| subdivisions | input tris | output tris | s | peak MiB |", "|---|---|---|---|---|"]
    lines += ["| %d | %d | %s | %s | %s |" % (r["input"], r["input_triangles"], r["output_triangles"], f(r["seconds"], "{:.1f}"), f(r["peak_mib"], "{:.0f}"))
              for r in input_rows]
    lines += ["", "Time grows as input^%s, peak memory as input^%s at a fixed resolution and edge length; between the two "
              "largest inputs, where the fixed costs no longer hide it, as input^%s and input^%s." % (
        f(fits["seconds_vs_input_triangles"]), f(fits["peak_memory_vs_input_triangles"]),
        f(fits["seconds_vs_input_triangles_largest"]), f(fits["peak_memory_vs_input_triangles_largest"])), ""]
for p in plots:
    lines.append("![%s](%s)" % (p, p))
with open(os.path.join(RESULTS, "summary.md"), "w") as out:
    out.write("\n".join(lines) + "\n")

# The README's "How it compares": generated here, so its numbers are the summary's.
readme = ["Generated by `bench/run_all.sh` on %s (%s, %s), simready %s; full tables in "
          "[bench/results/summary.md](bench/results/summary.md)." % (machine.get("date", "?"), machine.get("machine", "?"),
                                                                    machine.get("os", "?"), machine.get("simready", "?")), "",
          "Per model at default settings: simulation ready (closed 2-manifold, no self-intersections, parts disjoint, TetGen "
          "accepts), max distance to the source (% of the bbox diagonal), UV faces broken (> 4 texels), and the time of the "
          "algorithm alone. Blender 3.4: voxel remesh at the same voxel size + Data Transfer (nearest face interpolated). "
          "CGAL 5.5: alpha_wrap_3 + isotropic_remeshing (loses the UVs).", "",
          "| model | simready: ready / dist % / broken % / s | Blender: ready / SI pairs / dist % / broken % / s | CGAL: ready / dist % / s |",
          "|---|---|---|---|"]
ready_count = {"simready": 0, "blender": 0, "cgal": 0}
for m in models:
    s_, uv = m["simready"], ((m["simready"] or {}).get("uv") or {})
    cell_s = "%s / %s / %s / %s" % (yes(s_["simulation_ready"]), f(s_["distance_max_percent"], "{:.3f}"), f(uv.get("broken_percent")),
                                    f(m.get("algorithm_seconds"), "{:.1f}")) if s_ else "failed"
    ready_count["simready"] += bool(s_ and s_["simulation_ready"])
    cells = []
    for peer in ("blender", "cgal"):
        e = m.get(peer)
        c = e and e["check"]
        if not e:
            cells.append("not run")
        elif not c or e["run"]["exit"] != 0:
            cells.append("exit %s" % e["run"]["exit"])
        else:
            ready_count[peer] += bool(c["simulation_ready"])
            if peer == "blender":
                cells.append("%s / %d / %s / %s / %s" % (yes(c["simulation_ready"]), c["self_intersecting_pairs"], f(c["distance_max_percent"], "{:.3f}"),
                                                        f((c["uv"] or {}).get("broken_percent")), f(e["algorithm_seconds"], "{:.1f}")))
            else:
                cells.append("%s / %s / %s" % (yes(c["simulation_ready"]), f(c["distance_max_percent"], "{:.3f}"), f(e["algorithm_seconds"], "{:.1f}")))
    readme.append("| %s | %s | %s | %s |" % (m["name"], cell_s, cells[0], cells[1]))
readme += ["", "Simulation ready: simready %d of %d models, Blender %d, CGAL %d." % (
    ready_count["simready"], len(models), ready_count["blender"], ready_count["cgal"])]
if fits["seconds_vs_resolution"] is not None:
    readme.append("Scaling on spot: time grows as resolution^%s and peak memory as resolution^%s; at a fixed resolution, "
                  "time grows as input^%s (input^%s between the two largest inputs)." % (
                      f(fits["seconds_vs_resolution"]), f(fits["peak_memory_vs_resolution"]),
                      f(fits["seconds_vs_input_triangles"]), f(fits["seconds_vs_input_triangles_largest"])))
section = "\n".join(readme) + "\n"
with open(os.path.join(RESULTS, "readme_section.md"), "w") as out:
    out.write(section)
if len(sys.argv) > 3:
    path = sys.argv[3]
    text = open(path).read()
    begin, end = "<!-- how-it-compares:begin -->", "<!-- how-it-compares:end -->"
    if begin in text and end in text:
        head, rest = text.split(begin, 1)
        _, tail = rest.split(end, 1)
        with open(path, "w") as out:
            out.write(head + begin + "\n" + section + end + tail)
        print("summarize_all: updated the 'How it compares' section of " + path)
print("summarize_all: wrote %s/summary.md, summary.json%s" % (RESULTS, "".join(", " + p for p in plots)))
