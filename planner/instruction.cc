#include "planner/instruction.h"

#include <algorithm>
#include <cctype>
#include <map>

#include "planner/text_encoder.h"

namespace sgdb::planner {

using engine::World;

namespace {

std::string trimmed(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\n\r");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\n\r");
  return std::string(s.substr(b, e - b + 1));
}

std::size_t tokenCount(std::string_view s) { return tokenize(s).size(); }

// Sentences: a '.', '!' or '?' followed by whitespace or the end closes one
// ("3.5" does not).
std::vector<std::string> sentences(std::string_view text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if ((c == '.' || c == '!' || c == '?') &&
        (i + 1 == text.size() || std::isspace(static_cast<unsigned char>(text[i + 1])))) {
      if (auto t = trimmed(text.substr(start, i + 1 - start)); !t.empty()) out.push_back(t);
      start = i + 1;
    }
  }
  if (auto t = trimmed(text.substr(start)); !t.empty()) out.push_back(t);
  return out;
}

// Clause connectives that start a new goal inside a sentence: ", " or "; "
// followed by one of these (lower case), which begins the next part.
constexpr std::string_view kConnectives[] = {
    "then ",           "and then ",    "next ",       "and next ",       "after that ",
    "afterwards ",     "and finally ", "finally ",    "lastly ",         "and lastly ",
    "and at the end ", "at the end ",  "in the end ", "and in the end ", "subsequently "};

std::vector<std::string> clauses(const std::string& sentence) {
  std::string lower = sentence;
  for (auto& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t i = 0; i + 2 < lower.size(); ++i) {
    if ((lower[i] != ',' && lower[i] != ';') || lower[i + 1] != ' ') continue;
    const std::string_view rest = std::string_view(lower).substr(i + 2);
    for (auto k : kConnectives)
      if (rest.substr(0, k.size()) == k) {
        if (auto t = trimmed(std::string_view(sentence).substr(start, i - start)); !t.empty())
          out.push_back(t + ".");
        start = i + 2;
        break;
      }
  }
  if (auto t = trimmed(std::string_view(sentence).substr(start)); !t.empty()) out.push_back(t);
  return out;
}

// Lower case, every non-alphanumeric a space, padded: " red mug " is then a
// whole-word match inside " bring the red mug ".
std::string padded(std::string_view s) {
  std::string out = " ";
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    out += std::isalnum(u) ? static_cast<char>(std::tolower(u)) : ' ';
  }
  return out + ' ';
}

}  // namespace

bool namesAnObject(std::string_view text, const engine::SceneGraph& scene) {
  const std::string t = padded(text);
  for (const auto& n : scene.nodes()) {
    if (n.blank() || n.label.empty() || n.type == "room") continue;
    if (t.find(padded(n.label)) != std::string::npos) return true;
  }
  return false;
}

std::vector<std::string> namedObjects(std::string_view text, const engine::SceneGraph& scene) {
  std::string t = padded(text);
  // Longest labels first; a match blanks its words out of `t`, so "table"
  // does not match again inside "kitchen table".
  std::vector<std::string> labels;
  std::set<std::string> seen;
  for (const auto& n : scene.nodes())
    if (!n.blank() && !n.label.empty() && n.type != "room" && n.type != "floor" &&
        seen.insert(n.label).second)
      labels.push_back(n.label);
  std::stable_sort(labels.begin(), labels.end(),
                   [](const std::string& a, const std::string& b) { return a.size() > b.size(); });
  std::vector<std::pair<std::size_t, std::string>> found;  // (first position, label)
  for (const auto& l : labels) {
    const std::string p = padded(l);
    std::size_t first = std::string::npos;
    for (auto at = t.find(p); at != std::string::npos; at = t.find(p, at + 1)) {
      if (first == std::string::npos) first = at;
      for (std::size_t i = at + 1; i + 1 < at + p.size(); ++i) t[i] = '#';
    }
    if (first != std::string::npos) found.emplace_back(first, l);
  }
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  for (auto& f : found) out.push_back(std::move(f.second));
  return out;
}

UntouchedObjects::UntouchedObjects(std::string_view instruction, const engine::SceneGraph& scene)
    : named_(namedObjects(instruction, scene)) {}

void UntouchedObjects::executed(const World& before, const engine::Subtask& s) {
  if (s.action == engine::Action::kFinish) return;
  touched_.insert(s.label);
  for (auto c = before.scene.containerOf(s.object); c; c = before.scene.containerOf(*c)) {
    const engine::Node* n = before.scene.findNode(*c);
    if (!n || n->type == "room" || n->type == "floor") break;
    touched_.insert(n->label);
  }
}

std::vector<std::string> UntouchedObjects::remaining() const {
  std::vector<std::string> out;
  for (const auto& label : named_)
    if (!touched_.count(label)) out.push_back(label);
  return out;
}

int UntouchedObjects::remainingCount() const {
  int n = 0;
  for (const auto& label : named_) n += touched_.count(label) ? 0 : 1;
  return n;
}

std::vector<std::string> splitInstruction(std::string_view text, int max_tokens) {
  if (static_cast<int>(tokenCount(text)) <= max_tokens) return {std::string(text)};
  std::vector<std::string> parts;
  for (auto& sentence : sentences(text)) {
    if (static_cast<int>(tokenCount(sentence)) <= max_tokens) {
      parts.push_back(std::move(sentence));
      continue;
    }
    for (auto& c : clauses(sentence)) parts.push_back(std::move(c));
  }
  if (parts.empty()) parts.emplace_back(text);
  return parts;
}

std::vector<std::string> partsToPlan(const std::vector<std::string>& parts,
                                     const engine::SceneGraph& scene) {
  // Leading parts that name nothing are a preamble ("I have some tasks for you.").
  std::size_t first = 0;
  while (first < parts.size() && !namesAnObject(parts[first], scene)) ++first;
  if (first == parts.size()) return parts;  // no part names an object: as split
  std::vector<std::string> out{parts[first]};
  for (std::size_t i = first + 1; i < parts.size(); ++i) {
    const std::string& p = parts[i];
    if (namesAnObject(p, scene)) {
      out.push_back(p);
      continue;
    }
    // A later part that names nothing ("then close it.") is the rest of the
    // part before it: a clause split ("..., then close it") is rejoined with
    // its comma, a sentence split with its full stop.
    std::string& prev = out.back();
    if (!p.empty() && std::islower(static_cast<unsigned char>(p[0])) && !prev.empty() &&
        prev.back() == '.')
      prev.back() = ',';
    prev += ' ' + p;
  }
  return out;
}

bool oneSlip(const std::string& a, const std::string& b) {
  if (a == b) return false;
  const std::size_t n = a.size(), m = b.size();
  if (n == m) {
    std::size_t i = 0;
    while (a[i] == b[i]) ++i;
    if (a.compare(i + 1, std::string::npos, b, i + 1, std::string::npos) == 0) return true;
    return i + 1 < n && a[i] == b[i + 1] && a[i + 1] == b[i] &&
           a.compare(i + 2, std::string::npos, b, i + 2, std::string::npos) == 0;
  }
  if (n + 1 != m && m + 1 != n) return false;
  const std::string& s = n < m ? a : b;  // the shorter
  const std::string& l = n < m ? b : a;
  std::size_t i = 0;
  while (i < s.size() && s[i] == l[i]) ++i;
  return s.compare(i, std::string::npos, l, i + 1, std::string::npos) == 0;
}

namespace {

// Whether `t` is the plural of `w` ("lamps", "boxes", "shelves", "berries").
bool isPlural(const std::string& t, const std::string& w) {
  if (w.size() < 3 || t.size() <= w.size()) return false;
  const std::string stem = w.substr(0, w.size() - 1);
  const bool vowel_y = std::string_view("aeiou").find(w[w.size() - 2]) != std::string_view::npos;
  if (w.ends_with("y") && !vowel_y) return t == stem + "ies";
  if (w.ends_with("f")) return t == stem + "ves" || t == w + "s";
  if (w.ends_with("s") || w.ends_with("x") || w.ends_with("ch") || w.ends_with("sh"))
    return t == w + "es";
  return t == w + "s";
}

}  // namespace

std::vector<LabelMention> findLabels(const std::vector<std::string>& tokens,
                                     const std::vector<std::vector<std::string>>& labels,
                                     const std::function<bool(const std::string&)>& known) {
  // Longest label first.
  std::vector<std::size_t> order(labels.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
    return labels[x].size() > labels[y].size();
  });
  // A last word that stands for one label alone.
  std::map<std::string, std::vector<std::size_t>> heads;
  std::set<std::string> whole;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i].empty()) continue;
    heads[labels[i].back()].push_back(i);
    if (labels[i].size() == 1) whole.insert(labels[i].front());
  }
  auto wordMatches = [&](const std::string& t, const std::string& w, bool fuzzy) {
    if (t == w) return true;
    return fuzzy && w.size() >= 4 && oneSlip(t, w) && !(known && known(t));
  };
  std::vector<LabelMention> out;
  for (int fuzzy = 0; fuzzy < 2; ++fuzzy) {
    std::vector<bool> taken(tokens.size(), false);
    for (const auto& m : out)
      for (std::size_t k = m.begin; k < m.end; ++k) taken[k] = true;
    for (std::size_t i = 0; i < tokens.size();) {
      bool hit = false;
      for (std::size_t li : order) {
        const auto& toks = labels[li];
        if (toks.empty() || i + toks.size() > tokens.size()) continue;
        bool ok = true, plural = false;
        for (std::size_t k = 0; k < toks.size() && ok; ++k) {
          plural = k + 1 == toks.size() && isPlural(tokens[i + k], toks[k]);
          ok = !taken[i + k] && (plural || wordMatches(tokens[i + k], toks[k], fuzzy == 1));
        }
        if (!ok) continue;
        out.push_back({li, i, i + toks.size(), plural});
        for (std::size_t k = i; k < i + toks.size(); ++k) taken[k] = true;
        i += toks.size();
        hit = true;
        break;
      }
      if (hit) continue;
      if (fuzzy == 1 && !taken[i] && !whole.count(tokens[i])) {
        const auto h = heads.find(tokens[i]);
        if (h != heads.end() && h->second.size() == 1 && labels[h->second.front()].size() > 1) {
          out.push_back({h->second.front(), i, i + 1, false});
          taken[i] = true;
        }
      }
      ++i;
    }
  }
  std::sort(out.begin(), out.end(),
            [](const LabelMention& x, const LabelMention& y) { return x.begin < y.begin; });
  return out;
}

}  // namespace sgdb::planner
