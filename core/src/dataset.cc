#include "rwhe/dataset.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>

#include "rwhe/image_file.h"
#include "rwhe/output_file.h"
#include "yaml_keys.h"

namespace fs = std::filesystem;

namespace rwhe {

namespace {

// Tolerance on |R^T R - I| for matrices read from files: published data
// carries 4 to 9 decimals. Accepted matrices are re-orthonormalised.
constexpr double kRigidTol = 1e-3;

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
    if (!IsRigidMatrix(m, kRigidTol, &why)) Fail(field, "not a rigid transform: " + why);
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

// "matrix4x4_rowmajor, xyz_quat_xyzw, ..."
std::string PoseFormatList() {
  std::string out;
  for (PoseFormat f : PoseFormats())
    out += (out.empty() ? "" : ", ") + std::string(PoseFormatName(f));
  return out;
}

// What a pose block (robot_poses / camera_poses) says, checked.
struct PoseBlock {
  std::string file;  // full path
  PoseFormat format = PoseFormat::kMatrix4x4RowMajor;
  std::string frame;
  std::string units;
};

// A pose block {file, format, frame, units}; `want` or `inverse` frame.
// Returns the poses in the frame `want`.
std::vector<Rigid> ReadPoseBlock(const ManifestReader& rd, const std::string& dir,
                                 const std::string& block, const std::string& want,
                                 const std::string& inverse, PoseBlock* out) {
  const YAML::Node node = rd.Get(rd.root(), "", block, true);
  if (!node.IsMap()) rd.Fail(block, "expected a mapping {file, format, frame, units}");
  rd.CheckKeys(node, block, {"file", "format", "frame", "units"});
  const std::string file = rd.String(rd.Get(node, block, "file", true), block + ".file");
  const YAML::Node fmt = rd.Get(node, block, "format", false);
  if (fmt.IsDefined() && !fmt.IsNull()) {
    const std::string name = rd.String(fmt, block + ".format");
    if (!ParsePoseFormat(name, &out->format)) {
      rd.Fail(block + ".format", "unknown pose format '" + name + "' (known: " + PoseFormatList() +
                                     "; see datasets/README.md for the layout of each)");
    }
  }
  out->frame = rd.String(rd.Get(node, block, "frame", true), block + ".frame");
  if (out->frame != want && out->frame != inverse) {
    rd.Fail(block + ".frame",
            "expected '" + want + "' or '" + inverse + "', got '" + out->frame + "'");
  }
  out->units = rd.String(rd.Get(node, block, "units", true), block + ".units");
  if (out->units != "m" && out->units != "mm") {
    rd.Fail(block + ".units", "expected 'm' or 'mm', got '" + out->units + "'");
  }
  out->file = (fs::path(dir) / file).string();
  std::vector<Rigid> poses = ReadPoseFile(out->file, out->format, out->units);
  if (out->frame == inverse) {
    for (Rigid& p : poses) p = p.inverse();
  }
  return poses;
}

// Natural order: digit runs compare as numbers (im_2 < im_10), the rest
// character by character; ties (im_02 vs im_2) fall back to plain order.
bool NaturalLess(const std::string& a, const std::string& b) {
  auto digit = [](char c) { return c >= '0' && c <= '9'; };
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (digit(a[i]) && digit(b[j])) {
      size_t ie = i, je = j;
      while (ie < a.size() && digit(a[ie])) ++ie;
      while (je < b.size() && digit(b[je])) ++je;
      size_t is = i, js = j;  // skip leading zeros
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      if (ie - is != je - js) return ie - is < je - js;
      const int c = a.compare(is, ie - is, b, js, je - js);
      if (c != 0) return c < 0;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
      ++i;
      ++j;
    }
  }
  if ((i < a.size()) != (j < b.size())) return j < b.size();
  return a < b;
}

// Shell-style match of a file name: '*' any run, '?' one character.
bool WildcardMatch(const std::string& pattern, const std::string& name) {
  size_t p = 0, n = 0, star = std::string::npos, back = 0;
  while (n < name.size()) {
    if (p < pattern.size() && (pattern[p] == '?' || pattern[p] == name[n])) {
      ++p;
      ++n;
    } else if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      back = n;
    } else if (star != std::string::npos) {
      p = star + 1;
      n = ++back;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

// `images: "dir/*.png"`: the regular files matching the file-name part, in
// natural order. The directory part (relative to the manifest) has no wildcards.
std::vector<std::string> GlobImages(const ManifestReader& rd, const std::string& dir,
                                    const std::string& pattern) {
  if (pattern.empty()) rd.Fail("images", "empty pattern (write e.g. \"*.png\")");
  const fs::path pat(pattern);
  const std::string name_pattern = pat.filename().string();
  const fs::path sub = pat.parent_path();
  if (sub.string().find_first_of("*?") != std::string::npos) {
    rd.Fail("images", "pattern '" + pattern +
                          "': wildcards are allowed in the file name only, "
                          "not in the folder part (write e.g. 'images/*.png')");
  }
  if (name_pattern.empty()) {
    rd.Fail("images", "pattern '" + pattern + "' names a folder; add the file part, e.g. '" +
                          pattern + (pattern.back() == '/' ? "" : "/") + "*.png'");
  }
  const fs::path folder = fs::path(dir) / sub;
  std::vector<std::string> names;
  std::error_code ec;
  if (fs::is_directory(folder, ec)) {
    for (const fs::directory_entry& e : fs::directory_iterator(folder, ec)) {
      const std::string name = e.path().filename().string();
      if (name[0] == '.' && name_pattern[0] != '.') continue;  // hidden, as in a shell
      if (WildcardMatch(name_pattern, name) && e.is_regular_file(ec)) names.push_back(name);
    }
  }
  if (names.empty()) {
    rd.Fail("images", "no image file matches the pattern '" + pattern + "' in " +
                          folder.lexically_normal().string() +
                          " (the pattern is relative to the manifest; '*' and '?' match in the "
                          "file name)");
  }
  std::sort(names.begin(), names.end(), NaturalLess);
  std::vector<std::string> files;
  for (const std::string& n : names) files.push_back((folder / n).string());
  return files;
}

// Checks known intrinsics against an image size (camera_file.h).
std::string FitCameraToImages(KnownCamera* kc, int width, int height, bool* distortion = nullptr) {
  return FitKnownCameraToImages(kc, width, height, distortion);
}

// The manifest's `camera:` block: inline K/dist or a camera file.
KnownCamera ReadCameraBlock(const ManifestReader& rd, const YAML::Node& node, const Dataset& d) {
  if (!node.IsMap()) rd.Fail("camera", "expected a mapping with 'K' (and 'dist') or 'file'");
  rd.CheckKeys(node, "camera", {"K", "dist", "file"});
  const YAML::Node k = node["K"], dist = node["dist"], file = node["file"];
  const bool has_k = k.IsDefined() && !k.IsNull();
  const bool has_file = file.IsDefined() && !file.IsNull();
  if (has_k && has_file) {
    rd.Fail("camera", "give either 'K' (with 'dist') or 'file', not both");
  }
  if (!has_k && !has_file) {
    rd.Fail("camera",
            "expected 'K' (with 'dist') or 'file' (a camera file relative to the "
            "manifest)");
  }
  KnownCamera kc;
  if (has_file) {
    if (dist.IsDefined() && !dist.IsNull()) {
      rd.Fail("camera.dist", "the distortion comes from the camera file; remove 'dist' here");
    }
    const fs::path path = fs::path(d.directory) / rd.String(file, "camera.file");
    kc = ReadCameraFile(path.string());
    const std::string why = FitCameraToImages(&kc, d.image_width, d.image_height);
    if (!why.empty()) rd.Fail("camera.file", path.string() + " " + why);
    return kc;
  }
  kc.source = rd.path() + ": camera";
  kc.format = "inline";
  if (!k.IsSequence() || k.size() != 3) {
    rd.Fail("camera.K", "expected 3 rows of 3 numbers [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]");
  }
  for (int r = 0; r < 3; ++r) {
    const std::string row = "camera.K[" + std::to_string(r) + "]";
    if (!k[r].IsSequence() || k[r].size() != 3) rd.Fail(row, "expected 3 numbers");
    for (int c = 0; c < 3; ++c) kc.camera.K(r, c) = rd.Number(k[r][c], row);
  }
  if (dist.IsDefined() && !dist.IsNull()) {
    if (!dist.IsSequence()) rd.Fail("camera.dist", "expected a list of 0, 4, 5 or 8 numbers");
    const size_t n = dist.size();
    if (n != 0 && n != 4 && n != 5 && n != 8) {
      rd.Fail("camera.dist",
              "expected 0, 4, 5 or 8 numbers in OpenCV order (k1 k2 p1 p2 [k3 [k4 "
              "k5 k6]]), got " +
                  std::to_string(n));
    }
    for (size_t i = 0; i < n; ++i) {
      kc.camera.dist.push_back(rd.Number(dist[i], "camera.dist[" + std::to_string(i) + "]"));
    }
  }
  bool in_dist = false;
  const std::string why = FitCameraToImages(&kc, d.image_width, d.image_height, &in_dist);
  if (!why.empty()) rd.Fail(in_dist ? "camera.dist" : "camera.K", why);
  return kc;
}

// The names in `sets`, for messages: "DICT_4X4_50, DICT_4X4_100, ...".
std::string Names(const std::vector<CodeSet>& sets) {
  std::string out;
  for (const CodeSet& c : sets) out += (out.empty() ? "" : ", ") + c.name;
  return out;
}

const CodeSet* FindCodeSet(const std::vector<CodeSet>& sets, const std::string& name) {
  for (const CodeSet& c : sets)
    if (c.name == name) return &c;
  return nullptr;
}

// "'a', 'b' or 'c'"
std::string Quoted(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) {
    out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + ("'" + names[i] + "'");
  }
  return out;
}

// A number in a message: 0.045, 1e-07 (15 significant digits at most).
std::string Num(double v) {
  std::ostringstream s;
  s << std::setprecision(15) << v;
  return s.str();
}

// What is wrong with one field of a board, named as in the manifest; an
// empty field when nothing is.
struct BoardProblem {
  std::string field;
  std::string what;
};

// Board sizes are metres whatever the pose files' units: from 0.1 mm (a
// printed microscope target) to 10 m. Outside that a number is a slip (mm
// for m) or garbage (1e-300) that would reach the solvers as 0 or infinity.
constexpr double kMinBoardSize = 1e-4, kMaxBoardSize = 10;

// "" when `v` is a size in metres, kMinBoardSize <= v <= kMaxBoardSize (or
// 0 <= v <= kMaxBoardSize with allow_zero: a gap).
std::string SizeProblem(double v, bool allow_zero = false) {
  if (allow_zero) {
    if (v >= 0 && v <= kMaxBoardSize) return "";
    return "expected a size in metres (0 <= s <= 10), got '" + Num(v) + "'";
  }
  if (v >= kMinBoardSize && v <= kMaxBoardSize) return "";
  std::string hint;
  if (v > kMaxBoardSize && v <= 1e4) {
    hint = " (board sizes are in metres whatever the pose files' units: " + Num(v) + " mm is " +
           Num(v / 1000) + ")";
  }
  return "expected a size in metres (0.0001 <= s <= 10, i.e. 0.1 mm to 10 m), got '" + Num(v) +
         "'" + hint;
}

// The most inner corners (chessboard), squares (ChArUco) or tags (AprilTag)
// a board may have: far above any printed board (a 9x6 chessboard has 54
// corners, a 12x9 ChArUco 108 squares), and small enough that every count
// derived from them (4 corners a tag) fits an int.
constexpr long long kMaxBoardCount = 100000;

// Counts in 64 bits, before anything multiplies them as ints.
BoardProblem GridProblem(const BoardSpec& b) {
  const long long cols = b.cols, rows = b.rows;
  const std::string grid = "[" + std::to_string(b.cols) + ", " + std::to_string(b.rows) + "]";
  const std::string limit = " (at most " + std::to_string(kMaxBoardCount) + ")";
  switch (b.type) {
    case BoardType::kChessboard:
      if (cols * rows > kMaxBoardCount) {
        return {"board.inner_corners", grid + " is " + std::to_string(cols * rows) +
                                           " inner corners, more than any board has" + limit};
      }
      return {};
    case BoardType::kCharuco:
      if (cols * rows > kMaxBoardCount) {
        return {"board.squares", grid + " is " + std::to_string(cols * rows) +
                                     " squares, more than any board has" + limit};
      }
      return {};
    case BoardType::kAprilTag:
      if (cols * rows > kMaxBoardCount) {
        return {"board.tags", grid + " is " + std::to_string(cols * rows) +
                                  " tags, more than any board has" + limit};
      }
      return {};
  }
  return {};
}

// The first problem of `b` in the order the manifest's fields are documented.
BoardProblem FindBoardProblem(const BoardSpec& b) {
  if (BoardProblem p = GridProblem(b); !p.field.empty()) return p;
  const std::string grid = "[" + std::to_string(b.cols) + ", " + std::to_string(b.rows) + "]";
  switch (b.type) {
    case BoardType::kChessboard:
      if (b.cols < 2 || b.rows < 2) return {"board.inner_corners", "needs at least 2 x 2 corners"};
      if (const std::string why = SizeProblem(b.square_size); !why.empty()) {
        return {"board.square_size", why};
      }
      return {};
    case BoardType::kCharuco: {
      if (b.cols < 3 || b.rows < 3) {
        return {"board.squares",
                "needs at least 3 x 3 squares (columns x rows of SQUARES, not inner corners), "
                "got " +
                    grid};
      }
      if (b.rows % 2 == 0) {
        return {"board.squares",
                std::to_string(b.rows) +
                    " rows: an even number of rows is refused because OpenCV 4.6 changed where "
                    "the markers of such boards sit (opencv_contrib issue 3291: the top-left "
                    "square became black), so a board printed with another version or tool "
                    "would get silently wrong corner ids; use a board with an odd number of rows "
                    "(their layout is the same in every version)"};
      }
      if (const std::string why = SizeProblem(b.square_size); !why.empty()) {
        return {"board.square_size", why};
      }
      if (const std::string why = SizeProblem(b.marker_size); !why.empty()) {
        return {"board.marker_size", why};
      }
      if (b.marker_size >= b.square_size) {
        return {"board.marker_size", "the markers must be smaller than the squares (marker_size " +
                                         Num(b.marker_size) + " >= square_size " +
                                         Num(b.square_size) + ")"};
      }
      const CodeSet* dict = FindCodeSet(ArucoDictionaries(), b.dictionary);
      if (!dict) {
        return {"board.dictionary", "unknown ArUco dictionary '" + b.dictionary +
                                        "' (known: " + Names(ArucoDictionaries()) + ")"};
      }
      const long long markers = static_cast<long long>(b.cols) * b.rows / 2;
      if (markers > dict->codes) {
        return {"board.dictionary", b.dictionary + " holds " + std::to_string(dict->codes) +
                                        " markers but a board of " + std::to_string(b.cols) +
                                        " x " + std::to_string(b.rows) + " squares needs " +
                                        std::to_string(markers)};
      }
      return {};
    }
    case BoardType::kAprilTag: {
      const CodeSet* fam = FindCodeSet(AprilTagFamilies(), b.family);
      if (!fam) {
        return {"board.family", "unknown or unsupported AprilTag family '" + b.family +
                                    "' (supported: " + Names(AprilTagFamilies()) + ")"};
      }
      if (b.cols < 1 || b.rows < 1) return {"board.tags", "needs at least 1 x 1 tags, got " + grid};
      if (const std::string why = SizeProblem(b.tag_size); !why.empty()) {
        return {"board.tag_size", why};
      }
      if (const std::string why = SizeProblem(b.tag_spacing, true); !why.empty()) {
        return {"board.tag_spacing", why};
      }
      if (b.first_id < 0) {
        return {"board.first_id",
                "expected a whole number >= 0, got '" + std::to_string(b.first_id) + "'"};
      }
      const long long last =
          static_cast<long long>(b.first_id) + static_cast<long long>(b.cols) * b.rows - 1;
      if (last >= fam->codes) {
        return {b.first_id != 0 ? "board.first_id" : "board.tags",
                "the board's tags " + std::to_string(b.first_id) + ".." + std::to_string(last) +
                    " run past the " + std::to_string(fam->codes) + " tags of " + b.family +
                    " (ids 0.." + std::to_string(fam->codes - 1) + ")"};
      }
      return {};
    }
  }
  return {"board.type", "unknown board type"};  // not reached: the switch names every type
}

// The `board:` block: the fields read by type (numbers, text, presence),
// then BoardSpec's checks (datasets/README.md).
BoardSpec ReadBoard(const ManifestReader& rd, const YAML::Node& board) {
  BoardSpec b;
  if (!board.IsMap()) rd.Fail("board", "expected a mapping (type: ..., then the type's fields)");
  // Every board key first, so that a misspelt 'type' is named as such; then
  // the keys of the board's type.
  const std::map<BoardType, std::vector<std::string>> keys{
      {BoardType::kChessboard, {"type", "inner_corners", "square_size", "fit_scale"}},
      {BoardType::kCharuco,
       {"type", "squares", "square_size", "marker_size", "dictionary", "fit_scale"}},
      {BoardType::kAprilTag,
       {"type", "family", "tags", "tag_size", "tag_spacing", "first_id", "fit_scale"}}};
  std::vector<std::string> all;
  for (const auto& [t, k] : keys)
    for (const std::string& key : k)
      if (std::find(all.begin(), all.end(), key) == all.end()) all.push_back(key);
  rd.CheckKeys(board, "board", all);
  const std::string type = rd.String(rd.Get(board, "board", "type", true), "board.type");
  if (!ParseBoardType(type, &b.type)) {
    rd.Fail("board.type", "expected " + Quoted(BoardSpec::Types()) + ", got '" + type + "'");
  }
  rd.CheckKeys(board, "board", keys.at(b.type), [&](const std::string& key) {
    std::vector<std::string> owners;
    for (const auto& [t, k] : keys)
      if (std::find(k.begin(), k.end(), key) != k.end()) owners.push_back(BoardTypeName(t));
    return "a key of " + Quoted(owners) + " boards, not of " + BoardTypeName(b.type) +
           " boards, whose keys are " + yaml_keys::QuotedList(keys.at(b.type)) +
           ": remove it or fix board.type";
  });
  auto get = [&](const std::string& key, bool required) {
    return rd.Get(board, "board", key, required);
  };
  auto given = [](const YAML::Node& node) { return node.IsDefined() && !node.IsNull(); };
  auto grid = [&](const std::string& key) {
    const std::vector<int> v = rd.IntPair(get(key, true), "board." + key);
    b.cols = v[0];
    b.rows = v[1];
    const BoardProblem p = GridProblem(b);
    if (!p.field.empty()) rd.Fail(p.field, p.what);
  };
  auto number = [&](const std::string& key) {
    const YAML::Node node = get(key, true);
    if (node.IsScalar() && node.as<std::string>() == "fit") {
      rd.Fail("board." + key,
              "'fit' needs the nominal size as well (the board's pose in each image is found "
              "with it): give the size as printed or measured, in metres, and 'fit_scale: "
              "true' in the board block, e.g. " +
                  key + ": 0.025 and fit_scale: true");
    }
    return rd.Number(node, "board." + key);
  };
  const YAML::Node fit_scale = get("fit_scale", false);
  if (given(fit_scale)) {
    const std::string text = rd.String(fit_scale, "board.fit_scale");
    if (text != "true" && text != "false") {
      rd.Fail("board.fit_scale", "expected true or false, got '" + text + "'");
    }
    b.fit_scale = text == "true";
  }
  switch (b.type) {
    case BoardType::kChessboard:
      grid("inner_corners");
      b.square_size = number("square_size");
      break;
    case BoardType::kCharuco:
      grid("squares");
      b.square_size = number("square_size");
      b.marker_size = number("marker_size");
      b.dictionary = rd.String(get("dictionary", true), "board.dictionary");
      break;
    case BoardType::kAprilTag: {
      const YAML::Node family = get("family", false);
      if (given(family)) b.family = rd.String(family, "board.family");
      grid("tags");
      b.tag_size = number("tag_size");
      const YAML::Node spacing = get("tag_spacing", false);
      if (given(spacing)) {
        b.tag_spacing = rd.Number(spacing, "board.tag_spacing");
      } else if (b.NumCodes() > 1) {
        rd.Fail("board.tag_spacing",
                "missing (required for a grid of more than one tag: the gap "
                "between neighbouring tags' detected squares, in metres)");
      }
      const YAML::Node first = get("first_id", false);
      if (given(first)) b.first_id = rd.NonNegativeInt(first, "board.first_id");
      break;
    }
  }
  const BoardProblem problem = FindBoardProblem(b);
  if (!problem.field.empty()) rd.Fail(problem.field, problem.what);
  return b;
}

}  // namespace

const char* BoardTypeName(BoardType type) {
  switch (type) {
    case BoardType::kChessboard:
      return "chessboard";
    case BoardType::kCharuco:
      return "charuco";
    case BoardType::kAprilTag:
      return "apriltag";
  }
  return "?";
}

bool ParseBoardType(const std::string& name, BoardType* type) {
  for (BoardType t : {BoardType::kChessboard, BoardType::kCharuco, BoardType::kAprilTag}) {
    if (name == BoardTypeName(t)) {
      *type = t;
      return true;
    }
  }
  return false;
}

const std::vector<std::string>& BoardSpec::Types() {
  static const std::vector<std::string> types{BoardTypeName(BoardType::kChessboard),
                                              BoardTypeName(BoardType::kCharuco),
                                              BoardTypeName(BoardType::kAprilTag)};
  return types;
}

std::string BoardSpec::Check() const {
  const BoardProblem problem = FindBoardProblem(*this);
  return problem.field.empty() ? "" : problem.field + ": " + problem.what;
}

std::string BoardSpec::CheckFitsImage(int width, int height) const {
  constexpr long long kMinCellPixels = 4 * 4;
  const SquareGrid squares = Squares();
  const bool tags = type == BoardType::kAprilTag;
  const long long across = tags ? cols : squares.cols, down = tags ? rows : squares.rows;
  if (width <= 0 || height <= 0 || across <= 0 || down <= 0) return "";
  if (across * down * kMinCellPixels <= static_cast<long long>(width) * height) return "";
  const char* field = type == BoardType::kChessboard ? "board.inner_corners"
                      : tags                         ? "board.tags"
                                                     : "board.squares";
  return std::string(field) + ": the board's " + std::to_string(across) + " x " +
         std::to_string(down) + (tags ? " tags" : " squares") + " cannot be seen whole in a " +
         std::to_string(width) + " x " + std::to_string(height) +
         " image: each would get under 4 x 4 pixels even if the board filled the image (" +
         Describe() + "); check the counts against the printed board";
}

int BoardSpec::NumCorners() const {
  switch (type) {
    case BoardType::kChessboard:
      return cols * rows;
    case BoardType::kCharuco:
      return (cols - 1) * (rows - 1);
    case BoardType::kAprilTag:
      return 4 * cols * rows;
  }
  return 0;
}

int BoardSpec::NumCodes() const {
  switch (type) {
    case BoardType::kChessboard:
      return 0;
    case BoardType::kCharuco:
      return cols * rows / 2;  // the white squares
    case BoardType::kAprilTag:
      return cols * rows;
  }
  return 0;
}

const char* SetupName(Setup setup) {
  return setup == Setup::kEyeInHand ? "eye_in_hand" : "eye_to_hand";
}
const char* HandEyeName(Setup setup) {
  return setup == Setup::kEyeInHand ? "tool_from_cam" : "base_from_cam";
}
const char* RobotWorldName(Setup setup) {
  return setup == Setup::kEyeInHand ? "base_from_target" : "tool_from_target";
}

Vec3 BoardSpec::CornerPoint(int id) const {
  switch (type) {
    case BoardType::kChessboard:
      break;
    case BoardType::kCharuco: {
      const int n = cols - 1;
      return Vec3((id % n + 1) * square_size, (id / n + 1) * square_size, 0.0);
    }
    case BoardType::kAprilTag: {
      const int k = id % 4;
      const Vec2 origin = TagOrigin(id / 4);
      // The library's p[0..3]: bottom-left, bottom-right, top-right, top-left (y down).
      static const double dx[4] = {0, 1, 1, 0}, dy[4] = {1, 1, 0, 0};
      return Vec3(origin.x() + dx[k] * tag_size, origin.y() + dy[k] * tag_size, 0.0);
    }
  }
  return Vec3((id % cols) * square_size, (id / cols) * square_size, 0.0);
}

BoardSpec::SquareGrid BoardSpec::Squares() const {
  switch (type) {
    case BoardType::kChessboard:
      return {-1, -1, cols + 1, rows + 1};
    case BoardType::kCharuco:
      return {0, 0, cols, rows};
    case BoardType::kAprilTag:
      break;
  }
  return {};
}

double BoardSpec::TagPitch() const { return tag_size + tag_spacing; }

Vec2 BoardSpec::TagOrigin(int t) const {
  const double pitch = TagPitch();
  return Vec2((t % cols) * pitch, (t / cols) * pitch);
}

std::string BoardSpec::Describe() const {
  auto mm = [](double m) {
    std::ostringstream t;
    t << std::setprecision(6) << m * 1000 << " mm";
    return t.str();
  };
  std::ostringstream s;
  switch (type) {
    case BoardType::kChessboard:
      s << "chessboard " << cols << " x " << rows << " inner corners, " << mm(square_size)
        << " squares";
      break;
    case BoardType::kCharuco:
      s << "ChArUco " << cols << " x " << rows << " squares of " << mm(square_size) << ", "
        << mm(marker_size) << " " << dictionary << " markers";
      break;
    case BoardType::kAprilTag:
      s << "AprilTag " << family << " grid of " << cols << " x " << rows << " tags of "
        << mm(tag_size) << " (gap " << mm(tag_spacing) << "), ids " << first_id << ".."
        << first_id + static_cast<long long>(cols) * rows - 1;
      break;
  }
  return s.str();
}

const std::vector<CodeSet>& ArucoDictionaries() {
  // Index = cv::aruco::PREDEFINED_DICTIONARY_NAME (a test checks it against OpenCV).
  static const std::vector<CodeSet> sets{
      {"DICT_4X4_50", 50},        {"DICT_4X4_100", 100},         {"DICT_4X4_250", 250},
      {"DICT_4X4_1000", 1000},    {"DICT_5X5_50", 50},           {"DICT_5X5_100", 100},
      {"DICT_5X5_250", 250},      {"DICT_5X5_1000", 1000},       {"DICT_6X6_50", 50},
      {"DICT_6X6_100", 100},      {"DICT_6X6_250", 250},         {"DICT_6X6_1000", 1000},
      {"DICT_7X7_50", 50},        {"DICT_7X7_100", 100},         {"DICT_7X7_250", 250},
      {"DICT_7X7_1000", 1000},    {"DICT_ARUCO_ORIGINAL", 1024}, {"DICT_APRILTAG_16h5", 30},
      {"DICT_APRILTAG_25h9", 35}, {"DICT_APRILTAG_36h10", 2320}, {"DICT_APRILTAG_36h11", 587}};
  return sets;
}

const std::vector<CodeSet>& AprilTagFamilies() {
  // Square families with a black border the corners sit on (a test checks the
  // counts against the library).
  static const std::vector<CodeSet> sets{
      {"tag36h11", 587}, {"tag25h9", 35}, {"tag16h5", 30}, {"tagStandard41h12", 2115}};
  return sets;
}

BoardSpec LoadBoardFile(const std::string& path) {
  if (!fs::exists(path)) throw InputError(path + ": no such file (pass --board PATH/board.yaml)");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path + ": cannot read the file (check its permissions)");
  } catch (const YAML::Exception& e) {
    throw InputError(path + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) throw InputError(path + ": expected a YAML mapping with a 'board:' block");
  if (const std::string dup = yaml_keys::FindDuplicateKey(root); !dup.empty()) {
    throw InputError(path + ": " + dup);
  }
  const ManifestReader rd(path, root);
  rd.CheckKeys(root, "", {"board", "name", "notes"}, [](const std::string& key) -> std::string {
    if (key != "images" && key != "robot_poses" && key != "camera_poses" && key != "image_size")
      return "";
    return "a board file holds only a 'board:' block (and optional 'name:', 'notes:'); this looks "
           "like a "
           "dataset manifest: pass it as the dataset instead";
  });
  return ReadBoard(rd, rd.Get(root, "", "board", true));
}

std::vector<Rigid> Dataset::SolverRobotPoses() const {
  std::vector<Rigid> robot = base_from_tool;
  if (setup == Setup::kEyeToHand) {
    for (Rigid& a : robot) a = a.inverse();
  }
  return robot;
}

std::string Dataset::ViewName(size_t i) const {
  if (i < image_files.size()) return fs::path(image_files[i]).filename().string();
  return "pose " + std::to_string(i + 1);
}

namespace {

struct PoseFormatInfo {
  PoseFormat format;
  const char* name;
  int count;
  const char* fields;
};

const PoseFormatInfo kPoseFormats[] = {
    {PoseFormat::kMatrix4x4RowMajor, "matrix4x4_rowmajor", 16, "a row-major 4x4 matrix"},
    {PoseFormat::kXyzQuatXyzw, "xyz_quat_xyzw", 7, "x y z qx qy qz qw"},
    {PoseFormat::kXyzQuatWxyz, "xyz_quat_wxyz", 7, "x y z qw qx qy qz"},
    {PoseFormat::kXyzRotvec, "xyz_rotvec", 6, "x y z rx ry rz"},
    {PoseFormat::kXyzAbcKuka, "xyz_abc_kuka", 6, "X Y Z A B C"},
};

const PoseFormatInfo& Info(PoseFormat f) {
  for (const PoseFormatInfo& i : kPoseFormats)
    if (i.format == f) return i;
  throw std::logic_error("unknown PoseFormat");
}

// Quaternions read from files: |q| = 1 within this (4 to 9 decimals).
constexpr double kQuatNormTol = 1e-3;

// KUKA's A B C (degrees): R = Rz(A) * Ry(B) * Rx(C).
Mat3 RotationFromKukaAbc(double a_deg, double b_deg, double c_deg) {
  return (Eigen::AngleAxisd(Rad(a_deg), Vec3::UnitZ()) *
          Eigen::AngleAxisd(Rad(b_deg), Vec3::UnitY()) *
          Eigen::AngleAxisd(Rad(c_deg), Vec3::UnitX()))
      .toRotationMatrix();
}

// The inverse, B in [-90, 90]; at B = +-90 (gimbal lock) C = 0 and A takes
// the whole rotation about z.
Vec3 KukaAbcFromRotation(const Mat3& r) {
  const double cb = std::hypot(r(0, 0), r(1, 0));
  const double b = std::atan2(-r(2, 0), cb);
  double a, c;
  if (cb < 1e-12) {
    a = std::atan2(-r(0, 1), r(1, 1));
    c = 0.0;
  } else {
    a = std::atan2(r(1, 0), r(0, 0));
    c = std::atan2(r(2, 1), r(2, 2));
  }
  return Vec3(Deg(a), Deg(b), Deg(c));
}

// A field of a pose line for a message: at most 40 characters.
std::string Shown(const std::string& field) {
  return "'" + (field.size() <= 40 ? field : field.substr(0, 37) + "...") + "'";
}

bool IsDigits(const std::string& s, size_t min_size = 1, size_t max_size = std::string::npos) {
  if (s.size() < min_size || s.size() > max_size) return false;
  return std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// "e-3", "E+12" or "": the exponent a number may end with.
bool IsExponent(const std::string& s) {
  if (s.empty()) return true;
  if (s[0] != 'e' && s[0] != 'E') return false;
  const size_t digits = s.size() > 1 && (s[1] == '+' || s[1] == '-') ? 2 : 1;
  return IsDigits(s.substr(digits));
}

// A field with a comma between digits, as a spreadsheet writes a number:
// "0,512" (a decimal comma), "1,234.5" or "1,234,567" (thousands
// separators), "1,234" (either). Returns why it cannot be read, "" when
// the commas in `field` separate numbers (CSV). Only asked of a field that
// whitespace or semicolons delimit, so "1,0,0,0.5" stays four numbers.
std::string CommaInNumber(const std::string& field) {
  const size_t sign = !field.empty() && (field[0] == '-' || field[0] == '+') ? 1 : 0;
  std::vector<std::string> parts;
  for (size_t at = sign;;) {
    const size_t comma = field.find(',', at);
    parts.push_back(field.substr(at, comma == std::string::npos ? comma : comma - at));
    if (comma == std::string::npos) break;
    at = comma + 1;
  }
  if (parts.size() < 2) return "";
  // The last part: digits, then ".digits" (thousands only) and an exponent.
  const std::string& last = parts.back();
  const size_t digits_end = std::min(last.find_first_not_of("0123456789"), last.size());
  const std::string last_digits = last.substr(0, digits_end);
  std::string rest = last.substr(digits_end);
  bool point = false;
  if (!rest.empty() && rest[0] == '.') {
    point = true;
    const size_t fraction = std::min(rest.find_first_not_of("0123456789", 1), rest.size());
    rest = rest.substr(fraction);
  }
  if (!IsExponent(rest)) return "";
  const bool decimal = parts.size() == 2 && IsDigits(parts[0]) && IsDigits(last_digits) && !point;
  bool thousands = IsDigits(parts[0], 1, 3) && (parts[0][0] != '0') && last_digits.size() == 3;
  for (size_t k = 1; k + 1 < parts.size(); ++k) thousands = thousands && IsDigits(parts[k], 3, 3);
  std::string dotted = field, grouped;
  std::replace(dotted.begin(), dotted.end(), ',', '.');
  for (char c : field)
    if (c != ',') grouped += c;
  if (decimal && !thousands) {
    return Shown(field) +
           " is written with a decimal comma (in a pose file a comma separates numbers): write " +
           Shown(dotted) +
           " (export with '.' as the decimal separator, or replace every ',' in the file by '.' "
           "when the numbers are separated by spaces, tabs or semicolons)";
  }
  if (thousands && !decimal) {
    return Shown(field) +
           " is written with a thousands separator (in a pose file a comma separates numbers, "
           "so it would read as more than one number): write " +
           Shown(grouped) + " (export the numbers without digit grouping)";
  }
  if (decimal && thousands) {
    return Shown(field) +
           " has a comma inside a number, a decimal comma or a thousands separator (in a pose "
           "file a comma separates numbers): write " +
           Shown(dotted) + " or " + Shown(grouped) +
           " (export with '.' as the decimal separator and without digit grouping)";
  }
  return "";
}

// Splits a pose-file line into its numbers' tokens: whitespace, semicolons
// and commas separate them (a trailing one too), and a '#' starts a comment
// to the end of the line ("... 1  # note"), except after a '.' (MSVC's
// "1.#INF" stays one token, refused as not a number). A number written with
// a comma inside it is refused: returns false with the reason.
bool PoseLineTokens(std::string line, std::vector<std::string>* tokens, std::string* why) {
  const auto separator = [](char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f' || c == ';' || c == ',';
  };
  for (size_t at = line.find('#'); at != std::string::npos; at = line.find('#', at + 1)) {
    if (at == 0 || line[at - 1] != '.') {
      line.erase(at);
      break;
    }
  }
  // Fields between whitespace and semicolons, stripped of commas at their ends.
  std::vector<std::string> fields;
  std::string field;
  const auto flush = [&] {
    const size_t first = field.find_first_not_of(',');
    if (first != std::string::npos) {
      fields.push_back(field.substr(first, field.find_last_not_of(',') - first + 1));
    }
    field.clear();
  };
  for (char c : line) {
    if (separator(c) && c != ',') {
      flush();
    } else {
      field += c;
    }
  }
  flush();
  tokens->clear();
  for (const std::string& f : fields) {
    if (fields.size() > 1) {
      *why = CommaInNumber(f);
      if (!why->empty()) return false;
    }
    size_t at = 0;
    while (at <= f.size()) {
      const size_t comma = std::min(f.find(',', at), f.size());
      if (comma > at) tokens->push_back(f.substr(at, comma - at));
      at = comma + 1;
    }
  }
  return true;
}

// "; a line of 7 numbers is format xyz_quat_xyzw or xyz_quat_wxyz"
std::string FormatsWithCount(size_t n) {
  std::vector<std::string> names;
  for (const PoseFormatInfo& i : kPoseFormats)
    if (static_cast<size_t>(i.count) == n) names.push_back(i.name);
  if (names.empty()) return "";
  std::string out = "; a line of " + std::to_string(n) + " numbers is format ";
  for (size_t i = 0; i < names.size(); ++i) out += (i ? " or " : "") + names[i];
  return out;
}

}  // namespace

const char* PoseFormatName(PoseFormat f) { return Info(f).name; }
int PoseFormatCount(PoseFormat f) { return Info(f).count; }
const char* PoseFormatFields(PoseFormat f) { return Info(f).fields; }

const std::vector<PoseFormat>& PoseFormats() {
  static const std::vector<PoseFormat> all = [] {
    std::vector<PoseFormat> v;
    for (const PoseFormatInfo& i : kPoseFormats) v.push_back(i.format);
    return v;
  }();
  return all;
}

bool ParsePoseFormat(const std::string& name, PoseFormat* f) {
  for (const PoseFormatInfo& i : kPoseFormats) {
    if (name == i.name) {
      *f = i.format;
      return true;
    }
  }
  return false;
}

std::vector<double> PoseToRow(const Rigid& pose, PoseFormat format, double scale_to_units) {
  const Vec3 t = pose.translation() * scale_to_units;
  const Mat3 r = pose.linear();
  switch (format) {
    case PoseFormat::kMatrix4x4RowMajor: {
      Mat4 m = pose.matrix();
      m.block<3, 1>(0, 3) = t;
      std::vector<double> v(16);
      for (int k = 0; k < 16; ++k) v[k] = m(k / 4, k % 4);
      return v;
    }
    case PoseFormat::kXyzQuatXyzw: {
      const Eigen::Quaterniond q = CanonicalQuaternion(r);
      return {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()};
    }
    case PoseFormat::kXyzQuatWxyz: {
      const Eigen::Quaterniond q = CanonicalQuaternion(r);
      return {t.x(), t.y(), t.z(), q.w(), q.x(), q.y(), q.z()};
    }
    case PoseFormat::kXyzRotvec: {
      const Vec3 rv = AxisAngleFromRotation(r);
      return {t.x(), t.y(), t.z(), rv.x(), rv.y(), rv.z()};
    }
    case PoseFormat::kXyzAbcKuka: {
      const Vec3 abc = KukaAbcFromRotation(r);
      return {t.x(), t.y(), t.z(), abc.x(), abc.y(), abc.z()};
    }
  }
  throw std::logic_error("unknown PoseFormat");
}

bool PoseFromRow(const std::vector<double>& v, PoseFormat format, Rigid* pose, std::string* why) {
  if (v.size() != static_cast<size_t>(PoseFormatCount(format))) {
    *why = "expected " + std::to_string(PoseFormatCount(format)) + " numbers";
    return false;
  }
  if (format == PoseFormat::kMatrix4x4RowMajor) {
    Mat4 m;
    for (int k = 0; k < 16; ++k) m(k / 4, k % 4) = v[k];
    if (!IsRigidMatrix(m, kRigidTol, why)) {
      *why = "not a rigid transform: " + *why;
      return false;
    }
    *pose = RigidFromMatrix(m);
    return true;
  }
  const Vec3 t(v[0], v[1], v[2]);
  if (format == PoseFormat::kXyzQuatXyzw || format == PoseFormat::kXyzQuatWxyz) {
    const bool xyzw = format == PoseFormat::kXyzQuatXyzw;
    // Eigen's constructor takes w, x, y, z.
    const Eigen::Quaterniond q = xyzw ? Eigen::Quaterniond(v[6], v[3], v[4], v[5])
                                      : Eigen::Quaterniond(v[3], v[4], v[5], v[6]);
    const double norm = q.norm();
    if (std::abs(norm - 1.0) > kQuatNormTol) {
      std::ostringstream s;
      s << std::setprecision(6) << "the quaternion (" << (xyzw ? "qx qy qz qw" : "qw qx qy qz")
        << " = " << v[3] << " " << v[4] << " " << v[5] << " " << v[6] << ") has norm " << norm
        << ", not 1 (within " << kQuatNormTol << "): check that the file holds "
        << PoseFormatFields(format) << " in this order (format " << PoseFormatName(format)
        << (xyzw ? "; ABB and others put qw first: xyz_quat_wxyz"
                 : "; ROS puts qw last: xyz_quat_xyzw")
        << ") with a unit quaternion, not Euler angles";
      *why = s.str();
      return false;
    }
    *pose = MakeRigid(q.normalized(), t);
    return true;
  }
  if (format == PoseFormat::kXyzRotvec) {
    *pose = MakeRigid(RotationFromAxisAngle(Vec3(v[3], v[4], v[5])), t);
    return true;
  }
  *pose = MakeRigid(RotationFromKukaAbc(v[3], v[4], v[5]), t);
  return true;
}

std::vector<Rigid> ReadPoseFile(const std::string& path, const std::string& units) {
  return ReadPoseFile(path, PoseFormat::kMatrix4x4RowMajor, units);
}

std::vector<PoseRow> ReadPoseRows(const std::string& path, PoseFormat format) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (fs::is_directory(st)) {
    throw InputError(path +
                     ": is a folder, not a pose file (check the 'file' entry in dataset.yaml)");
  }
  if (fs::exists(st) && !fs::is_regular_file(st)) {
    // /dev/zero or a pipe would be read for ever.
    throw InputError(path + ": not a regular file (a device, pipe or socket); give a pose file");
  }
  std::ifstream in(path);
  if (!in) {
    throw InputError(path +
                     ": cannot open the pose file (check the 'file' entry in "
                     "dataset.yaml and that the file exists and is readable)");
  }
  const size_t count = PoseFormatCount(format);
  const std::string fmt = std::string("format ") + PoseFormatName(format);
  std::vector<PoseRow> rows;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string where = path + ":" + std::to_string(line_no) + ": ";
    if (line_no == 1) {
      // A spreadsheet's "UTF-8 with BOM" starts with EF BB BF: not text to read.
      if (line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);
      if (line.compare(0, 2, "\xFF\xFE") == 0 || line.compare(0, 2, "\xFE\xFF") == 0) {
        throw InputError(where +
                         "the file is UTF-16 text (it starts with a UTF-16 byte order mark): "
                         "save it as UTF-8 or plain text");
      }
    }
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::vector<std::string> tokens;
    std::string why;
    if (!PoseLineTokens(line, &tokens, &why)) throw InputError(where + why);
    std::vector<double> v;
    for (const std::string& tok : tokens) {
      char* end = nullptr;
      const double x = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0') {
        throw InputError(where + Shown(tok) + " is not a number (" + fmt + " expects " +
                         std::to_string(count) + " numbers per line; " +
                         (v.empty() ? "comment out header lines with '#'"
                                    : "a note after the numbers must start with '#'") +
                         ")");
      }
      if (!std::isfinite(x)) {
        throw InputError(where + Shown(tok) +
                         " is not a finite number (a NaN or infinity: fix or remove the pose)");
      }
      v.push_back(x);
    }
    if (v.size() != count) {
      std::string hint = FormatsWithCount(v.size());
      if (!hint.empty()) hint += ": set 'format' of the pose block in dataset.yaml to match";
      throw InputError(where + "expected " + std::to_string(count) + " numbers (" +
                       PoseFormatFields(format) + ": " + fmt + "), found " +
                       std::to_string(v.size()) + hint);
    }
    rows.push_back({line_no, std::move(v)});
  }
  if (rows.empty()) throw InputError(path + ": the pose file has no poses");
  return rows;
}

std::vector<Rigid> ReadPoseFile(const std::string& path, PoseFormat format,
                                const std::string& units) {
  if (units != "m" && units != "mm") {
    throw std::invalid_argument("ReadPoseFile: units must be 'm' or 'mm', got '" + units + "'");
  }
  const double scale = units == "mm" ? 1e-3 : 1.0;
  std::vector<Rigid> poses;
  for (const PoseRow& row : ReadPoseRows(path, format)) {
    Rigid pose;
    std::string why;
    if (!PoseFromRow(row.numbers, format, &pose, &why)) {
      throw InputError(path + ":" + std::to_string(row.line) + ": " + why);
    }
    pose.translation() *= scale;
    poses.push_back(pose);
  }
  return poses;
}

void SetKnownCamera(Dataset* d, const KnownCamera& cam) {
  if (!d->HasImages()) {
    throw InputError(cam.source + ": known intrinsics are of no use for " + d->manifest_path +
                     ", which gives camera poses instead of images");
  }
  KnownCamera kc = cam;
  const std::string why = FitCameraToImages(&kc, d->image_width, d->image_height);
  if (!why.empty()) throw InputError(cam.source + " " + why);
  d->camera = kc;
}

Dataset LoadDataset(const std::string& given_path) {
  std::string manifest_path = given_path;
  std::error_code ec;
  if (!given_path.empty() && fs::is_directory(given_path, ec)) {
    manifest_path = (fs::path(given_path) / "dataset.yaml").string();
    if (!fs::exists(manifest_path, ec)) {
      throw InputError(given_path +
                       " is a folder without a dataset.yaml: give the path of the dataset's "
                       "manifest (dataset.yaml)");
    }
  }
  if (!fs::exists(manifest_path)) {
    throw InputError(manifest_path + ": no such file (pass --dataset PATH/dataset.yaml)");
  }
  YAML::Node root;
  try {
    root = YAML::LoadFile(manifest_path);
  } catch (const YAML::BadFile&) {
    throw InputError(manifest_path + ": cannot read the file (check its permissions)");
  } catch (const YAML::Exception& e) {
    throw InputError(manifest_path + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) throw InputError(manifest_path + ": expected a YAML mapping at top level");
  if (const std::string dup = yaml_keys::FindDuplicateKey(root); !dup.empty()) {
    throw InputError(manifest_path + ": " + dup);
  }
  const ManifestReader rd(manifest_path, root);
  // Informative keys are not read; their content is free (datasets/README.md).
  rd.CheckKeys(root, "",
               {"name", "setup", "images", "image_size", "robot_poses", "camera_poses", "board",
                "camera", "ground_truth", "source", "kind", "image_note", "lens_focal_length_mm",
                "camera_truth", "generator", "notes"});

  Dataset d;
  d.manifest_path = manifest_path;
  d.directory = fs::absolute(manifest_path).parent_path().string();
  const YAML::Node name = rd.Get(root, "", "name", false);
  d.name = name.IsDefined() && !name.IsNull() ? rd.String(name, "name")
                                              : fs::path(d.directory).filename().string();

  const YAML::Node setup = rd.Get(root, "", "setup", false);
  if (setup.IsDefined() && !setup.IsNull()) {
    const std::string s = rd.String(setup, "setup");
    if (s == "eye_to_hand") {
      d.setup = Setup::kEyeToHand;
    } else if (s != "eye_in_hand") {
      rd.Fail("setup",
              "expected 'eye_in_hand' (camera on the tool) or 'eye_to_hand' (camera "
              "fixed, board on the tool), got '" +
                  s + "'");
    }
  }

  const YAML::Node images = rd.Get(root, "", "images", false);
  const YAML::Node camera_poses = rd.Get(root, "", "camera_poses", false);
  const bool has_images = images.IsDefined() && !images.IsNull();
  const bool has_camera_poses = camera_poses.IsDefined() && !camera_poses.IsNull();
  if (has_images == has_camera_poses) {
    rd.Fail("images", has_images ? "give either 'images' or 'camera_poses', not both"
                                 : "missing: give 'images' (with 'board') or 'camera_poses'");
  }

  PoseBlock robot;
  d.base_from_tool =
      ReadPoseBlock(rd, d.directory, "robot_poses", "base_from_tool", "tool_from_base", &robot);
  d.robot_pose_file = robot.file;
  d.robot_pose_format = robot.format;
  d.robot_pose_frame = robot.frame;
  d.robot_pose_units = robot.units;

  if (has_images) {
    if (images.IsScalar()) {
      d.image_files = GlobImages(rd, d.directory, images.as<std::string>());
    } else {
      if (!images.IsSequence() || images.size() == 0) {
        rd.Fail("images", "expected a list of image files or a pattern such as \"*.png\"");
      }
      for (size_t i = 0; i < images.size(); ++i) {
        const std::string field = "images[" + std::to_string(i) + "]";
        const fs::path file = fs::path(d.directory) / rd.String(images[i], field);
        std::error_code ec;
        const fs::file_status st = fs::status(file, ec);
        if (fs::is_directory(st)) {
          rd.Fail(field, file.string() + " is a folder, not an image file");
        } else if (fs::exists(st) && !fs::is_regular_file(st)) {
          rd.Fail(field, file.string() + " is not a regular file (a device, pipe or socket)");
        } else if (!fs::is_regular_file(st)) {
          rd.Fail(field, "image file not found: " + file.string());
        }
        d.image_files.push_back(file.string());
      }
    }
    const std::vector<int> size = rd.IntPair(rd.Get(root, "", "image_size", true), "image_size");
    d.image_width = size[0];
    d.image_height = size[1];
    if (static_cast<long long>(size[0]) * size[1] > kMaxImagePixels) {
      rd.Fail("image_size", std::to_string(size[0]) + "x" + std::to_string(size[1]) +
                                " is more than the limit of " +
                                std::to_string(kMaxImagePixels / 1000000) +
                                " megapixels (give the width and height in pixels)");
    }
    d.board = ReadBoard(rd, rd.Get(root, "", "board", true));
    d.fit_board_scale = d.board->fit_scale;
    if (d.image_files.size() != d.base_from_tool.size()) {
      rd.Fail("images", std::to_string(d.image_files.size()) + " images but " +
                            std::to_string(d.base_from_tool.size()) + " robot poses in " +
                            d.robot_pose_file +
                            ": the i-th image pairs with the i-th pose, "
                            "so the counts must match");
    }
    const YAML::Node camera = rd.Get(root, "", "camera", false);
    if (camera.IsDefined() && !camera.IsNull()) d.camera = ReadCameraBlock(rd, camera, d);
  } else {
    const YAML::Node camera = rd.Get(root, "", "camera", false);
    if (camera.IsDefined() && !camera.IsNull()) {
      rd.Fail("camera",
              "known intrinsics are of no use here: the dataset gives camera poses, "
              "not images (remove the block)");
    }
    PoseBlock cam;
    d.cam_from_target =
        ReadPoseBlock(rd, d.directory, "camera_poses", "cam_from_target", "target_from_cam", &cam);
    d.camera_pose_file = cam.file;
    d.camera_pose_format = cam.format;
    d.camera_pose_frame = cam.frame;
    d.camera_pose_units = cam.units;
    if (d.cam_from_target.size() != d.base_from_tool.size()) {
      rd.Fail("camera_poses", std::to_string(d.cam_from_target.size()) + " camera poses in " +
                                  d.camera_pose_file + " but " +
                                  std::to_string(d.base_from_tool.size()) + " robot poses in " +
                                  d.robot_pose_file + ": the counts must match");
    }
  }

  const YAML::Node gt = rd.Get(root, "", "ground_truth", false);
  if (gt.IsDefined() && !gt.IsNull()) {
    GroundTruth truth;
    const std::string x = HandEyeName(d.setup), z = RobotWorldName(d.setup);
    if (!gt.IsMap()) rd.Fail("ground_truth", "expected a mapping {" + x + ", " + z + "} or null");
    const Setup other = d.setup == Setup::kEyeInHand ? Setup::kEyeToHand : Setup::kEyeInHand;
    rd.CheckKeys(gt, "ground_truth", {x, z}, [&](const std::string& key) -> std::string {
      if (key != HandEyeName(other) && key != RobotWorldName(other)) return "";
      return "'" + key + "' is the " + SetupName(other) +
             " name; with setup: " + SetupName(d.setup) + " the ground truth is '" + x + "' and '" +
             z + "'";
    });
    truth.tool_from_cam = rd.Matrix4(rd.Get(gt, "ground_truth", x, true), "ground_truth." + x);
    truth.base_from_target = rd.Matrix4(rd.Get(gt, "ground_truth", z, true), "ground_truth." + z);
    d.ground_truth = truth;
  }
  return d;
}

namespace {
// The `board:` block of the manifest, as ReadBoard reads it.
void EmitBoard(YAML::Emitter& out, const BoardSpec& b) {
  const auto pair = [&](const char* key, int cols, int rows) {
    out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq << cols << rows
        << YAML::EndSeq;
  };
  out << YAML::Key << "board" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "type" << YAML::Value << BoardTypeName(b.type);
  switch (b.type) {
    case BoardType::kChessboard:
      pair("inner_corners", b.cols, b.rows);
      out << YAML::Key << "square_size" << YAML::Value << b.square_size;
      break;
    case BoardType::kCharuco:
      pair("squares", b.cols, b.rows);
      out << YAML::Key << "square_size" << YAML::Value << b.square_size;
      out << YAML::Key << "marker_size" << YAML::Value << b.marker_size;
      out << YAML::Key << "dictionary" << YAML::Value << b.dictionary;
      break;
    case BoardType::kAprilTag:
      out << YAML::Key << "family" << YAML::Value << b.family;
      pair("tags", b.cols, b.rows);
      out << YAML::Key << "tag_size" << YAML::Value << b.tag_size;
      out << YAML::Key << "tag_spacing" << YAML::Value << b.tag_spacing;
      out << YAML::Key << "first_id" << YAML::Value << b.first_id;
      break;
  }
  if (b.fit_scale) out << YAML::Key << "fit_scale" << YAML::Value << true;
  out << YAML::EndMap;
}

// Rows of numbers, one flow sequence each.
void EmitRows(YAML::Emitter& out, const Eigen::MatrixXd& m) {
  out << YAML::BeginSeq;
  for (int r = 0; r < m.rows(); ++r) {
    out << YAML::Flow << YAML::BeginSeq;
    for (int c = 0; c < m.cols(); ++c) out << m(r, c);
    out << YAML::EndSeq;
  }
  out << YAML::EndSeq;
}
}  // namespace

void WriteBoardFile(const std::string& path, const BoardSpec& board) {
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out << YAML::BeginMap;
  EmitBoard(out, board);
  out << YAML::EndMap;
  WriteFileAtomically(path, std::string(out.c_str()) + "\n");
}

void WriteDataset(const std::string& directory, const DatasetWriteSpec& spec) {
  fs::create_directories(directory);
  const fs::path manifest = fs::path(directory) / "dataset.yaml";
  // yaml-cpp's emitter quotes what needs it (a name such as "lab #2: UR5").
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << spec.name;
  if (!spec.source.empty()) out << YAML::Key << "source" << YAML::Value << spec.source;
  if (!spec.kind.empty()) out << YAML::Key << "kind" << YAML::Value << spec.kind;
  out << YAML::Key << "setup" << YAML::Value << SetupName(spec.setup);
  out << YAML::Key << "images" << YAML::Value << YAML::Flow << spec.image_names;
  out << YAML::Newline << YAML::Comment("the i-th image pairs with the i-th line of the pose file");
  out << YAML::Key << "image_size" << YAML::Value << YAML::Flow << YAML::BeginSeq
      << spec.image_width << spec.image_height << YAML::EndSeq;
  out << YAML::Key << "robot_poses" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "file" << YAML::Value << spec.pose_file_name;
  out << YAML::Key << "format" << YAML::Value << PoseFormatName(spec.pose_format);
  out << YAML::Key << "frame" << YAML::Value << "base_from_tool";
  out << YAML::Key << "units" << YAML::Value << "m";
  out << YAML::EndMap;
  EmitBoard(out, spec.board);
  if (spec.camera) {
    const Camera& c = *spec.camera;
    out << YAML::Key << "camera" << YAML::Value;
    out << YAML::Comment("known intrinsics: Zhang calibration is skipped");
    out << YAML::BeginMap << YAML::Key << "K" << YAML::Value;
    EmitRows(out, c.K);
    out << YAML::Key << "dist" << YAML::Value << YAML::Flow << c.dist << YAML::EndMap;
  }
  out << YAML::Key << "ground_truth" << YAML::Value;
  if (spec.ground_truth) {
    out << YAML::BeginMap << YAML::Key << HandEyeName(spec.setup) << YAML::Value;
    EmitRows(out, spec.ground_truth->tool_from_cam.matrix());
    out << YAML::Key << RobotWorldName(spec.setup) << YAML::Value;
    EmitRows(out, spec.ground_truth->base_from_target.matrix());
    out << YAML::EndMap;
  } else {
    out << YAML::Null;
  }
  out << YAML::EndMap;
  if (!out.good()) throw std::logic_error("WriteDataset: " + out.GetLastError());
  WriteFileAtomically(manifest.string(), std::string(out.c_str()) + "\n");
  std::ofstream poses(fs::path(directory) / spec.pose_file_name);
  poses << std::setprecision(15);
  for (const Rigid& p : spec.base_from_tool) {
    const std::vector<double> row = PoseToRow(p, spec.pose_format);
    for (size_t k = 0; k < row.size(); ++k) poses << (k ? " " : "") << row[k];
    poses << "\n";
  }
}

}  // namespace rwhe
