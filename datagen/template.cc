#include "datagen/template.h"

#include <cctype>

namespace sgdb::datagen::tmpl {

namespace {

class Parser {
 public:
  explicit Parser(std::string_view s) : s_(s) {}
  GNode parse() {
    GNode n = seq(false);
    if (pos_ != s_.size()) fail("unexpected '}' or '|'");
    return n;
  }

 private:
  [[noreturn]] void fail(std::string_view why) const {
    throw Error(Code::kInternal, fmt::format("realiser template \"{}\" at {}: {}", s_, pos_, why));
  }
  GNode seq(bool in_alt) {
    GNode n;
    n.kind = GNode::kSeq;
    std::string text;
    auto flush = [&] {
      if (!text.empty()) {
        GNode t;
        t.kind = GNode::kText;
        t.text = std::move(text);
        n.kids.push_back(std::move(t));
        text.clear();
      }
    };
    while (pos_ < s_.size()) {
      char c = s_[pos_];
      if (c == '|' || c == '}') {
        if (!in_alt) fail("stray '|' or '}'");
        break;
      }
      if (c == '{') {
        flush();
        ++pos_;
        GNode alt;
        alt.kind = GNode::kAlt;
        for (;;) {
          alt.kids.push_back(seq(true));
          if (pos_ >= s_.size()) fail("unclosed '{'");
          if (s_[pos_++] == '}') break;
        }
        n.kids.push_back(std::move(alt));
      } else if (c == '@' || c == '~') {
        flush();
        ++pos_;
        GNode r;
        r.kind = c == '@' ? GNode::kRole : GNode::kPrep;
        if (c == '@' && pos_ < s_.size() && s_[pos_] == '!') {
          r.force_article = true;
          ++pos_;
        }
        if (pos_ >= s_.size() || !std::isupper(static_cast<unsigned char>(s_[pos_])))
          fail("a role letter must follow @ or ~");
        r.role = s_[pos_++];
        n.kids.push_back(std::move(r));
      } else if (c == '#') {
        flush();
        ++pos_;
        GNode m;
        m.kind = GNode::kMacro;
        while (pos_ < s_.size() &&
               (std::islower(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_'))
          m.text += s_[pos_++];
        if (m.text.empty()) fail("a macro name must follow #");
        n.kids.push_back(std::move(m));
      } else if (c == '%') {
        flush();
        ++pos_;
        GNode h;
        h.kind = GNode::kHole;
        n.kids.push_back(std::move(h));
      } else {
        text += c;
        ++pos_;
      }
    }
    flush();
    return n;
  }
  std::string_view s_;
  std::size_t pos_ = 0;
};

}  // namespace

GNode parse(std::string_view text) { return Parser(text).parse(); }

void collectRoles(const GNode& n, std::unordered_set<char>& out, const Macros& macros, int depth) {
  if (depth > 16) return;
  if (n.kind == GNode::kRole || n.kind == GNode::kPrep) out.insert(n.role);
  if (n.kind == GNode::kMacro) {
    auto it = macros.find(n.text);
    if (it != macros.end()) collectRoles(it->second, out, macros, depth + 1);
  }
  for (const auto& k : n.kids) collectRoles(k, out, macros, depth + 1);
}

std::string tidy(std::string s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    if (c == ' ' && (o.empty() || o.back() == ' ')) continue;
    if ((c == ',' || c == '.' || c == '?' || c == ';' || c == ':') && !o.empty() && o.back() == ' ')
      o.pop_back();
    if (c == ',' && !o.empty() && (o.back() == ',' || o.back() == '.' || o.back() == '?')) continue;
    if ((c == '.' || c == '?') && !o.empty() &&
        (o.back() == '.' || o.back() == '?' || o.back() == ',')) {
      if (o.back() == ',') o.back() = c;
      continue;
    }
    o += c;
  }
  while (!o.empty() && o.back() == ' ') o.pop_back();
  bool cap = true;
  for (std::size_t i = 0; i < o.size(); ++i) {
    unsigned char c = o[i];
    if (cap && std::isalpha(c)) {
      o[i] = static_cast<char>(std::toupper(c));
      cap = false;
    } else if (c == '.' || c == '?' || c == '!') {
      cap = true;
    } else if (std::isalnum(c)) {
      cap = false;
    }
  }
  return o;
}

}  // namespace sgdb::datagen::tmpl
