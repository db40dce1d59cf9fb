#include "yaml_keys.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <set>
#include <utility>

namespace rwhe {
namespace yaml_keys {

int EditDistance(const std::string& a_in, const std::string& b_in) {
  auto lower = [](std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
  };
  const std::string a = lower(a_in), b = lower(b_in);
  const size_t n = a.size(), m = b.size();
  // Optimal string alignment: three rows of the dynamic programme.
  std::vector<int> prev2(m + 1), prev(m + 1), cur(m + 1);
  for (size_t j = 0; j <= m; ++j) prev[j] = static_cast<int>(j);
  for (size_t i = 1; i <= n; ++i) {
    cur[0] = static_cast<int>(i);
    for (size_t j = 1; j <= m; ++j) {
      const int cost = a[i - 1] == b[j - 1] ? 0 : 1;
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        cur[j] = std::min(cur[j], prev2[j - 2] + 1);
      }
    }
    std::swap(prev2, prev);
    std::swap(prev, cur);
  }
  return prev[m];
}

std::string Nearest(const std::string& key, const std::vector<std::string>& known) {
  std::string best;
  int best_d = 1 << 30;
  for (const std::string& k : known) {
    // Long keys are not compared (a key of 1000 characters is not a typo).
    if (key.size() > k.size() + 2) continue;
    const int d = EditDistance(key, k);
    const int len = static_cast<int>(k.size());
    const int limit = len <= 2 ? 0 : std::min(2, std::max(1, len / 3));
    if (d <= limit && d < best_d) {
      best = k;
      best_d = d;
    }
  }
  return best;
}

std::string QuotedList(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "'" : ", '") + n + "'";
  return out;
}

std::string Printable(const std::string& text, size_t max) {
  std::string out;
  for (size_t i = 0; i < text.size(); ++i) {
    if (out.size() >= max) return out + "...";
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7f) {
      static const char* hex = "0123456789abcdef";
      out += std::string("\\x") + hex[c >> 4] + hex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

int Line(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.is_null() ? 0 : mark.line + 1;
}

std::string KeyText(const YAML::Node& key) { return key.IsScalar() ? key.Scalar() : ""; }

namespace {

std::string Join(const std::string& parent, const std::string& child) {
  return parent.empty() ? child : parent + "." + child;
}

}  // namespace

std::string FindDuplicateKey(const YAML::Node& root) {
  // Depth-first with an explicit stack: the parser bounds the depth, but a
  // walk of its own keeps the stack flat whatever that bound is.
  std::vector<std::pair<YAML::Node, std::string>> todo{{root, ""}};
  std::set<int> seen;  // Mark().pos of the collections visited: an alias shares its anchor's
  while (!todo.empty()) {
    const YAML::Node node = todo.back().first;
    const std::string name = todo.back().second;
    todo.pop_back();
    if (!node.IsMap() && !node.IsSequence()) continue;
    const YAML::Mark mark = node.Mark();
    if (!mark.is_null() && !seen.insert(mark.pos).second) continue;
    if (node.IsSequence()) {
      for (size_t i = node.size(); i-- > 0;) {
        todo.emplace_back(node[i], name + "[" + std::to_string(i) + "]");
      }
      continue;
    }
    std::map<std::string, int> lines;  // key -> line of its first occurrence
    std::vector<std::pair<YAML::Node, std::string>> children;
    for (const auto& kv : node) {
      const std::string key = KeyText(kv.first);
      if (!kv.first.IsScalar()) continue;  // the readers refuse such keys
      const auto [it, fresh] = lines.emplace(key, Line(kv.first));
      if (!fresh) {
        return "duplicate key '" + Printable(Join(name, key)) + "' (lines " +
               std::to_string(it->second) + " and " + std::to_string(Line(kv.first)) +
               "): YAML keeps only one of them; remove or rename one";
      }
      children.emplace_back(kv.second, Join(name, key));
    }
    for (size_t i = children.size(); i-- > 0;) todo.push_back(children[i]);
  }
  return "";
}

}  // namespace yaml_keys
}  // namespace rwhe
