// The TorchScript encoder: tiny modules this test builds and saves itself, loaded back through
// makeEncoder; broken modules give typed errors.
#include <fstream>
#include <string>
#include <vector>

#include <torch/script.h>

#include <doctest/doctest.h>

#include "engine/error.h"
#include "planner/text_encoder.h"
#include "planner/torchscript_encoder.h"
#include "tests/test_util.h"

namespace sgdb::planner {
namespace {

using engine::Code;

// Word row i of "a b c": [len(token), i, 1, 0]; sentence = mean of the rows.
const char* kTupleModule = R"(
def forward(self, text: str) -> Tuple[Tensor, Tensor]:
    toks = text.lower().split()
    rows = torch.zeros([len(toks), 4])
    for i in range(len(toks)):
        rows[i, 0] = float(len(toks[i]))
        rows[i, 1] = float(i)
        rows[i, 2] = 1.0
    if len(toks) == 0:
        return rows, torch.zeros([4])
    return rows, rows.mean(0)

def tokens(self, text: str) -> List[str]:
    return text.lower().split()
)";

// Sentence only, in float64, width 3, no tokens() and no dim.
const char* kSentenceModule = R"(
def forward(self, text: str) -> Tensor:
    return torch.tensor([float(len(text)), 1.0, -2.0]).double()
)";

std::string save(const testing::TempDir& dir, const std::string& name, const std::string& src,
                 int dim_attr = 0) {
  torch::jit::Module m("TinyEncoder");
  if (dim_attr > 0) m.register_attribute("dim", c10::IntType::get(), dim_attr);
  m.define(src);
  const std::string path = (dir / name).string();
  m.save(path);
  return path;
}

Code codeOf(const std::function<void()>& f, std::string* msg = nullptr) {
  try {
    f();
  } catch (const engine::Error& e) {
    if (msg) *msg = e.what();
    return e.code();
  }
  FAIL("no engine::Error thrown");
  return Code::kInternal;
}

TEST_CASE("torchscript encoder: words + sentence + tokens through makeEncoder") {
  testing::TempDir dir;
  const std::string path = save(dir, "tiny.pt", kTupleModule, 4);
  EncoderOptions o;
  o.kind = "torchscript";
  o.path = path;
  auto enc = makeEncoder(o);
  CHECK(enc->dim() == 4);
  CHECK(enc->id().rfind("torchscript:", 0) == 0);
  auto e = enc->encode("Pick UP  apple");
  CHECK(e.tokens == std::vector<std::string>{"pick", "up", "apple"});
  CHECK(e.words == std::vector<float>{4, 0, 1, 0, 2, 1, 1, 0, 5, 2, 1, 0});
  REQUIRE(e.sentence.size() == 4);
  CHECK(e.sentence[0] == doctest::Approx(11.0 / 3));
  CHECK(e.sentence[1] == doctest::Approx(1.0));
  CHECK(e.sentence[2] == doctest::Approx(1.0));
  CHECK(enc->encodeSentence("Pick UP  apple") == e.sentence);
  auto empty = enc->encode("");
  CHECK(empty.tokens.empty());
  CHECK(empty.words.empty());
  CHECK(empty.sentence == std::vector<float>(4, 0.0f));
  // Same file -> same id; another module -> another id.
  CHECK(makeEncoder(o)->id() == enc->id());
  o.path = save(dir, "sent.pt", kSentenceModule);
  CHECK(makeEncoder(o)->id() != enc->id());
}

TEST_CASE("torchscript encoder: sentence-only module, width found by a probe") {
  testing::TempDir dir;
  EncoderOptions o;
  o.kind = "torchscript";
  o.path = save(dir, "sent.pt", kSentenceModule);
  auto enc = makeEncoder(o);
  CHECK(enc->dim() == 3);
  auto e = enc->encode("hello");
  CHECK(e.tokens == std::vector<std::string>{"<s>"});
  CHECK(e.sentence == std::vector<float>{5, 1, -2});
  CHECK(e.words == e.sentence);
}

TEST_CASE("torchscript encoder: tokens from tokenize() or placeholders without tokens()") {
  testing::TempDir dir;
  EncoderOptions o;
  o.kind = "torchscript";
  o.path = save(dir, "split.pt", R"(
def forward(self, text: str) -> Tuple[Tensor, Tensor]:
    n = len(text.split())
    return torch.ones([n, 2]), torch.ones([2])
)");
  auto enc = makeEncoder(o);
  CHECK(enc->encode("red apple").tokens == std::vector<std::string>{"red", "apple"});
  // tokenize() gives 4 tokens ("it" "'s" "red" "."), the module 2 rows.
  CHECK(enc->encode("it's red.").tokens == std::vector<std::string>{"<0>", "<1>"});
}

TEST_CASE("torchscript encoder: missing, broken and non-conforming modules") {
  testing::TempDir dir;
  EncoderOptions o;
  o.kind = "torchscript";
  CHECK(codeOf([&] { makeEncoder(o); }) == Code::kInvalidArgument);  // no path
  o.path = (dir / "none.pt").string();
  CHECK(codeOf([&] { makeEncoder(o); }) == Code::kNotFound);

  o.path = (dir / "garbage.pt").string();
  {
    std::ofstream f(o.path, std::ios::binary);
    f << "this is not a zip archive";
  }
  std::string msg;
  CHECK(codeOf([&] { makeEncoder(o); }, &msg) == Code::kModel);
  CHECK(msg.find(o.path) != std::string::npos);

  o.path = save(dir, "str.pt", "def forward(self, text: str) -> str:\n    return text\n");
  CHECK(codeOf([&] { makeEncoder(o); }, &msg) == Code::kModel);
  CHECK(msg.find("str.pt") != std::string::npos);

  o.path = save(dir, "shape.pt", R"(
def forward(self, text: str) -> Tuple[Tensor, Tensor]:
    return torch.ones([2, 3]), torch.ones([4])
)");
  CHECK(codeOf([&] { makeEncoder(o); }) == Code::kModel);

  o.path = save(dir, "dim.pt", kTupleModule, 7);  // says 7, returns 4
  CHECK(codeOf([&] { makeEncoder(o); }) == Code::kModel);

  // Fails only on some inputs: a TorchScript runtime error becomes kModel at encode time.
  o.path = save(dir, "raise.pt", R"(
def forward(self, text: str) -> Tensor:
    if text == "boom":
        return torch.ones([2]).reshape([3])
    return torch.ones([2])
)");
  auto enc = makeEncoder(o);
  CHECK(enc->encode("fine").sentence == std::vector<float>{1, 1});
  CHECK(codeOf([&] { enc->encode("boom"); }, &msg) == Code::kModel);
  CHECK(msg.find("raise.pt") != std::string::npos);
}

}  // namespace
}  // namespace sgdb::planner
