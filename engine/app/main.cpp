// The `cavern` command line. Exit codes: 0 success, 2 bad input (one line naming the file and
// the JSON pointer or line:column), 1 runtime failure.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "core/errors.hpp"

int main(int argc, char** argv) {
  CLI::App app{"cavern: a scenario testbed for safety filters on exploring aerial robots"};
  app.require_subcommand(1);
  app.set_version_flag("--version", CAVERN_VERSION);

  std::vector<std::unique_ptr<cavern::Command>> cmds = cavern::make_commands();
  for (auto& c : cmds) c->add_to(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    std::fprintf(stderr, "cavern: %s (see cavern --help)\n", what.c_str());
    return 2;
  }
  try {
    for (auto& c : cmds)
      if (c->parsed()) return c->run();
    return 2;
  } catch (const cavern::InputError& e) {
    std::fprintf(stderr, "cavern: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cavern: runtime error: %s\n", e.what());
    return 1;
  }
}
