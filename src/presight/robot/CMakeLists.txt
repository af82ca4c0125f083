# robot module: the PUMA 560 model (kinematics, dynamics, tools, URDF).
presight_add_library(robot
  SRCS puma560_parameters.cc arm_config.cc tool.cc puma560.cc urdf.cc
  HDRS puma560_parameters.h arm_config.h tool.h puma560.h urdf.h
  DEPS presight::util presight::geometry Eigen3::Eigen
  PRIVATE_DEPS presight_kdl::kdl)

presight_add_test(robot_puma560_parameters_test SRCS puma560_parameters_test.cc DEPS presight::robot)
presight_add_test(robot_arm_config_test SRCS arm_config_test.cc DEPS presight::robot)
presight_add_test(robot_tool_test SRCS tool_test.cc DEPS presight::robot)
presight_add_test(robot_puma560_test SRCS puma560_test.cc DEPS presight::robot)
presight_add_test(robot_urdf_test SRCS urdf_test.cc DEPS presight::robot)

# Simulated plant, joint-level control, safety, the real-time loop and trajectory generation.
set(PRESIGHT_ROBOT_CONTROL_HDRS setpoint.h safety.h plant.h joint_controller.h control_loop.h trajectory.h
    simulation.h program.h)
target_sources(presight_robot PRIVATE setpoint.cc safety.cc plant.cc joint_controller.cc control_loop.cc
               trajectory.cc simulation.cc program.cc ${PRESIGHT_ROBOT_CONTROL_HDRS})
install(FILES ${PRESIGHT_ROBOT_CONTROL_HDRS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/presight/robot)
presight_add_test(robot_plant_test SRCS plant_test.cc DEPS presight::robot)
presight_add_test(robot_joint_controller_test SRCS joint_controller_test.cc DEPS presight::robot)
presight_add_test(robot_trajectory_test SRCS trajectory_test.cc DEPS presight::robot)
presight_add_test(robot_program_test SRCS program_test.cc DEPS presight::robot)
presight_add_test(robot_simulation_test SRCS simulation_test.cc DEPS presight::robot)

# Programming utilities and tasks: the arm seam for programs, taught positions and the teach pendant,
# encoder calibration (PotVal, PumaCal), the tool rack and the motor disassembly.
set(PRESIGHT_ROBOT_TASK_HDRS task_event.h robot_arm.h taught_positions.h teach_pendant.h encoder_calibration.h
    tool_rack.h disassembly.h)
target_sources(presight_robot PRIVATE task_event.cc robot_arm.cc taught_positions.cc teach_pendant.cc
               encoder_calibration.cc tool_rack.cc disassembly.cc
               ${PRESIGHT_ROBOT_TASK_HDRS})
install(FILES ${PRESIGHT_ROBOT_TASK_HDRS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/presight/robot)
presight_add_test(robot_task_event_test SRCS task_event_test.cc DEPS presight::robot)
presight_add_test(robot_robot_arm_test SRCS robot_arm_test.cc DEPS presight::robot)
presight_add_test(robot_setpoint_test SRCS setpoint_test.cc DEPS presight::robot)
presight_add_test(robot_safety_test SRCS safety_test.cc DEPS presight::robot)
presight_add_test(robot_control_loop_test SRCS control_loop_test.cc DEPS presight::robot)
presight_add_test(robot_no_allocation_test SRCS no_allocation_test.cc DEPS presight::robot presight::testing_allocation)
presight_add_test(robot_taught_positions_test SRCS taught_positions_test.cc DEPS presight::robot)
presight_add_test(robot_teach_pendant_test SRCS teach_pendant_test.cc DEPS presight::robot)
presight_add_test(robot_encoder_calibration_test SRCS encoder_calibration_test.cc DEPS presight::robot)
presight_add_test(robot_tool_rack_test SRCS tool_rack_test.cc DEPS presight::robot)
presight_add_test(robot_disassembly_test SRCS disassembly_test.cc DEPS presight::robot)
if(TARGET robot_disassembly_test)
  target_compile_definitions(robot_disassembly_test PRIVATE PRESIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
