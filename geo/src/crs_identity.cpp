#include "terrain/crs_identity.h"

#include <cstdlib>
#include <cstring>

#include "proj_context.h"

namespace terrain::geo {
namespace {

int EpsgCode(const PJ* object) {
    const char* authority = proj_get_id_auth_name(object, 0);
    const char* code = proj_get_id_code(object, 0);
    if (authority == nullptr || code == nullptr || std::strcmp(authority, "EPSG") != 0) return 0;
    return std::atoi(code);
}

}  // namespace

CrsInfo IdentifyCrs(const std::string& wkt) {
    ProjContext& context = ThisThreadContext();
    const ProjObject crs = context.CreateCrs(wkt);
    CrsInfo identity;
    identity.wkt = wkt;
    if (const char* name = proj_get_name(crs.get())) identity.name = name;
    const PJ_TYPE type = proj_get_type(crs.get());
    identity.geographic = type == PJ_TYPE_GEOGRAPHIC_2D_CRS || type == PJ_TYPE_GEOGRAPHIC_3D_CRS;
    identity.epsg = EpsgCode(crs.get());
    if (identity.epsg == 0) {
        // As GDAL's FindMatches is used by the loader: one match at least 90% sure, no tie.
        int* confidence = nullptr;
        PJ_OBJ_LIST* matches =
            proj_identify(context.get(), crs.get(), "EPSG", nullptr, &confidence);
        const int count = matches != nullptr ? proj_list_get_count(matches) : 0;
        if (count > 0 && confidence[0] >= 90 && (count == 1 || confidence[1] < confidence[0])) {
            const ProjObject best{proj_list_get(context.get(), matches, 0)};
            identity.epsg = EpsgCode(best.get());
        }
        proj_int_list_destroy(confidence);
        proj_list_destroy(matches);
    }
    if (const ProjObject cs{proj_crs_get_coordinate_system(context.get(), crs.get())}) {
        const char* unit = nullptr;
        if (proj_cs_get_axis_info(context.get(), cs.get(), 0, nullptr, nullptr, nullptr, nullptr,
                                  &unit, nullptr, nullptr) != 0 &&
            unit != nullptr) {
            identity.horizontal_unit = unit;
        }
    }
    return identity;
}

}  // namespace terrain::geo
