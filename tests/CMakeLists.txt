# End-to-end tests: they run the `presight` command as a user would.
presight_add_test(cli_test SRCS cli_test.cc run_command.cc DEPS presight::util nlohmann_json::nlohmann_json TIMEOUT 600)
target_compile_definitions(cli_test PRIVATE PRESIGHT_EXECUTABLE="$<TARGET_FILE:presight>")
add_dependencies(cli_test presight)
presight_add_test(robot_cli_test SRCS robot_cli_test.cc run_command.cc DEPS presight::util nlohmann_json::nlohmann_json
                  TIMEOUT 600)
target_compile_definitions(robot_cli_test PRIVATE PRESIGHT_EXECUTABLE="$<TARGET_FILE:presight>"
                           PRESIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(robot_cli_test presight)
presight_add_test(calibrate_geometry_cli_test SRCS calibrate_geometry_cli_test.cc run_command.cc
                  DEPS presight::util nlohmann_json::nlohmann_json Eigen3::Eigen TIMEOUT 600)
target_compile_definitions(calibrate_geometry_cli_test PRIVATE PRESIGHT_EXECUTABLE="$<TARGET_FILE:presight>")
add_dependencies(calibrate_geometry_cli_test presight)
presight_add_test(calibrate_cli_test SRCS calibrate_cli_test.cc run_command.cc
                  DEPS presight::util presight::calib presight::geometry nlohmann_json::nlohmann_json TIMEOUT 600)
target_compile_definitions(calibrate_cli_test PRIVATE PRESIGHT_EXECUTABLE="$<TARGET_FILE:presight>")
add_dependencies(calibrate_cli_test presight)
presight_add_test(sim_cli_test SRCS sim_cli_test.cc run_command.cc
                  DEPS presight::util presight::image nlohmann_json::nlohmann_json TIMEOUT 600)
target_compile_definitions(sim_cli_test PRIVATE PRESIGHT_EXECUTABLE="$<TARGET_FILE:presight>")
add_dependencies(sim_cli_test presight)
# Calibration end to end on images rendered by the simulator, against its ground truth.
presight_add_test(calib_sim_test SRCS calib_sim_test.cc
                  DEPS presight::calib presight::sim presight::model presight::geometry presight::image presight::robot
                       opencv_calib3d opencv_imgproc
                  LABELS sim TIMEOUT 600)
presight_add_test(transport_multiprocess_test SRCS transport_multiprocess_test.cc DEPS presight::transport TIMEOUT 300)
# DDS Security between processes: identities made by InitSecurity, intruders refused.
presight_add_test(security_multiprocess_test SRCS security_multiprocess_test.cc DEPS presight::transport TIMEOUT 300)
presight_add_test(security_cli_test SRCS security_cli_test.cc run_command.cc DEPS presight::util TIMEOUT 300)
target_compile_definitions(security_cli_test PRIVATE PRESIGHT_EXECUTABLE="$<TARGET_FILE:presight>")
add_dependencies(security_cli_test presight)
# Site, link and operator as three processes (`presight demo --processes`), an outage, the replay.
presight_add_test(distributed_test SRCS distributed_test.cc run_command.cc DEPS presight::util nlohmann_json::nlohmann_json
                  TIMEOUT 600)
target_compile_definitions(distributed_test PRIVATE PRESIGHT_EXECUTABLE="$<TARGET_FILE:presight>")
add_dependencies(distributed_test presight)
