// What the demo_report node waits for and prints (config/demo_report.yaml).
#pragma once

#include <string>
#include <vector>

#include "planetary_perception/common/config.h"

namespace planetary_perception {

struct DemoReportConfig {
  std::string reference_frame = "base_link";  ///< frame the rover frames are printed in
  std::vector<std::string> frames;            ///< frames that must appear in tf
  double timeout_s = 10.0;                    ///< wait for each frame at most this long [s]

  static DemoReportConfig fromConfig(ConfigReader& r) {
    DemoReportConfig c;
    r.read("reference_frame", c.reference_frame, frameId());
    r.require("frames", c.frames);
    if (c.frames.empty()) r.fail("frames", "must name at least one frame");
    for (std::size_t i = 0; i < c.frames.size(); ++i)
      if (auto problem = frameId()(c.frames[i])) r.fail("frames[" + std::to_string(i) + "]", *problem);
    r.read("timeout_s", c.timeout_s, positive<double>());
    return c;
  }
};

}  // namespace planetary_perception
