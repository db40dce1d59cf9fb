// Self-registering factories, one registry per plugin kind. A duplicate name
// keeps the first entry and is recorded as a conflict (registration runs in
// static initialisers, inside dlopen for a plugin, where a throw would end
// the process): LoadPlugin reports it. An unknown name lists the known ones.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace rwhe {

template <typename Base>
class Registry {
 public:
  using Factory = std::function<std::unique_ptr<Base>()>;

  explicit Registry(std::string kind) : kind_(std::move(kind)) {}

  void Register(const std::string& name, Factory factory) {
    if (!factories_.emplace(name, std::move(factory)).second) conflicts_.push_back(name);
  }
  // The names registered twice since the last call (the first entry kept).
  std::vector<std::string> TakeConflicts() { return std::exchange(conflicts_, {}); }
  const std::string& kind() const { return kind_; }
  bool Has(const std::string& name) const { return factories_.count(name) > 0; }
  std::vector<std::string> Names() const {
    std::vector<std::string> names;
    for (const auto& kv : factories_) names.push_back(kv.first);
    return names;
  }
  // Throws std::invalid_argument naming the known entries (and the name
  // itself, cut to 80 characters).
  std::unique_ptr<Base> Create(const std::string& name) const {
    auto it = factories_.find(name);
    if (it == factories_.end()) {
      std::string known;
      for (const auto& kv : factories_) known += (known.empty() ? "" : ", ") + kv.first;
      const std::string shown = name.size() > 80 ? name.substr(0, 77) + "..." : name;
      throw std::invalid_argument("unknown " + kind_ + " '" + shown + "' (known: " + known + ")");
    }
    return it->second();
  }

 private:
  std::string kind_;
  std::map<std::string, Factory> factories_;
  std::vector<std::string> conflicts_;
};

// Loads a plugin (a shared module whose static registrars add solvers or
// detectors). Throws rwhe::InputError when it cannot be loaded or when it
// registers a name that is already taken (by rwhe or an earlier plugin).
void LoadPlugin(const std::string& path);

namespace internal {
template <typename Base>
struct Registrar {
  Registrar(Registry<Base>& registry, const std::string& name,
            typename Registry<Base>::Factory factory) {
    registry.Register(name, std::move(factory));
  }
};
}  // namespace internal

#define RWHE_CONCAT_INNER(a, b) a##b
#define RWHE_CONCAT(a, b) RWHE_CONCAT_INNER(a, b)
#define RWHE_REGISTER_IN(registry, Base, Class, name)                        \
  static ::rwhe::internal::Registrar<Base> RWHE_CONCAT(rwhe_registrar_,      \
                                                       __LINE__)(            \
      registry, name, [] { return std::unique_ptr<Base>(new Class()); })

}  // namespace rwhe
