// skyline_query_publisher against a real master: the query's image, sky mask and camera_info are
// the set's files with one stamp in the camera's optical frame; tf base_footprint -> the optical
// frame holds the query's pitch and roll, dem -> <camera>_ground_truth and ~ground_truth its true
// pose; skyline_localization fed by it gives an accepted fix near that truth (the demo's chain);
// a cycling publisher shows each query in turn with tf at each image's stamp; a bad index or
// query folder stops the node naming the parameter.
#include <cmath>
#include <map>

#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_ros/transform_listener.h>
#include <opencv2/imgcodecs.hpp>

#include "node_runner.h"
#include "planetary_perception/SkylineFix.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/ros/tf_lookup.h"
#include "planetary_perception/skyline_localization/delineation.h"
#include "planetary_perception/skyline_localization/dem.h"
#include "planetary_perception/skyline_localization/queries.h"

#include "spin_until.h"

namespace pp = planetary_perception;
namespace sky = planetary_perception::skyline;

namespace {

using planetary_perception::testing::spinUntil;

constexpr double kDeg = M_PI / 180.0;
constexpr double kCameraHeightM = 2.0;  // the shipped config's, and the test queries'

struct Fixture {
  sky::QuerySet set;
  sky::Dem dem;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture f;
    ros::NodeHandle pnh("~");
    std::string folder, dem;
    pnh.getParam("queries", folder);
    pnh.getParam("dem", dem);
    auto set = sky::loadQuerySet(folder);
    if (!set)
      ADD_FAILURE() << set.error();
    else
      f.set = *set;
    auto d = sky::loadDem(dem);
    if (!d)
      ADD_FAILURE() << d.error();
    else
      f.dem = *d;
    return f;
  }();
  return f;
}

pp::Pose truthOf(const sky::Query& q) {
  return pp::makePose(Eigen::AngleAxisd(q.heading_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                      Eigen::Vector3d(q.x_m, q.y_m, fixture().dem.heightAt(q.x_m, q.y_m) + kCameraHeightM));
}

}  // namespace

TEST(SkylineQueryPublisher, PublishesTheQuerysFilesWithOneStampAndItsTf) {
  const auto& f = fixture();
  ASSERT_FALSE(f.set.queries.empty());
  const sky::Query& q = f.set.queries[0];
  ros::NodeHandle nh;
  sensor_msgs::ImageConstPtr image, mask;
  sensor_msgs::CameraInfoConstPtr info;
  geometry_msgs::PoseStampedConstPtr truth;
  auto s1 = nh.subscribe<sensor_msgs::Image>("skyline_camera/image", 1, [&](const auto& m) { image = m; });
  auto s2 = nh.subscribe<sensor_msgs::Image>("skyline_camera/sky_mask", 1, [&](const auto& m) { mask = m; });
  auto s3 = nh.subscribe<sensor_msgs::CameraInfo>("skyline_camera/camera_info", 1, [&](const auto& m) { info = m; });
  auto s4 = nh.subscribe<geometry_msgs::PoseStamped>("skyline_query_publisher/ground_truth", 1,
                                                     [&](const auto& m) { truth = m; });
  ASSERT_TRUE(spinUntil(
      [&] {
        return image && mask && info && truth && image->header.stamp == mask->header.stamp &&
               image->header.stamp == info->header.stamp;
      },
      20))
      << "no image, sky mask, camera_info and ground truth with one stamp";
  EXPECT_EQ(image->header.frame_id, "skyline_camera_optical_frame");
  EXPECT_EQ(mask->header.frame_id, "skyline_camera_optical_frame");
  EXPECT_EQ(info->header.frame_id, "skyline_camera_optical_frame");
  const cv::Mat file_image = cv::imread(q.image, cv::IMREAD_UNCHANGED);
  const cv::Mat file_mask = cv::imread(q.sky_mask, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(file_image.empty());
  const auto got_image = pp::glue::toCvImage(*image);
  const auto got_mask = pp::glue::toCvImage(*mask, "mono8");
  ASSERT_TRUE(got_image.ok() && got_mask.ok());
  EXPECT_EQ(image->encoding, file_image.channels() == 1 ? "mono8" : "bgr8");
  EXPECT_EQ(cv::norm(*got_image, file_image, cv::NORM_INF), 0.0) << "the image is not " << q.image;
  EXPECT_EQ(cv::norm(*got_mask, file_mask, cv::NORM_INF), 0.0) << "the sky mask is not " << q.sky_mask;
  EXPECT_EQ(static_cast<int>(info->width), f.set.camera_info.width);
  EXPECT_EQ(info->K[0], f.set.camera_info.K(0, 0));

  tf2_ros::Buffer buffer;
  tf2_ros::TransformListener listener(buffer);
  const auto optical = pp::glue::lookupTransform(buffer, "base_footprint", "skyline_camera_optical_frame", ros::Time(0),
                                                 ros::Duration(5));
  ASSERT_TRUE(optical.ok()) << optical.error();
  EXPECT_TRUE(optical->linear().isApprox(sky::levelledFromOptical(q.pitch_deg * kDeg, q.roll_deg * kDeg), 1e-9));
  EXPECT_LT(optical->translation().norm(), 1e-12);
  const auto T_truth =
      pp::glue::lookupTransform(buffer, "dem", "skyline_camera_ground_truth", ros::Time(0), ros::Duration(5));
  ASSERT_TRUE(T_truth.ok()) << T_truth.error();
  EXPECT_TRUE(T_truth->isApprox(truthOf(q), 1e-9)) << T_truth->matrix() << "\nagainst\n" << truthOf(q).matrix();
  EXPECT_EQ(truth->header.frame_id, "dem");
  EXPECT_TRUE(pp::glue::toPose(truth->pose).isApprox(truthOf(q), 1e-9));
}

TEST(SkylineQueryPublisher, FeedsSkylineLocalizationToAnAcceptedFixNearTheTruth) {
  const sky::Query& q = fixture().set.queries.at(0);
  ros::NodeHandle nh;
  planetary_perception::SkylineFixConstPtr fix;
  auto sub = nh.subscribe<planetary_perception::SkylineFix>("skyline_localization/fix", 5, [&](const auto& m) {
    if (!(fix && fix->accepted)) fix = m;
  });
  ASSERT_TRUE(spinUntil([&] { return fix && fix->accepted; }, 60))
      << (fix ? "no accepted fix; last: " + fix->message : std::string("no fix"));
  const auto& p = fix->pose.pose.position;
  const double error_m = std::hypot(p.x - q.x_m, p.y - q.y_m);
  const double heading_error_deg = std::abs(std::remainder(fix->heading_rad - q.heading_deg * kDeg, 2 * M_PI)) / kDeg;
  std::printf("fix (%.1f, %.1f) m, heading %.3f deg against (%.1f, %.1f), %.3f: %.1f m, %.3f deg; %.2f s\n", p.x, p.y,
              fix->heading_rad / kDeg, q.x_m, q.y_m, q.heading_deg, error_m, heading_error_deg, fix->processing_time_s);
  EXPECT_LT(error_m, 100.0) << fix->message;
  EXPECT_LT(heading_error_deg, 0.5) << fix->message;
}

TEST(SkylineQueryPublisher, CyclingShowsEachQueryWithTfAtItsStamp) {
  const auto& f = fixture();
  ASSERT_GE(f.set.queries.size(), 2u);
  ros::NodeHandle nh;
  tf2_ros::Buffer buffer;
  tf2_ros::TransformListener listener(buffer);
  std::map<double, geometry_msgs::PoseStamped> truths;  // by stamp
  std::vector<ros::Time> images;
  auto s1 = nh.subscribe<geometry_msgs::PoseStamped>("cycling_publisher/ground_truth", 10,
                                                     [&](const auto& m) { truths[m->header.stamp.toSec()] = *m; });
  auto s2 = nh.subscribe<sensor_msgs::Image>("cycling_camera/image", 10,
                                             [&](const auto& m) { images.push_back(m->header.stamp); });
  ASSERT_TRUE(spinUntil([&] { return images.size() >= 2 * f.set.queries.size() + 1; }, 20));
  std::vector<int> seen(f.set.queries.size(), 0);
  for (std::size_t i = 1; i < images.size(); ++i) {  // the first may predate the tf listener
    const ros::Time stamp = images[i];
    ASSERT_TRUE(truths.count(stamp.toSec())) << "no ground truth at the image's stamp " << stamp;
    const pp::Pose T = pp::glue::toPose(truths[stamp.toSec()].pose);
    int k = -1;
    for (std::size_t j = 0; j < f.set.queries.size(); ++j)
      if (T.isApprox(truthOf(f.set.queries[j]), 1e-9)) k = static_cast<int>(j);
    ASSERT_GE(k, 0) << "the ground truth at " << stamp << " is no query's";
    ++seen[k];
    const auto optical =
        pp::glue::lookupTransform(buffer, "base_footprint", "cycling_camera_optical_frame", stamp, ros::Duration(2));
    ASSERT_TRUE(optical.ok()) << optical.error();
    const auto& q = f.set.queries[k];
    EXPECT_TRUE(optical->linear().isApprox(sky::levelledFromOptical(q.pitch_deg * kDeg, q.roll_deg * kDeg), 1e-9))
        << "tf at " << stamp << " is not query " << k << "'s pitch and roll";
    const auto gt = pp::glue::lookupTransform(buffer, "dem", "cycling_camera_ground_truth", stamp, ros::Duration(2));
    ASSERT_TRUE(gt.ok()) << gt.error();
    EXPECT_TRUE(gt->isApprox(T, 1e-9));
  }
  for (std::size_t j = 0; j < seen.size(); ++j) EXPECT_GT(seen[j], 0) << "query " << j << " never shown";
}

TEST(SkylineQueryPublisher, ABadIndexOrQueryFolderStopsTheNodeNamingIt) {
  ros::NodeHandle pnh("~");
  std::string queries, dem;
  ASSERT_TRUE(pnh.getParam("queries", queries));
  ASSERT_TRUE(pnh.getParam("dem", dem));
  ros::param::set("/bad_index/queries", queries);
  ros::param::set("/bad_index/dem", dem);
  ros::param::set("/bad_index/index", 99);
  auto run = pp::testing::runNodeBinary(SKYLINE_QUERY_PUBLISHER_BIN, "__name:=bad_index");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("/bad_index/index"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("has " + std::to_string(fixture().set.queries.size()) + " queries"), std::string::npos)
      << run.output;

  const std::string missing = "/tmp/pp_no_such_queries_" + std::to_string(::getpid());
  ros::param::set("/no_queries/queries", missing);
  ros::param::set("/no_queries/dem", dem);
  run = pp::testing::runNodeBinary(SKYLINE_QUERY_PUBLISHER_BIN, "__name:=no_queries");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("/no_queries/queries"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find(missing), std::string::npos) << run.output;

  ros::param::set("/bad_dem/queries", queries);
  ros::param::set("/bad_dem/dem", missing + ".tif");
  run = pp::testing::runNodeBinary(SKYLINE_QUERY_PUBLISHER_BIN, "__name:=bad_dem");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("/bad_dem/dem"), std::string::npos) << run.output;
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_skyline_query_publisher");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
