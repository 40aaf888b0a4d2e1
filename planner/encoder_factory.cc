// The one place that knows every text encoder kind: makeEncoder
// (planner/text_encoder.h) and its overload for a checkpoint's EncoderInfo
// (planner/checkpoint.h).
#include <memory>
#include <string>

#include "engine/error.h"
#include "planner/checkpoint.h"
#include "planner/glove.h"
#include "planner/hashing_encoder.h"
#include "planner/text_encoder.h"
#include "planner/torchscript_encoder.h"

namespace sgdb::planner {

using engine::Code;
using engine::Error;

std::unique_ptr<TextEncoder> makeEncoder(const EncoderOptions& opts) {
  if (opts.kind == "hashing") return std::make_unique<HashingEncoder>(opts.hashing_dim);
  if (opts.kind == "glove") return GloveEncoder::open(opts.path);
  if (opts.kind == "torchscript") {
    if (opts.path.empty())
      throw Error(
          Code::kInvalidArgument,
          "text encoder 'torchscript' needs the path of a .pt module (EncoderOptions::path)");
    return TorchScriptEncoder::open(opts.path);
  }
  throw Error(Code::kInvalidArgument, "unknown text encoder kind '" + opts.kind +
                                          "' (expected glove, hashing or torchscript)");
}

std::unique_ptr<TextEncoder> makeEncoder(EncoderInfo& info) {
  EncoderOptions eo;
  eo.kind = info.kind;
  eo.path = info.path;
  eo.hashing_dim = info.hashing_dim;
  auto enc = makeEncoder(eo);
  info.id = enc->id();
  info.dim = enc->dim();
  return enc;
}

}  // namespace sgdb::planner
