// skyline_localization against a real master, real topics and real tf: a query rendered on a
// synthetic DEM (image, sky mask, camera_info) with its pitch and roll in tf gives an accepted fix
// within one grid cell of the truth and its heading within 0.5 degrees, on ~fix and ~pose, and a
// ~score_map of the grid's size whose best cell is the truth's; a sky mask of another size gives
// a rejected fix naming both sizes and the node carries on; ~localize on the latest image, on a
// given image (with the request's pitch and roll when tf has none), and its refusals; a database
// made for another grid, or missing, stops the node naming it.
#include <algorithm>
#include <cmath>

#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <opencv2/imgcodecs.hpp>

#include "node_runner.h"
#include "planetary_perception/LocalizeSkyline.h"
#include "planetary_perception/SkylineFix.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/skyline_localization/database.h"
#include "planetary_perception/skyline_localization/delineation.h"
#include "planetary_perception/skyline_localization/queries.h"

namespace pp = planetary_perception;
namespace sky = planetary_perception::skyline;
using planetary_perception::SkylineFix;

namespace {

constexpr const char* kOpticalFrame = "skyline_camera_optical_frame";
constexpr const char* kGravityFrame = "base_footprint";
constexpr double kDeg = M_PI / 180.0;

struct Fixture {
  sky::QuerySet set;
  sky::Query query;
  cv::Mat image, mask;
  sky::CandidateGrid grid;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture f;
    ros::NodeHandle pnh("~");
    std::string folder;
    pnh.getParam("queries", folder);
    auto set = sky::loadQuerySet(folder);
    if (!set) ADD_FAILURE() << set.error();
    f.set = *set;
    if (f.set.queries.empty()) ADD_FAILURE() << folder << " has no queries";
    f.query = f.set.queries.at(0);
    f.image = cv::imread(f.query.image, cv::IMREAD_UNCHANGED);
    f.mask = cv::imread(f.query.sky_mask, cv::IMREAD_GRAYSCALE);
    double span_m = 0, spacing_m = 0;
    pnh.getParam("span_m", span_m);
    pnh.getParam("spacing_m", spacing_m);
    f.grid.span_x_m = f.grid.span_y_m = span_m;
    f.grid.spacing_m = spacing_m;
    return f;
  }();
  return f;
}

double angleBetween(double a, double b) { return std::abs(std::remainder(a - b, 2 * M_PI)); }

/// Publishes the query (and the static tf of its pitch and roll) and collects what the node says.
class QueryPublisher {
 public:
  /// Publishes on camera's topics for the node of that name.
  explicit QueryPublisher(const std::string& camera = "skyline_camera",
                          const std::string& node = "skyline_localization") {
    ros::NodeHandle nh;
    image_ = nh.advertise<sensor_msgs::Image>(camera + "/image", 2);
    mask_ = nh.advertise<sensor_msgs::Image>(camera + "/sky_mask", 2);
    info_ = nh.advertise<sensor_msgs::CameraInfo>(camera + "/camera_info", 2);
    fixes_ = nh.subscribe<SkylineFix>(
        node + "/fix", 10, [this](const planetary_perception::SkylineFixConstPtr& m) { fixes.push_back(*m); });
    poses_ = nh.subscribe<geometry_msgs::PoseWithCovarianceStamped>(
        node + "/pose", 10, [this](const geometry_msgs::PoseWithCovarianceStampedConstPtr& m) { poses.push_back(*m); });
    maps_ = nh.subscribe<nav_msgs::OccupancyGrid>(
        node + "/score_map", 10, [this](const nav_msgs::OccupancyGridConstPtr& m) { maps.push_back(*m); });
    // The camera's pitch and roll in tf; its yaw in base_footprint is arbitrary (the heading comes
    // from the match, not from tf).
    const auto& q = fixture().query;
    const Eigen::Matrix3d R_gravity_optical = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                                              sky::levelledFromOptical(q.pitch_deg * kDeg, q.roll_deg * kDeg);
    static tf2_ros::StaticTransformBroadcaster broadcaster;
    broadcaster.sendTransform(pp::glue::toTransformStamped(pp::makePose(R_gravity_optical, Eigen::Vector3d(0, 0, 1.5)),
                                                           kGravityFrame, kOpticalFrame, ros::Time(0)));
    // The node loads its DEM and database first: wait until it listens.
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(60);
    while (ros::WallTime::now() < until && (image_.getNumSubscribers() == 0 || mask_.getNumSubscribers() == 0 ||
                                            info_.getNumSubscribers() == 0 || fixes_.getNumPublishers() == 0))
      ros::WallDuration(0.05).sleep();
  }

  std_msgs::Header header(const ros::Time& stamp, const std::string& frame = kOpticalFrame) const {
    std_msgs::Header h;
    h.stamp = stamp;
    h.frame_id = frame;
    return h;
  }
  sensor_msgs::Image imageMsg(const ros::Time& stamp, const std::string& frame = kOpticalFrame) const {
    const cv::Mat& image = fixture().image;
    return pp::glue::toImageMsg(image, image.channels() == 1 ? "mono8" : "bgr8", header(stamp, frame));
  }

  void publishMask(const ros::Time& stamp, const cv::Mat& mask) {
    mask_.publish(pp::glue::toImageMsg(mask, "mono8", header(stamp)));
  }
  void publish(const ros::Time& stamp, const cv::Mat& mask) {
    publishMask(stamp, mask);
    info_.publish(pp::glue::toCameraInfoMsg(fixture().set.camera_info, header(stamp)));
    image_.publish(imageMsg(stamp));
  }

  /// The fix for stamp, waiting at most timeout.
  std::optional<SkylineFix> fixAt(const ros::Time& stamp, double timeout = 30) {
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(timeout);
    while (ros::WallTime::now() < until) {
      ros::spinOnce();
      for (const auto& f : fixes)
        if (f.header.stamp == stamp) return f;
      ros::WallDuration(0.02).sleep();
    }
    return std::nullopt;
  }
  /// Spins until pred() or timeout.
  template <typename Pred>
  bool waitFor(Pred pred, double timeout = 5) {
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(timeout);
    while (!pred() && ros::WallTime::now() < until) ros::spinOnce(), ros::WallDuration(0.02).sleep();
    return pred();
  }

  std::vector<SkylineFix> fixes;
  std::vector<geometry_msgs::PoseWithCovarianceStamped> poses;
  std::vector<nav_msgs::OccupancyGrid> maps;

 private:
  ros::Publisher image_, mask_, info_;
  ros::Subscriber fixes_, poses_, maps_;
};

ros::Time nextStamp() {
  static double t = 1000;
  return ros::Time(t += 1);
}

/// Position and heading errors of a fix against the query's truth, printed.
void expectNearTruth(const SkylineFix& fix, const std::string& what) {
  const auto& f = fixture();
  const auto& p = fix.pose.pose.position;
  const double error_m = std::hypot(p.x - f.query.x_m, p.y - f.query.y_m);
  const double heading_error_deg = angleBetween(fix.heading_rad, f.query.heading_deg * kDeg) / kDeg;
  std::printf(
      "%s: (%.1f, %.1f) m against (%.1f, %.1f): %.1f m; heading %.3f deg against %.3f: %.3f deg; skyline range %.0f "
      "m; %.2f s; %s\n",
      what.c_str(), p.x, p.y, f.query.x_m, f.query.y_m, error_m, fix.heading_rad / kDeg, f.query.heading_deg,
      heading_error_deg, fix.skyline_range_m, fix.processing_time_s, fix.message.c_str());
  EXPECT_LT(error_m, f.grid.spacing_m) << what;
  EXPECT_LT(heading_error_deg, 0.5) << what;
}

}  // namespace

TEST(SkylineLocalizationNode, AQueryIsLocalizedWithinOneCellOnFixPoseAndScoreMap) {
  const auto& f = fixture();
  ASSERT_FALSE(f.image.empty()) << f.query.image;
  ASSERT_FALSE(f.mask.empty()) << f.query.sky_mask;
  QueryPublisher pub;
  const ros::Time stamp = nextStamp();
  pub.publish(stamp, f.mask);
  const auto fix = pub.fixAt(stamp);
  ASSERT_TRUE(fix) << "no fix";
  ASSERT_TRUE(fix->accepted) << fix->message;
  EXPECT_EQ(fix->header.frame_id, "dem");
  expectNearTruth(*fix, "fix");
  EXPECT_GT(fix->skyline_points, 20u);
  EXPECT_GT(fix->candidates, 0u);
  EXPECT_LE(fix->candidates, static_cast<unsigned>(f.grid.size()));
  EXPECT_GT(fix->score, 0.0);
  EXPECT_LE(fix->score, fix->second_score);
  EXPECT_NEAR(fix->ambiguity, fix->score / fix->second_score, 1e-9);
  EXPECT_GE(fix->processing_time_s, 0.0);
  // Refined beyond the grid (refine/levels 4 by default), with the range of the matched skyline.
  EXPECT_NE(fix->message.find("refined about"), std::string::npos) << fix->message;
  double min_skyline_range_m = 0;
  ros::NodeHandle("~").getParam("min_skyline_range_m", min_skyline_range_m);
  EXPECT_GE(fix->skyline_range_m, min_skyline_range_m);
  // The pose: heading as a yaw about +z, x, y and yaw covariance from the fix, 1e6 on the rest.
  const auto& c = fix->pose.covariance;
  EXPECT_GT(c[0], 0.0);
  EXPECT_GT(c[7], 0.0);
  EXPECT_GT(c[35], 0.0);
  for (const int k : {14, 21, 28}) EXPECT_EQ(c[k], 1e6);
  const pp::Pose T = pp::glue::toPose(fix->pose.pose);
  const Eigen::Vector3d axis = T.linear() * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(axis.z(), 0.0, 1e-9);
  EXPECT_NEAR(std::atan2(axis.y(), axis.x()), fix->heading_rad, 1e-9);

  ASSERT_TRUE(pub.waitFor([&] { return !pub.poses.empty() && pub.poses.back().header.stamp == stamp; }));
  EXPECT_EQ(pub.poses.back().header.frame_id, "dem");
  EXPECT_EQ(pub.poses.back().pose.pose.position.x, fix->pose.pose.position.x);
  EXPECT_EQ(pub.poses.back().pose.covariance[35], c[35]);

  // The score map: the grid's size and place, row 0 at the south, its best cell at the truth.
  ASSERT_TRUE(pub.waitFor([&] { return !pub.maps.empty() && pub.maps.back().header.stamp == stamp; }));
  const nav_msgs::OccupancyGrid& map = pub.maps.back();
  EXPECT_EQ(map.header.frame_id, "dem");
  ASSERT_EQ(static_cast<int>(map.info.width), f.grid.cols());
  ASSERT_EQ(static_cast<int>(map.info.height), f.grid.rows());
  EXPECT_FLOAT_EQ(map.info.resolution, static_cast<float>(f.grid.spacing_m));
  EXPECT_NEAR(map.info.origin.position.x, f.grid.position(0).x() - 0.5 * f.grid.spacing_m, 1e-6);
  EXPECT_NEAR(map.info.origin.position.y, f.grid.position(0).y() - 0.5 * f.grid.spacing_m, 1e-6);
  ASSERT_EQ(map.data.size(), static_cast<std::size_t>(f.grid.size()));
  int best = 0;
  for (int i = 0; i < f.grid.size(); ++i) {
    EXPECT_GE(map.data[i], -1);
    EXPECT_LE(map.data[i], 100);
    if (map.data[i] > map.data[best]) best = i;
  }
  const double cx = map.info.origin.position.x + (best % f.grid.cols() + 0.5) * map.info.resolution;
  const double cy = map.info.origin.position.y + (best / f.grid.cols() + 0.5) * map.info.resolution;
  EXPECT_LT(std::hypot(cx - f.query.x_m, cy - f.query.y_m), 1.5 * f.grid.spacing_m)
      << "best score-map cell (" << cx << ", " << cy << ")";
}

TEST(SkylineLocalizationNode, PitchAndRollFromAnImuTopicGiveTheSameFix) {
  const auto& f = fixture();
  // The second node (orientation_source imu) listens to its own camera topics.
  QueryPublisher pub("skyline_camera_imu", "skyline_localization_imu");
  ros::NodeHandle nh;
  const ros::Publisher imu = nh.advertise<sensor_msgs::Imu>("imu/data", 10, true);
  ASSERT_TRUE(pub.waitFor([&] { return imu.getNumSubscribers() > 0; }, 60));
  // No IMU message yet: the image is skipped, no fix.
  const ros::Time first = nextStamp();
  pub.publish(first, f.mask);
  EXPECT_FALSE(pub.fixAt(first, 3.0)) << "a fix without any IMU orientation";
  // The IMU in the gravity frame, turned by an arbitrary yaw (the heading comes from the match):
  // with tf's mounting of the camera on it, the same levelled camera as from tf.
  const ros::Time stamp = nextStamp();
  sensor_msgs::Imu m;
  m.header = pub.header(stamp, kGravityFrame);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitZ()));
  m.orientation.w = q.w(), m.orientation.x = q.x(), m.orientation.y = q.y(), m.orientation.z = q.z();
  imu.publish(m);
  ros::WallDuration(0.3).sleep();
  pub.publish(stamp, f.mask);
  const auto fix = pub.fixAt(stamp, 60);
  ASSERT_TRUE(fix) << "no fix from the IMU node";
  ASSERT_TRUE(fix->accepted) << fix->message;
  expectNearTruth(*fix, "imu fix");
}

TEST(SkylineLocalizationNode, AMaskOfAnotherSizeGivesNoFixAndTheNodeCarriesOn) {
  const auto& f = fixture();
  QueryPublisher pub;
  ros::Time stamp = nextStamp();
  const cv::Mat small = f.mask(cv::Rect(0, 0, f.mask.cols / 2, f.mask.rows / 2)).clone();
  pub.publish(stamp, small);
  auto fix = pub.fixAt(stamp);
  ASSERT_TRUE(fix) << "no fix message for a mask of another size";
  EXPECT_FALSE(fix->accepted);
  const auto size = [](const cv::Mat& m) { return std::to_string(m.cols) + "x" + std::to_string(m.rows); };
  EXPECT_NE(fix->message.find(size(small)), std::string::npos) << fix->message;
  EXPECT_NE(fix->message.find(size(f.image)), std::string::npos) << fix->message;
  const auto posed = [&] {
    return std::any_of(pub.poses.begin(), pub.poses.end(), [&](const auto& p) { return p.header.stamp == stamp; });
  };
  EXPECT_FALSE(pub.waitFor(posed, 1.0)) << "a pose was published for a mask of another size";

  // The node still answers, and a good set still gives an accepted fix.
  ASSERT_TRUE(ros::service::waitForService("skyline_localization/localize", ros::Duration(5)));
  stamp = nextStamp();
  pub.publish(stamp, f.mask);
  fix = pub.fixAt(stamp);
  ASSERT_TRUE(fix);
  EXPECT_TRUE(fix->accepted) << fix->message;
}

TEST(SkylineLocalizationNode, LocalizeServiceOnTheLatestOrAGivenImage) {
  const auto& f = fixture();
  QueryPublisher pub;
  const ros::Time stamp = nextStamp();
  pub.publish(stamp, f.mask);
  ASSERT_TRUE(pub.fixAt(stamp));
  ASSERT_TRUE(ros::service::waitForService("skyline_localization/localize", ros::Duration(10)));

  // Empty request: the latest synchronised set.
  planetary_perception::LocalizeSkyline srv;
  ASSERT_TRUE(ros::service::call("skyline_localization/localize", srv));
  EXPECT_TRUE(srv.response.success) << srv.response.message;
  EXPECT_EQ(srv.response.fix.header.stamp, stamp);
  expectNearTruth(srv.response.fix, "~localize, latest image");

  // A given image in a frame tf does not know, with a sky mask of its stamp on the topic: the
  // request's pitch and roll stand in for tf.
  const ros::Time given = nextStamp();
  pub.publishMask(given, f.mask);
  srv.request.image = pub.imageMsg(given, "frame_without_tf");
  srv.request.camera_pitch_rad = f.query.pitch_deg * kDeg;
  srv.request.camera_roll_rad = f.query.roll_deg * kDeg;
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(5);
  for (;;) {  // until the node has the mask
    ASSERT_TRUE(ros::service::call("skyline_localization/localize", srv));
    if (srv.response.message.find("no sky mask") == std::string::npos || ros::WallTime::now() > until) break;
    ros::WallDuration(0.1).sleep();
  }
  EXPECT_TRUE(srv.response.success) << srv.response.message;
  EXPECT_NE(srv.response.message.find("tf failed"), std::string::npos) << srv.response.message;
  EXPECT_EQ(srv.response.fix.header.stamp, given);
  expectNearTruth(srv.response.fix, "~localize, given image");

  // A given image without a sky mask of its stamp: refused, naming the mask topic.
  srv.request.image = pub.imageMsg(nextStamp());
  ASSERT_TRUE(ros::service::call("skyline_localization/localize", srv));
  EXPECT_FALSE(srv.response.success);
  EXPECT_NE(srv.response.message.find("no sky mask on /skyline_camera/sky_mask"), std::string::npos)
      << srv.response.message;
}

TEST(SkylineLocalizationNode, ADatabaseForAnotherGridOrNoneStopsTheNodeNamingIt) {
  ros::NodeHandle pnh("~");
  std::string dem, database;
  ASSERT_TRUE(pnh.getParam("dem", dem));
  ASSERT_TRUE(pnh.getParam("database", database));
  double spacing_m = 0;
  pnh.getParam("spacing_m", spacing_m);
  ros::param::set("/other_grid/dem", dem);
  ros::param::set("/other_grid/database", database);
  ros::param::set("/other_grid/grid/spacing_m", 2 * spacing_m);
  auto run = pp::testing::runNodeBinary(SKYLINE_LOCALIZATION_BIN, "__name:=other_grid");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("/other_grid/database"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find(database + " was not made for"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("skyline_database_build"), std::string::npos) << run.output;

  const std::string missing = "/tmp/pp_no_such_database_" + std::to_string(::getpid());
  ros::param::set("/no_database/dem", dem);
  ros::param::set("/no_database/database", missing);
  ros::param::set("/no_database/build_database_if_missing", false);
  run = pp::testing::runNodeBinary(SKYLINE_LOCALIZATION_BIN, "__name:=no_database");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find(missing + " does not exist"), std::string::npos) << run.output;

  ros::param::set("/bad_dem/dem", missing + ".tif");
  ros::param::set("/bad_dem/database", database);
  run = pp::testing::runNodeBinary(SKYLINE_LOCALIZATION_BIN, "__name:=bad_dem");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("/bad_dem/dem"), std::string::npos) << run.output;
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_skyline_localization");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
