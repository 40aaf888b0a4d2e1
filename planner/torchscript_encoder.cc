#include "planner/torchscript_encoder.h"

#include <torch/script.h>

#include <filesystem>
#include <fstream>
#include <mutex>

#include "engine/error.h"
#include "planner/encoder_internal.h"

namespace sgdb::planner {
namespace {

using engine::Code;
using engine::Error;

// FNV-1a 64 (8-byte-word form) of a file's bytes, read in 1 MiB chunks.
std::uint64_t fileHash(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(Code::kNotFound, "TorchScript encoder: cannot read " + path);
  std::vector<char> buf(1 << 20);
  std::uint64_t h = internal::kFnvOffset;
  while (f) {
    f.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    auto n = static_cast<std::uint64_t>(f.gcount());
    h = internal::fnv1a64Words(reinterpret_cast<const unsigned char*>(buf.data()), n, h);
  }
  return h;
}

std::string what(const c10::Error& e) { return e.what_without_backtrace(); }

}  // namespace

struct TorchScriptEncoder::Impl {
  std::string path;
  std::string id;
  int dim = 0;
  bool has_tokens = false;
  mutable std::mutex mu;
  mutable torch::jit::Module module;

  [[noreturn]] void fail(const std::string& msg) const {
    throw Error(Code::kModel, "TorchScript encoder " + path + ": " + msg);
  }

  // Runs the module on text.  REQUIRES: mu held.
  TextEncoding run(std::string_view text, int expect_dim) const {
    c10::InferenceMode guard;
    torch::Tensor words, sentence;
    std::vector<std::string> tokens;
    try {
      c10::IValue out = module.forward({c10::IValue(std::string(text))});
      if (out.isTuple()) {
        const auto& el = out.toTupleRef().elements();
        if (el.size() != 2 || !el[0].isTensor() || !el[1].isTensor())
          fail("forward must return (Tensor words [T, D], Tensor sentence [D]) or a Tensor");
        words = el[0].toTensor();
        sentence = el[1].toTensor();
      } else if (out.isTensor()) {
        sentence = out.toTensor();
      } else {
        fail("forward returned " + out.tagKind() + ", expected a Tensor or a tuple of two");
      }
      if (!sentence.is_floating_point() || (words.defined() && !words.is_floating_point()))
        fail("forward must return floating-point tensors");
      if (sentence.dim() == 2 && sentence.size(0) == 1) sentence = sentence.reshape({-1});
      if (sentence.dim() != 1 || sentence.size(0) < 1)
        fail("the sentence embedding must have shape [D], got " + c10::str(sentence.sizes()));
      const auto d = sentence.size(0);
      if (words.defined() && (words.dim() != 2 || words.size(1) != d))
        fail("the word embeddings must have shape [T, " + std::to_string(d) + "], got " +
             c10::str(words.sizes()));
      if (expect_dim > 0 && d != expect_dim)
        fail("width " + std::to_string(d) + " differs from dim " + std::to_string(expect_dim));
      sentence = sentence.to(torch::kCPU, torch::kFloat).contiguous();
      if (!words.defined()) {
        words = sentence.reshape({1, d});
        tokens = {"<s>"};
      } else {
        words = words.to(torch::kCPU, torch::kFloat).contiguous();
        const auto t = static_cast<std::size_t>(words.size(0));
        if (has_tokens) {
          c10::IValue tv = module.get_method("tokens")({c10::IValue(std::string(text))});
          if (!tv.isList()) fail("tokens() must return List[str]");
          for (const auto& x : tv.toListRef()) {
            if (!x.isString()) fail("tokens() must return List[str]");
            tokens.push_back(x.toStringRef());
          }
          if (tokens.size() != t)
            fail("tokens() gave " + std::to_string(tokens.size()) + " tokens but forward gave " +
                 std::to_string(t) + " word rows");
        } else {
          tokens = tokenize(text);
          if (tokens.size() != t) {
            tokens.clear();
            for (std::size_t i = 0; i < t; ++i) tokens.push_back("<" + std::to_string(i) + ">");
          }
        }
      }
    } catch (const engine::Error&) {
      throw;
    } catch (const c10::Error& e) {
      fail("encoding failed: " + what(e));
    } catch (const std::exception& e) {  // the interpreter's own errors (torch::jit::JITException)
      fail(std::string("encoding failed: ") + e.what());
    }
    TextEncoding e;
    e.tokens = std::move(tokens);
    const float* w = words.data_ptr<float>();
    e.words.assign(w, w + words.numel());
    const float* s = sentence.data_ptr<float>();
    e.sentence.assign(s, s + sentence.numel());
    return e;
  }
};

std::unique_ptr<TorchScriptEncoder> TorchScriptEncoder::open(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(Code::kNotFound, "TorchScript encoder: no such file: " + path);
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->id = "torchscript:" + internal::hex64(fileHash(path));
  try {
    impl->module = torch::jit::load(path, torch::kCPU);
  } catch (const c10::Error& e) {
    impl->fail("not a loadable TorchScript module: " + what(e));
  } catch (const std::exception& e) {
    impl->fail(std::string("not a loadable TorchScript module: ") + e.what());
  }
  try {
    impl->module.eval();
    if (!impl->module.find_method("forward")) impl->fail("the module has no forward(text: str)");
    impl->has_tokens = impl->module.find_method("tokens").has_value();
    if (impl->module.hasattr("dim")) {
      c10::IValue d = impl->module.attr("dim");
      if (!d.isInt()) impl->fail("attribute 'dim' must be an int");
      if (d.toInt() < 1) impl->fail("attribute 'dim' must be positive");
      impl->dim = static_cast<int>(d.toInt());
    } else if (auto m = impl->module.find_method("dim")) {
      c10::IValue d = (*m)({});
      if (!d.isInt() || d.toInt() < 1) impl->fail("dim() must return a positive int");
      impl->dim = static_cast<int>(d.toInt());
    }
  } catch (const engine::Error&) {
    throw;
  } catch (const c10::Error& e) {
    impl->fail(what(e));
  } catch (const std::exception& e) {
    impl->fail(e.what());
  }
  if (impl->dim < 0 || impl->dim > 1 << 20) impl->fail("dim must be positive");
  {
    // Probe once: checks the calling convention, and gives D when the module does not say.
    std::lock_guard<std::mutex> lk(impl->mu);
    impl->dim = static_cast<int>(impl->run("the robot", impl->dim).sentence.size());
  }
  return std::unique_ptr<TorchScriptEncoder>(new TorchScriptEncoder(std::move(impl)));
}

TorchScriptEncoder::TorchScriptEncoder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
TorchScriptEncoder::~TorchScriptEncoder() = default;

std::string TorchScriptEncoder::id() const { return impl_->id; }
int TorchScriptEncoder::dim() const { return impl_->dim; }

TextEncoding TorchScriptEncoder::encode(std::string_view text) const {
  std::lock_guard<std::mutex> lk(impl_->mu);
  return impl_->run(text, impl_->dim);
}

}  // namespace sgdb::planner
