# eval: closed-loop sessions of site, link and operator, comparison with the simulator's truth, metrics
# and the HTML report. The only module that sees both the truth (sim) and the prediction (predict).
presight_add_library(eval
  SRCS html_report.cc charts.cc session.cc session_report.cc session_script.cc
  HDRS html_report.h charts.h session.h session_report.h session_script.h
  DEPS presight::predict presight::image presight::util presight::sim presight::model presight::robot
  PRIVATE_DEPS presight::render presight::transport
               nlohmann_json::nlohmann_json opencv_core)
target_compile_definitions(presight_eval PRIVATE PRESIGHT_WEB_MODULES_DIR="${PROJECT_SOURCE_DIR}/web/node_modules")

presight_add_test(eval_html_report_test SRCS html_report_test.cc DEPS presight::eval nlohmann_json::nlohmann_json)

# The charting scripts beside the installed command (FindChartScripts looks in share/presight/web).
foreach(script vega/build/vega.min.js vega-lite/build/vega-lite.min.js vega-embed/build/vega-embed.min.js)
  if(EXISTS ${PROJECT_SOURCE_DIR}/web/node_modules/${script})
    get_filename_component(folder ${script} DIRECTORY)
    install(FILES ${PROJECT_SOURCE_DIR}/web/node_modules/${script} DESTINATION ${CMAKE_INSTALL_DATADIR}/presight/web/${folder})
  endif()
endforeach()
presight_add_test(eval_session_script_test SRCS session_script_test.cc DEPS presight::eval presight::model)
