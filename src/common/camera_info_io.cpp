#include "planetary_perception/common/camera_info_io.h"

#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <yaml-cpp/yaml.h>

namespace planetary_perception {

namespace {

struct ParseError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::vector<double> readMatrix(const YAML::Node& root, const std::string& key, int rows, int cols) {
  const YAML::Node m = root[key];
  if (!m) throw ParseError("missing '" + key + "'");
  if (!m.IsMap() || !m["data"] || !m["data"].IsSequence())
    throw ParseError("'" + key + "' must be a map with rows, cols and data");
  const int r = m["rows"] ? m["rows"].as<int>() : rows;
  const int c = m["cols"] ? m["cols"].as<int>() : cols;
  const std::vector<double> data = m["data"].as<std::vector<double>>();
  if (rows > 0 && (r != rows || c != cols))
    throw ParseError("'" + key + "' must be " + std::to_string(rows) + "x" + std::to_string(cols) + ", got " +
                     std::to_string(r) + "x" + std::to_string(c));
  if (static_cast<int>(data.size()) != r * c)
    throw ParseError("'" + key + "' has " + std::to_string(data.size()) + " values for " + std::to_string(r) + "x" +
                     std::to_string(c));
  return data;
}

template <int R, int C>
Eigen::Matrix<double, R, C> toEigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::Matrix<double, R, C, Eigen::RowMajor>>(v.data());
}

void emitMatrix(YAML::Emitter& out, const char* key, int rows, int cols, const double* data_row_major) {
  out << YAML::Key << key << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "rows" << YAML::Value << rows;
  out << YAML::Key << "cols" << YAML::Value << cols;
  out << YAML::Key << "data" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < rows * cols; ++i) out << data_row_major[i];
  out << YAML::EndSeq << YAML::EndMap;
}

}  // namespace

Result<CameraInfo> parseCameraInfoYaml(const std::string& text, const std::string& source) {
  using R = Result<CameraInfo>;
  CameraInfo info;
  try {
    const YAML::Node root = YAML::Load(text);
    if (!root.IsMap()) throw ParseError("not a YAML map");
    if (!root["image_width"] || !root["image_height"]) throw ParseError("missing image_width or image_height");
    info.width = root["image_width"].as<int>();
    info.height = root["image_height"].as<int>();
    if (root["camera_name"]) info.camera_name = root["camera_name"].as<std::string>();
    info.K = toEigen<3, 3>(readMatrix(root, "camera_matrix", 3, 3));
    info.distortion_model = root["distortion_model"] ? root["distortion_model"].as<std::string>() : "plumb_bob";
    info.D = root["distortion_coefficients"] ? readMatrix(root, "distortion_coefficients", -1, -1)
                                             : std::vector<double>(5, 0.0);
    info.R = root["rectification_matrix"] ? toEigen<3, 3>(readMatrix(root, "rectification_matrix", 3, 3))
                                          : Eigen::Matrix3d::Identity();
    if (root["projection_matrix"]) {
      info.P = toEigen<3, 4>(readMatrix(root, "projection_matrix", 3, 4));
    } else {
      info.P.setZero();
      info.P.leftCols<3>() = info.K;
    }
  } catch (const ParseError& e) {
    return R::failure(source + ": " + e.what());
  } catch (const YAML::Exception& e) {
    return R::failure(source + ": not valid camera_info YAML (" + e.msg + ")");
  }
  const std::string problem = info.problem();
  if (!problem.empty()) return R::failure(source + ": " + problem);
  return R::success(info);
}

Result<CameraInfo> readCameraInfoYaml(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Result<CameraInfo>::failure(path + ": cannot open camera_info file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parseCameraInfoYaml(buffer.str(), path);
}

std::string cameraInfoToYaml(const CameraInfo& info) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  out << YAML::Key << "image_width" << YAML::Value << info.width;
  out << YAML::Key << "image_height" << YAML::Value << info.height;
  out << YAML::Key << "camera_name" << YAML::Value << info.camera_name;
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> K = info.K, R = info.R;
  const Eigen::Matrix<double, 3, 4, Eigen::RowMajor> P = info.P;
  emitMatrix(out, "camera_matrix", 3, 3, K.data());
  out << YAML::Key << "distortion_model" << YAML::Value << info.distortion_model;
  emitMatrix(out, "distortion_coefficients", 1, static_cast<int>(info.D.size()), info.D.data());
  emitMatrix(out, "rectification_matrix", 3, 3, R.data());
  emitMatrix(out, "projection_matrix", 3, 4, P.data());
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

Status writeCameraInfoYaml(const CameraInfo& info, const std::string& path) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) return Status::failure(path + ": cannot write camera_info file");
    out << cameraInfoToYaml(info);
    if (!out.flush()) return Status::failure(path + ": write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return Status::failure(path + ": cannot move the written file into place");
  }
  return okStatus();
}

}  // namespace planetary_perception
