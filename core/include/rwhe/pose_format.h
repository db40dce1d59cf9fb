// The pose file formats (datasets/README.md has the table): one pose per
// line, reading and writing.
#pragma once

#include <string>
#include <vector>

#include "rwhe/rigid.h"

namespace rwhe {

// |R^T R - I| accepted in a matrix read from a file (published data carries
// 4 to 9 decimals); accepted matrices are re-orthonormalised. Quaternions
// must have norm 1 within the same.
constexpr double kFileRigidTolerance = 1e-3;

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
// A pose file's text: `comment` (each line prefixed with "# ", none when
// empty), then one line per pose in `format`, translations in metres, with
// `digits` significant digits (17: every double read back exactly).
std::string PoseFileText(const std::vector<Rigid>& poses, PoseFormat format,
                         const std::string& comment = "", int digits = 17);
// The poses of `rows` (ReadPoseRows of `path` in `format`), translations in
// `units` ("m" or "mm"): PoseFromRow of each, with ReadPoseFile's errors
// (InputError naming path:line).
std::vector<Rigid> PosesFromRows(const std::vector<PoseRow>& rows, PoseFormat format,
                                 const std::string& units, const std::string& path);

}  // namespace rwhe
