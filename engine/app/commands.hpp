// Subcommands of the `cavern` command line, one class each.
#ifndef CAVERN_APP_COMMANDS_HPP
#define CAVERN_APP_COMMANDS_HPP

#include <CLI/CLI.hpp>
#include <memory>
#include <vector>

namespace cavern {

class Command {
 public:
  virtual ~Command() = default;
  // Registers the subcommand and its options.
  virtual void add_to(CLI::App& app) = 0;
  // Runs it; returns the exit code. Throws InputError (exit 2) or anything else (exit 1).
  virtual int run() = 0;
  bool parsed() const { return sub_ && sub_->parsed(); }

 protected:
  CLI::App* sub_ = nullptr;
};

std::vector<std::unique_ptr<Command>> make_commands();

namespace viewer {
// Defined by the viewer library (viewer/): appends `render` and `plot`.
void register_commands(std::vector<std::unique_ptr<Command>>& cmds);
}  // namespace viewer

}  // namespace cavern

#endif
