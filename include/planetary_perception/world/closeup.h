// Close-up rock surfaces for toolpoint registration (the PIXL case of the toolpoint paper): a
// patch of bedrock seen by a mast ("context") camera about 1.5 m away, in colour under one sun,
// and by an arm ("target") camera 0.2 to 0.7 m away, rotated about its axis and shifted, under
// another sun or in another modality, with the exact image-to-image similarity.
//
// Both cameras look straight down at the patch, so points of its mean plane map between the
// images by a similarity: p_target = s R(theta) p_context + t. The relief off that plane (a few
// millimetres) adds parallax, reported as max_parallax_px.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/world/renderer.h"

namespace planetary_perception::world {

struct CloseupConfig {
  std::uint64_t seed = 1;
  double relief_m = 0.004;  ///< amplitude of the surface's relief

  double context_distance_m = 1.5;
  double context_hfov_deg = 20.0;
  int context_width = 800, context_height = 600;
  double context_sun_azimuth_deg = 100.0, context_sun_elevation_deg = 55.0;

  double target_distance_m = 0.4;
  double target_hfov_deg = 25.0;
  int target_width = 640, target_height = 480;
  double target_rotation_deg = 25.0;  ///< arm camera roll about its optical axis
  double target_offset_x_m = 0.02;    ///< where the arm camera looks, from the context view's centre
  double target_offset_y_m = -0.015;
  double target_sun_azimuth_deg = 250.0, target_sun_elevation_deg = 30.0;
  Modality target_modality = Modality::kVisible;

  std::string problem() const;
};

struct CloseupPair {
  cv::Mat context;  ///< bgr8
  cv::Mat target;   ///< mono8
  PinholeCamera context_camera, target_camera;
  Pose T_map_context, T_map_target;
  /// p_target = scale * R(rotation_rad) * p_context + (tx_px, ty_px), pixels of the full images;
  /// rotation counter-clockwise as displayed (v down).
  double scale = 1, rotation_rad = 0, tx_px = 0, ty_px = 0;
  Eigen::Matrix<double, 2, 3> A_target_context;
  double max_parallax_px = 0;  ///< largest distance between the similarity and the true mapping
};

Result<CloseupPair> renderCloseup(const CloseupConfig& config);

}  // namespace planetary_perception::world
