// Inputs that are not files are refused before anything opens them: open() on a FIFO blocks until
// a writer comes (for ever, for tf-pack and the server), and a device is read without end.
#pragma once

#include <string>

namespace terrain::detail {

// For the readers that parse a file themselves (LandXML, OBJ, PLY): `path` must be a regular file
// (symbolic links followed). Throws LoadError "PATH: not a regular file (a FIFO)"; a path that
// does not exist is left to the opener, whose error says so.
void RequireRegularFile(const std::string& path);

// For GDAL datasets, which may also be folders (some drivers read one) or GDAL's virtual paths
// ("/vsizip/...", "/vsimem/..."): those pass, and so does anything stat() does not find (a
// connection string, "DRIVER:file:subdataset"), for GDAL to judge. FIFOs, sockets and devices
// throw LoadError.
void RequireDatasetPath(const std::string& path);

}  // namespace terrain::detail
