// The dataset manifest (dataset.yaml), documented in datasets/README.md.
// LoadDataset validates every field and throws rwhe::InputError whose message
// names the file and the field, and says how to fix it. Unknown keys (with
// the nearest known one suggested) and keys given twice are errors too.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rwhe/camera.h"
#include "rwhe/camera_file.h"
#include "rwhe/rigid.h"

namespace rwhe {

// Bad user input (files, manifests, data): the CLI prints what() and exits 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The board types a manifest names in board.type. A switch over BoardType
// without a default makes a new type a compile error (-Wswitch) wherever a
// type must be handled.
enum class BoardType { kChessboard, kCharuco, kAprilTag };
const char* BoardTypeName(BoardType type);  // "chessboard" | "charuco" | "apriltag"
// False (and *type untouched) for a name that is not a board type.
bool ParseBoardType(const std::string& name, BoardType* type);

// The calibration board: which corners a detector reports (ids) and where
// they sit on the board (target frame, metres, z = 0 on the board plane).
//
//   chessboard  cols x rows INNER corners; id r * cols + c at (c * s, r * s, 0):
//               the origin is the first inner corner.
//   charuco     cols x rows SQUARES of OpenCV's CharucoBoard (markers of
//               `dictionary` in the white squares, ids 0, 1, ... from the top
//               left, the top-left square black); its (cols-1) x (rows-1) inner
//               corners have OpenCV's ChArUco ids k = r * (cols-1) + c at
//               ((c + 1) * s, (r + 1) * s, 0), i.e. chessboardCorners[k]: the
//               origin is the board's outer corner next to square (0, 0).
//   apriltag    cols x rows tags of `family`, ids first_id, first_id + 1, ...
//               row by row; tag t = id - first_id sits at column t % cols, row
//               t / cols with its detected square's top-left corner at
//               (c * p, r * p, 0), pitch p = tag_size + tag_spacing. Corner id
//               4 * t + k is the library's detection p[k]: k = 0 bottom-left,
//               1 bottom-right, 2 top-right, 3 top-left, with x right and y
//               down the board as the tag's image is printed.
//
// Example: a single tag36h11 tag of 80 mm (id 5):
//   BoardSpec b;  b.type = BoardType::kAprilTag;  b.family = "tag36h11";
//   b.cols = b.rows = 1;  b.tag_size = 0.08;  b.first_id = 5;
//   b.CornerPoint(0) == (0, 0.08, 0)   // p[0] of tag 5, its bottom-left corner
struct BoardSpec {
  BoardType type = BoardType::kChessboard;
  int cols = 0;  // along x: inner corners (chessboard), squares (charuco), tags (apriltag)
  int rows = 0;  // along y: the same
  double square_size = 0.0;  // metres: chessboard and charuco squares
  // charuco
  double marker_size = 0.0;  // metres: side of the ArUco markers (< square_size)
  std::string dictionary;    // one of ArucoDictionaries(), e.g. DICT_5X5_100
  // apriltag
  std::string family = "tag36h11";  // one of AprilTagFamilies()
  // Side of the square whose corners the library detects, in metres: the
  // outer edge of the black border for tag36h11, tag25h9 and tag16h5 (8, 7,
  // 6 bits of the 10, 9, 8-bit tag image); for tagStandard41h12 the inner
  // edge of its black ring (5 of 9 bits). The AprilTag docs' "tag size".
  double tag_size = 0.0;
  double tag_spacing = 0.0;  // metres: gap between the detected squares of neighbours
  int first_id = 0;          // the id of the tag at column 0, row 0
  // The manifest's `fit_scale: true`: the sizes above are nominal, and the
  // board's true scale s (true size = s x nominal) is fitted by the methods
  // that can (Dataset::fit_board_scale).
  bool fit_scale = false;

  // Target-frame coordinates of corner `id` (0 <= id < NumCorners()).
  Vec3 CornerPoint(int id) const;
  // The printed squares of a chessboard or ChArUco board, counted in squares
  // from the target origin: square (i, j) covers [i s, (i + 1) s) x
  // [j s, (j + 1) s) for x0 <= i < x0 + cols, y0 <= j < y0 + rows, and square
  // (x0, y0) is black. Chessboard: the (cols + 1) x (rows + 1) squares around
  // the inner corners, from (-1, -1); ChArUco: its cols x rows squares, from
  // (0, 0). None (0 x 0) for AprilTag grids.
  struct SquareGrid {
    int x0 = 0, y0 = 0;
    int cols = 0, rows = 0;
  };
  SquareGrid Squares() const;
  // AprilTag grids: the distance between neighbouring tags' detected squares,
  // tag_size + tag_spacing, along x and y.
  double TagPitch() const;
  // AprilTag grids: the top-left corner (x, y) of the detected square of tag
  // t = id - first_id, at column t % cols, row t / cols: (c, r) * TagPitch().
  Vec2 TagOrigin(int t) const;
  // Corner ids run from 0 to NumCorners() - 1 for every type.
  int NumCorners() const;
  // Number of markers (charuco) or tags (apriltag) on the board; 0 for chessboards.
  int NumCodes() const;
  // One line for messages: "ChArUco 12 x 9 squares of 60 mm, 45 mm DICT_5X5_100 markers".
  std::string Describe() const;

  // "" when the board is valid, else what is wrong, naming the field as the
  // manifest spells it (datasets/README.md), e.g.
  //   "board.squares: needs at least 3 x 3 squares (...), got [2, 9]".
  // The checks LoadDataset applies after reading the fields: counts (in 64
  // bits: at most 100000 corners, squares or tags), sizes (0.0001 <= s <=
  // 10 m; tag_spacing 0 <= s <= 10), ChArUco rows odd, markers smaller
  // than squares, the dictionary or family known and large enough, first_id
  // in range. Whether tag_spacing was given at all is the reader's concern.
  std::string Check() const;

  // "" when the board, seen whole, can give each of its squares (tags for
  // AprilTag grids) at least 4 x 4 pixels of a width x height image, else
  // why not: "board.inner_corners: the board's 301 x 301 squares cannot be
  // seen whole in a 640 x 480 image ...". No detector finds a board whose
  // cells get fewer pixels even when the board fills the image, and
  // cv::findChessboardCornersSB takes seconds per image to give up on one.
  std::string CheckFitsImage(int width, int height) const;

  // The board types' names (BoardTypeName of each), for messages.
  static const std::vector<std::string>& Types();
};

// Code sets the loader accepts, with how many codes each holds. The ArUco
// dictionaries are listed in the order of OpenCV's
// cv::aruco::PREDEFINED_DICTIONARY_NAME (index = enum value).
struct CodeSet {
  std::string name;
  int codes = 0;
};
const std::vector<CodeSet>& ArucoDictionaries();
const std::vector<CodeSet>& AprilTagFamilies();

// Reads a file holding just a `board:` block in the manifest format (the
// detect tool's --board). Throws InputError naming the file and the field.
BoardSpec LoadBoardFile(const std::string& path);

// Where the camera is. Eye-in-hand: on the tool; the unknowns are
// tool_from_cam (X) and base_from_target (Z). Eye-to-hand: fixed in the base
// frame, watching a board on the tool; the unknowns are base_from_cam and
// tool_from_target. PrepareProblem turns eye-to-hand data into the
// eye-in-hand form in one place (A_i -> inv(A_i) = tool_from_base_i), so that
// solvers and metrics see one form, in which X = base_from_cam and
// Z = tool_from_target:  inv(A_i) * base_from_cam * B_i = tool_from_target.
enum class Setup { kEyeInHand, kEyeToHand };
const char* SetupName(Setup setup);       // "eye_in_hand" | "eye_to_hand"
const char* HandEyeName(Setup setup);     // X: "tool_from_cam" | "base_from_cam"
const char* RobotWorldName(Setup setup);  // Z: "base_from_target" | "tool_from_target"

// Layouts of a pose file line (datasets/README.md has the table). Angles in
// files are radians except xyz_abc_kuka (degrees); translations follow the
// block's `units`.
//   matrix4x4_rowmajor  16 numbers: the 4x4 matrix, row by row
//   xyz_quat_xyzw       x y z qx qy qz qw  (ROS geometry_msgs order)
//   xyz_quat_wxyz       x y z qw qx qy qz  (ABB robtarget: q1..q4 = w x y z)
//   xyz_rotvec          x y z rx ry rz: rotation vector = axis * angle, radians
//                       (Universal Robots, ViSP vpPoseVector)
//   xyz_abc_kuka        X Y Z A B C, degrees, R = Rz(A) * Ry(B) * Rx(C) (KUKA)
//
//   PoseFormat f;
//   ParsePoseFormat("xyz_quat_xyzw", &f);        // true
//   PoseToRow(Rigid::Identity(), f)               // {0, 0, 0, 0, 0, 0, 1}
enum class PoseFormat { kMatrix4x4RowMajor, kXyzQuatXyzw, kXyzQuatWxyz, kXyzRotvec, kXyzAbcKuka };
const char* PoseFormatName(PoseFormat f);      // "matrix4x4_rowmajor", "xyz_quat_xyzw", ...
const std::vector<PoseFormat>& PoseFormats();  // all, for messages and tests
// False (and *f untouched) for an unknown name.
bool ParsePoseFormat(const std::string& name, PoseFormat* f);
// How many numbers one line of `f` holds (16, 7, 7, 6, 6).
int PoseFormatCount(PoseFormat f);
// The numbers of one line, for messages: "x y z qx qy qz qw".
const char* PoseFormatFields(PoseFormat f);
// One pose -> the numbers of one line of `format`, translation times
// scale_to_units (1000 for a file in mm). Quaternions come with qw >= 0,
// rotation vectors with an angle in [0, pi], KUKA angles in degrees with B in
// [-90, 90].
std::vector<double> PoseToRow(const Rigid& pose, PoseFormat format, double scale_to_units = 1.0);
// The inverse: a line's numbers (PoseFormatCount of them; the translation
// is taken as it stands, the caller applies the units) -> a pose. Returns false with the reason in
// *why for a quaternion whose norm is not 1 within 1e-3 or a matrix that is not rigid within 1e-3.
bool PoseFromRow(const std::vector<double>& row, PoseFormat format, Rigid* pose, std::string* why);

// Ground truth in the solvers' form: the fields are named for eye-in-hand;
// for eye-to-hand, tool_from_cam holds base_from_cam (X) and
// base_from_target holds tool_from_target (Z). The manifest uses the
// setup's own names (HandEyeName / RobotWorldName).
struct GroundTruth {
  Rigid tool_from_cam;     // X
  Rigid base_from_target;  // Z
};

struct Dataset {
  std::string manifest_path;  // as given
  std::string directory;      // folder of the manifest; relative paths start here
  std::string name;
  Setup setup = Setup::kEyeInHand;
  // Either images + board, or camera_poses (pose-only data).
  std::vector<std::string> image_files;  // full paths
  int image_width = 0;
  int image_height = 0;
  std::optional<BoardSpec> board;
  std::vector<Rigid> base_from_tool;   // one per view, metres, as the robot gives them
  std::vector<Rigid> cam_from_target;  // pose-only datasets, one per view
  std::string robot_pose_file;
  std::string camera_pose_file;
  // What the pose blocks said, as read (the frame and units strings as given
  // in the manifest), so that a file can be re-read another way.
  PoseFormat robot_pose_format = PoseFormat::kMatrix4x4RowMajor;
  std::string robot_pose_frame;  // "base_from_tool" | "tool_from_base"
  std::string robot_pose_units;  // "m" | "mm"
  PoseFormat camera_pose_format = PoseFormat::kMatrix4x4RowMajor;  // pose-only data
  std::string camera_pose_frame;  // "cam_from_target" | "target_from_cam"
  std::string camera_pose_units;
  std::optional<GroundTruth> ground_truth;
  // Known intrinsics (the manifest's `camera:` block, or SetKnownCamera):
  // Zhang calibration is skipped. Its width/height equal image_width/height.
  std::optional<KnownCamera> camera;
  // The board's scale is one more unknown of the iterative methods (a board
  // printed at another scale, a size measured wrongly): the manifest's
  // board.fit_scale, or calibrate --fit-board-scale. The views' checks must
  // then not refuse a scale error the fit absorbs.
  bool fit_board_scale = false;

  bool HasImages() const { return !image_files.empty(); }
  size_t NumViews() const { return base_from_tool.size(); }
  // The robot's poses in the solvers' eye-in-hand form A_i X B_i = Z (the
  // one place where the setup is translated): base_from_tool as given for
  // eye-in-hand; for eye-to-hand its inverses, tool_from_base_i, so that
  // X = base_from_cam and Z = tool_from_target.
  std::vector<Rigid> SolverRobotPoses() const;
  // A short display name for view i (image file name or "pose <i+1>").
  std::string ViewName(size_t i) const;
};

// manifest_path: dataset.yaml, or a folder holding one (then
// Dataset::manifest_path is that folder's dataset.yaml).
Dataset LoadDataset(const std::string& manifest_path);

// Reads a pose file: one pose per line in `format` (numbers separated by
// whitespace or commas; blank lines and lines starting with '#' skipped).
// units "m" or "mm" (the translation numbers). Quaternions must have norm 1
// within 1e-3 and matrices an orthonormal rotation within 1e-3; accepted
// rotations are normalised. Throws InputError naming the file and the line.
std::vector<Rigid> ReadPoseFile(const std::string& path, PoseFormat format,
                                const std::string& units);
// The pose lines of a file in `format` as written: each line's number and
// its PoseFormatCount numbers, before any conversion (no units, no angle
// reading), with ReadPoseFile's checks of the text. For readers that try
// another reading of the same numbers (the diagnosis: angles in degrees).
struct PoseRow {
  int line = 0;
  std::vector<double> numbers;
};
std::vector<PoseRow> ReadPoseRows(const std::string& path, PoseFormat format);
// The same for matrix4x4_rowmajor.
std::vector<Rigid> ReadPoseFile(const std::string& path, const std::string& units);

// Applies known intrinsics to an image dataset (calibrate --intrinsics FILE,
// which overrides the manifest's `camera:` block). A camera without a size
// takes the dataset's image_size; one with another size is refused with the
// reason, as are pose-only datasets and unusable models (Camera::CheckModel).
// Throws InputError naming cam.source.
void SetKnownCamera(Dataset* d, const KnownCamera& cam);

// Writes a manifest + pose file (used by the dataset generator and tests).
struct DatasetWriteSpec {
  std::string name;
  std::string source;
  std::string kind;
  std::vector<std::string> image_names;  // relative to the manifest
  int image_width = 0;
  int image_height = 0;
  BoardSpec board;
  std::vector<Rigid> base_from_tool;  // the robot's own poses, whatever the setup
  Setup setup = Setup::kEyeInHand;
  std::optional<GroundTruth> ground_truth;  // solvers' form, see GroundTruth
  std::string pose_file_name = "RobotPosesVec.txt";
  PoseFormat pose_format = PoseFormat::kMatrix4x4RowMajor;  // of the written pose file
  std::optional<Camera> camera;  // written as the inline `camera:` block (known intrinsics)
};
void WriteDataset(const std::string& directory, const DatasetWriteSpec& spec);
// Writes a board file: the manifest's `board:` block alone, as LoadBoardFile
// and `detect --board` read it (make_board writes one beside each image).
void WriteBoardFile(const std::string& path, const BoardSpec& board);

}  // namespace rwhe
