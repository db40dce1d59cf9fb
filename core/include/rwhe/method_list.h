// Method lists as the front doors take them (calibrate --methods, the
// Python module's methods=): names, "all" (every registered method) and
// "study" (the study's 12), and the methods "all" leaves out of a large
// problem (SolverTraits::max_views_in_all).
//
//   std::vector<std::string> methods = rwhe::ExpandMethods(rwhe::SplitMethodList("all,study"));
#pragma once

#include <string>
#include <vector>

#include "rwhe/warning.h"

namespace rwhe {

// "a,b,,c" -> {"a", "b", "c"}.
std::vector<std::string> SplitMethodList(const std::string& list);

// The items in the order given, "all" and "study" expanded, each method
// once. Throws the registry's std::invalid_argument (listing the known
// names) on an unknown name. Empty when the items name no method: the
// caller refuses that in its own words.
std::vector<std::string> ExpandMethods(const std::vector<std::string>& items);

// True when the items are "all" alone (a list of every method, which
// LeaveOutOfAll trims).
bool IsAllMethods(const std::vector<std::string>& items);

// Removes from *methods those whose SolverTraits::max_views_in_all is below
// `views`, returning one warning (method_left_out) for each.
std::vector<Warning> LeaveOutOfAll(size_t views, std::vector<std::string>* methods);

}  // namespace rwhe
