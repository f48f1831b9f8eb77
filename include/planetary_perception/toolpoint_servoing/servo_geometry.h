// Geometry around the toolpoint servo (the toolpoint-registration paper's Experimental Process 1),
// ROS-free so that the servo node stays a thin wrapper and its tests and the demo can judge a
// result against ground truth: the target view an operator's region of interest defines, the
// first registration prior from the cameras' poses and distance estimates, the part of the
// context image each registration searches, and the true error of a toolpoint camera pose.
//
// Pixels are (u right, v down) with (0, 0) the centre of the top-left pixel; poses T_a_b map
// points from frame b into frame a; camera frames are optical (z forward, x right, y down).
#pragma once

#include <Eigen/Core>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"
#include "planetary_perception/toolpoint_servoing/registration.h"

namespace planetary_perception::toolpoint {

/// A rectangle of whole pixels: the top-left pixel (x, y) and the size [px].
struct PixelRect {
  int x = 0, y = 0, width = 0, height = 0;

  bool empty() const { return width <= 0 || height <= 0; }
  /// Lies wholly inside a width x height image.
  bool inside(int image_width, int image_height) const;
};

/// The region of the context image the toolpoint camera sees from standoff_m, centred on a target
/// pixel: the toolpoint image's size scaled by (f_context / d_context) / (f_tool / standoff_m).
PixelRect footprintRoi(const Eigen::Vector2d& target_px, const PinholeCamera& context, double context_distance_m,
                       const PinholeCamera& tool, double standoff_m);

/// The target view (the ROI at the toolpoint image's size) -> context pixels: no rotation, the
/// centres aligned, the scale the geometric mean of the width and height ratios (an ROI of
/// another aspect than the toolpoint image is matched on its area).
Similarity targetViewToContext(const PixelRect& roi, int tool_width, int tool_height);

/// Where the toolpoint camera is against the surface, seen from the context camera.
struct ViewGeometry {
  double tool_distance_m = 0;    ///< along the toolpoint camera's optical axis to the surface
  double relative_roll_rad = 0;  ///< the toolpoint image's +u axis in the context image (Similarity's angle)
  Similarity tool_to_context;    ///< the prior: scale from focal lengths and distances, rotation the roll,
                                 ///< translation where the toolpoint's principal point lands
};

/// The surface is the plane at context_distance_m in front of the context camera (normal to its
/// optical axis). Fails when the toolpoint camera does not look at it (optical axis more than
/// 60 degrees off the context camera's, or the plane behind it).
Result<ViewGeometry> viewGeometry(const Pose& T_context_tool, const PinholeCamera& context, double context_distance_m,
                                  const PinholeCamera& tool);

/// The part of the context image a registration searches: the bounding box of the ROI and of the
/// toolpoint image's corners mapped by tool_to_context, grown by margin times its size on each
/// side and clipped to the image. Fails when less than 32 x 32 pixels of it lie in the image.
Result<PixelRect> referenceCrop(const PixelRect& roi, const Similarity& tool_to_context, int tool_width,
                                int tool_height, double margin, int context_width, int context_height);

/// A prior for the full context image, made for a registration onto its crop.
RegistrationPrior toCropPrior(RegistrationPrior prior, const PixelRect& crop);
/// A registration onto a crop, made onto the full context image (its transform and inliers' reference points).
Registration toFullReference(Registration registration, const PixelRect& crop);

/// The true error of a toolpoint camera pose against the target, from ground truth, on the
/// surface plane z = surface_z_m of a world frame (the simulated arm's arm_base).
struct TrueTargetError {
  double centre_m = 0;      ///< surface distance between the ROI centre's point and the point the view centre sees
  double corner_px = 0;     ///< largest distance, over the target view's corners, from where they should be in the
                            ///< toolpoint image to where they are [px]
  double scale_error = 0;   ///< s - 1 of the current view -> target view similarity (least squares on the
                            ///< corners), as ServoErrors::scale: > 0 when the camera is too far
  double rotation_rad = 0;  ///< its rotation, as ServoErrors::rotation_rad
  double distance_m = 0;    ///< the toolpoint camera's true distance to the surface, along its optical axis
};
Result<TrueTargetError> trueTargetError(const Pose& T_world_context, const PinholeCamera& context,
                                        const Pose& T_world_tool, const PinholeCamera& tool, const PixelRect& roi,
                                        double surface_z_m = 0.0);

}  // namespace planetary_perception::toolpoint
