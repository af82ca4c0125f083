# model module: meshes, the scene description and its YAML format, the built-in scenes and the world
# timeline that turns robot states and task events into scene states.
presight_add_library(model
  SRCS mesh.cc scene.cc scene_yaml.cc procedural_texture.cc workcell.cc world_timeline.cc
  HDRS mesh.h scene.h procedural_texture.h workcell.h world_timeline.h
  DEPS presight::geometry presight::image presight::robot presight::util Eigen3::Eigen
  PRIVATE_DEPS assimp::assimp yaml-cpp)

presight_add_test(model_mesh_test SRCS mesh_test.cc DEPS presight::model)
presight_add_test(model_scene_test SRCS scene_test.cc DEPS presight::model)
if(TARGET model_scene_test)
  target_compile_definitions(model_scene_test PRIVATE PRESIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
presight_add_test(model_workcell_test SRCS workcell_test.cc DEPS presight::model)
if(TARGET model_workcell_test)
  target_compile_definitions(model_workcell_test PRIVATE PRESIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
presight_add_test(model_world_timeline_test SRCS world_timeline_test.cc DEPS presight::model)
if(TARGET model_world_timeline_test)
  target_compile_definitions(model_world_timeline_test PRIVATE PRESIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The model's benchmark lives with the others in bench/.
presight_add_benchmark(model_bench SRCS ${PROJECT_SOURCE_DIR}/bench/model_bench.cc DEPS presight::model)
