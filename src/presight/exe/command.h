// The `presight` command: a registry of subcommands that modules extend.
//
// Each group of subcommands lives in one file of this folder (info_command.cc, demo_command.cc,
// robot_command.cc, ...) and exposes one function `void RegisterXxxCommands(CommandRegistry&)`
// that main.cc calls. A leaf command is registered with the function that runs it; that function
// returns the process's exit status:
//   0 success, 1 the work failed (bad input file, no solution, ...), 2 bad usage.
// Errors go to standard error as one line "presight: error: <message>", never as a stack trace;
// results go to standard output (JSON with `--json`).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "presight/util/status.h"

namespace presight::exe {

using CommandFn = std::function<int()>;

class CommandRegistry {
 public:
  explicit CommandRegistry(CLI::App& root) : root_(root) {}

  CLI::App& root() { return root_; }

  // A command that only holds subcommands (`presight robot ...`); `parent` nullptr = the root. Adding
  // a group that exists under the same parent returns the existing one, so that several files can
  // add commands to one group (`calibrate`).
  CLI::App* AddGroup(CLI::App* parent, const std::string& name, const std::string& description);
  // A command that does work when invoked; options are added to the returned app by the caller.
  CLI::App* AddCommand(CLI::App* parent, const std::string& name, const std::string& description, CommandFn run);

  // After a successful parse: runs the deepest invoked leaf command and returns its exit status.
  // Returns 2 with a usage hint when only a group was named.
  int RunParsed();

  // The names of all leaf commands ("robot fk", "info", ...), for tests and help.
  std::vector<std::string> CommandNames() const;

 private:
  struct Entry {
    CLI::App* app;
    std::string path;
    CommandFn run;
  };
  CLI::App& root_;
  std::vector<Entry> commands_;
  std::vector<CLI::App*> groups_;
};

// Prints "presight: error: <message>" to standard error and returns 1.
int ReportError(const Error& error);

// Parses a list of numbers written as "1 2 3", "1,2,3" or "[1, 2, 3]". `what` names the argument in
// the error ("--q"); `expected_count` < 0 accepts any count.
Result<std::vector<double>> ParseNumberList(std::string_view text, std::string_view what, int expected_count = -1);

// Registration functions of the command groups.
void RegisterInfoCommand(CommandRegistry& registry);
void RegisterDemoCommand(CommandRegistry& registry);
void RegisterRobotCommands(CommandRegistry& registry);
// `presight robot simulate` and `presight robot bench`, added to the group made by RegisterRobotCommands.
void RegisterRobotSimCommands(CommandRegistry& registry, CLI::App* robot_group);
// `presight robot teach`, `disassemble` and `calibrate-encoders`.
void RegisterRobotTaskCommands(CommandRegistry& registry, CLI::App* robot_group);
// `presight calibrate camera`, `stereo` and `hand-eye` (calibrate_command.cc).
void RegisterCalibrateCommands(CommandRegistry& registry);
// `presight calibrate dlt` and `laser` (calibrate_geometry_command.cc).
void RegisterCalibrateGeometryCommands(CommandRegistry& registry);
// `presight sim scenes`, `render` and `stripe` (sim_command.cc).
void RegisterSimCommands(CommandRegistry& registry);
void RegisterSecurityCommands(CommandRegistry& registry);  // `presight security init` (security_command.cc)
// `presight site`, `link` and `operator` (node_command.cc).
void RegisterNodeCommands(CommandRegistry& registry);

}  // namespace presight::exe
