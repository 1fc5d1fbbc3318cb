#include "commands.h"

#include <iostream>

namespace umf::cli {

CLI::App* Registry::add(CLI::App& parent, const std::string& name, const std::string& description,
                        std::function<int()> run) {
  CLI::App* command = parent.add_subcommand(name, description);
  commands_.emplace_back(command, std::move(run));
  return command;
}

CLI::App* Registry::add_group(CLI::App& parent, const std::string& name,
                              const std::string& description) {
  CLI::App* group = parent.add_subcommand(name, description);
  group->require_subcommand(1);
  return group;
}

int Registry::run_selected() const {
  for (const auto& [command, run] : commands_)
    if (command->parsed()) return run();
  std::cerr << app_.help();
  return kExitUsage;
}

void register_all(Registry& registry) {
  register_help(registry);
  register_import(registry);
  register_export(registry);
  register_info(registry);
  register_corpus(registry);
  register_bench(registry);
  register_vocab(registry);
  register_humanoid(registry);
  register_retarget(registry);
  register_render(registry);
  register_score(registry);
  register_serve(registry);
  register_subscribe(registry);
  register_vae(registry);
  register_flow(registry);
  register_eval(registry);
}

void register_help(Registry& registry) {
  CLI::App& app = registry.app();
  registry.add(app, "help", "Print this help", [&app] {
    // app.help() would describe the selected subcommand (`help` itself); format the top level.
    std::cout << app.get_formatter()->make_help(&app, "umf", CLI::AppFormatMode::Normal);
    return kExitOk;
  });
}

}  // namespace umf::cli
