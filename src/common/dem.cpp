// A DEM's GeoTIFF through GDAL: float32, north-up, cell-edge geotransform, nodata NaN, no CRS.
#include "planetary_perception/common/dem.h"

#include <cmath>

#include <gdal_priv.h>

namespace planetary_perception {

Status writeDemGeoTiff(const Dem& dem, const std::string& path, const std::string& source) {
  if (dem.height.empty() || dem.height.type() != CV_32FC1)
    return Status::failure(path + ": the DEM needs a non-empty CV_32FC1 height grid");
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
  ds->SetMetadataItem("source", source.c_str());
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

}  // namespace planetary_perception
