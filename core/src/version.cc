#include "rwhe/version.h"

namespace rwhe {

const char* Version() { return RWHE_VERSION_STRING; }

}  // namespace rwhe
