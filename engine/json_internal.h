// Internal to engine/: not installed (public headers: cmake/SgdbInstall.cmake).
// Reading JSON input whose errors
// name their source, shared by the GRID and the Spark-DSG readers.
#pragma once

#include <string>
#include <string_view>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/error.h"

namespace sgdb::engine::json_input {

// Error(kBadInput) "<where>: <what>".
[[noreturn]] inline void bad(std::string_view where, const std::string& what) {
  throw Error(Code::kBadInput, fmt::format("{}: {}", where, what));
}

// Parses `text`; malformed JSON is Error(kBadInput) naming `where` (and the byte).
inline nlohmann::json parseJson(std::string_view text, std::string_view where) {
  try {
    return nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    bad(where, fmt::format("malformed JSON at byte {}: {}", e.byte, e.what()));
  } catch (const nlohmann::json::exception& e) {  // e.g. out_of_range 406: a number too large
    bad(where, fmt::format("malformed JSON: {}", e.what()));
  }
}

}  // namespace sgdb::engine::json_input
