// The `presight` command.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>

#include "presight/exe/command.h"
#include "presight/util/build_info.h"
#include "presight/util/logging.h"

int main(int argc, char** argv) {
  CLI::App app{"presight: predictive display for teleoperating robots across slow networks", "presight"};
  app.set_version_flag(
      "--version", "presight " + presight::GetBuildInfo().version + " (" + presight::GetBuildInfo().git_revision + ")");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")->capture_default_str();
  app.require_subcommand(0, 1);

  presight::exe::CommandRegistry registry(app);
  presight::exe::RegisterInfoCommand(registry);
  presight::exe::RegisterDemoCommand(registry);
  presight::exe::RegisterRobotCommands(registry);
  presight::exe::RegisterCalibrateCommands(registry);
  presight::exe::RegisterCalibrateGeometryCommands(registry);
  presight::exe::RegisterSimCommands(registry);
  presight::exe::RegisterSecurityCommands(registry);
  presight::exe::RegisterNodeCommands(registry);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int status = app.exit(e);
    return status == 0 ? 0 : 2;
  }
  const auto level = presight::ParseLogLevel(log_level);
  if (!level.ok()) return presight::exe::ReportError(level.error());
  presight::SetupLogging(*level);
  try {
    return registry.RunParsed();
  } catch (const std::exception& e) {
    // A last line of defence: no command should throw, but none may end in a stack trace either.
    std::fprintf(stderr, "presight: error: %s\n", e.what());
    return 1;
  }
}
