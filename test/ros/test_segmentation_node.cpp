// The segmentation node against a real master: an image in, labels and masks out with the
// input's header and size, equal to what the library computes on the same image; an image of an
// unsupported encoding is dropped and the node carries on.
#include <gtest/gtest.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <sensor_msgs/image_encodings.h>
#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/segmentation/segmenter.h"

namespace pp = planetary_perception;

namespace {

struct Received {
  sensor_msgs::ImageConstPtr labels, rock, overlay;
};

// Publishes img (repeatedly, until the outputs of that stamp arrive or 20 s pass).
Received exchange(const sensor_msgs::Image& img) {
  ros::NodeHandle nh;
  Received r;
  auto take = [&img](sensor_msgs::ImageConstPtr& slot) {
    return [&slot, &img](const sensor_msgs::ImageConstPtr& m) {
      if (m->header.stamp == img.header.stamp) slot = m;
    };
  };
  ros::Subscriber s1 = nh.subscribe<sensor_msgs::Image>("camera/segmentation/labels", 2, take(r.labels));
  ros::Subscriber s2 = nh.subscribe<sensor_msgs::Image>("camera/segmentation/mask_rock", 2, take(r.rock));
  ros::Subscriber s3 = nh.subscribe<sensor_msgs::Image>("camera/segmentation/overlay", 2, take(r.overlay));
  ros::Publisher pub = nh.advertise<sensor_msgs::Image>("camera/image", 1);
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(20);
  while (ros::WallTime::now() < until && !(r.labels && r.rock && r.overlay)) {
    pub.publish(img);
    for (int i = 0; i < 20; ++i) {
      ros::spinOnce();
      ros::WallDuration(0.01).sleep();
    }
  }
  return r;
}

}  // namespace

TEST(SegmentationNode, LabelsAndMasksCarryTheHeaderAndMatchTheLibrary) {
  ros::NodeHandle pnh("~");
  std::string model, image_file;
  ASSERT_TRUE(pnh.getParam("model", model));
  ASSERT_TRUE(pnh.getParam("image_file", image_file));
  const cv::Mat image = cv::imread(image_file, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty()) << image_file;
  std_msgs::Header h;
  h.stamp = ros::Time(1234, 5678);
  h.frame_id = "fetch_camera_left_optical_frame";
  const Received r = exchange(pp::glue::toImageMsg(image, sensor_msgs::image_encodings::BGR8, h));
  ASSERT_TRUE(r.labels && r.rock && r.overlay) << "no output for the image";
  EXPECT_EQ(r.labels->header.frame_id, h.frame_id);
  EXPECT_EQ(r.rock->header.stamp, h.stamp);
  EXPECT_EQ(r.labels->encoding, "mono8");
  EXPECT_EQ(r.overlay->encoding, "bgr8");
  EXPECT_EQ(static_cast<int>(r.labels->width), image.cols);
  EXPECT_EQ(static_cast<int>(r.rock->height), image.rows);

  auto seg = pp::segmentation::Segmenter::load(model);
  ASSERT_TRUE(seg.ok()) << seg.error();
  auto expected = seg.value().run(image);
  ASSERT_TRUE(expected.ok());
  const cv::Mat labels = *pp::glue::toCvImage(*r.labels);
  EXPECT_EQ(cv::norm(labels, expected->labels, cv::NORM_INF), 0.0);
  const cv::Mat rock = *pp::glue::toCvImage(*r.rock);
  const cv::Mat want = pp::segmentation::Segmenter::mask(*expected, 1, 0.5, 50);
  EXPECT_EQ(cv::norm(rock, want, cv::NORM_INF), 0.0);
  // Masks hold 0 and 255 only.
  EXPECT_EQ(cv::countNonZero(rock) + cv::countNonZero(rock == 0), static_cast<int>(rock.total()));
  EXPECT_EQ(cv::countNonZero((rock != 0) & (rock != 255)), 0);
}

TEST(SegmentationNode, UnsupportedEncodingIsDroppedAndTheNodeCarriesOn) {
  std_msgs::Header h;
  h.stamp = ros::Time(99, 0);
  sensor_msgs::Image depth = pp::glue::toImageMsg(cv::Mat::zeros(64, 96, CV_16UC1), "mono16", h);
  ros::NodeHandle nh;
  sensor_msgs::ImageConstPtr got;
  ros::Subscriber s =
      nh.subscribe<sensor_msgs::Image>("camera/segmentation/labels", 2, [&](const sensor_msgs::ImageConstPtr& m) {
        if (m->header.stamp == h.stamp) got = m;
      });
  ros::Publisher pub = nh.advertise<sensor_msgs::Image>("camera/image", 1);
  for (int i = 0; i < 30; ++i) {
    pub.publish(depth);
    ros::spinOnce();
    ros::WallDuration(0.05).sleep();
  }
  EXPECT_FALSE(got) << "a mono16 image was segmented";
  // Still alive: a good image is processed.
  h.stamp = ros::Time(100, 0);
  const Received r = exchange(pp::glue::toImageMsg(cv::Mat(64, 96, CV_8UC1, cv::Scalar(128)), "mono8", h));
  EXPECT_TRUE(r.labels);
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_segmentation_node");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
