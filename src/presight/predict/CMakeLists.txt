# predict: the predictive display (state at t_r and t_p, texture memory, baselines, accuracy monitor).
presight_add_library(predict
  SRCS accuracy_monitor.cc joint_history.cc local_model.cc baselines.cc texture_memory.cc predictive_display.cc
  HDRS accuracy_monitor.h joint_history.h local_model.h baselines.h texture_memory.h predictive_display.h
  DEPS presight::render presight::photometry presight::model presight::image presight::robot presight::util
  PRIVATE_DEPS opencv_imgproc)

presight_add_test(predict_accuracy_monitor_test SRCS accuracy_monitor_test.cc DEPS presight::predict opencv_core opencv_imgproc)
presight_add_test(predict_joint_history_test SRCS joint_history_test.cc DEPS presight::predict)
presight_add_test(predict_local_model_test SRCS local_model_test.cc DEPS presight::predict)
presight_add_test(predict_baselines_test SRCS baselines_test.cc DEPS presight::predict opencv_core opencv_imgproc)
presight_add_test(predict_predictive_display_test SRCS predictive_display_test.cc DEPS presight::predict opencv_core opencv_imgproc)
