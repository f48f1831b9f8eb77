// replay.launch and record.launch as a user runs them: a synthetic stereo bag played in a loop
// (rosbag play --clock --loop, use_sim_time) into the pipeline's SLAM and segmentation. Every pair
// is tracked; the second pass (the SLAM resets its map at the jump back in time) gives the first
// pass's odometry (to 1 nm); and a twin SLAM node taking the same replay gives it again, bit for
// bit in the first pass: in deterministic mode the output depends on the input alone, not on the
// timing of processes sharing the CPU. The segmentation labels the bag's images, /diagnostics_agg groups the nodes'
// statuses with their input rates, and the bag record.launch wrote holds the inputs and the odometry.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <mutex>
#include <set>
#include <utility>
#include <vector>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/network.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/Image.h>
#include <xmlrpcpp/XmlRpcClient.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include "spin_until.h"

namespace fs = std::filesystem;

namespace {

using planetary_perception::testing::spinUntil;

std::string param(const std::string& name) {
  std::string value;
  ros::NodeHandle("~").getParam(name, value);
  return value;
}

std::size_t pairsInBag(const std::string& path) {
  rosbag::Bag bag(path);
  rosbag::View view(bag, rosbag::TopicQuery("/fetch_camera/left/image_rect"));
  return view.size();
}

/// Asks a node to shut down over its XML-RPC API (what rosnode kill does): rosbag record then
/// closes its bag.
bool shutdownNode(const std::string& name) {
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ros::this_node::getName();
  args[1] = name;
  if (!ros::master::execute("lookupNode", args, result, payload, true)) return false;
  std::string host;
  std::uint32_t port = 0;
  if (!ros::network::splitURI(static_cast<std::string>(payload), host, port)) return false;
  XmlRpc::XmlRpcClient client(host.c_str(), static_cast<int>(port), "/");
  XmlRpc::XmlRpcValue request, response;
  request[0] = ros::this_node::getName();
  request[1] = "test_replay: the replay is checked";
  return client.execute("shutdown", request, response);
}

}  // namespace

TEST(Replay, TwoPassesAndATwinGiveTheSameOdometryAndTheRecordHoldsIt) {
  ros::NodeHandle nh;
  const auto test_start = fs::file_time_type::clock::now();
  const std::string bag_path = param("bag");
  const std::size_t pairs = pairsInBag(bag_path);
  ASSERT_GT(pairs, 10u) << bag_path;

  bool sim_time = false;
  ASSERT_TRUE(nh.getParam("/use_sim_time", sim_time) && sim_time) << "replay.launch must set /use_sim_time";

  std::mutex mutex;
  std::vector<nav_msgs::Odometry> odometry, twin;
  std::set<ros::Time> labelled;
  std::vector<diagnostic_msgs::DiagnosticStatus> aggregated;
  auto odometry_sub = nh.subscribe<nav_msgs::Odometry>("/stereo_slam/odometry", 200, [&](const auto& m) {
    std::lock_guard<std::mutex> lock(mutex);
    odometry.push_back(*m);
  });
  auto twin_sub = nh.subscribe<nav_msgs::Odometry>("/stereo_slam_twin/odometry", 200, [&](const auto& m) {
    std::lock_guard<std::mutex> lock(mutex);
    twin.push_back(*m);
  });
  // A subscriber makes the segmentation run (it segments only while someone listens).
  auto labels_sub = nh.subscribe<sensor_msgs::Image>("/fetch_camera/left/segmentation/labels", 50, [&](const auto& m) {
    std::lock_guard<std::mutex> lock(mutex);
    labelled.insert(m->header.stamp);
  });
  auto agg_sub = nh.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics_agg", 5, [&](const auto& m) {
    std::lock_guard<std::mutex> lock(mutex);
    aggregated = m->status;
  });

  // Two passes at real time (about 8 s each) plus the processing: every pair tracked by both nodes.
  const auto tracked = [&](std::size_t n) {
    return spinUntil(
        [&] {
          std::lock_guard<std::mutex> lock(mutex);
          return odometry.size() >= n && twin.size() >= n;
        },
        200.0);
  };
  ASSERT_TRUE(tracked(2 * pairs)) << odometry.size() << " and " << twin.size()
                                  << " odometry messages (pipeline, twin) of two passes of the bag's " << pairs
                                  << " pairs";
  std::vector<nav_msgs::Odometry> pipeline, other;
  {
    std::lock_guard<std::mutex> lock(mutex);
    pipeline.assign(odometry.begin(), odometry.begin() + 2 * pairs);
    other.assign(twin.begin(), twin.begin() + 2 * pairs);
  }
  const std::vector<nav_msgs::Odometry> first(pipeline.begin(), pipeline.begin() + pairs);
  // The same input, processed in the same order from an empty map. Bit for bit in a fresh process
  // (the first pass, in two processes). After a reset, in a process whose heap the first pass
  // shaped, an occasional pose differs in its last bits (seen once in 5 runs, at one pair; a sum's
  // order can follow its data's alignment), so a later pass is held to 1 nm and 1e-9; the largest
  // difference is printed.
  const auto expectSame = [&](const nav_msgs::Odometry& a, const nav_msgs::Odometry& b, double tolerance,
                              const std::string& what) {
    SCOPED_TRACE(what + " at " + std::to_string(a.header.stamp.toSec()));
    ASSERT_EQ(a.header.stamp, b.header.stamp);
    const auto& p = a.pose.pose;
    const auto& q = b.pose.pose;
    for (const auto& [x, y] : {std::pair{p.position.x, q.position.x}, std::pair{p.position.y, q.position.y},
                               std::pair{p.position.z, q.position.z}, std::pair{p.orientation.w, q.orientation.w},
                               std::pair{p.orientation.x, q.orientation.x}, std::pair{p.orientation.y, q.orientation.y},
                               std::pair{p.orientation.z, q.orientation.z}}) {
      if (tolerance == 0)
        EXPECT_EQ(x, y);
      else
        EXPECT_NEAR(x, y, tolerance);
    }
  };
  double largest = 0;
  for (std::size_t i = 0; i < pairs; ++i) {
    const auto& p = first[i].pose.pose.position;
    const auto& q = pipeline[pairs + i].pose.pose.position;
    largest = std::max({largest, std::abs(p.x - q.x), std::abs(p.y - q.y), std::abs(p.z - q.z)});
  }
  std::printf("second pass against the first: largest position difference %.3g m\n", largest);
  for (std::size_t i = 0; i < pairs; ++i) {
    expectSame(first[i], pipeline[pairs + i], 1e-9, "pair " + std::to_string(i) + " of the second pass");
    EXPECT_EQ(first[i].header.frame_id, "map");
  }
  for (std::size_t i = 0; i < 2 * pairs; ++i) {
    expectSame(pipeline[i], other[i], i < pairs ? 0.0 : 1e-9, "the twin's message " + std::to_string(i));
    EXPECT_EQ(other[i].header.frame_id, "twin_map");
  }
  if (HasFailure()) return;
  const ros::Time last_stamp = first.back().header.stamp;
  EXPECT_GT(last_stamp - first.front().header.stamp, ros::Duration(5.0)) << "the odometry covers the bag";

  // The segmentation labelled images of the bag (their stamps are the bag's).
  ASSERT_TRUE(spinUntil([&] { return !labelled.empty(); }, 10.0)) << "no labels from the segmentation";
  EXPECT_GE(*labelled.begin(), first.front().header.stamp);
  EXPECT_LE(*labelled.rbegin(), last_stamp);

  // The aggregator groups the nodes under Perception, with the nodes' input rates.
  ASSERT_TRUE(spinUntil(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return std::any_of(aggregated.begin(), aggregated.end(),
                           [](const auto& s) { return s.name == "/Perception/Stereo SLAM"; });
      },
      10.0))
      << "no /Perception/Stereo SLAM in /diagnostics_agg";
  {
    std::lock_guard<std::mutex> lock(mutex);
    bool rate_seen = false;
    for (const auto& s : aggregated) {
      if (s.name.find("/Perception/Stereo SLAM/") != 0) continue;
      for (const auto& kv : s.values)
        if (kv.key == "input rate [Hz]") rate_seen = true;
    }
    EXPECT_TRUE(rate_seen) << "the SLAM's status under /Perception/Stereo SLAM has no input rate";
  }

  // The recorder closes its bag on shutdown; it holds the inputs and the odometry published so far.
  std::size_t odometry_published;
  {
    std::lock_guard<std::mutex> lock(mutex);
    odometry_published = odometry.size();
  }
  ASSERT_TRUE(shutdownNode("/recorder")) << "cannot reach rosbag record (/recorder)";
  const fs::path prefix = param("record_prefix");
  fs::path recorded;  // this run's: the newest closed bag of the prefix, written since the test began
  ASSERT_TRUE(spinUntil(
      [&] {
        if (!fs::exists(prefix.parent_path())) return false;
        for (const auto& e : fs::directory_iterator(prefix.parent_path()))
          if (e.path().extension() == ".bag" &&
              e.path().filename().string().rfind(prefix.filename().string(), 0) == 0 &&
              e.last_write_time() >= test_start &&
              (recorded.empty() || e.last_write_time() > fs::last_write_time(recorded)))
            recorded = e.path();
        return !recorded.empty();
      },
      20.0))
      << "record.launch wrote no closed bag named " << prefix << "_<date>.bag";
  rosbag::Bag bag(recorded.string());
  rosbag::View odometry_view(bag, rosbag::TopicQuery("/stereo_slam/odometry"));
  rosbag::View images_view(bag, rosbag::TopicQuery(std::vector<std::string>{"/fetch_camera/left/image_rect",
                                                                            "/fetch_camera/right/image_rect"}));
  rosbag::View tf_view(bag, rosbag::TopicQuery("/tf"));
  // The recorder subscribed before the first pass; a message in flight at its shutdown may be missing.
  EXPECT_GE(odometry_view.size() + 2, odometry_published) << recorded;
  EXPECT_GE(images_view.size(), 2 * pairs) << recorded << ": both images of every pair";
  EXPECT_GT(tf_view.size(), 0u) << recorded;
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_replay");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
