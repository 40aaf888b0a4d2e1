// Internal to datagen/: not installed (public headers: cmake/SgdbInstall.cmake).
// The realiser's template language.
//
//   {a|b|c}   one alternative, uniformly (an empty alternative is allowed)
//   @X        the referring expression of role X ('H': the held object's phrase)
//   @!X       the same, always with "the" (sentence starts)
//   ~X        a preposition fitting role X ("on"/"onto"/"at", or "in"/"into"/"inside")
//   #name     a macro (a named template, below)
//   %         the hole of a frame (the verb phrase it wraps)

#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include <fmt/format.h>

#include "engine/error.h"
#include "engine/rng.h"

namespace sgdb::datagen::tmpl {

using engine::Code;
using engine::Error;
using engine::Rng;

struct GNode {
  enum Kind { kText, kSeq, kAlt, kRole, kMacro, kPrep, kHole } kind = kSeq;
  std::string text;
  char role = 0;
  bool force_article = false;
  std::vector<GNode> kids;
};

// Parses one template.  Throws Error(kInternal) naming the template and the
// position of a syntax error (templates are the project's own text).
GNode parse(std::string_view text);

using Macros = std::unordered_map<std::string, GNode>;

struct Expander {
  const Macros& macros;
  Rng& rng;
  std::function<std::string(char, bool)> role;  // (role, force_article) -> text
  std::function<std::string(char)> prep;
  const std::string* hole = nullptr;

  void run(const GNode& n, std::string& out) {
    switch (n.kind) {
      case GNode::kText:
        out += n.text;
        break;
      case GNode::kSeq:
        for (const auto& k : n.kids) run(k, out);
        break;
      case GNode::kAlt:
        run(n.kids[rng.below(n.kids.size())], out);
        break;
      case GNode::kRole:
        out += role(n.role, n.force_article);
        break;
      case GNode::kPrep:
        out += prep(n.role);
        break;
      case GNode::kMacro: {
        auto it = macros.find(n.text);
        if (it == macros.end())
          throw Error(Code::kInternal, fmt::format("realiser: unknown macro #{}", n.text));
        run(it->second, out);
        break;
      }
      case GNode::kHole:
        if (hole) out += *hole;
        break;
    }
  }
  std::string operator()(const GNode& n) {
    std::string s;
    run(n, s);
    return s;
  }
};

// The roles (and preposition roles) a template uses, macros followed.
void collectRoles(const GNode& n, std::unordered_set<char>& out, const Macros& macros,
                  int depth = 0);

// Spaces, punctuation and capitals of an expanded text.
std::string tidy(std::string s);

}  // namespace sgdb::datagen::tmpl
