# predict: the predictive display (state at t_r and t_p, texture memory, baselines, accuracy monitor).
presight_add_library(predict
  SRCS accuracy_monitor.cc joint_history.cc
  HDRS accuracy_monitor.h joint_history.h
  DEPS presight::image presight::robot presight::util)

presight_add_test(predict_accuracy_monitor_test SRCS accuracy_monitor_test.cc DEPS presight::predict opencv_core)
presight_add_test(predict_joint_history_test SRCS joint_history_test.cc DEPS presight::predict)
