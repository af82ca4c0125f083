# render module: OpenGL 4.5 core through EGL (headless) or GLFW (window), the scene rasterizer with
# projective texture mapping, id buffers and read-back.
presight_add_library(render
  SRCS atlas_renderer.cc egl_context.cc gl_program.cc gpu_resource_cache.cc occluder_cut.cc render_camera.cc render_target.cc
       scene_renderer.cc
       window_target.cc
  HDRS atlas_renderer.h egl_context.h gl_program.h gpu_resource_cache.h occluder_cut.h render_camera.h render_target.h
       scene_renderer.h
       window_target.h
  DEPS presight::model presight::geometry presight::image presight::photometry presight::util
  PRIVATE_DEPS PkgConfig::epoxy glfw opencv_imgproc)

presight_add_test(render_egl_context_test SRCS egl_context_test.cc DEPS presight::render PkgConfig::epoxy)
presight_add_test(render_camera_test SRCS render_camera_test.cc DEPS presight::render)
presight_add_test(render_occluder_cut_test SRCS occluder_cut_test.cc DEPS presight::render)
presight_add_test(render_target_test SRCS render_target_test.cc DEPS presight::render PkgConfig::epoxy)
presight_add_test(render_scene_renderer_test SRCS scene_renderer_test.cc DEPS presight::render)
presight_add_test(render_projective_texture_test SRCS projective_texture_test.cc DEPS presight::render opencv_imgproc)
presight_add_test(render_window_target_test SRCS window_target_test.cc DEPS presight::render)
presight_add_test(render_no_allocation_test SRCS no_allocation_test.cc DEPS presight::render presight::testing_allocation)
presight_add_test(render_atlas_renderer_test SRCS atlas_renderer_test.cc DEPS presight::render opencv_imgproc)
