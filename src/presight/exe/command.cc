#include "presight/exe/command.h"

#include <cstdio>
#include <optional>

#include "presight/util/text.h"

namespace presight::exe {

CLI::App* CommandRegistry::AddGroup(CLI::App* parent, const std::string& name, const std::string& description) {
  CLI::App* owner = parent != nullptr ? parent : &root_;
  for (CLI::App* group : groups_) {
    if (group->get_parent() == owner && group->get_name() == name) return group;
  }
  CLI::App* app = owner->add_subcommand(name, description);
  app->require_subcommand(0, 1);
  groups_.push_back(app);
  return app;
}

CLI::App* CommandRegistry::AddCommand(CLI::App* parent, const std::string& name, const std::string& description,
                                      CommandFn run) {
  CLI::App* owner = parent != nullptr ? parent : &root_;
  CLI::App* app = owner->add_subcommand(name, description);
  std::string path = name;
  for (CLI::App* p = owner; p != nullptr && p != &root_; p = p->get_parent()) path = p->get_name() + " " + path;
  commands_.push_back({app, std::move(path), std::move(run)});
  return app;
}

int CommandRegistry::RunParsed() {
  for (const Entry& entry : commands_) {
    if (entry.app->parsed()) return entry.run();
  }
  for (CLI::App* group : groups_) {
    if (group->parsed()) {
      std::fprintf(stderr, "%s", group->help().c_str());
      std::fprintf(stderr, "presight: error: '%s' needs a subcommand\n", group->get_name().c_str());
      return 2;
    }
  }
  std::fprintf(stderr, "%s", root_.help().c_str());
  return 2;
}

std::vector<std::string> CommandRegistry::CommandNames() const {
  std::vector<std::string> names;
  for (const Entry& entry : commands_) names.push_back(entry.path);
  return names;
}

int ReportError(const Error& error) {
  std::fprintf(stderr, "presight: error: %s\n", error.message().c_str());
  return 1;
}

Result<std::vector<double>> ParseNumberList(std::string_view text, std::string_view what, int expected_count) {
  std::vector<double> values;
  std::string token;
  int index = 0;
  auto flush = [&]() -> Status {
    if (token.empty()) return OkStatus();
    ++index;
    const std::optional<double> v = ParseFiniteDouble(token);
    if (!v) {
      return Error(ErrorCode::kInvalidArgument,
                   std::string(what) + ": value " + std::to_string(index) + " '" + token + "' is not a finite number");
    }
    values.push_back(*v);
    token.clear();
    return OkStatus();
  };
  for (char c : text) {
    if (c == ' ' || c == ',' || c == '\t' || c == '\n' || c == '[' || c == ']' || c == ';') {
      PRESIGHT_TRY(flush());
    } else {
      token += c;
    }
  }
  PRESIGHT_TRY(flush());
  if (expected_count >= 0 && static_cast<int>(values.size()) != expected_count) {
    return Error(ErrorCode::kInvalidArgument, std::string(what) + ": expected " + std::to_string(expected_count) +
                                                  " numbers, got " + std::to_string(values.size()));
  }
  return values;
}

}  // namespace presight::exe
