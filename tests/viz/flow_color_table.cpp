// flow_color_table — prints teflow::FlowColor on a table of flows as JSON lines [u, v, radius, r,
// g, b] for the browser test of the viewer (viewer/test/browser_test.mjs), which checks the page's
// JavaScript colour wheel against it.
#include <cstdio>

#include "teflow/viz/flow_colors.hpp"

int main() {
  std::printf("[");
  bool first = true;
  for (const double radius : {0.5, 1.0, 2.0}) {
    for (int i = -6; i <= 6; ++i) {
      for (int j = -6; j <= 6; ++j) {
        const double u = 0.23 * i, v = 0.19 * j;
        const teflow::Rgb c = teflow::FlowColor(u, v, radius);
        std::printf(
            "%s\n[%.17g, %.17g, %.17g, %d, %d, %d]", first ? "" : ",", u, v, radius, c.r, c.g, c.b);
        first = false;
      }
    }
  }
  std::printf("\n]\n");
  return 0;
}
