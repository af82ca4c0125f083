# image: the image type (views of OpenCV matrices), image files and codecs, quality metrics.
presight_add_library(image
  SRCS image.cc image_io.cc quality.cc colour.cc test_pattern.cc
  HDRS image.h image_io.h quality.h colour.h test_pattern.h
  DEPS presight::util opencv_core opencv_imgproc
  PRIVATE_DEPS opencv_imgcodecs JPEG::JPEG)

presight_add_test(image_image_test SRCS image_test.cc DEPS presight::image)
presight_add_test(image_colour_test SRCS colour_test.cc DEPS presight::image)
presight_add_test(image_image_io_test SRCS image_io_test.cc DEPS presight::image opencv_imgcodecs)
presight_add_test(image_quality_test SRCS quality_test.cc DEPS presight::image opencv_quality)
