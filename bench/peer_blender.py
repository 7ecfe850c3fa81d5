# Peer baseline for bench/run_all.sh: Blender's voxel remesh (OpenVDB) at the voxel size simready
# uses (each part's longest side / resolution), then its Data Transfer of the UVs from the
# original ("nearest face interpolated", the proximity transfer the paper criticises), exported as
# OBJ with one object per part. The output goes through `simready check` like any other tool's.
#
#   blender -b --factory-startup --python bench/peer_blender.py -- IN OUT.obj [RESOLUTION]
#
# Prints one line "PEER_JSON {...}" with the seconds per step. Exit 3: a format Blender cannot read;
# 4: Blender imported no mesh (its glTF importer fails on Debian 12's NumPy).
import json
import os
import sys
import time

import bpy

argv = sys.argv[sys.argv.index("--") + 1:]
source_path, out_path = argv[0], argv[1]
resolution = float(argv[2]) if len(argv) > 2 else 256.0

bpy.ops.wm.read_factory_settings(use_empty=True)
ext = os.path.splitext(source_path)[1].lower()
t0 = time.time()
if ext == ".obj":
    # Blender 3.4 makes an object of every OBJ `o` and `g`; default axes both ways.
    bpy.ops.wm.obj_import(filepath=source_path)
elif ext in (".glb", ".gltf"):
    bpy.ops.import_scene.gltf(filepath=source_path)
elif ext == ".ply":
    bpy.ops.import_mesh.ply(filepath=source_path)
elif ext == ".stl":
    bpy.ops.import_mesh.stl(filepath=source_path)
elif ext == ".off":
    # Blender has no OFF importer: the polygons go in through the Python API, with the OBJ
    # importer's axis change (Y up in the file, Z up in Blender) so that the export undoes it.
    with open(source_path) as f:
        words = [w for line in f for w in line.split("#")[0].split()]
    if words[0].upper().endswith("OFF"):
        words = words[1:]
    nv, nf = int(words[0]), int(words[1])
    at = 3
    verts = []
    for _ in range(nv):
        x, y, z = (float(w) for w in words[at:at + 3])
        verts.append((x, -z, y))
        at += 3
    polys = []
    for _ in range(nf):
        n = int(words[at])
        polys.append([int(w) for w in words[at + 1:at + 1 + n]])
        at += 1 + n
    mesh = bpy.data.meshes.new(os.path.splitext(os.path.basename(source_path))[0])
    mesh.from_pydata(verts, [], polys)
    mesh.validate()
    bpy.context.scene.collection.objects.link(bpy.data.objects.new(mesh.name, mesh))
else:
    print("peer_blender: Blender 3.4 reads no %s files" % ext, file=sys.stderr)
    sys.exit(3)
import_seconds = time.time() - t0

sources = [o for o in bpy.context.scene.objects if o.type == "MESH" and len(o.data.polygons) > 0]
if not sources:
    # Debian's Blender 3.4 glTF importer fails with Debian 12's NumPy (np.bool), for one.
    print("peer_blender: Blender imported no mesh from %s" % source_path, file=sys.stderr)
    sys.exit(4)
remesh_seconds = transfer_seconds = 0.0
parts = []
results = []
for src in sources:
    dup = src.copy()
    dup.data = src.data.copy()
    bpy.context.scene.collection.objects.link(dup)
    for o in bpy.context.scene.objects:
        o.select_set(False)
    bpy.context.view_layer.objects.active = dup
    dup.select_set(True)
    longest = max(src.dimensions) / max(max(abs(s) for s in src.scale), 1e-30)  # local units
    dup.data.remesh_voxel_size = longest / resolution
    t = time.time()
    bpy.ops.object.voxel_remesh()
    remesh_seconds += time.time() - t
    has_uv = len(src.data.uv_layers) > 0
    t = time.time()
    if has_uv:
        dup.data.uv_layers.new(name=src.data.uv_layers.active.name)
        m = dup.modifiers.new("uv", "DATA_TRANSFER")
        m.object = src
        m.use_loop_data = True
        m.data_types_loops = {"UV"}
        m.loop_mapping = "POLYINTERP_NEAREST"
        m.use_object_transform = True
        bpy.ops.object.modifier_apply(modifier=m.name)
    transfer_seconds += time.time() - t
    parts.append({"name": src.name, "voxel_size": dup.data.remesh_voxel_size, "triangles_or_quads": len(dup.data.polygons),
                  "uvs": has_uv})
    results.append((src, dup))

# Keep only the results, under their source part names, and export them.
for src, dup in results:
    name = src.name
    bpy.data.objects.remove(src, do_unlink=True)
    dup.name = name
t = time.time()
bpy.ops.wm.obj_export(filepath=out_path, export_selected_objects=False, export_uv=True, export_normals=False,
                      export_materials=True, export_triangulated_mesh=True, apply_modifiers=True)
export_seconds = time.time() - t
print("PEER_JSON " + json.dumps({"tool": "Blender %s voxel remesh + Data Transfer (nearest face interpolated)" % bpy.app.version_string,
                                 "resolution": resolution, "import_seconds": import_seconds, "remesh_seconds": remesh_seconds,
                                 "transfer_seconds": transfer_seconds, "export_seconds": export_seconds,
                                 "seconds": remesh_seconds + transfer_seconds, "parts": parts}))
