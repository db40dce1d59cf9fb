#include <algorithm>

#include "rwhe/detector.h"

namespace rwhe {

std::string ResolveDetectorName(const std::string& requested, const BoardSpec& board,
                                const std::string& source) {
  std::string name = requested;
  if (requested == "auto") {
    name = board.type;
  } else {
    const std::string family = requested.substr(0, requested.find('.'));
    const std::vector<std::string>& types = BoardSpec::Types();
    const bool names_a_type = std::find(types.begin(), types.end(), family) != types.end();
    if (names_a_type && family != board.type) {
      throw InputError("--detector " + requested + " cannot read board.type '" + board.type +
                       "' in " + source + " (use --detector auto or " + board.type + ")");
    }
  }
  if (!DetectorRegistry().Has(name)) DetectorRegistry().Create(name);  // throws, listing names
  return name;
}

}  // namespace rwhe
