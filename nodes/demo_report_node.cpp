// demo_report: waits for what the suite publishes and prints it for `make demo`, then exits
// (0 when everything it was told to expect arrived, 1 otherwise). Each node adds its results here.
#include <cstdio>

#include <ros/ros.h>
#include <tf2_ros/transform_listener.h>

#include "planetary_perception/common/demo_report_config.h"
#include "planetary_perception/common/se3.h"
#include "planetary_perception/ros/param_loader.h"
#include "planetary_perception/ros/tf_lookup.h"

namespace pp = planetary_perception;

int main(int argc, char** argv) {
  ros::init(argc, argv, "demo_report");
  int status = 1;
  const int started = pp::glue::runNode([&status] {
    ros::NodeHandle pnh("~");
    const auto cfg = pp::glue::loadConfig<pp::DemoReportConfig>(pnh);
    tf2_ros::Buffer buffer;
    tf2_ros::TransformListener listener(buffer);

    std::printf("\n== planetary_perception demo ==\n");
    std::printf("Rover frames (tf, relative to %s): x y z [m], roll pitch yaw [deg]\n", cfg.reference_frame.c_str());
    int missing = 0;
    for (const std::string& frame : cfg.frames) {
      auto T =
          pp::glue::lookupTransform(buffer, cfg.reference_frame, frame, ros::Time(0), ros::Duration(cfg.timeout_s));
      if (!T) {
        std::printf("  %-36s MISSING: %s\n", frame.c_str(), T.error().c_str());
        ++missing;
        continue;
      }
      // Rounding noise would print as "-0.0".
      const auto tidy = [](Eigen::Vector3d v) {
        return v.unaryExpr([](double x) { return std::abs(x) < 1e-9 ? 0.0 : x; });
      };
      const Eigen::Vector3d t = tidy(T->translation());
      const Eigen::Vector3d rpy = tidy(pp::rpyFromRotation(T->linear()) * 180.0 / M_PI);
      std::printf("  %-36s %7.3f %7.3f %7.3f   %7.1f %7.1f %7.1f\n", frame.c_str(), t.x(), t.y(), t.z(), rpy.x(),
                  rpy.y(), rpy.z());
    }
    std::printf("%zu of %zu frames present\n\n", cfg.frames.size() - missing, cfg.frames.size());
    if (missing == 0)
      std::printf("demo: OK\n");
    else
      std::printf("demo: FAILED (%d frames missing)\n", missing);
    std::fflush(stdout);
    status = missing == 0 ? 0 : 1;
  });
  return started != 0 ? started : status;
}
