#include "gdal_support.h"

#include <cpl_error.h>
#include <ogrsf_frmts.h>

#include <cstdlib>
#include <mutex>
#include <string_view>

#include "input_file.h"
#include "terrain/load_error.h"

namespace terrain::detail {

void EnsureGdalRegistered() {
    static std::once_flag once;
    std::call_once(once, [] { GDALAllRegister(); });
}

GdalErrorCapture::GdalErrorCapture() { CPLPushErrorHandlerEx(&Handler, this); }

GdalErrorCapture::~GdalErrorCapture() { CPLPopErrorHandler(); }

void CPL_STDCALL GdalErrorCapture::Handler(CPLErr error_class, CPLErrorNum number,
                                           const char* message) {
    if (error_class == CE_Failure || error_class == CE_Fatal) {
        auto* self = static_cast<GdalErrorCapture*>(CPLGetErrorHandlerUserData());
        self->last_failure_ = message != nullptr ? message : "";
        return;
    }
    CPLDefaultErrorHandler(error_class, number, message);
}

std::string GdalErrorCapture::Suffix() const {
    return last_failure_.empty() ? std::string() : ": " + last_failure_;
}

namespace {

GDALDatasetUniquePtr Open(const std::string& path, unsigned kind, const char* what,
                          const GdalErrorCapture& errors) {
    RequireDatasetPath(path);
    EnsureGdalRegistered();
    GDALDatasetUniquePtr ds(GDALDataset::Open(
        path.c_str(), kind | GDAL_OF_READONLY | GDAL_OF_VERBOSE_ERROR, nullptr, nullptr, nullptr));
    if (!ds) throw LoadError(path + ": GDAL cannot open it as a " + what + errors.Suffix());
    return ds;
}

int EpsgCodeOf(const OGRSpatialReference& srs) {
    const char* authority = srs.GetAuthorityName(nullptr);
    const char* code = srs.GetAuthorityCode(nullptr);
    if (authority == nullptr || code == nullptr || !EQUAL(authority, "EPSG")) return 0;
    return std::atoi(code);
}

// PROJ's identification, for WKT without AUTHORITY nodes that AutoIdentifyEPSG does not know
// (it covers UTM and a few geographic CRSs only): an EPSG match PROJ is at least 90% sure of and
// that no other candidate ties.
int BestEpsgMatch(const OGRSpatialReference& srs) {
    int count = 0;
    int* confidence = nullptr;
    OGRSpatialReferenceH* matches = srs.FindMatches(nullptr, &count, &confidence);
    int code = 0;
    if (matches != nullptr && count > 0 && confidence[0] >= 90 &&
        (count == 1 || confidence[1] < confidence[0]))
        code = EpsgCodeOf(*OGRSpatialReference::FromHandle(matches[0]));
    OSRFreeSRSArray(matches);
    CPLFree(confidence);
    return code;
}

}  // namespace

GDALDatasetUniquePtr OpenRasterDataset(const std::string& path, const GdalErrorCapture& errors) {
    // A GeoTIFF's vertical CRS (VerticalCSTypeGeoKey: Copernicus DEMs say EGM2008) is reported
    // only when asked for.
    CPLSetThreadLocalConfigOption("GTIFF_REPORT_COMPD_CS", "YES");
    GDALDatasetUniquePtr ds = Open(path, GDAL_OF_RASTER, "raster", errors);
    CPLSetThreadLocalConfigOption("GTIFF_REPORT_COMPD_CS", nullptr);
    return ds;
}

GDALDatasetUniquePtr OpenVectorDataset(const std::string& path, const GdalErrorCapture& errors) {
    return Open(path, GDAL_OF_VECTOR, "vector dataset", errors);
}

OGRLayer& FindLayer(GDALDataset& dataset, const std::string& path, const std::string& name) {
    const int count = dataset.GetLayerCount();
    if (count == 0) throw LoadError(path + ": the dataset has no vector layer");
    if (name.empty()) return *dataset.GetLayer(0);
    if (OGRLayer* layer = dataset.GetLayerByName(name.c_str())) return *layer;
    std::string names;
    for (int i = 0; i < count; ++i)
        names += std::string(i == 0 ? "" : ", ") + "'" + dataset.GetLayer(i)->GetName() + "'";
    throw LoadError(path + ": no layer named '" + name + "' (layers: " + names + ")");
}

CrsInfo CrsFromSpatialRef(const OGRSpatialReference* srs) {
    CrsInfo info;
    if (srs == nullptr || srs->IsEmpty()) return info;
    char* wkt = nullptr;
    const char* const options[] = {"FORMAT=WKT2_2019", nullptr};
    if (srs->exportToWkt(&wkt, options) == OGRERR_NONE && wkt != nullptr) info.wkt = wkt;
    CPLFree(wkt);
    info.epsg = EpsgCodeOf(*srs);
    if (info.epsg == 0) {
        OGRSpatialReference copy(*srs);
        if (copy.AutoIdentifyEPSG() == OGRERR_NONE) info.epsg = EpsgCodeOf(copy);
    }
    if (info.epsg == 0) info.epsg = BestEpsgMatch(*srs);
    if (const char* name = srs->GetName()) info.name = name;
    info.geographic = srs->IsGeographic();
    const char* unit = nullptr;
    if (info.geographic)
        srs->GetAngularUnits(&unit);
    else
        srs->GetLinearUnits(&unit);
    if (unit != nullptr) info.horizontal_unit = unit;
    if (srs->IsCompound() || srs->IsVertical()) {
        const char* vertical = nullptr;
        srs->GetTargetLinearUnits("VERT_CS", &vertical);
        if (vertical != nullptr && std::string_view(vertical) != "unknown") {
            info.vertical_unit = vertical;
        }
        const char* datum = srs->GetAttrValue(srs->IsCompound() ? "COMPD_CS|VERT_CS" : "VERT_CS");
        if (datum != nullptr) info.vertical_datum = datum;
    } else if (info.geographic && srs->GetAxesCount() == 3) {
        // A geographic 3D CRS: heights above its ellipsoid.
        const char* datum = srs->GetAttrValue("DATUM");
        info.vertical_datum = std::string("ellipsoidal (") + (datum != nullptr ? datum : "") + ")";
    }
    return info;
}

CrsInfo CrsFromEpsg(int epsg) {
    OGRSpatialReference srs;
    CrsInfo info;
    if (srs.importFromEPSG(epsg) == OGRERR_NONE) info = CrsFromSpatialRef(&srs);
    info.epsg = epsg;
    return info;
}

CrsInfo CrsFromWkt(const std::string& wkt) {
    OGRSpatialReference srs;
    if (srs.importFromWkt(wkt.c_str()) != OGRERR_NONE) return {};
    return CrsFromSpatialRef(&srs);
}

}  // namespace terrain::detail
