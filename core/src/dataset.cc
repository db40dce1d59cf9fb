#include "rwhe/dataset.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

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
    throw InputError(path_ + ": field '" + field + "': " + what);
  }

  YAML::Node Get(const YAML::Node& parent, const std::string& parent_name,
                 const std::string& key, bool required) const {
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

  const std::string& path() const { return path_; }
  const YAML::Node& root() const { return root_; }

 private:
  std::string path_;
  YAML::Node root_;
};

// A pose block (robot_poses / camera_poses): {file, format, frame, units}.
// Returns the poses in the frame `want`, accepting its inverse too.
std::vector<Rigid> ReadPoseBlock(const ManifestReader& rd, const std::string& dir,
                                 const std::string& block, const std::string& want,
                                 const std::string& inverse, std::string* file_out) {
  const YAML::Node node = rd.Get(rd.root(), "", block, true);
  const std::string file = rd.String(rd.Get(node, block, "file", true), block + ".file");
  const YAML::Node fmt = rd.Get(node, block, "format", false);
  if (fmt.IsDefined() && !fmt.IsNull() &&
      rd.String(fmt, block + ".format") != "matrix4x4_rowmajor") {
    rd.Fail(block + ".format", "only 'matrix4x4_rowmajor' is supported, got '" +
                                   fmt.as<std::string>() + "'");
  }
  const std::string frame = rd.String(rd.Get(node, block, "frame", true), block + ".frame");
  if (frame != want && frame != inverse) {
    rd.Fail(block + ".frame", "expected '" + want + "' or '" + inverse + "', got '" + frame + "'");
  }
  const std::string units = rd.String(rd.Get(node, block, "units", true), block + ".units");
  if (units != "m" && units != "mm") {
    rd.Fail(block + ".units", "expected 'm' or 'mm', got '" + units + "'");
  }
  const fs::path full = fs::path(dir) / file;
  *file_out = full.string();
  std::vector<Rigid> poses = ReadPoseFile(full.string(), units);
  if (frame == inverse) {
    for (Rigid& p : poses) p = p.inverse();
  }
  return poses;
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

// A length in metres: 0 < v <= 10 (0 <= v <= 10 with allow_zero).
double Length(const ManifestReader& rd, const YAML::Node& node, const std::string& field,
              bool allow_zero = false) {
  const double v = rd.Number(node, field);
  if (v < 0 || (v == 0 && !allow_zero) || v > 10) {
    rd.Fail(field, std::string("expected a size in metres (") + (allow_zero ? "0 <= " : "0 < ") +
                       "s <= 10), got '" + node.as<std::string>() + "'");
  }
  return v;
}

// The `board:` block, validated field by field (datasets/README.md).
BoardSpec ReadBoard(const ManifestReader& rd, const YAML::Node& board) {
  BoardSpec b;
  b.type = rd.String(rd.Get(board, "board", "type", true), "board.type");
  const std::vector<std::string>& types = BoardSpec::Types();
  if (std::find(types.begin(), types.end(), b.type) == types.end()) {
    rd.Fail("board.type", "expected " + Quoted(types) + ", got '" + b.type + "'");
  }
  auto get = [&](const std::string& key, bool required) {
    return rd.Get(board, "board", key, required);
  };
  if (b.type == "chessboard") {
    const std::vector<int> corners = rd.IntPair(get("inner_corners", true), "board.inner_corners");
    b.cols = corners[0];
    b.rows = corners[1];
    if (b.cols < 2 || b.rows < 2) rd.Fail("board.inner_corners", "needs at least 2 x 2 corners");
    b.square_size = Length(rd, get("square_size", true), "board.square_size");
  } else if (b.type == "charuco") {
    const std::vector<int> squares = rd.IntPair(get("squares", true), "board.squares");
    b.cols = squares[0];
    b.rows = squares[1];
    if (b.cols < 3 || b.rows < 3) {
      rd.Fail("board.squares", "needs at least 3 x 3 squares (columns x rows of SQUARES, not "
                               "inner corners), got [" +
                                   std::to_string(b.cols) + ", " + std::to_string(b.rows) + "]");
    }
    if (b.rows % 2 == 0) {
      rd.Fail("board.squares",
              std::to_string(b.rows) +
                  " rows: an even number of rows is refused because OpenCV 4.6 changed where "
                  "the markers of such boards sit (opencv_contrib issue 3291: the top-left "
                  "square became black), so a board printed with another version or tool would "
                  "get silently wrong corner ids; use a board with an odd number of rows (their "
                  "layout is the same in every version)");
    }
    b.square_size = Length(rd, get("square_size", true), "board.square_size");
    b.marker_size = Length(rd, get("marker_size", true), "board.marker_size");
    if (b.marker_size >= b.square_size) {
      rd.Fail("board.marker_size", "the markers must be smaller than the squares (marker_size " +
                                       get("marker_size", true).as<std::string>() +
                                       " >= square_size " +
                                       get("square_size", true).as<std::string>() + ")");
    }
    b.dictionary = rd.String(get("dictionary", true), "board.dictionary");
    const CodeSet* dict = FindCodeSet(ArucoDictionaries(), b.dictionary);
    if (!dict) {
      rd.Fail("board.dictionary", "unknown ArUco dictionary '" + b.dictionary +
                                      "' (known: " + Names(ArucoDictionaries()) + ")");
    }
    if (b.NumCodes() > dict->codes) {
      rd.Fail("board.dictionary", b.dictionary + " holds " + std::to_string(dict->codes) +
                                      " markers but a board of " + std::to_string(b.cols) +
                                      " x " + std::to_string(b.rows) + " squares needs " +
                                      std::to_string(b.NumCodes()));
    }
  } else {  // apriltag
    const YAML::Node family = get("family", false);
    if (family.IsDefined() && !family.IsNull()) b.family = rd.String(family, "board.family");
    const CodeSet* fam = FindCodeSet(AprilTagFamilies(), b.family);
    if (!fam) {
      rd.Fail("board.family", "unknown or unsupported AprilTag family '" + b.family +
                                  "' (supported: " + Names(AprilTagFamilies()) + ")");
    }
    const std::vector<int> tags = rd.IntPair(get("tags", true), "board.tags");
    b.cols = tags[0];
    b.rows = tags[1];
    b.tag_size = Length(rd, get("tag_size", true), "board.tag_size");
    const YAML::Node spacing = get("tag_spacing", false);
    if (spacing.IsDefined() && !spacing.IsNull()) {
      b.tag_spacing = Length(rd, spacing, "board.tag_spacing", true);
    } else if (b.NumCodes() > 1) {
      rd.Fail("board.tag_spacing", "missing (required for a grid of more than one tag: the gap "
                                   "between neighbouring tags' detected squares, in metres)");
    }
    const YAML::Node first = get("first_id", false);
    if (first.IsDefined() && !first.IsNull()) {
      b.first_id = rd.NonNegativeInt(first, "board.first_id");
    }
    const long long last = static_cast<long long>(b.first_id) + b.NumCodes() - 1;
    if (last >= fam->codes) {
      rd.Fail(first.IsDefined() && !first.IsNull() ? "board.first_id" : "board.tags",
              "the board's tags " + std::to_string(b.first_id) + ".." + std::to_string(last) +
                  " run past the " + std::to_string(fam->codes) + " tags of " + b.family +
                  " (ids 0.." + std::to_string(fam->codes - 1) + ")");
    }
  }
  return b;
}

}  // namespace

const std::vector<std::string>& BoardSpec::Types() {
  static const std::vector<std::string> types{"chessboard", "charuco", "apriltag"};
  return types;
}

int BoardSpec::NumCorners() const {
  if (type == "charuco") return (cols - 1) * (rows - 1);
  if (type == "apriltag") return 4 * cols * rows;
  return cols * rows;
}

int BoardSpec::NumCodes() const {
  if (type == "charuco") return cols * rows / 2;  // the white squares
  if (type == "apriltag") return cols * rows;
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
  if (type == "charuco") {
    const int n = cols - 1;
    return Vec3((id % n + 1) * square_size, (id / n + 1) * square_size, 0.0);
  }
  if (type == "apriltag") {
    const int t = id / 4, k = id % 4;
    const double pitch = tag_size + tag_spacing;
    const double x0 = (t % cols) * pitch, y0 = (t / cols) * pitch;
    // The library's p[0..3]: bottom-left, bottom-right, top-right, top-left (y down).
    static const double dx[4] = {0, 1, 1, 0}, dy[4] = {1, 1, 0, 0};
    return Vec3(x0 + dx[k] * tag_size, y0 + dy[k] * tag_size, 0.0);
  }
  return Vec3((id % cols) * square_size, (id / cols) * square_size, 0.0);
}

std::string BoardSpec::Describe() const {
  auto mm = [](double m) {
    std::ostringstream t;
    t << std::setprecision(6) << m * 1000 << " mm";
    return t.str();
  };
  std::ostringstream s;
  if (type == "charuco") {
    s << "ChArUco " << cols << " x " << rows << " squares of " << mm(square_size) << ", "
      << mm(marker_size) << " " << dictionary << " markers";
  } else if (type == "apriltag") {
    s << "AprilTag " << family << " grid of " << cols << " x " << rows << " tags of "
      << mm(tag_size) << " (gap " << mm(tag_spacing) << "), ids " << first_id << ".."
      << first_id + cols * rows - 1;
  } else {
    s << "chessboard " << cols << " x " << rows << " inner corners, " << mm(square_size)
      << " squares";
  }
  return s.str();
}

const std::vector<CodeSet>& ArucoDictionaries() {
  // Index = cv::aruco::PREDEFINED_DICTIONARY_NAME (a test checks it against OpenCV).
  static const std::vector<CodeSet> sets{
      {"DICT_4X4_50", 50},        {"DICT_4X4_100", 100},      {"DICT_4X4_250", 250},
      {"DICT_4X4_1000", 1000},    {"DICT_5X5_50", 50},        {"DICT_5X5_100", 100},
      {"DICT_5X5_250", 250},      {"DICT_5X5_1000", 1000},    {"DICT_6X6_50", 50},
      {"DICT_6X6_100", 100},      {"DICT_6X6_250", 250},      {"DICT_6X6_1000", 1000},
      {"DICT_7X7_50", 50},        {"DICT_7X7_100", 100},      {"DICT_7X7_250", 250},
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
  const ManifestReader rd(path, root);
  return ReadBoard(rd, rd.Get(root, "", "board", true));
}

std::string Dataset::ViewName(size_t i) const {
  if (i < image_files.size()) return fs::path(image_files[i]).filename().string();
  return "pose " + std::to_string(i + 1);
}

std::vector<Rigid> ReadPoseFile(const std::string& path, const std::string& units) {
  std::ifstream in(path);
  if (!in) {
    throw InputError(path + ": cannot open the pose file (check the 'file' entry in "
                            "dataset.yaml and that the file exists and is readable)");
  }
  const double scale = units == "mm" ? 1e-3 : 1.0;
  std::vector<Rigid> poses;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream s(line);
    std::vector<double> v;
    std::string tok;
    while (s >> tok) {
      char* end = nullptr;
      const double x = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0') {
        throw InputError(path + ":" + std::to_string(line_no) + ": '" + tok +
                         "' is not a number");
      }
      v.push_back(x);
    }
    if (v.size() != 16) {
      throw InputError(path + ":" + std::to_string(line_no) + ": expected 16 numbers "
                       "(a row-major 4x4 matrix), found " + std::to_string(v.size()));
    }
    Mat4 m;
    for (int k = 0; k < 16; ++k) m(k / 4, k % 4) = v[k];
    std::string why;
    if (!IsRigidMatrix(m, kRigidTol, &why)) {
      throw InputError(path + ":" + std::to_string(line_no) + ": not a rigid transform: " + why);
    }
    Rigid pose = RigidFromMatrix(m);
    pose.translation() *= scale;
    poses.push_back(pose);
  }
  if (poses.empty()) throw InputError(path + ": the pose file has no poses");
  return poses;
}

Dataset LoadDataset(const std::string& manifest_path) {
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
  const ManifestReader rd(manifest_path, root);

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
      rd.Fail("setup", "expected 'eye_in_hand' (camera on the tool) or 'eye_to_hand' (camera "
                       "fixed, board on the tool), got '" + s + "'");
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

  d.base_from_tool = ReadPoseBlock(rd, d.directory, "robot_poses", "base_from_tool",
                                   "tool_from_base", &d.robot_pose_file);

  if (has_images) {
    if (!images.IsSequence() || images.size() == 0) rd.Fail("images", "expected a list of image files");
    for (size_t i = 0; i < images.size(); ++i) {
      const std::string field = "images[" + std::to_string(i) + "]";
      const fs::path file = fs::path(d.directory) / rd.String(images[i], field);
      if (!fs::is_regular_file(file)) rd.Fail(field, "image file not found: " + file.string());
      d.image_files.push_back(file.string());
    }
    const std::vector<int> size = rd.IntPair(rd.Get(root, "", "image_size", true), "image_size");
    d.image_width = size[0];
    d.image_height = size[1];
    d.board = ReadBoard(rd, rd.Get(root, "", "board", true));
    if (d.image_files.size() != d.base_from_tool.size()) {
      rd.Fail("images", std::to_string(d.image_files.size()) + " images but " +
                            std::to_string(d.base_from_tool.size()) + " robot poses in " +
                            d.robot_pose_file + ": the i-th image pairs with the i-th pose, "
                            "so the counts must match");
    }
  } else {
    d.cam_from_target = ReadPoseBlock(rd, d.directory, "camera_poses", "cam_from_target",
                                      "target_from_cam", &d.camera_pose_file);
    if (d.cam_from_target.size() != d.base_from_tool.size()) {
      rd.Fail("camera_poses", std::to_string(d.cam_from_target.size()) + " camera poses in " +
                                  d.camera_pose_file + " but " +
                                  std::to_string(d.base_from_tool.size()) +
                                  " robot poses in " + d.robot_pose_file +
                                  ": the counts must match");
    }
  }

  const YAML::Node gt = rd.Get(root, "", "ground_truth", false);
  if (gt.IsDefined() && !gt.IsNull()) {
    GroundTruth truth;
    const std::string x = HandEyeName(d.setup), z = RobotWorldName(d.setup);
    truth.tool_from_cam = rd.Matrix4(rd.Get(gt, "ground_truth", x, true), "ground_truth." + x);
    truth.base_from_target = rd.Matrix4(rd.Get(gt, "ground_truth", z, true), "ground_truth." + z);
    d.ground_truth = truth;
  }
  return d;
}

namespace {
// The `board:` block of the manifest, as ReadBoard reads it.
void WriteBoardYaml(std::ostream& out, const BoardSpec& b) {
  out << "board:\n  type: " << b.type << "\n";
  if (b.type == "charuco") {
    out << "  squares: [" << b.cols << ", " << b.rows << "]\n  square_size: " << b.square_size
        << "\n  marker_size: " << b.marker_size << "\n  dictionary: " << b.dictionary << "\n";
  } else if (b.type == "apriltag") {
    out << "  family: " << b.family << "\n  tags: [" << b.cols << ", " << b.rows
        << "]\n  tag_size: " << b.tag_size << "\n  tag_spacing: " << b.tag_spacing
        << "\n  first_id: " << b.first_id << "\n";
  } else {
    out << "  inner_corners: [" << b.cols << ", " << b.rows << "]\n  square_size: "
        << b.square_size << "\n";
  }
}

void WriteMatrixYaml(std::ostream& out, const Rigid& t, const std::string& indent) {
  const Mat4 m = t.matrix();
  for (int r = 0; r < 4; ++r) {
    out << indent << "- [";
    for (int c = 0; c < 4; ++c) out << (c ? ", " : "") << m(r, c);
    out << "]\n";
  }
}
}  // namespace

void WriteDataset(const std::string& directory, const DatasetWriteSpec& spec) {
  fs::create_directories(directory);
  const fs::path manifest = fs::path(directory) / "dataset.yaml";
  std::ofstream out(manifest);
  if (!out) throw InputError(manifest.string() + ": cannot write");
  out << std::setprecision(12);
  out << "name: " << spec.name << "\n";
  if (!spec.source.empty()) out << "source: " << spec.source << "\n";
  if (!spec.kind.empty()) out << "kind: " << spec.kind << "\n";
  out << "setup: " << SetupName(spec.setup) << "\n";
  out << "images: [";
  for (size_t i = 0; i < spec.image_names.size(); ++i) out << (i ? ", " : "") << spec.image_names[i];
  out << "]\n";
  out << "# the i-th image pairs with the i-th line of the pose file\n";
  out << "image_size: [" << spec.image_width << ", " << spec.image_height << "]\n";
  out << "robot_poses:\n  file: " << spec.pose_file_name
      << "\n  format: matrix4x4_rowmajor\n  frame: base_from_tool\n  units: m\n";
  WriteBoardYaml(out, spec.board);
  if (spec.ground_truth) {
    out << "ground_truth:\n  " << HandEyeName(spec.setup) << ":\n";
    WriteMatrixYaml(out, spec.ground_truth->tool_from_cam, "    ");
    out << "  " << RobotWorldName(spec.setup) << ":\n";
    WriteMatrixYaml(out, spec.ground_truth->base_from_target, "    ");
  } else {
    out << "ground_truth: null\n";
  }
  std::ofstream poses(fs::path(directory) / spec.pose_file_name);
  poses << std::setprecision(15);
  for (const Rigid& p : spec.base_from_tool) {
    const Mat4 m = p.matrix();
    for (int k = 0; k < 16; ++k) poses << (k ? " " : "") << m(k / 4, k % 4);
    poses << "\n";
  }
}

}  // namespace rwhe
