// Internal to planner/: not installed (public headers: cmake/SgdbInstall.cmake).
// Reading a configuration (ModelConfig, TrainConfig) from JSON text, with
// the configs' one error style: engine::Error(kInvalidArgument) naming the config
// and the key.
//
//   readConfigObject(text, "model config", [&](const std::string& key, const ConfigJson& v) {
//     if (key == "d_model") { c.d_model = v.get<int>(); return true; }
//     return false;  // unknown key
//   });
#pragma once

#include <string>
#include <string_view>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/error.h"

namespace sgdb::planner::internal {

using ConfigJson = nlohmann::ordered_json;

// Calls `field(key, value)` for each key of the JSON object `j`, in order;
// `field` returns false for a key it does not know.
// Throws engine::Error(kInvalidArgument): "WHAT: not a JSON object", "WHAT: key
// 'K' has the wrong type: ..." (a nlohmann::json exception thrown by `field`),
// "WHAT: unknown key 'K'".  An engine::Error thrown by `field` passes through
// unchanged.
template <class Field>
void readConfigObject(const ConfigJson& j, std::string_view what, Field&& field) {
  using engine::Code;
  using engine::Error;
  if (!j.is_object())
    throw Error(Code::kInvalidArgument, fmt::format("{}: not a JSON object", what));
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    bool known = false;
    try {
      known = field(k, it.value());
    } catch (const ConfigJson::exception& e) {
      throw Error(Code::kInvalidArgument,
                  fmt::format("{}: key '{}' has the wrong type: {}", what, k, e.what()));
    }
    if (!known) throw Error(Code::kInvalidArgument, fmt::format("{}: unknown key '{}'", what, k));
  }
}

// The same for JSON text; also "WHAT: bad JSON: ..." when `text` does not parse.
template <class Field>
void readConfigObject(std::string_view text, std::string_view what, Field&& field) {
  ConfigJson j;
  try {
    j = ConfigJson::parse(text);
  } catch (const ConfigJson::exception& e) {
    throw engine::Error(engine::Code::kInvalidArgument,
                        fmt::format("{}: bad JSON: {}", what, e.what()));
  }
  readConfigObject(j, what, std::forward<Field>(field));
}

}  // namespace sgdb::planner::internal
