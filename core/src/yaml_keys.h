// Key checks for the YAML files core reads (manifests, board files, ROS
// camera files), internal to core/src: duplicate keys, which yaml-cpp 0.7
// keeps silently (operator[] finds the first), and unknown keys with the
// nearest known one suggested.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

namespace rwhe {
namespace yaml_keys {

// Edit distance of a and b, case-insensitive: insertions, deletions,
// substitutions and swaps of neighbours ("setpu" -> "setup" is 1).
int EditDistance(const std::string& a, const std::string& b);

// The entry of `known` nearest to `key` when it is close enough to be a
// typo of it (distance <= 2 and <= a third of its length; a case
// difference only for keys of 1 or 2 characters), else "".
std::string Nearest(const std::string& key, const std::vector<std::string>& known);

// "'a', 'b', 'c'"
std::string QuotedList(const std::vector<std::string>& names);

// `text` for a one-line message: control characters as \xNN, at most
// `max` characters (then "...").
std::string Printable(const std::string& text, size_t max = 60);

// 1-based line of a node, or 0 when it has none (a node built in code).
int Line(const YAML::Node& node);

// A key's text, or "" for a key that is not a plain scalar (a list or map
// used as a key).
std::string KeyText(const YAML::Node& key);

// The first key that occurs twice in one mapping anywhere in the document
// (visited once per node, so aliases cost nothing), as
//   "duplicate key 'board.square_size' (lines 9 and 12): YAML keeps only one
//    of them; remove or rename one"
// or "" when there is none. Keys are named from the root, dotted; items of
// lists as [i].
std::string FindDuplicateKey(const YAML::Node& root);

}  // namespace yaml_keys
}  // namespace rwhe
