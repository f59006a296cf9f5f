#include "gdal_grid.h"

#include <gdal_priv.h>
#include <gdal_utils.h>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>

#include <cmath>

namespace terrain::testing {

std::string SharedTerrain(const std::string& relative) {
    return std::string(TERRAIN_SHARED_DATA) + "/" + relative;
}

HeightGrid ReadWithGdal(const std::string& path, int col0, int row0, int columns, int rows) {
    GDALAllRegister();
    HeightGrid grid;
    GDALDatasetUniquePtr ds(GDALDataset::Open(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
    if (!ds) {
        ADD_FAILURE() << "GDAL cannot open " << path;
        return grid;
    }
    if (columns == 0) {
        columns = ds->GetRasterXSize();
        rows = ds->GetRasterYSize();
    }
    double gt[6];
    ds->GetGeoTransform(gt);
    GDALRasterBand* band = ds->GetRasterBand(1);
    grid.columns = static_cast<uint32_t>(columns);
    grid.rows = static_cast<uint32_t>(rows);
    grid.dx = gt[1];
    grid.dy = gt[5];
    grid.x0 = gt[0] + (col0 + 0.5) * gt[1];
    grid.y0 = gt[3] + (row0 + 0.5) * gt[5];
    grid.heights.resize(size_t{grid.columns} * grid.rows);
    if (band->RasterIO(GF_Read, col0, row0, columns, rows, grid.heights.data(), columns, rows,
                       GDT_Float32, 0, 0) != CE_None) {
        ADD_FAILURE() << "GDAL cannot read " << path;
    }
    int has_nodata = 0;
    const double nodata = band->GetNoDataValue(&has_nodata);
    if (has_nodata)
        for (float& h : grid.heights)
            if (h == static_cast<float>(nodata)) h = NAN;
    return grid;
}

void TranslateWithGdal(const std::string& in, const std::string& out,
                       const std::vector<std::string>& args) {
    GDALAllRegister();
    GDALDatasetH source = GDALOpen(in.c_str(), GA_ReadOnly);
    ASSERT_NE(source, nullptr) << in;
    char** argv = nullptr;
    for (const std::string& a : args) argv = CSLAddString(argv, a.c_str());
    GDALTranslateOptions* options = GDALTranslateOptionsNew(argv, nullptr);
    CSLDestroy(argv);
    int failed = 0;
    GDALClose(GDALTranslate(out.c_str(), source, options, &failed));
    GDALTranslateOptionsFree(options);
    GDALClose(source);
    ASSERT_EQ(failed, 0) << in << " to " << out;
}

GdalTransform::GdalTransform(const std::string& from, const std::string& to)
    : a_(std::make_unique<OGRSpatialReference>()), b_(std::make_unique<OGRSpatialReference>()) {
    EXPECT_EQ(a_->SetFromUserInput(from.c_str()), OGRERR_NONE) << from;
    EXPECT_EQ(b_->SetFromUserInput(to.c_str()), OGRERR_NONE) << to;
    a_->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    b_->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    t_.reset(OGRCreateCoordinateTransformation(a_.get(), b_.get()));
    EXPECT_TRUE(t_) << from << " to " << to;
}

GdalTransform::~GdalTransform() = default;

Vec2 GdalTransform::operator()(Vec2 p) const {
    EXPECT_TRUE(t_ && t_->Transform(1, &p.x, &p.y));
    return p;
}

}  // namespace terrain::testing
