# sim module: the simulated work cell's ground-truth renderer (Embree 3 ray tracing, never OpenGL).
presight_add_library(sim
  SRCS embree_scene.cc laser_stripe.cc lighting_cache.cc parallel.cc renderer.cc shading.cc
  HDRS embree_scene.h laser_stripe.h lighting_cache.h parallel.h renderer.h sample_random.h shading.h
  DEPS presight::model presight::geometry presight::image presight::util
  PRIVATE_DEPS embree opencv_imgproc)

presight_add_test(sim_renderer_test SRCS renderer_test.cc sim_test_scenes.cc DEPS presight::sim opencv_imgproc)
presight_add_test(sim_lighting_test SRCS lighting_cache_test.cc sim_test_scenes.cc DEPS presight::sim)
presight_add_test(sim_laser_stripe_test SRCS laser_stripe_test.cc sim_test_scenes.cc DEPS presight::sim)
