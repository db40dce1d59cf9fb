#include "rwhe/detector.h"

namespace rwhe {

std::string ResolveDetectorName(const std::string& requested, const BoardSpec& board,
                                const std::string& source) {
  std::string name = requested;
  const std::string type = BoardTypeName(board.type);
  if (requested == "auto") {
    name = type;
  } else {
    BoardType named;
    if (ParseBoardType(requested.substr(0, requested.find('.')), &named) && named != board.type) {
      throw InputError("--detector " + requested + " cannot read board.type '" + type + "' in " +
                       source + " (use --detector auto or " + type + ")");
    }
  }
  if (!DetectorRegistry().Has(name)) DetectorRegistry().Create(name);  // throws, listing names
  return name;
}

}  // namespace rwhe
