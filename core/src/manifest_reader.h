// Reading a manifest (dataset.yaml) or a board file, internal to core/src:
// the reader that names the file and the field in every error, and the
// `board:` block both files hold.
#pragma once

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "rwhe/board.h"
#include "rwhe/errors.h"
#include "rwhe/pose_format.h"
#include "rwhe/rigid.h"
#include "yaml_keys.h"

namespace rwhe {

// Reports problems in one manifest, always naming the file and the field.
class ManifestReader {
 public:
  ManifestReader(std::string path, YAML::Node root) : path_(std::move(path)), root_(root) {}

  [[noreturn]] void Fail(const std::string& field, const std::string& what) const {
    throw InputError(
        yaml_keys::Printable(path_ + ": field '" + field + "': " + what, std::string::npos));
  }

  YAML::Node Get(const YAML::Node& parent, const std::string& parent_name, const std::string& key,
                 bool required) const {
    const std::string field = parent_name.empty() ? key : parent_name + "." + key;
    if (!parent.IsMap()) Fail(parent_name, "expected a mapping (key: value)");
    YAML::Node node = parent[key];
    if (required && (!node.IsDefined() || node.IsNull())) {
      Fail(field, "missing (required)");
    }
    return node;
  }

  std::string String(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) Fail(field, "expected a text value");
    return node.as<std::string>();
  }

  double Number(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) Fail(field, "expected a number");
    const std::string text = node.as<std::string>();
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v)) {
      Fail(field, "expected a finite number, got '" + text + "'");
    }
    return v;
  }

  int PositiveInt(const YAML::Node& node, const std::string& field) const {
    const double v = Number(node, field);
    if (v != std::floor(v) || v <= 0 || v > 1e6) {
      Fail(field, "expected a positive whole number, got '" + node.as<std::string>() + "'");
    }
    return static_cast<int>(v);
  }

  int NonNegativeInt(const YAML::Node& node, const std::string& field) const {
    const double v = Number(node, field);
    if (v != std::floor(v) || v < 0 || v > 1e9) {
      Fail(field, "expected a whole number >= 0, got '" + node.as<std::string>() + "'");
    }
    return static_cast<int>(v);
  }

  std::vector<int> IntPair(const YAML::Node& node, const std::string& field) const {
    if (!node.IsSequence() || node.size() != 2) Fail(field, "expected two numbers [a, b]");
    return {PositiveInt(node[0], field + "[0]"), PositiveInt(node[1], field + "[1]")};
  }

  Rigid Matrix4(const YAML::Node& node, const std::string& field) const {
    if (!node.IsSequence() || node.size() != 4) Fail(field, "expected 4 rows of 4 numbers");
    Mat4 m;
    for (int r = 0; r < 4; ++r) {
      const std::string row = field + "[" + std::to_string(r) + "]";
      if (!node[r].IsSequence() || node[r].size() != 4) Fail(row, "expected 4 numbers");
      for (int c = 0; c < 4; ++c) m(r, c) = Number(node[r][c], row);
    }
    std::string why;
    if (!IsRigidMatrix(m, kFileRigidTolerance, &why)) Fail(field, "not a rigid transform: " + why);
    return RigidFromMatrix(m);
  }

  // Refuses a key of the mapping `map` (the block `block`, "" for the top
  // level) that is not in `known`, naming it with its line and suggesting
  // the nearest known key, else listing them. `hint(key)` may explain a key
  // that is known elsewhere (another board type, the other setup).
  template <typename Hint>
  void CheckKeys(const YAML::Node& map, const std::string& block,
                 const std::vector<std::string>& known, Hint hint) const {
    if (!map.IsMap()) return;  // the block's reader says what it expects
    for (const auto& kv : map) {
      const int line = yaml_keys::Line(kv.first);
      const std::string at = path_ + (line > 0 ? ":" + std::to_string(line) : "") + ": ";
      if (!kv.first.IsScalar()) {
        throw InputError(at + (block.empty() ? "" : "in '" + block + "': ") +
                         "a key must be a plain name, not a list or mapping (known keys: " +
                         yaml_keys::QuotedList(known) + ")");
      }
      const std::string key = kv.first.Scalar();
      if (std::find(known.begin(), known.end(), key) != known.end()) continue;
      const std::string full = yaml_keys::Printable(block.empty() ? key : block + "." + key);
      const std::string prefix = block.empty() ? "" : block + ".";
      std::string why = hint(key);
      if (why.empty()) {
        const std::string near = yaml_keys::Nearest(key, known);
        why = near.empty()
                  ? "known keys" + std::string(block.empty() ? "" : " of '" + block + "'") + ": " +
                        yaml_keys::QuotedList(known)
                  : "did you mean '" + prefix + near + "'?";
      }
      throw InputError(at + "unknown key '" + full + "' (" + why + ")");
    }
  }
  void CheckKeys(const YAML::Node& map, const std::string& block,
                 const std::vector<std::string>& known) const {
    CheckKeys(map, block, known, [](const std::string&) { return std::string(); });
  }

  const std::string& path() const { return path_; }
  const YAML::Node& root() const { return root_; }

 private:
  std::string path_;
  YAML::Node root_;
};

// A manifest or board file's YAML: InputError naming `path` when it is
// missing (`missing_hint` says what to pass), unreadable, not YAML, not a
// mapping (`not_a_map`) or has a key twice.
YAML::Node LoadYamlFile(const std::string& path, const std::string& missing_hint,
                        const std::string& not_a_map);

// The `board:` block: the fields read by type (numbers, text, presence),
// then BoardSpec's checks (datasets/README.md).
BoardSpec ReadBoardBlock(const ManifestReader& rd, const YAML::Node& board);
// The `board:` block of the manifest, as ReadBoardBlock reads it.
void EmitBoardBlock(YAML::Emitter& out, const BoardSpec& b);

}  // namespace rwhe
