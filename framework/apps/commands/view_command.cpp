// teflow view — an interactive 3-D viewer in the browser (teflow/run/view_export.hpp):
//
//   teflow view --data SOURCE [--split val] [--scene S] [--first-frame T] [--frames N]
//               [--pred NAME=FOLDER | --pred NAME=key:DATASET | --pred FOLDER]... [--labels DIR]
//               [--votes [--checkpoint model.pt]] [--experiment EXP.yaml [--variant V]
//               [--profile P] [--set a.b=v]] --out DIR [--serve [--port 8000]]
//   teflow view --serve --out DIR          serve a folder written before
//
// --experiment gives what the command line leaves out: the data section, the label chain (its
// cached labels-<hash>/ folder) and, for --votes, the supervisor and backbone.
#include <unistd.h>

#include <filesystem>
#include <iostream>

#include "command.hpp"
#include "override_flags.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/number_text.hpp"
#include "teflow/core/static_file_server.hpp"
#include "teflow/run/session.hpp"
#include "teflow/run/view_export.hpp"

namespace teflow_apps {
namespace {

// "--pred NAME=FOLDER", "--pred NAME=key:DATASET" or "--pred FOLDER" (named after the folder).
teflow::ViewPrediction ParsePrediction(const std::string& flag) {
  teflow::ViewPrediction p;
  const std::size_t eq = flag.find('=');
  std::string value = eq == std::string::npos ? flag : flag.substr(eq + 1);
  if (eq != std::string::npos) p.name = flag.substr(0, eq);
  if (value.rfind("key:", 0) == 0) {
    p.key = value.substr(4);
    if (p.name.empty()) p.name = p.key;
  } else {
    if (!std::filesystem::is_directory(value)) {
      throw teflow::ConfigError("--pred " + flag + ": " + value +
                                " is not a folder; give NAME=FOLDER (a `teflow predict --out` "
                                "folder) or NAME=key:DATASET (a dataset of the scene files)");
    }
    p.folder = value;
    if (p.name.empty())
      p.name = std::filesystem::path(value).lexically_normal().filename().string();
  }
  if (p.name.empty() || p.key.empty())
    throw teflow::ConfigError("--pred " + flag + ": empty name or dataset");
  return p;
}

class ViewCommand : public Command {
 public:
  CLI::App* AddTo(CLI::App& app, CommandContext&) override {
    command_ = app.add_subcommand(
        "view",
        "an interactive 3-D viewer in the browser: scene, labels, ground truth, predictions, "
        "errors and TeFlow's votes (a static folder; --serve serves it)");
    command_->add_option("--data",
                         request_.data_source_flag,
                         "synth:<preset> | h5:<folder> | kitti:<folder> | a folder of .h5 scenes");
    command_->add_option("--split", request_.view.split, "train | val")->capture_default_str();
    command_->add_option("--scene", request_.view.scene, "scene name (default: the split's first)");
    command_->add_option("--first-frame", request_.view.first_frame, "first frame shown");
    command_->add_option("--frames", request_.view.frames, "frames shown (default: to the end)");
    command_->add_option(
        "--pred",
        preds_,
        "a prediction beside the ground truth: NAME=FOLDER (teflow predict --out), "
        "NAME=key:DATASET (in the scene files) or FOLDER (repeatable: one view each)");
    command_->add_option("--labels",
                         request_.view.labels,
                         "folder of label sidecars (cache/labels-<hash>/, which a run logs)");
    command_->add_flag("--votes",
                       request_.view.votes,
                       "run the supervisor on every frame: a click on a cluster shows its "
                       "candidates, votes and target");
    command_->add_option("--checkpoint",
                         request_.view.supervise.checkpoint,
                         "with --votes: the trained backbone whose prediction the supervisor sees "
                         "(default: zero, the start of training)");
    command_->add_option("--experiment", experiment_, "take data, labels, supervisor from it");
    command_->add_option("--variant", variant_, "with --experiment: the variant");
    command_->add_option("--profile", profile_, "with --experiment: smoke | cpu | paper");
    overrides_.AddTo(command_);
    command_->add_option("--out", request_.view.out, "the folder to write (or to --serve)")
        ->required();
    command_->add_option("--max-flow", request_.view.max_flow, "colour wheel radius (m/frame)")
        ->capture_default_str();
    command_->add_option("--max-error", request_.view.max_error, "top of the error scale (m)")
        ->capture_default_str();
    command_->add_flag("--serve", serve_, "serve the folder on 127.0.0.1 after writing it");
    command_->add_option("--port", port_, "with --serve: the port (0 = any free one)")
        ->capture_default_str();
    return command_;
  }

  int Run(const CommandContext& context) override {
    const bool write = !request_.data_source_flag.empty() || !experiment_.empty();
    if (!write && !serve_) {
      throw teflow::ConfigError(
          "view: give --data SOURCE (or --experiment EXP.yaml) to write a viewer folder, or "
          "--serve to serve one written before");
    }
    if (write) Write(context);
    if (serve_) Serve();
    return 0;
  }

 private:
  struct Request {
    std::string data_source_flag;
    teflow::ViewRequest view;
  };

  void Write(const CommandContext& context) {
    LoadPluginsWarningOnFailures(context.plugin_dirs);
    teflow::ViewRequest& view = request_.view;
    view.supervise.threads = teflow::SetThreads(0);
    if (!experiment_.empty()) {
      const teflow::ExperimentPlan plan =
          LoadOneVariant(experiment_, profile_, variant_, overrides_.Parse());
      view.data = plan.variants.front().config.data();
      TakeSuperviseSettings(plan, view.supervise, false, false);
      view.label_chain = view.supervise.label_chain;
      PrintVariantLine(plan);
    } else {
      overrides_.RefuseWithoutExperiment(variant_, profile_);
    }
    if (!request_.data_source_flag.empty())
      view.data.source(DataSourceFlag(request_.data_source_flag)).train("").val("");
    for (const std::string& p : preds_) view.predictions.push_back(ParsePrediction(p));
    const teflow::ViewSummary s = teflow::WriteViewFolder(view);
    std::cout << "scene   " << s.scene << " of " << s.source << "\nframes  " << s.frames
              << " (up to " << s.max_points << " points each)\nviews  ";
    for (const std::string& v : s.views) std::cout << " [" << v << "]";
    std::cout << "\nlabels  " << s.labels_from << "\n";
    if (view.votes) std::cout << "votes   " << s.vote_frames << " frames\n";
    std::cout << "wrote " << view.out << "/ ("
              << teflow::FixedDecimal(static_cast<double>(s.bytes) / 1e6, 1) << " MB)\n";
    if (!serve_) {
      std::cout << "open it with: teflow view --serve --out " << view.out
                << "  (a browser needs a server for the page's modules)\n";
    }
  }

  void Serve() {
    teflow::StaticFileServer server(request_.view.out, port_);
    const int port = server.port();
    char host[256] = "this-machine";
    gethostname(host, sizeof host - 1);
    std::cout << "serving " << request_.view.out << "/ at http://127.0.0.1:" << port
              << "/  (Ctrl-C stops)\nfrom another machine: ssh -N -L " << port
              << ":127.0.0.1:" << port << " <you>@" << host
              << "  then open http://127.0.0.1:" << port << "/" << std::endl;
    server.Run();
  }

  CLI::App* command_ = nullptr;
  Request request_;
  std::vector<std::string> preds_;
  std::string experiment_, variant_, profile_;
  OverrideFlags overrides_;
  bool serve_ = false;
  int port_ = 8000;
};

}  // namespace

std::unique_ptr<Command> MakeViewCommand() { return std::make_unique<ViewCommand>(); }

}  // namespace teflow_apps
