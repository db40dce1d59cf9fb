#include "rwhe/dataset.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iomanip>

#include "manifest_reader.h"
#include "rwhe/image_file.h"
#include "rwhe/output_file.h"
#include "yaml_keys.h"

namespace fs = std::filesystem;

namespace rwhe {

namespace {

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
  std::vector<PoseRow> rows;  // the file's lines as written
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
  out->rows = ReadPoseRows(out->file, out->format);
  std::vector<Rigid> poses = PosesFromRows(out->rows, out->format, out->units, out->file);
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

const char* SetupName(Setup setup) {
  return setup == Setup::kEyeInHand ? "eye_in_hand" : "eye_to_hand";
}
const char* HandEyeName(Setup setup) {
  return setup == Setup::kEyeInHand ? "tool_from_cam" : "base_from_cam";
}
const char* RobotWorldName(Setup setup) {
  return setup == Setup::kEyeInHand ? "base_from_target" : "tool_from_target";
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

namespace {

// The manifest's path (dataset.yaml, or a folder holding one) and its YAML,
// refused unless it is a mapping without duplicate keys.
YAML::Node OpenManifest(const std::string& given_path, std::string* manifest_path_out) {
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
  *manifest_path_out = manifest_path;
  return LoadYamlFile(manifest_path, "pass --dataset PATH/dataset.yaml",
                      "expected a YAML mapping at top level");
}

// `setup:` (eye_in_hand when absent).
Setup ReadSetup(const ManifestReader& rd) {
  const YAML::Node& root = rd.root();
  const YAML::Node setup = rd.Get(root, "", "setup", false);
  if (!setup.IsDefined() || setup.IsNull()) return Setup::kEyeInHand;
  const std::string s = rd.String(setup, "setup");
  if (s == "eye_to_hand") return Setup::kEyeToHand;
  if (s != "eye_in_hand") {
    rd.Fail("setup",
            "expected 'eye_in_hand' (camera on the tool) or 'eye_to_hand' (camera "
            "fixed, board on the tool), got '" +
                s + "'");
  }
  return Setup::kEyeInHand;
}

// `robot_poses:`.
void ReadRobotPoses(const ManifestReader& rd, Dataset* out) {
  Dataset& d = *out;
  PoseBlock robot;
  d.base_from_tool =
      ReadPoseBlock(rd, d.directory, "robot_poses", "base_from_tool", "tool_from_base", &robot);
  d.robot_pose_file = robot.file;
  d.robot_pose_format = robot.format;
  d.robot_pose_frame = robot.frame;
  d.robot_pose_units = robot.units;
  d.robot_pose_rows = std::move(robot.rows);
}

// `images:` (a list or a pattern), `image_size:`, `board:` and `camera:`.
void ReadImageViews(const ManifestReader& rd, const YAML::Node& images, Dataset* out) {
  Dataset& d = *out;
  const YAML::Node& root = rd.root();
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
  d.board = ReadBoardBlock(rd, rd.Get(root, "", "board", true));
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
}

// `camera_poses:` (pose-only data: no `camera:` block).
void ReadCameraPoseViews(const ManifestReader& rd, Dataset* out) {
  Dataset& d = *out;
  const YAML::Node camera = rd.Get(rd.root(), "", "camera", false);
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
  d.camera_pose_rows = std::move(cam.rows);
  if (d.cam_from_target.size() != d.base_from_tool.size()) {
    rd.Fail("camera_poses", std::to_string(d.cam_from_target.size()) + " camera poses in " +
                                d.camera_pose_file + " but " +
                                std::to_string(d.base_from_tool.size()) + " robot poses in " +
                                d.robot_pose_file + ": the counts must match");
  }
}

// `ground_truth:`, under the setup's names of X and Z.
std::optional<GroundTruth> ReadGroundTruth(const ManifestReader& rd, Setup setup) {
  const YAML::Node gt = rd.Get(rd.root(), "", "ground_truth", false);
  if (!gt.IsDefined() || gt.IsNull()) return std::nullopt;
  GroundTruth truth;
  const std::string x = HandEyeName(setup), z = RobotWorldName(setup);
  if (!gt.IsMap()) rd.Fail("ground_truth", "expected a mapping {" + x + ", " + z + "} or null");
  const Setup other = setup == Setup::kEyeInHand ? Setup::kEyeToHand : Setup::kEyeInHand;
  rd.CheckKeys(gt, "ground_truth", {x, z}, [&](const std::string& key) -> std::string {
    if (key != HandEyeName(other) && key != RobotWorldName(other)) return "";
    return "'" + key + "' is the " + SetupName(other) + " name; with setup: " + SetupName(setup) +
           " the ground truth is '" + x + "' and '" + z + "'";
  });
  truth.tool_from_cam = rd.Matrix4(rd.Get(gt, "ground_truth", x, true), "ground_truth." + x);
  truth.base_from_target = rd.Matrix4(rd.Get(gt, "ground_truth", z, true), "ground_truth." + z);
  return truth;
}

}  // namespace

Dataset LoadDataset(const std::string& given_path) {
  std::string manifest_path;
  const YAML::Node root = OpenManifest(given_path, &manifest_path);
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
  d.setup = ReadSetup(rd);

  const YAML::Node images = rd.Get(root, "", "images", false);
  const YAML::Node camera_poses = rd.Get(root, "", "camera_poses", false);
  const bool has_images = images.IsDefined() && !images.IsNull();
  const bool has_camera_poses = camera_poses.IsDefined() && !camera_poses.IsNull();
  if (has_images == has_camera_poses) {
    rd.Fail("images", has_images ? "give either 'images' or 'camera_poses', not both"
                                 : "missing: give 'images' (with 'board') or 'camera_poses'");
  }
  ReadRobotPoses(rd, &d);
  if (has_images) {
    ReadImageViews(rd, images, &d);
  } else {
    ReadCameraPoseViews(rd, &d);
  }
  d.ground_truth = ReadGroundTruth(rd, d.setup);
  return d;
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
  EmitBoardBlock(out, spec.board);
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
  std::ofstream(fs::path(directory) / spec.pose_file_name)
      << PoseFileText(spec.base_from_tool, spec.pose_format, "", 15);
}

}  // namespace rwhe
