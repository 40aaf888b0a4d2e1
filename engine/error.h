// sgdb error type: the one error style of the public API.
//
// Every public function of sgdb reports failure by throwing sgdb::engine::Error
// (never by crashing, never by returning a half-built result).  Lower layers
// convert their native failures at the boundary: SQLite result codes in
// storage/, c10::Error in planner/, JSON parse errors in engine/grid_json.
//
// Each error carries a Code (for programs) and a message that names what is
// wrong and where (file, task, stage, node) for people.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace sgdb::engine {

enum class Code {
  kInvalidArgument,  // bad argument from the caller (unknown episode, bad flag ...)
  kNotFound,         // a named thing does not exist (file, episode, stage, node)
  kBadInput,         // malformed or inconsistent input data (JSON, dataset files)
  kPrecondition,     // a subtask's precondition fails in the current stage
  kSchema,           // database schema is newer/unknown, or a migration failed
  kStorage,          // SQLite reported an error (I/O, corruption, constraint ...)
  kReadOnly,         // the database cannot be written
  kFull,             // disk or database full
  kBusy,             // database locked by another writer past the busy timeout
  kModel,            // planner / model / checkpoint problem
  kTooLarge,         // over a stated limit (line length, nesting depth, rows, bytes,
                     // nodes, file size); the message names the limit and its flag
  kTimeout,          // ran past its time budget and was stopped (nothing written)
  kInternal,         // a bug in sgdb
};

std::string_view codeName(Code c);

class Error : public std::runtime_error {
 public:
  Error(Code code, const std::string& message) : std::runtime_error(message), code_(code) {}
  Code code() const noexcept { return code_; }

 private:
  Code code_;
};

}  // namespace sgdb::engine
