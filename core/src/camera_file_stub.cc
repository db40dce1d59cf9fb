// TEMPORARY stub so that helper-b links before core/src/camera_file.cc
// (another engineer's) lands. Deleted before the branch is handed over.
#include "rwhe/camera_file.h"
#include "rwhe/dataset.h"

namespace rwhe {

KnownCamera ReadCameraFile(const std::string& path) {
  throw InputError(path + ": camera files are not supported yet (stub)");
}

}  // namespace rwhe
