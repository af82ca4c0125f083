# Calibration: one concept per file triple name.h, name.cc, name_test.cc.
# Geometric calibration from correspondences and known motion.
set(presight_calib_geometry dlt bilinear rectification laser_plane recalibration)
# Calibration from board images and robot poses, and the calibration files.
set(presight_calib_boards chessboard hand_eye calibration_io)

set(presight_calib_srcs)
set(presight_calib_hdrs)
foreach(name IN LISTS presight_calib_geometry presight_calib_boards)
  list(APPEND presight_calib_srcs ${name}.cc)
  list(APPEND presight_calib_hdrs ${name}.h)
endforeach()

presight_add_library(calib
  SRCS ${presight_calib_srcs}
  HDRS ${presight_calib_hdrs}
  DEPS presight::geometry presight::image presight::util Eigen3::Eigen opencv_core opencv_calib3d
  PRIVATE_DEPS Ceres::ceres opencv_imgproc)

foreach(name IN LISTS presight_calib_geometry presight_calib_boards)
  presight_add_test(calib_${name}_test SRCS ${name}_test.cc DEPS presight::calib opencv_calib3d opencv_imgproc)
endforeach()
