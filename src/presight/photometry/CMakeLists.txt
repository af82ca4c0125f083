# photometry: texture extraction and memory, reflectance, radiosity, texture extrapolation.
presight_add_library(photometry
  SRCS irradiance_model.cc texture_atlas.cc
  HDRS irradiance_model.h texture_atlas.h
  DEPS presight::model presight::util Eigen3::Eigen)

presight_add_test(photometry_texture_atlas_test SRCS texture_atlas_test.cc DEPS presight::photometry)
presight_add_test(photometry_irradiance_model_test SRCS irradiance_model_test.cc DEPS presight::photometry)
