// Internal to planner/: not installed (public headers: cmake/SgdbInstall.cmake).
// The "torchscript" text encoder: a user's exported sentence encoder (e.g. INSTRUCTOR) in a
// TorchScript .pt file (torch-free header).
//
// Calling convention (methods of the saved module):
//   forward(self, text: str) -> Tuple[Tensor, Tensor]     required, one of two forms:
//       (words [T, D], sentence [D])  word-token embeddings and the sentence embedding, or
//   forward(self, text: str) -> Tensor
//       sentence [D] alone (or [1, D]); the encoding then has one word row equal to it, with
//       the token "<s>".
//   tokens(self, text: str) -> List[str]                  optional: the T token strings; without
//       it the tokens are planner::tokenize(text) when that gives T of them, else "<0>" ...
//   dim: int attribute, or dim(self) -> int               optional: D; without it D is found
//       by encoding "the robot" once at load.
// Tensors may have any floating dtype and device; they are converted to float32 on the CPU.
// The module runs in inference mode (no autograd), in evaluation mode, one call at a time.
//
// Exporting from Python, for instance:
//   class Enc(torch.nn.Module):
//       def forward(self, text: str) -> Tuple[torch.Tensor, torch.Tensor]: ...
//   torch.jit.script(Enc()).save("enc.pt")
// (a module that needs a Python tokenizer must do its tokenisation inside TorchScript).
#pragma once

#include <memory>
#include <string>

#include "planner/text_encoder.h"

namespace sgdb::planner {

class TorchScriptEncoder final : public TextEncoder {
 public:
  // Loads the module.  Throws engine::Error: kNotFound (no such file), kModel (not a TorchScript
  // archive, no forward method, or outputs that break the convention above; the message names
  // the file).
  static std::unique_ptr<TorchScriptEncoder> open(const std::string& path);
  ~TorchScriptEncoder() override;
  TorchScriptEncoder(const TorchScriptEncoder&) = delete;
  TorchScriptEncoder& operator=(const TorchScriptEncoder&) = delete;

  // "torchscript:<16 hex digits>": FNV-1a 64 over the file's 8-byte words (see
  // internal::fnv1a64Words), so a re-exported module gets a new id.
  std::string id() const override;
  int dim() const override;
  // Throws engine::Error(kModel) when the module fails or returns bad shapes for this text.
  TextEncoding encode(std::string_view text) const override;

  struct Impl;

 private:
  explicit TorchScriptEncoder(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace sgdb::planner
