#include "rwhe/output_file.h"

#include <filesystem>
#include <fstream>

#include "rwhe/dataset.h"

namespace rwhe {

void WriteFileAtomically(const std::string& path, const std::string& text) {
  const std::filesystem::path target(path);
  const std::filesystem::path tmp = target.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    if (!f)
      throw InputError("cannot write " + path + ": check that its folder exists and is writable");
    f << text;
    f.flush();
    if (!f) throw InputError("cannot write " + path + " (disk full?)");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, target, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InputError("cannot write " + path + ": " + ec.message());
  }
}

}  // namespace rwhe
