#pragma once
// The table behind config.hpp: each parameter bound to its Scenario member. A subsystem adds its keys in
// its own register_*_params function (listed in registry()).
#include <charconv>
#include <cstdint>
#include <functional>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "modloco/config.hpp"

namespace modloco::detail {

using Value = std::variant<bool, std::int64_t, double, std::string>;

struct ParamDesc {
  ParamInfo info;
  std::function<Value(const Scenario&)> get;
  std::function<void(Scenario&, const Value&)> set;
  /// left out of the dump and the config hash while at its default, so that a key added later leaves the
  /// files of every run that does not use it byte for byte as they were (and its hash: old runs resume, sweep
  /// ids stay). Every key added since the hash was defined (2026-12-17 on) is quiet; docs/parameters.md and
  /// `config --markdown` list every key.
  bool quiet_at_default = false;
};

class ParamRegistry {
 public:
  template <class Sec, class T>
  void add(std::string key, Sec Scenario::*sec, T Sec::*mem, double min, double max, std::string unit,
           std::string doc) {
    ParamDesc d;
    d.info = {std::move(key), type_name<T>(), min, max, std::move(unit), std::move(doc)};
    d.get = [sec, mem](const Scenario& s) -> Value {
      const T& v = s.*sec.*mem;
      if constexpr (std::is_same_v<T, bool>) return v;
      else if constexpr (std::is_integral_v<T>) return static_cast<std::int64_t>(v);
      else if constexpr (std::is_floating_point_v<T>) return static_cast<double>(v);
      else return std::string(v);
    };
    d.set = [sec, mem](Scenario& s, const Value& v) {
      T& dst = s.*sec.*mem;
      if constexpr (std::is_same_v<T, bool>) dst = std::get<bool>(v);
      else if constexpr (std::is_integral_v<T>) dst = static_cast<T>(std::get<std::int64_t>(v));
      else if constexpr (std::is_floating_point_v<T>) dst = std::get<double>(v);
      else dst = std::get<std::string>(v);
    };
    params_.push_back(std::move(d));
  }
  const std::vector<ParamDesc>& params() const { return params_; }
  /// mark the last key added as quiet_at_default
  void quiet_at_default() { params_.back().quiet_at_default = true; }

 private:
  template <class T>
  static std::string type_name() {
    if constexpr (std::is_same_v<T, bool>) return "bool";
    else if constexpr (std::is_integral_v<T>) return "integer";
    else if constexpr (std::is_floating_point_v<T>) return "float";
    else return "string";
  }
  std::vector<ParamDesc> params_;
};

// one function per subsystem, each in its own params_*.cpp
void register_physics_params(ParamRegistry& r);
void register_cpg_params(ParamRegistry& r);
void register_locomotion_params(ParamRegistry& r);

const ParamRegistry& registry();
const ParamDesc* find_param(std::string_view key);

/// shortest text that reads back to the same double, always with a '.' or an exponent
std::string format_double(double v);

}  // namespace modloco::detail
