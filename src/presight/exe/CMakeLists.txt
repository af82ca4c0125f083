# The `presight` command. Each command group is one *_command.cc file.
add_library(presight_exe_commands STATIC
  command.cc info_command.cc demo_command.cc robot_command.cc robot_sim_command.cc robot_task_command.cc calibrate_command.cc
  calibrate_geometry_command.cc sim_command.cc security_command.cc node_command.cc
  command.h node_command.h)
target_link_libraries(presight_exe_commands PUBLIC presight::util CLI11::CLI11 nlohmann_json::nlohmann_json
                      PRIVATE presight::geometry presight::image presight::render presight::robot presight::calib
                              presight::sim presight::model presight::eval presight::transport presight::node)
presight_set_warnings(presight_exe_commands)

presight_add_executable(presight SRCS main.cc DEPS presight_exe_commands)
# Tests and the demo find the command beside the build tree.
set(PRESIGHT_EXECUTABLE $<TARGET_FILE:presight> CACHE INTERNAL "")

presight_add_test(exe_command_test SRCS command_test.cc DEPS presight_exe_commands)
