// Internal to datagen/: not installed (public headers: cmake/SgdbInstall.cmake).
// The realiser's grammar, the
// templates of every task kind and sentence frame, parsed once.
#pragma once

#include <string>
#include <unordered_map>
#include <vector>

#include "datagen/template.h"

namespace sgdb::datagen {

using tmpl::GNode;
using tmpl::Macros;

struct Grammar {
  Macros macros;
  struct Kind {
    double p_full = 0;
    std::vector<GNode> vp, ger, full;
    std::vector<GNode> from;         // verb phrases naming role S (kFromTemplates)
    std::vector<GNode> terse;        // whole terse instructions (kTerseTemplates)
    std::vector<GNode> people;       // verb phrases as people say them (kPeople*)
    std::vector<GNode> people_from;  // ... naming role S, with one verb (kPeopleFrom)
    std::vector<GNode> then_goto;    // a delivery then a go-to, as people say it (kPeopleThenGoto)
    // A long task's deliveries as people list them (kListed): the first, the rest.
    std::vector<GNode> listed_first, listed_next;
  };
  std::unordered_map<std::string, Kind> kinds;  // by task kind
  std::vector<std::string> kind_names;          // the task kinds, in the tables' order
  // Sentence frames around a verb phrase, and the long tasks' preambles and
  // step connectives.
  std::vector<GNode> imperative, imperative_help, question, declarative, gerund, preamble;
  GNode first, next, last;
};

// The grammar, parsed on first use.  Throws Error(kInternal) for a broken
// template (a bug).
const Grammar& grammar();

}  // namespace sgdb::datagen
