// Skyline delineation from a sky / terrain segmentation (the skyline paper's Section 3): per image
// column, the highest terrain pixel directly below a sky pixel, with a confidence from the
// intensity contrast in a 0.25-degree vertical window about it; then elevation angles and azimuth
// offsets through the camera model and the camera's pitch and roll.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/result.h"

namespace planetary_perception::skyline {

struct DelineationOptions {
  bool dbscan = true;          ///< drop sky/terrain transitions in small clusters (specks of terrain in the sky)
  double dbscan_eps_px = 3.5;  ///< neighbourhood radius
  int dbscan_min_points = 5;   ///< neighbours (itself included) that make a core point
  /// Moves each point to the strongest sky-to-terrain intensity step within this many rows of the
  /// mask's edge (a network's coarse mask: its edge can be several pixels off a sharp skyline); 0: off.
  int snap_px = 0;
  double confidence_window_deg = 0.25;     ///< vertical window of the contrast
  double confidence_full_contrast = 40.0;  ///< max - min intensity (8-bit) that counts as confidence 1
  std::string problem() const;
};

/// One skyline point per usable image column.
struct SkylinePoint {
  cv::Point2f pixel;          ///< (column centre, row of the sky/terrain edge: the terrain pixel's top)
  double confidence = 1.0;    ///< [0, 1]
  double yaw_offset_rad = 0;  ///< counter-clockwise from the camera's heading (left is +)
  double elevation_rad = 0;   ///< above the horizontal
};

struct Skyline {
  std::vector<SkylinePoint> points;  ///< by increasing column (decreasing yaw offset)
  int columns_all_sky = 0, columns_all_terrain = 0, removed_by_dbscan = 0;
  double meanConfidence() const;
};

/// The sky mask of a segmentation: sky where labels == sky_label (CV_8UC1), or a binary mask
/// (nonzero = sky) when sky_label < 0.
cv::Mat skyMask(const cv::Mat& labels_or_mask, int sky_label);

/// Rotation from the camera's optical frame (z forward, x right, y down) to its levelled heading
/// frame (x along the optical axis' horizontal projection, y left, z up), for a camera pitched up
/// by pitch_rad and rolled by roll_rad (REP 103 roll about the forward axis: + tilts the camera's
/// top to the right, so the scene turns counter-clockwise in the image).
Eigen::Matrix3d levelledFromOptical(double pitch_rad, double roll_rad);
/// The same from the camera's orientation in a gravity-aligned frame (z up), yaw removed; also
/// gives the heading (yaw of the optical axis, REP 103) when asked.
Eigen::Matrix3d levelledFromOptical(const Eigen::Matrix3d& R_world_optical, double* heading_rad = nullptr);

/// Delineates the skyline of a grey image (CV_8UC1, or BGR converted) with its sky mask of the
/// same size, through the camera and its levelled orientation; fails naming a size or type
/// mismatch.
Result<Skyline> delineate(const cv::Mat& image, const cv::Mat& sky_mask, const PinholeCamera& camera,
                          const Eigen::Matrix3d& R_levelled_optical, const DelineationOptions& options = {});

/// The skyline drawn over an image (BGR): points coloured from red (confidence 0) to green (1).
cv::Mat drawSkyline(const cv::Mat& image, const Skyline& skyline);

}  // namespace planetary_perception::skyline
