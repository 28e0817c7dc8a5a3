// teflow version — the versions of teflow and of the LibTorch it was built against.
#include <iostream>

#include "command.hpp"
#include "teflow/core/version.hpp"

namespace teflow_apps {
namespace {

class VersionCommand : public Command {
 public:
  CLI::App* AddTo(CLI::App& app, CommandContext&) override {
    return app.add_subcommand("version", "print versions");
  }

  int Run(const CommandContext&) override {
    std::cout << "teflow " << TEFLOW_VERSION_STRING << ", LibTorch " << TEFLOW_TORCH_VERSION_MAJOR
              << "." << TEFLOW_TORCH_VERSION_MINOR << "\n";
    return 0;
  }
};

}  // namespace

std::unique_ptr<Command> MakeVersionCommand() { return std::make_unique<VersionCommand>(); }

}  // namespace teflow_apps
