// The built-in plugins as a library: a program outside the tree links
// rwhe::plugins (find_package(rwhe); see README, "Using rwhe from another
// project") and its registries then hold every built-in solver (opencv.*,
// visp.*, ceres.*, rwhe.*) and detector (chessboard, charuco, apriltag):
//
//   find_package(rwhe 0.1 REQUIRED)
//   target_link_libraries(my_tool PRIVATE rwhe::core rwhe::plugins)
//
// A plugin of one's own is a MODULE library that links rwhe::core and is
// loaded with rwhe::LoadPlugin (registry.h), as calibrate --plugin does.
#pragma once

namespace rwhe {

// True in a program linked with rwhe::plugins (defined in librwhe_plugins;
// a program that calls it fails to link without the library).
bool BuiltinPluginsLoaded();

}  // namespace rwhe
