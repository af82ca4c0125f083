# Benchmarks: figures go to docs/benchmarks.md with the command that produced them.
presight_add_benchmark(image_quality_bench SRCS image_quality_bench.cc DEPS presight::image opencv_quality)
target_compile_definitions(image_quality_bench PRIVATE PRESIGHT_BENCH_DATA_DIR="${PRESIGHT_DATA_DIR}")
presight_add_benchmark(robot_dynamics_bench SRCS robot_dynamics_bench.cc DEPS presight::robot)
presight_add_benchmark(robot_control_bench SRCS robot_control_bench.cc DEPS presight::robot)
presight_add_benchmark(render_bench SRCS render_bench.cc DEPS presight::render presight::predict presight::model presight::image PkgConfig::epoxy opencv_imgproc)
presight_add_benchmark(sim_render_bench SRCS sim_render_bench.cc DEPS presight::sim presight::model)
presight_add_benchmark(transport_bench SRCS transport_bench.cc DEPS presight::transport presight::image)
presight_add_benchmark(link_bench SRCS link_bench.cc DEPS presight::node presight::transport presight::image)
