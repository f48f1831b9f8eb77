// tube_localization against a real master: a synthetic Fetch pair (with rock masks from its
// labels) published on topics gives the tube within 5 mm of the world's ground truth, on the
// result, ~tube_pose and through tf (tube_localization_light.test: under opposing light, through
// the light channel); bad input gets a BAD_INPUT result and the node carries on.
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_ros/transform_listener.h>
#include <opencv2/imgcodecs.hpp>

#include "node_runner.h"
#include "planetary_perception/LocalizeTube.h"
#include "planetary_perception/TubeLocalization.h"
#include "planetary_perception/common/labels.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/ros/tf_lookup.h"
#include "planetary_perception/tube_localization/depot_map.h"
#include "planetary_perception/world/capture_grid.h"

namespace pp = planetary_perception;
using planetary_perception::TubeLocalization;

namespace {

constexpr const char* kLeftFrame = "fetch_camera_left_optical_frame";

struct Fixture {
  pp::world::CaptureDataset ds;
  pp::world::Capture fetch;
  cv::Mat left, right, mask_left, mask_right;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture f;
    std::string folder, id;
    ros::NodeHandle("~").getParam("dataset", folder);
    ros::NodeHandle("~").getParam("fetch_capture", id);
    auto ds = pp::world::loadCaptureDataset(folder);
    if (!ds) ADD_FAILURE() << ds.error();
    f.ds = *ds;
    for (const auto& c : f.ds.captures)
      if (c.id == id) f.fetch = c;
    f.left = cv::imread(f.ds.path(f.fetch.left), cv::IMREAD_UNCHANGED);
    f.right = cv::imread(f.ds.path(f.fetch.right), cv::IMREAD_UNCHANGED);
    f.mask_left = cv::imread(f.ds.path(f.fetch.labels_left), cv::IMREAD_GRAYSCALE) == pp::labels::kRock;
    f.mask_right = cv::imread(f.ds.path(f.fetch.labels_right), cv::IMREAD_GRAYSCALE) == pp::labels::kRock;
    return f;
  }();
  return f;
}

/// Publishes Fetch pairs (images, camera_info, masks) and collects the node's results.
class FetchPublisher {
 public:
  FetchPublisher() {
    ros::NodeHandle nh;
    for (const char* side : {"left", "right"}) {
      images_.push_back(nh.advertise<sensor_msgs::Image>(std::string("fetch_camera/") + side + "/image_rect", 2));
      infos_.push_back(nh.advertise<sensor_msgs::CameraInfo>(std::string("fetch_camera/") + side + "/camera_info", 2));
      masks_.push_back(nh.advertise<sensor_msgs::Image>(std::string("fetch_camera/") + side + "/mask_rock", 2));
    }
    results_ = nh.subscribe<TubeLocalization>(
        "tube_localization/result", 10,
        [this](const planetary_perception::TubeLocalizationConstPtr& m) { received_.push_back(*m); });
    poses_ = nh.subscribe<geometry_msgs::PoseWithCovarianceStamped>(
        "tube_localization/tube_pose", 10,
        [this](const geometry_msgs::PoseWithCovarianceStampedConstPtr& m) { tube_poses_.push_back(*m); });
    // Wait until the node listens.
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(30);
    while (ros::WallTime::now() < until && (images_[1].getNumSubscribers() == 0 || masks_[1].getNumSubscribers() == 0 ||
                                            results_.getNumPublishers() == 0))
      ros::WallDuration(0.05).sleep();
  }

  /// One pair at stamp; right_stamp_offset desynchronises the right image.
  void publish(const ros::Time& stamp, const cv::Mat& left, const cv::Mat& right, const sensor_msgs::CameraInfo& li,
               const sensor_msgs::CameraInfo& ri, double right_stamp_offset = 0) {
    const auto& f = fixture();
    std_msgs::Header h;
    h.stamp = stamp;
    h.frame_id = kLeftFrame;
    std_msgs::Header hr = h;
    hr.frame_id = "fetch_camera_right_optical_frame";
    std_msgs::Header hr_image = hr;
    hr_image.stamp = stamp + ros::Duration(right_stamp_offset);
    auto l = li, r = ri;
    l.header = h, r.header = hr;
    const auto enc = [](const cv::Mat& m) { return m.channels() == 1 ? "mono8" : "bgr8"; };
    masks_[0].publish(pp::glue::toImageMsg(f.mask_left, "mono8", h));
    masks_[1].publish(pp::glue::toImageMsg(f.mask_right, "mono8", hr));
    infos_[0].publish(l);
    infos_[1].publish(r);
    images_[0].publish(pp::glue::toImageMsg(left, enc(left), h));
    images_[1].publish(pp::glue::toImageMsg(right, enc(right), hr_image));
  }

  /// The result for stamp, waiting at most timeout.
  std::optional<TubeLocalization> resultAt(const ros::Time& stamp, double timeout = 20) {
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(timeout);
    while (ros::WallTime::now() < until) {
      ros::spinOnce();
      for (const auto& r : received_)
        if (r.header.stamp == stamp) return r;
      ros::WallDuration(0.02).sleep();
    }
    return std::nullopt;
  }

  std::vector<geometry_msgs::PoseWithCovarianceStamped> tube_poses_;

 private:
  std::vector<ros::Publisher> images_, infos_, masks_;
  ros::Subscriber results_, poses_;
  std::vector<TubeLocalization> received_;
};

sensor_msgs::CameraInfo info(bool left) {
  const auto& rig = fixture().ds.rigs.at(fixture().fetch.rig);
  return pp::glue::toCameraInfoMsg(left ? rig.left : rig.right, {});
}

ros::Time nextStamp() {
  static double t = 1000;
  return ros::Time(t += 1);
}

}  // namespace

TEST(TubeLocalizationNode, LocalizesTheTubeWithin5mmOnTopicsAndTf) {
  const auto& f = fixture();
  tf2_ros::Buffer buffer;  // listening before the estimate is broadcast
  tf2_ros::TransformListener listener(buffer);
  std::vector<sensor_msgs::Image> matches;  // drawn only while someone listens
  ros::Subscriber matches_sub = ros::NodeHandle().subscribe<sensor_msgs::Image>(
      "tube_localization/matches", 2, [&](const sensor_msgs::ImageConstPtr& m) { matches.push_back(*m); });
  FetchPublisher pub;
  const ros::WallTime listening = ros::WallTime::now() + ros::WallDuration(10);
  while (matches_sub.getNumPublishers() == 0 && ros::WallTime::now() < listening) ros::WallDuration(0.05).sleep();
  const ros::Time stamp = nextStamp();
  pub.publish(stamp, f.left, f.right, info(true), info(false));
  const auto result = pub.resultAt(stamp);
  ASSERT_TRUE(result) << "no result";
  ASSERT_EQ(result->status, TubeLocalization::SUCCESS) << result->message;
  EXPECT_EQ(result->header.frame_id, kLeftFrame);
  EXPECT_GE(result->inliers, 6u);
  // Under the reference's light the plain features do; under opposing light only the light channel.
  bool light_channel = false;
  ros::NodeHandle("~").getParam("light_channel", light_channel);
  EXPECT_EQ(result->light_channel, light_channel) << result->message;
  // The inliers come from the guided matches when the guided passes found more, else the circular ones.
  EXPECT_GE(result->guided_matches > 0 ? result->guided_matches : result->circular_matches, result->inliers);
  EXPECT_GT(result->fetch_features, result->circular_matches);
  EXPECT_GT(result->fetch_features, result->guided_matches);
  ASSERT_EQ(result->tubes.size(), 1u);
  EXPECT_EQ(result->tubes[0].id, f.ds.scene(f.fetch).tube_id);

  const pp::Pose truth = f.fetch.T_map_cam.inverse() * f.ds.scene(f.fetch).T_map_tube;
  const pp::Pose estimate = pp::glue::toPose(result->tubes[0].pose.pose);
  const double error = (estimate.translation() - truth.translation()).norm();
  std::printf("tube error %.2f mm (%s, %u inliers of %u circular, %u guided matches, rms %.2f px, %.2f s)\n",
              1e3 * error, result->light_channel ? "light channel" : "plain features", result->inliers,
              result->circular_matches, result->guided_matches, result->reprojection_rms_px, result->processing_time_s);
  EXPECT_LT(error, 0.005);
  const auto& c = result->tubes[0].pose.covariance;
  EXPECT_GT(c[0], 0.0);
  EXPECT_GT(c[35], 0.0);

  // ~tube_pose carries the same pose with the pair's header.
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(5);
  while (pub.tube_poses_.empty() && ros::WallTime::now() < until) ros::spinOnce(), ros::WallDuration(0.02).sleep();
  ASSERT_FALSE(pub.tube_poses_.empty());
  EXPECT_EQ(pub.tube_poses_.back().header.frame_id, kLeftFrame);
  EXPECT_LT((pp::glue::toPose(pub.tube_poses_.back().pose.pose).translation() - estimate.translation()).norm(), 1e-9);

  // ~matches: the reference's left image beside the Fetch one, with the pair's header.
  while (matches.empty() && ros::WallTime::now() < until + ros::WallDuration(5))
    ros::spinOnce(), ros::WallDuration(0.02).sleep();
  ASSERT_FALSE(matches.empty());
  EXPECT_EQ(matches.back().encoding, "bgr8");
  EXPECT_EQ(matches.back().width, 2u * static_cast<unsigned>(f.left.cols));
  EXPECT_EQ(matches.back().header.stamp, stamp);

  // tf: the Fetch camera to tube_<id> is the estimate; the map's frames are the depot map's.
  const std::string tube_frame = "tube_" + result->tubes[0].id;
  auto T = pp::glue::lookupTransform(buffer, kLeftFrame, tube_frame, stamp, ros::Duration(5));
  ASSERT_TRUE(T.ok()) << T.error();
  EXPECT_LT((T->translation() - estimate.translation()).norm(), 1e-6);
  std::string depot_map;
  ros::NodeHandle("~").getParam("depot_map", depot_map);
  const auto map = pp::tube_localization::loadDepotMap(depot_map);
  ASSERT_TRUE(map.ok()) << map.error();
  for (std::size_t k = 0; k < map->references.size(); ++k) {
    auto R =
        pp::glue::lookupTransform(buffer, "map", "m2020_camera_" + std::to_string(k), ros::Time(0), ros::Duration(5));
    ASSERT_TRUE(R.ok()) << R.error();
    EXPECT_TRUE(R->isApprox(map->references[k].T_map_cam, 1e-9));
  }
}

TEST(TubeLocalizationNode, BadInputIsReportedAndTheNodeCarriesOn) {
  const auto& f = fixture();
  FetchPublisher pub;
  // Right image of another size.
  ros::Time stamp = nextStamp();
  const cv::Mat small = f.right(cv::Rect(0, 0, f.right.cols / 2, f.right.rows / 2)).clone();
  pub.publish(stamp, f.left, small, info(true), info(false));
  auto result = pub.resultAt(stamp);
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, TubeLocalization::BAD_INPUT);
  EXPECT_NE(result->message.find("differ in size"), std::string::npos) << result->message;
  EXPECT_TRUE(result->tubes.empty());

  // camera_info that is not a rectified pair (right camera with another focal length).
  stamp = nextStamp();
  auto bad = info(false);
  bad.P[0] *= 1.5;
  pub.publish(stamp, f.left, f.right, info(true), bad);
  result = pub.resultAt(stamp);
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, TubeLocalization::BAD_INPUT);
  EXPECT_NE(result->message.find("camera_info"), std::string::npos) << result->message;

  // An unsynchronised pair gives no result at all.
  stamp = nextStamp();
  pub.publish(stamp, f.left, f.right, info(true), info(false), 0.5);
  EXPECT_FALSE(pub.resultAt(stamp, 2.0));

  // Sand only (no rock pixels): a failure with its reason, no pose.
  stamp = nextStamp();
  pub.publish(stamp, cv::Mat(f.left.size(), f.left.type(), cv::Scalar::all(128)),
              cv::Mat(f.right.size(), f.right.type(), cv::Scalar::all(128)), info(true), info(false));
  result = pub.resultAt(stamp);
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, TubeLocalization::TOO_FEW_MATCHES) << result->message;
  EXPECT_NE(result->message.find("6 needed"), std::string::npos) << result->message;

  // And a good pair still works.
  stamp = nextStamp();
  pub.publish(stamp, f.left, f.right, info(true), info(false));
  result = pub.resultAt(stamp);
  ASSERT_TRUE(result);
  EXPECT_EQ(result->status, TubeLocalization::SUCCESS) << result->message;
}

TEST(TubeLocalizationNode, ServiceLocalizesAgainstAChosenReferenceOrSaysWhy) {
  const auto& f = fixture();
  FetchPublisher pub;
  const ros::Time stamp = nextStamp();
  pub.publish(stamp, f.left, f.right, info(true), info(false));
  ASSERT_TRUE(pub.resultAt(stamp));
  ros::NodeHandle nh;
  ASSERT_TRUE(ros::service::waitForService("tube_localization/localize", ros::Duration(10)));
  planetary_perception::LocalizeTube srv;
  srv.request.reference_index = 7;
  ASSERT_TRUE(ros::service::call("tube_localization/localize", srv));
  EXPECT_FALSE(srv.response.success);
  EXPECT_NE(srv.response.message.find("reference_index 7"), std::string::npos) << srv.response.message;
  srv.request.reference_index = 1;
  ASSERT_TRUE(ros::service::call("tube_localization/localize", srv));
  EXPECT_TRUE(srv.response.success) << srv.response.message;
  EXPECT_EQ(srv.response.result.reference_index, 1u);
  EXPECT_EQ(srv.response.result.reference_frame, "m2020_camera_1");
}

TEST(TubeLocalizationNode, ADepotMapMissingAFileStopsTheNodeNamingIt) {
  std::string depot_map;
  ros::NodeHandle("~").getParam("depot_map", depot_map);
  const std::string broken = "/tmp/pp_broken_depot_map_" + std::to_string(::getpid());
  ASSERT_EQ(std::system(("rm -rf " + broken + " && cp -r " + depot_map + " " + broken).c_str()), 0);
  const auto map = pp::tube_localization::loadDepotMap(broken);
  ASSERT_TRUE(map.ok()) << map.error();
  const std::string gone = broken + "/" + map->references[0].mask_left;
  std::remove(gone.c_str());
  ros::param::set("/broken_map/depot_map", broken);
  const auto run = pp::testing::runNodeBinary(TUBE_LOCALIZATION_BIN, "__name:=broken_map");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find(gone + " does not exist"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("/broken_map/depot_map"), std::string::npos) << run.output;
  std::system(("rm -rf " + broken).c_str());
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_tube_localization");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
