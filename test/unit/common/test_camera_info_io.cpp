#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>

#include "planetary_perception/common/camera_info_io.h"

using namespace planetary_perception;

namespace {

// As written by ROS camera_calibration for a 640x480 camera.
const char* kCalibration = R"(image_width: 640
image_height: 480
camera_name: narrow_stereo/left
camera_matrix:
  rows: 3
  cols: 3
  data: [430.15, 0, 306.89, 0, 430.6, 252.69, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.337, 0.117, 0.001, -0.0002, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [0.999, 0.018, -0.033, -0.018, 0.999, 0.001, 0.033, -0.0001, 0.999]
projection_matrix:
  rows: 3
  cols: 4
  data: [295.53, 0, 285.55, 0, 0, 295.53, 223.29, 0, 0, 0, 1, 0]
)";

std::string tempPath(const std::string& name) { return ::testing::TempDir() + "/" + name; }

}  // namespace

TEST(CameraInfoIo, ParsesRosCalibration) {
  auto info = parseCameraInfoYaml(kCalibration);
  ASSERT_TRUE(info.ok()) << info.error();
  EXPECT_EQ(info->camera_name, "narrow_stereo/left");
  EXPECT_EQ(info->width, 640);
  EXPECT_EQ(info->height, 480);
  EXPECT_DOUBLE_EQ(info->K(0, 0), 430.15);
  EXPECT_DOUBLE_EQ(info->K(1, 2), 252.69);
  ASSERT_EQ(info->D.size(), 5u);
  EXPECT_DOUBLE_EQ(info->D[0], -0.337);
  EXPECT_DOUBLE_EQ(info->R(0, 2), -0.033);
  EXPECT_DOUBLE_EQ(info->P(1, 2), 223.29);
}

TEST(CameraInfoIo, WriteThenReadIsExact) {
  auto info = parseCameraInfoYaml(kCalibration);
  ASSERT_TRUE(info.ok());
  CameraInfo changed = *info;
  changed.K(0, 0) = 1.0 / 3.0 * 1000;  // needs all 17 digits to survive
  const std::string path = tempPath("camera_info_roundtrip.yaml");
  ASSERT_TRUE(writeCameraInfoYaml(changed, path).ok());
  auto back = readCameraInfoYaml(path);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->K, changed.K);
  EXPECT_EQ(back->D, changed.D);
  EXPECT_EQ(back->R, changed.R);
  EXPECT_EQ(back->P, changed.P);
  EXPECT_EQ(back->camera_name, changed.camera_name);
  std::remove(path.c_str());
}

TEST(CameraInfoIo, ErrorsNameTheFileAndTheField) {
  auto missing = readCameraInfoYaml("/nonexistent/cam.yaml");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("/nonexistent/cam.yaml"), std::string::npos);

  std::string text = kCalibration;
  text.replace(text.find("rows: 3\n  cols: 4"), 7, "rows: 2");
  auto bad = parseCameraInfoYaml(text, "cam.yaml");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("cam.yaml"), std::string::npos);
  EXPECT_NE(bad.error().find("projection_matrix"), std::string::npos);

  EXPECT_FALSE(parseCameraInfoYaml("image_width: 640\n").ok());
  EXPECT_FALSE(parseCameraInfoYaml("[1, 2").ok());
  EXPECT_NE(parseCameraInfoYaml(std::string(kCalibration).replace(0, 16, "image_width: -640")).error().find("size"),
            std::string::npos);
}

TEST(CameraInfoIo, FailedWriteLeavesNoFile) {
  auto info = parseCameraInfoYaml(kCalibration);
  ASSERT_TRUE(info.ok());
  auto s = writeCameraInfoYaml(*info, "/nonexistent/dir/cam.yaml");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find("/nonexistent/dir/cam.yaml"), std::string::npos);
}
