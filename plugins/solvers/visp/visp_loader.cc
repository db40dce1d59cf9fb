// visp.handeye, registered here and loaded on first use: the solver itself
// (visp_solver.cc) is the module librwhe_solvers_visp.so in rwhe/ beside
// librwhe (build/lib/rwhe/ in the build tree, LIBDIR/rwhe/ installed), so
// that only a run that uses ViSP loads ViSP's libraries.
#include <dlfcn.h>

#include <stdexcept>
#include <string>

#include "rwhe/solver.h"

namespace rwhe {
namespace {

using CreateSolver = Solver* (*)();

// The module next to the loaded librwhe (the library that defines
// SolverRegistry), whatever the prefix or the build folder.
std::string ModulePath() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&SolverRegistry), &info) == 0 || info.dli_fname == nullptr) {
    throw std::runtime_error("visp.handeye: cannot locate librwhe to find the ViSP module");
  }
  const std::string core = info.dli_fname;
  const size_t slash = core.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : core.substr(0, slash);
  return dir + "/rwhe/librwhe_solvers_visp.so";
}

// Loaded once (thread-safe: a function-local static); a failed load throws
// and is tried again by the next Create.
CreateSolver Factory() {
  static const CreateSolver create = [] {
    const std::string path = ModulePath();
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) {
      const char* why = dlerror();
      throw std::runtime_error("visp.handeye: cannot load the ViSP module " + path + ": " +
                               (why ? why : "unknown reason") +
                               " (rebuild or reinstall rwhe; the other methods do not need it)");
    }
    void* symbol = dlsym(handle, "rwhe_create_visp_handeye_solver");
    if (symbol == nullptr) {
      throw std::runtime_error("visp.handeye: " + path +
                               " has no rwhe_create_visp_handeye_solver: a module of "
                               "another rwhe version? (rebuild or reinstall rwhe)");
    }
    return reinterpret_cast<CreateSolver>(symbol);
  }();
  return create;
}

const internal::Registrar<Solver> kVispRegistrar(SolverRegistry(), "visp.handeye", [] {
  return std::unique_ptr<Solver>(Factory()());
});

}  // namespace
}  // namespace rwhe
