#include "manifest_reader.h"

#include <filesystem>

namespace rwhe {

namespace fs = std::filesystem;

YAML::Node LoadYamlFile(const std::string& path, const std::string& missing_hint,
                        const std::string& not_a_map) {
  if (!fs::exists(path)) throw InputError(path + ": no such file (" + missing_hint + ")");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path + ": cannot read the file (check its permissions)");
  } catch (const YAML::Exception& e) {
    throw InputError(path + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) throw InputError(path + ": " + not_a_map);
  if (const std::string dup = yaml_keys::FindDuplicateKey(root); !dup.empty()) {
    throw InputError(path + ": " + dup);
  }
  return root;
}

}  // namespace rwhe
