#include "planetary_perception/world/export.h"

#include <cmath>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

namespace planetary_perception::world {

Dem groundTruthDem(const Renderer& renderer, double cell_m) {
  const Heightfield& g = renderer.scene().ground;
  Dem dem;
  dem.cell_m = cell_m;
  dem.x0_m = g.x0_m;
  const int cols = static_cast<int>(std::floor((g.xMax() - g.x0_m) / cell_m)) + 1;
  const int rows = static_cast<int>(std::floor((g.yMax() - g.y0_m) / cell_m)) + 1;
  dem.y_max_m = g.y0_m + (rows - 1) * cell_m;
  dem.height = renderer.topSurface(dem.x0_m, g.y0_m, cell_m, cols, rows);
  return dem;
}

pcl::PointCloud<pcl::PointXYZ> demPointCloud(const Dem& dem) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (int r = 0; r < dem.height.rows; ++r)
    for (int c = 0; c < dem.height.cols; ++c) {
      const float z = dem.height.at<float>(r, c);
      if (std::isfinite(z))
        cloud.push_back(pcl::PointXYZ(static_cast<float>(dem.x0_m + c * dem.cell_m),
                                      static_cast<float>(dem.y_max_m - r * dem.cell_m), z));
    }
  return cloud;
}

Status writeDemPointCloud(const Dem& dem, const std::string& path) {
  const pcl::PointCloud<pcl::PointXYZ> cloud = demPointCloud(dem);
  if (cloud.empty()) return Status::failure(path + ": the DEM has no cells with data");
  if (pcl::io::savePCDFileBinary(path, cloud) != 0) return Status::failure(path + ": PCL cannot write it");
  return okStatus();
}

}  // namespace planetary_perception::world
