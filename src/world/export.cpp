#include "planetary_perception/world/export.h"

#include <cmath>

#include <gdal_priv.h>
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

Status writeDemGeoTiff(const Dem& dem, const std::string& path) {
  GDALAllRegister();
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
  if (!driver) return Status::failure("GDAL has no GTiff driver");
  char** options = nullptr;
  options = CSLSetNameValue(options, "COMPRESS", "DEFLATE");
  GDALDataset* ds = driver->Create(path.c_str(), dem.height.cols, dem.height.rows, 1, GDT_Float32, options);
  CSLDestroy(options);
  if (!ds) return Status::failure(path + ": GDAL cannot create the file: " + CPLGetLastErrorMsg());
  // Geotransform of the cells' outer edges: top-left corner, cell width, 0, top edge, 0, -cell height.
  double gt[6] = {dem.x0_m - dem.cell_m / 2, dem.cell_m, 0, dem.y_max_m + dem.cell_m / 2, 0, -dem.cell_m};
  ds->SetGeoTransform(gt);
  ds->SetMetadataItem("frame", "map");
  ds->SetMetadataItem("units", "m");
  ds->SetMetadataItem("source", "planetary_perception synthetic world (ground truth)");
  GDALRasterBand* band = ds->GetRasterBand(1);
  band->SetNoDataValue(std::nan(""));
  cv::Mat data = dem.height.isContinuous() ? dem.height : dem.height.clone();
  const CPLErr err =
      band->RasterIO(GF_Write, 0, 0, data.cols, data.rows, data.ptr<float>(), data.cols, data.rows, GDT_Float32, 0, 0);
  GDALClose(ds);
  if (err != CE_None) return Status::failure(path + ": GDAL write failed: " + CPLGetLastErrorMsg());
  return okStatus();
}

Result<Dem> readDemGeoTiff(const std::string& path) {
  GDALAllRegister();
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly));
  if (!ds) return Result<Dem>::failure(path + ": GDAL cannot open it: " + CPLGetLastErrorMsg());
  Dem dem;
  double gt[6];
  if (ds->GetGeoTransform(gt) != CE_None || gt[2] != 0 || gt[4] != 0 || std::abs(gt[1] + gt[5]) > 1e-9 * gt[1]) {
    GDALClose(ds);
    return Result<Dem>::failure(path + ": needs a north-up geotransform with square cells");
  }
  dem.cell_m = gt[1];
  dem.x0_m = gt[0] + gt[1] / 2;
  dem.y_max_m = gt[3] - gt[1] / 2;
  dem.height = cv::Mat(ds->GetRasterYSize(), ds->GetRasterXSize(), CV_32FC1);
  const CPLErr err =
      ds->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, dem.height.cols, dem.height.rows, dem.height.ptr<float>(),
                                     dem.height.cols, dem.height.rows, GDT_Float32, 0, 0);
  GDALClose(ds);
  if (err != CE_None) return Result<Dem>::failure(path + ": GDAL read failed: " + CPLGetLastErrorMsg());
  return Result<Dem>::success(dem);
}

Status writeDemPointCloud(const Dem& dem, const std::string& path) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (int r = 0; r < dem.height.rows; ++r)
    for (int c = 0; c < dem.height.cols; ++c) {
      const float z = dem.height.at<float>(r, c);
      if (std::isfinite(z))
        cloud.push_back(pcl::PointXYZ(static_cast<float>(dem.x0_m + c * dem.cell_m),
                                      static_cast<float>(dem.y_max_m - r * dem.cell_m), z));
    }
  if (cloud.empty()) return Status::failure(path + ": the DEM has no cells with data");
  if (pcl::io::savePCDFileBinary(path, cloud) != 0) return Status::failure(path + ": PCL cannot write it");
  return okStatus();
}

}  // namespace planetary_perception::world
