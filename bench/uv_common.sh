# What the UV bench scripts (uv_compare.sh, uv_sampling.sh) share, sourced after they set $here:
# the repository, the data, the output directory ($UV_OUT), the CLI, and the UV-mapped models of
# ../shared/data that issue 4's figures cover ($models; MODELS overrides them).
root="$(cd "$here/.." && pwd)"
data="${SIMREADY_DATA_DIR:-$root/../shared/data}"
out="${UV_OUT:-$root/build/uv_compare}"
bin="$root/build/simready"
models="${MODELS:-classic_uv/spot_triangulated.obj classic_uv/spot_quadrangulated.obj classic_uv/bob_tri.obj
classic_uv/blub_control_mesh.obj classic_uv/CesiumMilkTruck.glb anatomical_uv/sofa_tongue.obj anatomical_uv/sofa_head.obj
anatomical_uv/sofa_teeth.obj anatomical_uv/makehuman_body_only_EXTRACTED.obj anatomical_uv/makehuman_base_with_helpers.obj
broken_uv/sofa_frog_body.obj broken_uv/assimp_spider/spider.obj broken_uv/sofa_man.obj broken_uv/sofa_raptor_8kp.obj}"
mkdir -p "$out"
[ -x "$bin" ] || { echo "build first (make build)" >&2; exit 2; }
