#include "rwhe/method_list.h"

#include <algorithm>
#include <exception>
#include <sstream>

#include "rwhe/solver.h"
#include "rwhe/study.h"

namespace rwhe {

std::vector<std::string> SplitMethodList(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

std::vector<std::string> ExpandMethods(const std::vector<std::string>& items) {
  std::vector<std::string> out;
  const auto add = [&out](const std::string& m) {
    if (std::find(out.begin(), out.end(), m) == out.end()) out.push_back(m);
  };
  for (const std::string& item : items) {
    if (item == "all") {
      for (const std::string& m : SolverRegistry().Names()) add(m);
    } else if (item == "study") {
      for (const std::string& m : StudyMethods()) add(m);
    } else {
      if (!SolverRegistry().Has(item)) SolverRegistry().Create(item);  // throws, naming the known
      add(item);
    }
  }
  return out;
}

bool IsAllMethods(const std::vector<std::string>& items) {
  return items.size() == 1 && items[0] == "all";
}

std::vector<Warning> LeaveOutOfAll(size_t views, std::vector<std::string>* methods) {
  std::vector<Warning> warnings;
  std::vector<std::string> kept;
  for (const std::string& m : *methods) {
    SolverTraits traits;
    try {
      traits = SolverRegistry().Create(m)->Traits();
    } catch (const std::exception&) {
      kept.push_back(m);  // a plugin that cannot load fails in its own row, as when named
      continue;
    }
    const size_t limit = static_cast<size_t>(std::max(0, traits.max_views_in_all));
    if (limit == 0 || views <= limit) {
      kept.push_back(m);
      continue;
    }
    warnings.push_back({"method_left_out", m + " left out of --methods all with " +
                                               std::to_string(views) + " views (more than " +
                                               std::to_string(limit) + "): " + traits.why_left_out +
                                               "; name it in --methods to run it"});
  }
  *methods = kept;
  return warnings;
}

}  // namespace rwhe
