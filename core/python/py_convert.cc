#include "py_convert.h"

#include <algorithm>
#include <string>

#include "rwhe/calibration_json.h"

namespace rwhe_py {

using namespace pybind11::literals;
using nlohmann::json;

py::array_t<double> MatrixArray(const rwhe::Mat4& m) {
  py::array_t<double> out(std::vector<py::ssize_t>{4, 4});
  auto a = out.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) a(r, c) = m(r, c);
  }
  return out;
}

py::object RigidArray(const rwhe::Rigid& t) { return MatrixArray(t.matrix()); }

py::array_t<double> PoseStack(const std::vector<rwhe::Rigid>& poses) {
  py::array_t<double> out(std::vector<py::ssize_t>{static_cast<py::ssize_t>(poses.size()), 4, 4});
  auto a = out.mutable_unchecked<3>();
  for (size_t i = 0; i < poses.size(); ++i) {
    const rwhe::Mat4 m = poses[i].matrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) a(static_cast<py::ssize_t>(i), r, c) = m(r, c);
    }
  }
  return out;
}

py::array_t<double> VectorArray(const std::vector<double>& v) {
  py::array_t<double> out(static_cast<py::ssize_t>(v.size()));
  auto a = out.mutable_unchecked<1>();
  for (size_t i = 0; i < v.size(); ++i) a(static_cast<py::ssize_t>(i)) = v[i];
  return out;
}

namespace {

// The shape of a JSON array of numbers, or of rows of them all as long: {n}
// or {n, m}; empty otherwise.
std::vector<py::ssize_t> NumericShape(const json& j) {
  if (!j.is_array() || j.empty()) return {};
  if (std::all_of(j.begin(), j.end(), [](const json& v) { return v.is_number(); }))
    return {static_cast<py::ssize_t>(j.size())};
  const size_t cols = j[0].is_array() ? j[0].size() : 0;
  for (const json& row : j) {
    if (!row.is_array() || row.size() != cols || cols == 0) return {};
    for (const json& v : row)
      if (!v.is_number()) return {};
  }
  return {static_cast<py::ssize_t>(j.size()), static_cast<py::ssize_t>(cols)};
}

py::array_t<double> NumericArray(const json& j, const std::vector<py::ssize_t>& shape) {
  py::array_t<double> out(shape);
  double* p = out.mutable_data();
  for (const json& v : j) {
    if (shape.size() == 1) {
      *p++ = v.get<double>();
    } else {
      for (const json& x : v) *p++ = x.get<double>();
    }
  }
  return out;
}

}  // namespace

py::object FromJson(const json& j) {
  switch (j.type()) {
    case json::value_t::null:
      return py::none();
    case json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case json::value_t::number_integer:
      return py::int_(j.get<long long>());
    case json::value_t::number_unsigned:
      return py::int_(j.get<unsigned long long>());
    case json::value_t::number_float:
      return py::float_(j.get<double>());
    case json::value_t::string:
      return py::str(j.get<std::string>());
    case json::value_t::object: {
      py::dict d;
      for (const auto& [key, value] : j.items()) d[py::str(key)] = FromJson(value);
      return std::move(d);
    }
    case json::value_t::array: {
      const std::vector<py::ssize_t> shape = NumericShape(j);
      if (!shape.empty()) return NumericArray(j, shape);
      py::list l;
      for (const json& v : j) l.append(FromJson(v));
      return std::move(l);
    }
    default:
      return py::none();
  }
}

py::dict DictFromJson(const json& j, const std::vector<const char*>& keys) {
  py::dict d;
  for (const char* key : keys) {
    if (j.contains(key)) d[key] = FromJson(j[key]);
  }
  return d;
}

py::array_t<double> ArrayFromJson(const json& j) {
  return NumericArray(j, {static_cast<py::ssize_t>(j.size())});
}

py::dict SigmaFromJson(const json& covariance) {
  const json& s = covariance.at("sigma");
  return py::dict("rotation_deg"_a = ArrayFromJson(json::array({s[0], s[1], s[2]})),
                  "translation_mm"_a = ArrayFromJson(json::array({s[3], s[4], s[5]})));
}

py::dict SigmaDict(const rwhe::Mat6& covariance) {
  return SigmaFromJson(rwhe::CovarianceJson(covariance));
}

py::dict CameraDict(const rwhe::Camera& c) {
  py::array_t<double> K(std::vector<py::ssize_t>{3, 3});
  auto k = K.mutable_unchecked<2>();
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col) k(r, col) = c.K(r, col);
  }
  return py::dict("K"_a = K, "dist"_a = VectorArray(c.dist), "width"_a = c.width,
                  "height"_a = c.height);
}

namespace {

py::dict BoardDict(const rwhe::BoardSpec& b) {
  py::dict d("type"_a = rwhe::BoardTypeName(b.type), "cols"_a = b.cols, "rows"_a = b.rows,
             "corners"_a = b.NumCorners(), "description"_a = b.Describe());
  switch (b.type) {
    case rwhe::BoardType::kChessboard:
      d["square_size"] = b.square_size;
      break;
    case rwhe::BoardType::kCharuco:
      d["square_size"] = b.square_size;
      d["marker_size"] = b.marker_size;
      d["dictionary"] = b.dictionary;
      break;
    case rwhe::BoardType::kAprilTag:
      d["family"] = b.family;
      d["tag_size"] = b.tag_size;
      d["tag_spacing"] = b.tag_spacing;
      d["first_id"] = b.first_id;
      break;
  }
  return d;
}

}  // namespace

py::object TruthDict(const std::optional<rwhe::GroundTruth>& truth, rwhe::Setup setup) {
  if (!truth) return py::none();
  py::object X = RigidArray(truth->tool_from_cam), Z = RigidArray(truth->base_from_target);
  py::dict d("X"_a = X, "Z"_a = Z);
  d[rwhe::HandEyeName(setup)] = X;
  d[rwhe::RobotWorldName(setup)] = Z;
  return d;
}

py::dict DatasetDict(const rwhe::Dataset& d) {
  py::list images, names;
  for (const std::string& f : d.image_files) images.append(f);
  for (size_t i = 0; i < d.NumViews(); ++i) names.append(d.ViewName(i));
  py::dict out;
  out["name"] = d.name;
  out["manifest_path"] = d.manifest_path;
  out["directory"] = d.directory;
  out["setup"] = rwhe::SetupName(d.setup);
  out["X_name"] = rwhe::HandEyeName(d.setup);
  out["Z_name"] = rwhe::RobotWorldName(d.setup);
  out["num_views"] = d.NumViews();
  out["view_names"] = names;
  out["base_from_tool"] = PoseStack(d.base_from_tool);
  out["cam_from_target"] =
      d.cam_from_target.empty() ? py::object(py::none()) : py::object(PoseStack(d.cam_from_target));
  out["image_files"] = images;
  out["image_size"] = d.HasImages() ? py::object(py::make_tuple(d.image_width, d.image_height))
                                    : py::object(py::none());
  out["board"] = d.board ? py::object(BoardDict(*d.board)) : py::object(py::none());
  out["camera"] = d.camera ? CameraDict(d.camera->camera) : py::object(py::none());
  out["ground_truth"] = TruthDict(d.ground_truth, d.setup);
  return out;
}

}  // namespace rwhe_py
