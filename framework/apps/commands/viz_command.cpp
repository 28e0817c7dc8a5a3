// teflow viz SCENE.h5 [--frame K] [--out PNG] [--key flow|METHOD] [--range M] [--max-flow M]
//               [--next] — a bird's-eye PNG of one frame, points coloured by their residual flow.
#include <torch/torch.h>

#include <iostream>

#include "command.hpp"
#include "teflow/core/error.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/geometry/rigid.hpp"
#include "teflow/viz/bev.hpp"

namespace teflow_apps {
namespace {

class VizCommand : public Command {
 public:
  CLI::App* AddTo(CLI::App& app, CommandContext&) override {
    CLI::App* command = app.add_subcommand(
        "viz", "bird's-eye PNG of a frame of an .h5 scene, points coloured by flow");
    command->add_option("scene", scene_, "OpenSceneFlow .h5 scene file")->required();
    command->add_option("--frame", frame_, "frame index (0-based)");
    command->add_option("--out", out_, "PNG file to write");
    command->add_option("--key", key_, "flow (ground truth) or a prediction's method name");
    command->add_option("--range", range_, "half width of the view (m)");
    command->add_option(
        "--max-flow", max_flow_, "colour-wheel radius (m/frame; 0 = per-frame maximum)");
    command->add_flag("--next", next_, "draw frame t+1 underneath (moved into frame t)");
    return command;
  }

  int Run(const CommandContext&) override {
    const teflow::H5Scene scene(scene_);
    if (frame_ < 0 || frame_ >= scene.size()) {
      throw teflow::ConfigError("--frame " + std::to_string(frame_) + ": " + scene_ +
                                " has frames 0.." + std::to_string(scene.size() - 1));
    }
    const teflow::Frame f = scene.Read(frame_);
    torch::Tensor residual, overlay;
    const bool has_next = frame_ + 1 < scene.size();
    teflow::Frame next;
    if (has_next) next = scene.Read(frame_ + 1);
    torch::Tensor absolute;
    if (key_ == "flow") {
      absolute = f.flow;
    } else if (f.extra.count(key_)) {
      absolute = f.extra.at(key_);
    } else {
      std::string keys;
      for (const auto& e : f.extra) keys += " " + e.first;
      throw teflow::ConfigError(
          "--key " + key_ + ": frame " + f.key + " of " + scene_ +
          " has no such prediction; datasets besides the layout keys:" + keys);
    }
    if (absolute.defined() && has_next)
      residual = absolute - teflow::PoseFlow(f.points, f.pose, next.pose);
    if (next_ && has_next)
      overlay = teflow::TransformPoints(next.points, teflow::RelativePose(next.pose, f.pose));
    teflow::BevOptions options;
    options.range(range_).max_flow(max_flow_).title(scene.name() + "  frame " +
                                                    std::to_string(frame_) + " (" + f.key + ")  " +
                                                    key_ + (residual.defined() ? "" : ": none"));
    teflow::RenderBev(f.points, residual, f.ground_mask, overlay, options).WritePng(out_);
    std::cout << "wrote " << out_ << "\n";
    return 0;
  }

 private:
  std::string scene_, out_ = "frame.png", key_ = "flow";
  int frame_ = 0;
  double range_ = 40.0, max_flow_ = 1.0;
  bool next_ = false;
};

}  // namespace

std::unique_ptr<Command> MakeVizCommand() { return std::make_unique<VizCommand>(); }

}  // namespace teflow_apps
