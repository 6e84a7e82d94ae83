// ModelConfig (JSON/YAML), MakeModel and checkpoints (model.h).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/bounds.h"
#include "core/error.h"
#include "core/file_io.h"
#include "core/yaml_json.h"
#include "learning/cvae.h"
#include "learning/graph_model.h"
#include "learning/model.h"
#include "learning/pointnet_model.h"

namespace wts::learning {

namespace {
constexpr const char* kCheckpointFormat = "wts-checkpoint-1";

// A JSON integer as an int, range-checked before narrowing (4294967303 is refused, not read as 7); the
// sizes' own bounds are ValidateConfig's.
int AsInt(const nlohmann::json& v, const std::string& what) {
  return CheckedInteger<int>(v, std::numeric_limits<int>::min(), std::numeric_limits<int>::max(), what);
}
}  // namespace

nlohmann::json ModelConfig::ToJson() const {
  return {{"architecture", architecture},   {"preset", preset},           {"dof", dof},
          {"num_keypoints", num_keypoints}, {"robot_nodes", robot_nodes}, {"overrides", overrides}};
}

ModelConfig ModelConfig::FromJson(const nlohmann::json& j) {
  if (!j.is_object()) throw InputError("model config: expected an object");
  ModelConfig c;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    const nlohmann::json& v = it.value();
    auto need = [&](bool ok, const char* what) {
      if (!ok) throw InputError("model config: field " + k + " must be " + what + ", got " + v.dump());
    };
    if (k == "architecture") {
      need(v.is_string(), "a string");
      c.architecture = v.get<std::string>();
    } else if (k == "preset") {
      need(v.is_string(), "a string");
      c.preset = v.get<std::string>();
    } else if (k == "dof") {
      need(v.is_number_integer(), "an integer");
      c.dof = AsInt(v, "model config: dof");
    } else if (k == "num_keypoints") {
      need(v.is_number_integer(), "an integer");
      c.num_keypoints = AsInt(v, "model config: num_keypoints");
    } else if (k == "robot_nodes") {
      need(v.is_array(), "an array of integers");
      c.robot_nodes.clear();
      for (const auto& e : v) {
        need(e.is_number_integer(), "an array of integers");
        c.robot_nodes.push_back(AsInt(e, "model config: robot_nodes entry"));
      }
    } else if (k == "overrides") {
      need(v.is_object() || v.is_null(), "an object");
      c.overrides = v.is_null() ? nlohmann::json::object() : v;
    } else {
      throw InputError("model config: unknown field \"" + k +
                       "\" (expected architecture, preset, dof, num_keypoints, robot_nodes, overrides)");
    }
  }
  ValidateConfig(c);
  return c;
}

ModelConfig ModelConfig::FromYamlFile(const std::string& path) {
  nlohmann::json j;
  try {
    j = ReadYamlAsJson(path);
  } catch (const IoError& e) {
    throw IoError(std::string("cannot read model config: ") + e.what());
  } catch (const InputError& e) {
    throw InputError(std::string("cannot read model config: ") + e.what());
  }
  try {
    return FromJson(j);
  } catch (const std::exception& e) {
    throw InputError(path + ": " + e.what());
  }
}

template <typename T>
std::unique_ptr<AffordanceModel<T>> MakeModel(const ModelConfig& config, unsigned long long seed) {
  ValidateConfig(config);
  if (config.architecture == "cvae")
    throw InputError(
        "model config: cvae is the generative model (learning/cvae.h CvaeModel), not an "
        "affordance model");
  if (config.architecture == "graph" || config.architecture == "graph-eef") {
    return std::make_unique<GraphModel<T>>(config, seed);
  }
  return std::make_unique<PointNetModel<T>>(config, seed);
}
template std::unique_ptr<AffordanceModel<float>> MakeModel<float>(const ModelConfig&, unsigned long long);
template std::unique_ptr<AffordanceModel<double>> MakeModel<double>(const ModelConfig&, unsigned long long);

namespace {
nlohmann::json ParameterTable(const ParameterStore<float>& store) {
  nlohmann::json a = nlohmann::json::array();
  for (const ParameterSpec& s : store.specs()) {
    nlohmann::json shape =
        s.vector ? nlohmann::json::array({s.rows}) : nlohmann::json::array({s.rows, s.cols});
    a.push_back({{"name", s.name}, {"shape", shape}});
  }
  return a;
}
}  // namespace

namespace {
// The checkpoint file: the header line, then the float32 values; atomic (core/file_io.h).
void WriteCheckpointFile(const std::string& path, const ModelConfig& config,
                         const ParameterStore<float>& store, const nlohmann::json& extra) {
  const Eigen::Map<const VectorX<float>> values(store.data(), static_cast<Eigen::Index>(store.size()));
  if (!values.allFinite()) throw InputError(path + ": refusing to save non-finite parameters");
  nlohmann::json header = {
      {"format", kCheckpointFormat}, {"config", config.ToJson()}, {"parameters", ParameterTable(store)},
      {"num_values", values.size()}, {"dtype", "float32-le"},     {"extra", extra}};
  WriteAtomicWith(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(path + ": cannot write checkpoint (" + tmp.string() + ")");
    out << header.dump() << "\n";
    out.write(reinterpret_cast<const char*>(values.data()),
              static_cast<std::streamsize>(values.size() * sizeof(float)));
    out.close();
    if (!out) throw IoError(path + ": checkpoint write failed");
  });
}
}  // namespace

void SaveCheckpoint(const std::string& path, const AffordanceModel<float>& model,
                    const nlohmann::json& extra) {
  const auto* base = dynamic_cast<const ModelBase<float>*>(&model);
  if (base == nullptr) throw InternalError(path + ": cannot checkpoint a model not made by MakeModel");
  WriteCheckpointFile(path, model.config(), base->store(), extra);
}

void SaveCvae(const std::string& path, const CvaeModel<float>& model, const nlohmann::json& extra) {
  WriteCheckpointFile(path, model.config(), model.store(), extra);
}

namespace {
const nlohmann::json& FieldOf(const nlohmann::json& h, const char* key) {
  static const nlohmann::json kNull;
  const auto it = h.find(key);
  return it == h.end() ? kNull : *it;
}

// The header line, parsed and checked: format, dtype. InputError naming the file otherwise.
nlohmann::json ReadHeaderLine(std::ifstream& in, const std::string& path, std::string* line) {
  if (!std::getline(in, *line)) throw InputError(path + ": empty checkpoint");
  nlohmann::json h;
  try {
    h = nlohmann::json::parse(*line);
  } catch (const nlohmann::json::exception&) {
    throw InputError(path + ": not a wts checkpoint (the header line is not JSON)");
  }
  if (!h.is_object() || FieldOf(h, "format") != kCheckpointFormat) {
    throw InputError(path + ": not a wts checkpoint (format is not " + std::string(kCheckpointFormat) + ")");
  }
  if (FieldOf(h, "dtype") != "float32-le")
    throw InputError(path + ": dtype " + FieldOf(h, "dtype").dump() +
                     " is not supported (expected \"float32-le\")");
  return h;
}

// The values the header's parameter table declares (every shape dimension in [1, 2^31 - 1]); it must equal
// num_values and the bytes after the header line / 4. Checked before the model is made, so a header that
// declares more than the file holds allocates nothing.
long long CheckDeclaredSize(const nlohmann::json& h, const std::string& path, std::uintmax_t payload_bytes) {
  const long long num_values = CheckedInteger<long long>(
      FieldOf(h, "num_values"), 0, std::numeric_limits<long long>::max(), path + ": num_values");
  const nlohmann::json& table = FieldOf(h, "parameters");
  if (!table.is_array()) throw InputError(path + ": parameters: expected an array of {name, shape}");
  const std::uintmax_t available = payload_bytes / sizeof(float);
  std::uintmax_t declared = 0;
  for (std::size_t i = 0; i < table.size(); ++i) {
    const std::string what = path + ": parameters[" + std::to_string(i) + "].shape";
    const nlohmann::json& shape = table[i].is_object() ? FieldOf(table[i], "shape") : nlohmann::json();
    if (!shape.is_array() || shape.empty() || shape.size() > 2)
      throw InputError(what + ": expected 1 or 2 sizes");
    std::uintmax_t count = 1;
    for (const nlohmann::json& d : shape)
      count *= CheckedInteger<std::uintmax_t>(d, 1, std::numeric_limits<int>::max(), what);
    declared += count;  // at most 2^62 per tensor; the sum stops growing once past the file's values
    if (declared > available) break;
  }
  if (declared != static_cast<std::uintmax_t>(num_values))
    throw InputError(path + ": header num_values " + std::to_string(num_values) +
                     " disagrees with its parameter table (" +
                     (declared > available ? "more than the file holds" : std::to_string(declared)) + ")");
  const std::uintmax_t expected_bytes = static_cast<std::uintmax_t>(num_values) * sizeof(float);
  if (declared > available || payload_bytes < expected_bytes)
    throw InputError(path + ": truncated checkpoint (" + std::to_string(payload_bytes) + " of " +
                     (declared > available ? "more" : std::to_string(expected_bytes)) + " parameter bytes)");
  if (payload_bytes > expected_bytes) throw InputError(path + ": trailing bytes after the parameters");
  return num_values;
}
}  // namespace

namespace {
// A checkpoint file read and checked up to its architecture: the header (format, dtype, declared sizes
// against the file's length) and the stream positioned at the parameters.
struct OpenedCheckpoint {
  std::ifstream in;
  nlohmann::json header;
  long long num_values = 0;
  std::string architecture;  // the header's config.architecture ("" when absent)
};
void OpenCheckpoint(const std::string& path, OpenedCheckpoint* f) {
  f->in.open(path, std::ios::binary);
  if (!f->in) throw IoError(path + ": cannot open checkpoint");
  std::error_code ec;
  const std::uintmax_t file_bytes = std::filesystem::file_size(path, ec);
  if (ec) throw IoError(path + ": cannot read checkpoint size: " + ec.message());
  std::string line;
  f->header = ReadHeaderLine(f->in, path, &line);
  const std::uintmax_t header_bytes = line.size() + (f->in.eof() ? 0 : 1);
  f->num_values = CheckDeclaredSize(f->header, path, file_bytes - std::min(file_bytes, header_bytes));
  const nlohmann::json& config = FieldOf(f->header, "config");
  if (config.is_object() && config.contains("architecture") && config["architecture"].is_string())
    f->architecture = config["architecture"].get<std::string>();
}

// Checks the header's parameter table against the architecture's `store` and reads the values into `values`
// (the store's).
void ReadParameters(OpenedCheckpoint& f, const std::string& path, const ParameterStore<float>& store,
                    Eigen::Map<VectorX<float>> values) {
  const nlohmann::json expected = ParameterTable(store);
  const nlohmann::json& got = FieldOf(f.header, "parameters");
  if (got.size() != expected.size()) {
    throw InputError(path + ": header lists " + std::to_string(got.size()) +
                     " parameter tensors, the architecture has " + std::to_string(expected.size()));
  }
  for (std::size_t i = 0; i < expected.size(); ++i) {
    if (got[i] != expected[i]) {
      throw InputError(path + ": parameter " + std::to_string(i) + " is " + got[i].dump() +
                       " in the header but " + expected[i].dump() + " in the architecture");
    }
  }
  const auto n = static_cast<long long>(store.size());
  if (f.num_values != n) {
    throw InputError(path + ": header num_values disagrees with the architecture (" + std::to_string(n) +
                     ")");
  }
  std::vector<float> buf(static_cast<std::size_t>(n));
  f.in.read(reinterpret_cast<char*>(buf.data()), static_cast<std::streamsize>(buf.size() * sizeof(float)));
  if (f.in.gcount() != static_cast<std::streamsize>(buf.size() * sizeof(float))) {
    throw InputError(path + ": truncated checkpoint (" + std::to_string(f.in.gcount()) + " of " +
                     std::to_string(buf.size() * sizeof(float)) + " parameter bytes)");
  }
  if (f.in.peek() != std::char_traits<char>::eof())
    throw InputError(path + ": trailing bytes after the parameters");
  for (std::size_t i = 0; i < buf.size(); ++i) values[static_cast<Eigen::Index>(i)] = buf[i];
  if (!values.allFinite()) throw InputError(path + ": non-finite parameter values");
}

ModelConfig ConfigOf(const OpenedCheckpoint& f, const std::string& path) {
  try {
    return ModelConfig::FromJson(FieldOf(f.header, "config"));
  } catch (const std::exception& e) {
    throw InputError(path + ": " + e.what());
  }
}
}  // namespace

std::unique_ptr<AffordanceModel<float>> LoadCheckpoint(const std::string& path, nlohmann::json* header_out) {
  OpenedCheckpoint f;
  OpenCheckpoint(path, &f);
  if (f.architecture == "cvae")
    throw InputError(path + ": is a cvae model (the generative baseline): use --method generative");
  const ModelConfig config = ConfigOf(f, path);
  auto model = MakeModel<float>(config, 0);
  ReadParameters(f, path, dynamic_cast<const ModelBase<float>&>(*model).store(), model->parameters());
  if (header_out != nullptr) *header_out = f.header;
  return model;
}

std::unique_ptr<CvaeModel<float>> LoadCvae(const std::string& path, nlohmann::json* header_out) {
  OpenedCheckpoint f;
  OpenCheckpoint(path, &f);
  if (f.architecture.empty())
    throw InputError(path + ": the header's config names no architecture (a cvae checkpoint names \"cvae\")");
  if (f.architecture != "cvae")
    throw InputError(path + ": is a " + f.architecture +
                     " model, not a cvae (the generative baseline's): use it with --method ours");
  const ModelConfig config = ConfigOf(f, path);
  auto model = std::make_unique<CvaeModel<float>>(config, 0);
  ReadParameters(f, path, model->store(), model->parameters());
  if (header_out != nullptr) *header_out = f.header;
  return model;
}

}  // namespace wts::learning
