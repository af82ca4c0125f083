# eval: closed-loop sessions of site, link and operator, comparison with the simulator's truth, metrics
# and the HTML report. The only module that sees both the truth (sim) and the prediction (predict).
presight_add_library(eval
  SRCS html_report.cc charts.cc
  HDRS html_report.h charts.h
  DEPS presight::util
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(presight_eval PRIVATE PRESIGHT_WEB_MODULES_DIR="${PROJECT_SOURCE_DIR}/web/node_modules")

presight_add_test(eval_html_report_test SRCS html_report_test.cc DEPS presight::eval nlohmann_json::nlohmann_json)
