// The library's version, as the project() in CMakeLists.txt gives it.
#pragma once

namespace rwhe {

// "0.1.0": the version of the librwhe in use (tools print it with --version).
const char* Version();

}  // namespace rwhe
