# photometry: texture extraction and memory, reflectance, radiosity, texture extrapolation.
presight_add_library(photometry
  SRCS texture_atlas.cc
  HDRS texture_atlas.h
  DEPS presight::model presight::util Eigen3::Eigen)

presight_add_test(photometry_texture_atlas_test SRCS texture_atlas_test.cc DEPS presight::photometry)
