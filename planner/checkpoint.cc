#include "planner/checkpoint.h"

#include <fmt/format.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/types.h"

namespace sgdb::planner {
namespace {

using engine::Code;
using engine::Error;
using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

std::string metaJson(const CheckpointMeta& m) {
  json j;
  j["model_config"] = json::parse(m.model.toJson());
  j["train_config"] = json::parse(m.train_config_json);
  j["encoder"] = {{"kind", m.encoder.kind},
                  {"id", m.encoder.id},
                  {"dim", m.encoder.dim},
                  {"path", m.encoder.path},
                  {"hashing_dim", m.encoder.hashing_dim}};
  j["actions"] = m.actions;
  j["epoch"] = m.epoch;
  j["step"] = m.step;
  j["val_subtask_acc"] = m.val_subtask_acc;
  j["created_by"] = m.created_by;
  return j.dump();
}

CheckpointMeta parseMeta(const std::string& text, int version, const fs::path& where) {
  CheckpointMeta m;
  m.format_version = version;
  try {
    json j = json::parse(text);
    m.model = ModelConfig::fromJson(j.at("model_config").dump());
    m.train_config_json = j.value("train_config", json::object()).dump();
    const auto& e = j.at("encoder");
    m.encoder.kind = e.at("kind").get<std::string>();
    m.encoder.id = e.value("id", "");
    m.encoder.dim = e.at("dim").get<int>();
    m.encoder.path = e.value("path", "");
    m.encoder.hashing_dim = e.value("hashing_dim", 100);
    m.actions = j.at("actions").get<std::vector<std::string>>();
    m.epoch = j.value("epoch", 0);
    m.step = j.value("step", 0);
    m.val_subtask_acc = j.value("val_subtask_acc", -1.0);
    m.created_by = j.value("created_by", "");
  } catch (const json::exception& e) {
    throw Error(Code::kModel,
                fmt::format("{}: bad checkpoint metadata: {}", where.string(), e.what()));
  } catch (const Error& e) {
    throw Error(Code::kModel, fmt::format("{}: {}", where.string(), e.what()));
  }
  if (m.actions != actionVocabulary())
    throw Error(Code::kModel, fmt::format("{}: the checkpoint's action vocabulary ({} actions) "
                                          "differs from this build's",
                                          where.string(), m.actions.size()));
  if (m.model.num_actions != static_cast<std::int64_t>(m.actions.size()))
    throw Error(Code::kModel, fmt::format("{}: num_actions {} but {} action names", where.string(),
                                          m.model.num_actions, m.actions.size()));
  return m;
}

torch::serialize::InputArchive openArchive(const fs::path& path, CheckpointMeta& meta) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw Error(Code::kNotFound, fmt::format("model checkpoint not found: {}", path.string()));
  torch::serialize::InputArchive ar;
  try {
    ar.load_from(path.string());
  } catch (const c10::Error& e) {
    throw Error(Code::kModel, fmt::format("{}: not a readable checkpoint: {}", path.string(),
                                          e.what_without_backtrace()));
  }
  c10::IValue format, version, text;
  try {
    if (!ar.try_read("sgdb_format", format) || !format.isString() ||
        format.toStringRef() != kCheckpointFormat)
      throw Error(Code::kModel, fmt::format("{}: not an sgdb GRID checkpoint", path.string()));
    if (!ar.try_read("sgdb_format_version", version) || !version.isInt())
      throw Error(Code::kModel, fmt::format("{}: checkpoint has no format version", path.string()));
    if (version.toInt() < 1 || version.toInt() > kCheckpointFormatVersion)
      throw Error(Code::kModel,
                  fmt::format("{}: checkpoint format version {} is not supported (this build "
                              "reads 1..{})",
                              path.string(), version.toInt(), kCheckpointFormatVersion));
    if (!ar.try_read("sgdb_meta", text) || !text.isString())
      throw Error(Code::kModel, fmt::format("{}: checkpoint has no metadata", path.string()));
  } catch (const c10::Error& e) {
    throw Error(Code::kModel, fmt::format("{}: {}", path.string(), e.what_without_backtrace()));
  }
  meta = parseMeta(text.toStringRef(), static_cast<int>(version.toInt()), path);
  return ar;
}

}  // namespace

std::vector<std::string> actionVocabulary() {
  std::vector<std::string> v;
  for (int i = 0; i < engine::kActionCount; ++i)
    v.emplace_back(engine::actionName(static_cast<engine::Action>(i)));
  return v;
}

void saveCheckpoint(const fs::path& path, GridNet& net, torch::optim::Optimizer* optimizer,
                    const CheckpointMeta& meta) {
  const fs::path tmp = path.string() + fmt::format(".tmp{}", ::getpid());
  try {
    torch::serialize::OutputArchive ar;
    ar.write("sgdb_format", c10::IValue(std::string(kCheckpointFormat)));
    ar.write("sgdb_format_version",
             c10::IValue(static_cast<std::int64_t>(kCheckpointFormatVersion)));
    ar.write("sgdb_meta", c10::IValue(metaJson(meta)));
    torch::serialize::OutputArchive model_ar;
    net->save(model_ar);
    ar.write("model", model_ar);
    if (optimizer) {
      torch::serialize::OutputArchive opt_ar;
      optimizer->save(opt_ar);
      ar.write("optimizer", opt_ar);
    }
    if (path.has_parent_path()) fs::create_directories(path.parent_path());
    ar.save_to(tmp.string());
    fs::rename(tmp, path);
  } catch (const c10::Error& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw Error(Code::kModel, fmt::format("{}: cannot write checkpoint: {}", path.string(),
                                          e.what_without_backtrace()));
  } catch (const fs::filesystem_error& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw Error(Code::kModel,
                fmt::format("{}: cannot write checkpoint: {}", path.string(), e.what()));
  }
}

CheckpointMeta readCheckpointMeta(const fs::path& path) {
  CheckpointMeta meta;
  openArchive(path, meta);
  return meta;
}

void loadCheckpointInto(const fs::path& path, GridNet& net, torch::optim::Optimizer* optimizer,
                        CheckpointMeta* meta_out) {
  CheckpointMeta meta;
  auto ar = openArchive(path, meta);
  try {
    torch::serialize::InputArchive model_ar;
    ar.read("model", model_ar);
    net->load(model_ar);
    if (optimizer) {
      torch::serialize::InputArchive opt_ar;
      if (ar.try_read("optimizer", opt_ar)) optimizer->load(opt_ar);
    }
  } catch (const c10::Error& e) {
    throw Error(Code::kModel, fmt::format("{}: weights do not fit the stored configuration: {}",
                                          path.string(), e.what_without_backtrace()));
  }
  if (meta_out) *meta_out = std::move(meta);
}

GridNet loadCheckpoint(const fs::path& path, CheckpointMeta* meta_out) {
  CheckpointMeta meta = readCheckpointMeta(path);
  GridNet net(meta.model);
  loadCheckpointInto(path, net, nullptr, nullptr);
  net->eval();
  if (meta_out) *meta_out = std::move(meta);
  return net;
}

}  // namespace sgdb::planner
