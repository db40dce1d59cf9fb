// librwhe_plugins: every built-in solver and detector in one shared library
// for programs outside the tree (find_package(rwhe), target rwhe::plugins).
// Each plugin's object registers itself when the library is loaded. The
// symbol below is what keeps the library loaded: link_builtin_plugins.cc,
// compiled into every program that links rwhe::plugins, refers to it, so
// that the linker records the library as needed even under --as-needed.
#include "rwhe/plugins.h"

extern "C" {
extern const int rwhe_builtin_plugins_anchor;
const int rwhe_builtin_plugins_anchor = 1;
}

namespace rwhe {

bool BuiltinPluginsLoaded() { return rwhe_builtin_plugins_anchor == 1; }

}  // namespace rwhe
