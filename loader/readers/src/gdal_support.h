// What the GDAL-based readers share: registration, error capture, opening, layers, CRS.
#pragma once

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <string>

#include "terrain/crs_info.h"

namespace terrain::detail {

// GDALAllRegister, once per process.
void EnsureGdalRegistered();

// While alive, GDAL's failure messages on this thread are kept (for the LoadError) instead of
// printed; warnings and debug messages still go to GDAL's default handler.
class GdalErrorCapture {
  public:
    GdalErrorCapture();
    ~GdalErrorCapture();
    GdalErrorCapture(const GdalErrorCapture&) = delete;
    GdalErrorCapture& operator=(const GdalErrorCapture&) = delete;

    // ": <last failure message>", or "" when GDAL reported none.
    [[nodiscard]] std::string Suffix() const;
    // Whether GDAL reported a failure since construction or the last Clear.
    [[nodiscard]] bool failed() const { return !last_failure_.empty(); }
    void Clear() { last_failure_.clear(); }

  private:
    static void CPL_STDCALL Handler(CPLErr error_class, CPLErrorNum number, const char* message);
    std::string last_failure_;
};

// Opens `path` read-only as a raster or as a vector dataset; throws LoadError with GDAL's reason.
[[nodiscard]] GDALDatasetUniquePtr OpenRasterDataset(const std::string& path,
                                                     const GdalErrorCapture& errors);
[[nodiscard]] GDALDatasetUniquePtr OpenVectorDataset(const std::string& path,
                                                     const GdalErrorCapture& errors);

// The layer named `name`, or the first layer when `name` is empty; throws LoadError listing
// the dataset's layers when there is no such layer.
[[nodiscard]] OGRLayer& FindLayer(GDALDataset& dataset, const std::string& path,
                                  const std::string& name);

// The CRS fields of `srs` (an empty CrsInfo for null or an empty definition).
[[nodiscard]] CrsInfo CrsFromSpatialRef(const OGRSpatialReference* srs);

// The CRS of EPSG code `epsg` from PROJ's database; only the code when PROJ does not know it.
[[nodiscard]] CrsInfo CrsFromEpsg(int epsg);

// The CRS of a WKT (1 or 2) string; empty when it does not parse. Only WKT, never
// SetFromUserInput: a file's text must not make GDAL open files or URLs.
[[nodiscard]] CrsInfo CrsFromWkt(const std::string& wkt);

}  // namespace terrain::detail
