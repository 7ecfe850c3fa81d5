# The UV-mapped models of ../shared/data that issue 4's figures cover, by their path under it;
# sourced by uv_compare.sh and uv_sampling.sh (MODELS overrides it there).
uv_models="classic_uv/spot_triangulated.obj classic_uv/spot_quadrangulated.obj classic_uv/bob_tri.obj
classic_uv/blub_control_mesh.obj classic_uv/CesiumMilkTruck.glb anatomical_uv/sofa_tongue.obj anatomical_uv/sofa_head.obj
anatomical_uv/sofa_teeth.obj anatomical_uv/makehuman_body_only_EXTRACTED.obj anatomical_uv/makehuman_base_with_helpers.obj
broken_uv/sofa_frog_body.obj broken_uv/assimp_spider/spider.obj broken_uv/sofa_man.obj broken_uv/sofa_raptor_8kp.obj"
