#!/usr/bin/env python3
"""Midpoint subdivision of an OBJ, for the input-size scaling curve of bench/run_all.sh: every
polygon is fanned into triangles, then every triangle split into four, LEVELS times; positions
and UVs are interpolated the same way (the shape and the UV mapping are unchanged, only denser).
Groups, objects and usemtl lines are kept; mtllib becomes an absolute path.

    bench/subdivide_obj.py IN.obj OUT.obj LEVELS
"""
import os
import sys


def main():
    src, dst, levels = sys.argv[1], sys.argv[2], int(sys.argv[3])
    points, uvs, faces, header = [], [], [], []
    state = []  # the g / o / usemtl lines in force, emitted before the faces they govern
    for line in open(src, encoding="utf-8", errors="replace"):
        t = line.split()
        if not t:
            continue
        if t[0] == "v":
            points.append(tuple(float(x) for x in t[1:4]))
        elif t[0] == "vt":
            uvs.append(tuple(float(x) for x in t[1:3]))
        elif t[0] == "f":
            corners = []
            for c in t[1:]:
                parts = c.split("/")
                p = int(parts[0])
                p = p - 1 if p > 0 else len(points) + p
                u = None
                if len(parts) > 1 and parts[1]:
                    u = int(parts[1])
                    u = u - 1 if u > 0 else len(uvs) + u
                corners.append((p, u))
            for k in range(1, len(corners) - 1):
                faces.append((tuple(state), [corners[0], corners[k], corners[k + 1]]))
        elif t[0] in ("g", "o", "usemtl"):
            state = [s for s in state if s.split()[0] != t[0]] + [line.strip()]
        elif t[0] == "mtllib":
            # Absolute, so the materials and textures still resolve from wherever OUT is.
            lib = line.strip()[len("mtllib"):].strip()
            header.append("mtllib " + os.path.join(os.path.dirname(os.path.abspath(src)), lib))
    for _ in range(levels):
        point_mid, uv_mid, out = {}, {}, []

        def mid(table, values, a, b):
            key = (min(a, b), max(a, b))
            if key not in table:
                table[key] = len(values)
                values.append(tuple((x + y) / 2 for x, y in zip(values[a], values[b])))
            return table[key]

        for st, (a, b, c) in faces:
            ab = (mid(point_mid, points, a[0], b[0]), mid(uv_mid, uvs, a[1], b[1]) if a[1] is not None else None)
            bc = (mid(point_mid, points, b[0], c[0]), mid(uv_mid, uvs, b[1], c[1]) if b[1] is not None else None)
            ca = (mid(point_mid, points, c[0], a[0]), mid(uv_mid, uvs, c[1], a[1]) if c[1] is not None else None)
            out += [(st, [a, ab, ca]), (st, [ab, b, bc]), (st, [ca, bc, c]), (st, [ab, bc, ca])]
        faces = out
    with open(dst, "w") as f:
        for h in header:
            f.write(h + "\n")
        for p in points:
            f.write("v %.17g %.17g %.17g\n" % p)
        for u in uvs:
            f.write("vt %.17g %.17g\n" % u)
        current = None
        for st, corners in faces:
            if st != current:
                for s in st:
                    f.write(s + "\n")
                current = st
            f.write("f " + " ".join("%d/%d" % (p + 1, u + 1) if u is not None else "%d" % (p + 1) for p, u in corners) + "\n")


if __name__ == "__main__":
    main()
