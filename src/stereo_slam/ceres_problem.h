// What the stereo SLAM's two Ceres problems (bundle adjustment, pose graph) share so that a replay
// gives bit-identical results: the solver's settings, and poses as parameter blocks held in one
// contiguous vector in id order. Ceres orders the blocks of a group by address (its default
// ordering and the Schur elimination groups), so blocks in node-based maps would make the solve
// order, and the last bits of the result, depend on the heap.
#pragma once

#include <string>

#include <ceres/ceres.h>
#include <Eigen/Geometry>

#include "planetary_perception/common/se3.h"

namespace planetary_perception::stereo_slam {

/// A pose as Ceres parameter blocks: quaternion (x, y, z, w; EigenQuaternionManifold) and translation.
struct PoseBlock {
  double q[4], t[3];

  static PoseBlock of(const Pose& T) {
    PoseBlock b;
    Eigen::Map<Eigen::Vector4d>(b.q) = Eigen::Quaterniond(T.linear()).normalized().coeffs();
    Eigen::Map<Eigen::Vector3d>(b.t) = T.translation();
    return b;
  }
  Pose pose() const { return makePose(Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized(), Eigen::Vector3d(t)); }
};

/// One thread, and Eigen rather than LAPACK / SuiteSparse: Debian's BLAS (ATLAS) gives last-bit
/// differences between runs. fallback: when Ceres was built without a sparse library.
inline ceres::Solver::Options deterministicSolverOptions(int max_iterations, ceres::LinearSolverType type,
                                                         ceres::LinearSolverType fallback) {
  ceres::Solver::Options so;
  so.linear_solver_type = type;
  so.max_num_iterations = max_iterations;
  so.num_threads = 1;
  so.dense_linear_algebra_library_type = ceres::EIGEN;
  so.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  so.minimizer_progress_to_stdout = false;
  so.logging_type = ceres::SILENT;
  std::string why;
  if (!so.IsValid(&why)) so.linear_solver_type = fallback;
  return so;
}

}  // namespace planetary_perception::stereo_slam
