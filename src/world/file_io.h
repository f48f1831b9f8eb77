// Writing dataset files with errors that name the file (shared by the world's dataset writers).
#pragma once

#include <fstream>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/result.h"

namespace planetary_perception::world {

inline Status writeImage(const std::string& path, const cv::Mat& image) {
  try {
    if (!cv::imwrite(path, image)) return Status::failure(path + ": cannot write image");
  } catch (const cv::Exception& e) {
    return Status::failure(path + ": cannot write image: " + e.what());
  }
  return okStatus();
}

inline Status writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  if (!out || !(out << text) || !out.flush()) return Status::failure(path + ": cannot write");
  return okStatus();
}

}  // namespace planetary_perception::world
