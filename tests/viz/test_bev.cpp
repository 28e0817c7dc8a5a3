// Colour wheel values, PNG output and the bird's-eye renderer.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <fstream>

#include "teflow/viz/bev.hpp"
#include "teflow/viz/flow_colors.hpp"

namespace teflow {
namespace {

TEST(FlowColors, WheelByHand) {
  // Zero flow is white; flow along +x (angle atan2(-0, -1) = pi -> the last wheel entry ~ red).
  const Rgb zero = FlowColor(0, 0, 1);
  EXPECT_EQ(zero.r, 255);
  EXPECT_EQ(zero.g, 255);
  EXPECT_EQ(zero.b, 255);
  // Flow along -x: atan2(0, 1) = 0 -> fk = 27 of 55 entries: the cyan-blue segment, (0, 208, 255).
  const Rgb minus_x = FlowColor(-1, 0, 1);
  EXPECT_EQ(minus_x.r, 0);
  EXPECT_EQ(minus_x.g, 208);
  EXPECT_EQ(minus_x.b, 255);
  // Half the radius fades half-way to white; beyond the radius colours darken.
  const Rgb half = FlowColor(-0.5, 0, 1);
  EXPECT_EQ(half.r, 127);
  const Rgb beyond = FlowColor(-2, 0, 1);
  EXPECT_EQ(beyond.b, 191);
}

TEST(Bev, RendersPointsLegendAndWritesAPng) {
  const torch::Tensor points = torch::tensor({{10.f, 0.f, 0.f}, {-5.f, 5.f, -1.7f}});
  const torch::Tensor flow = torch::tensor({{-1.f, 0.f, 0.f}, {0.f, 0.f, 0.f}});
  const torch::Tensor ground = torch::tensor({false, true});
  const Image image = RenderBev(
      points, flow, ground, torch::Tensor(), BevOptions().range(20).metres_per_pixel(0.1));
  EXPECT_EQ(image.width(), 400);
  EXPECT_EQ(image.height(), 510);         // view + legend strip
  const Rgb moving = image.At(300, 200);  // x = 10 m -> column 300, y = 0 -> row 200
  EXPECT_EQ(moving.g, 208);
  const Rgb ground_px = image.At(150, 150);
  EXPECT_EQ(ground_px.r, 200);
  const std::string path =
      (std::filesystem::temp_directory_path() / ("teflow_bev_" + std::to_string(getpid()) + ".png"))
          .string();
  image.WritePng(path);
  std::ifstream in(path, std::ios::binary);
  char signature[8];
  in.read(signature, 8);
  EXPECT_EQ(std::string(signature + 1, 3), "PNG");
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace teflow
