// The board file (a manifest's `board:` block alone) and the block itself,
// read and written.
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <map>

#include "manifest_reader.h"
#include "rwhe/board.h"
#include "rwhe/output_file.h"

namespace fs = std::filesystem;

namespace rwhe {

namespace {

// "'a', 'b' or 'c'"
std::string Quoted(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) {
    out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + ("'" + names[i] + "'");
  }
  return out;
}

}  // namespace

BoardSpec ReadBoardBlock(const ManifestReader& rd, const YAML::Node& board) {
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
    const BoardProblem p = BoardCountProblem(b);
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

void EmitBoardBlock(YAML::Emitter& out, const BoardSpec& b) {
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

BoardSpec LoadBoardFile(const std::string& path) {
  const YAML::Node root = LoadYamlFile(path, "pass --board PATH/board.yaml",
                                       "expected a YAML mapping with a 'board:' block");
  const ManifestReader rd(path, root);
  rd.CheckKeys(root, "", {"board", "name", "notes"}, [](const std::string& key) -> std::string {
    if (key != "images" && key != "robot_poses" && key != "camera_poses" && key != "image_size")
      return "";
    return "a board file holds only a 'board:' block (and optional 'name:', 'notes:'); this looks "
           "like a "
           "dataset manifest: pass it as the dataset instead";
  });
  return ReadBoardBlock(rd, rd.Get(root, "", "board", true));
}

void WriteBoardFile(const std::string& path, const BoardSpec& board) {
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out << YAML::BeginMap;
  EmitBoardBlock(out, board);
  out << YAML::EndMap;
  WriteFileAtomically(path, std::string(out.c_str()) + "\n");
}

}  // namespace rwhe
