#include "rwhe/pose_format.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "rwhe/errors.h"

namespace fs = std::filesystem;

namespace rwhe {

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
    if (!IsRigidMatrix(m, kFileRigidTolerance, why)) {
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

std::string PoseFileText(const std::vector<Rigid>& poses, PoseFormat format,
                         const std::string& comment, int digits) {
  std::ostringstream text;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) text << "# " << line << "\n";
  text << std::setprecision(digits);
  for (const Rigid& p : poses) {
    const std::vector<double> row = PoseToRow(p, format);
    for (size_t k = 0; k < row.size(); ++k) text << (k ? " " : "") << row[k];
    text << "\n";
  }
  return text.str();
}

std::vector<Rigid> PosesFromRows(const std::vector<PoseRow>& rows, PoseFormat format,
                                 const std::string& units, const std::string& path) {
  if (units != "m" && units != "mm") {
    throw std::invalid_argument("ReadPoseFile: units must be 'm' or 'mm', got '" + units + "'");
  }
  const double scale = units == "mm" ? 1e-3 : 1.0;
  std::vector<Rigid> poses;
  for (const PoseRow& row : rows) {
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

std::vector<Rigid> ReadPoseFile(const std::string& path, PoseFormat format,
                                const std::string& units) {
  if (units != "m" && units != "mm") {
    throw std::invalid_argument("ReadPoseFile: units must be 'm' or 'mm', got '" + units + "'");
  }
  return PosesFromRows(ReadPoseRows(path, format), format, units, path);
}

}  // namespace rwhe
