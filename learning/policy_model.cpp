// The behaviour-cloning policy network and its checkpoint (policy_model.h).
#include "learning/policy_model.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/bounds.h"
#include "core/error.h"
#include "core/file_io.h"

namespace wts::learning {

namespace {
constexpr const char* kPolicyFormat = "wts-policy-1";
constexpr const char* kAffordanceFormat = "wts-checkpoint-1";
constexpr int kMaxWidth = 4096;
constexpr int kMaxLayers = 8;
constexpr int kMaxCentroids = 65536;
constexpr int kMaxNeighbours = 1024;
constexpr double kMaxUnit = 10.0;  // translation_unit (metres) and rotation_unit
constexpr Eigen::Index kMaxCloudPoints = 1 << 20;
constexpr double kMaxCoordinate = 100.0;          // metres (core/bounds.h's rule)
constexpr std::size_t kMaxHeaderBytes = 1 << 24;  // a header line longer than this is not one

long long MlpCount(int in, const std::vector<int>& widths) {
  long long n = 0;
  for (const int w : widths) {
    n += static_cast<long long>(in) * w + w;
    in = w;
  }
  return n;
}

void CheckWidths(const std::vector<int>& w, const char* field) {
  if (w.empty() || static_cast<int>(w.size()) > kMaxLayers)
    throw InputError(std::string("policy config: ") + field + " has " + std::to_string(w.size()) +
                     " widths, expected 1 to " + std::to_string(kMaxLayers));
  for (std::size_t i = 0; i < w.size(); ++i)
    if (w[i] < 1 || w[i] > kMaxWidth)
      throw InputError(std::string("policy config: ") + field + "[" + std::to_string(i) +
                       "] = " + std::to_string(w[i]) + " is not in [1, " + std::to_string(kMaxWidth) + "]");
}
void CheckInt(int v, int lo, int hi, const char* field) {
  if (v < lo || v > hi)
    throw InputError(std::string("policy config: ") + field + " = " + std::to_string(v) + " is not in [" +
                     std::to_string(lo) + ", " + std::to_string(hi) + "]");
}
void CheckPositive(double v, double hi, const char* field) {
  if (!(std::isfinite(v) && v > 0 && v <= hi))
    throw InputError(std::string("policy config: ") + field + " = " + std::to_string(v) + " is not in (0, " +
                     std::to_string(hi) + "]");
}

double ReadNumber(const nlohmann::json& v, const char* key) {
  if (!v.is_number())
    throw InputError(std::string("policy config: ") + key + " must be a number, got " + v.dump());
  return v.get<double>();
}
int ReadInt(const nlohmann::json& v, const char* key) {
  return CheckedInteger<int>(v, 1, std::numeric_limits<int>::max(), std::string("policy config: ") + key);
}
std::vector<int> ReadWidths(const nlohmann::json& v, const char* key) {
  if (!v.is_array()) throw InputError(std::string("policy config: ") + key + " must be an array of widths");
  if (v.size() > static_cast<std::size_t>(kMaxLayers))
    throw InputError(std::string("policy config: ") + key + " has " + std::to_string(v.size()) +
                     " widths, expected 1 to " + std::to_string(kMaxLayers));
  std::vector<int> out;
  for (std::size_t i = 0; i < v.size(); ++i)
    out.push_back(CheckedInteger<int>(v[i], 1, kMaxWidth,
                                      std::string("policy config: ") + key + "[" + std::to_string(i) + "]"));
  return out;
}

template <typename T>
void ValidateCloud(const MatrixN3<T>& cloud, std::size_t step) {
  const std::string what = "policy: the cloud of step " + std::to_string(step);
  if (cloud.rows() < 1) throw InputError(what + " is empty");
  if (cloud.rows() > kMaxCloudPoints)
    throw InputError(what + " has " + std::to_string(cloud.rows()) + " points, more than " +
                     std::to_string(kMaxCloudPoints));
  for (Eigen::Index r = 0; r < cloud.rows(); ++r)
    if (!cloud.row(r).allFinite() || !(cloud.row(r).cwiseAbs().maxCoeff() <= static_cast<T>(kMaxCoordinate)))
      throw InputError(what + ": row " + std::to_string(r) + " is not finite or beyond 100 m");
}
}  // namespace

// ---- config ----------------------------------------------------------------------------------------------

long long PolicyConfig::ParameterCount() const {
  const long long H = hidden, F = feature_size();
  return MlpCount(3, sa1) + MlpCount(3 + sa1.back(), sa2) + MlpCount(3 + sa2.back(), global) +
         4 * H * (F + H) + 8 * H + (H + 1) * (3 + 6 + 1);
}

void PolicyConfig::Validate() const {
  if (!(std::isfinite(pos_scale) && pos_scale > 0 && pos_scale <= 1000))
    throw InputError("policy config: pos_scale = " + std::to_string(pos_scale) + " is not in (0, 1000]");
  CheckInt(m1, 1, kMaxCentroids, "m1");
  CheckInt(m2, 1, kMaxCentroids, "m2");
  CheckInt(k1, 1, kMaxNeighbours, "k1");
  CheckInt(k2, 1, kMaxNeighbours, "k2");
  CheckPositive(r1, 1.0, "r1");
  CheckPositive(r2, 1.0, "r2");
  CheckWidths(sa1, "sa1");
  CheckWidths(sa2, "sa2");
  CheckWidths(global, "global");
  CheckInt(hidden, 1, kMaxWidth, "hidden");
  CheckPositive(translation_unit, kMaxUnit, "translation_unit");
  CheckPositive(rotation_unit, kMaxUnit, "rotation_unit");
}

nlohmann::json PolicyConfig::ToJson() const {
  return {{"pos_scale", pos_scale},
          {"m1", m1},
          {"r1", r1},
          {"k1", k1},
          {"sa1", sa1},
          {"m2", m2},
          {"r2", r2},
          {"k2", k2},
          {"sa2", sa2},
          {"global", global},
          {"hidden", hidden},
          {"translation_unit", translation_unit},
          {"rotation_unit", rotation_unit}};
}

PolicyConfig PolicyConfig::FromJson(const nlohmann::json& j) {
  if (!j.is_object()) throw InputError("policy config: expected a JSON object");
  PolicyConfig c;
  for (const auto& [key, v] : j.items()) {
    if (key == "pos_scale")
      c.pos_scale = ReadNumber(v, "pos_scale");
    else if (key == "m1")
      c.m1 = ReadInt(v, "m1");
    else if (key == "r1")
      c.r1 = ReadNumber(v, "r1");
    else if (key == "k1")
      c.k1 = ReadInt(v, "k1");
    else if (key == "sa1")
      c.sa1 = ReadWidths(v, "sa1");
    else if (key == "m2")
      c.m2 = ReadInt(v, "m2");
    else if (key == "r2")
      c.r2 = ReadNumber(v, "r2");
    else if (key == "k2")
      c.k2 = ReadInt(v, "k2");
    else if (key == "sa2")
      c.sa2 = ReadWidths(v, "sa2");
    else if (key == "global")
      c.global = ReadWidths(v, "global");
    else if (key == "hidden")
      c.hidden = ReadInt(v, "hidden");
    else if (key == "translation_unit")
      c.translation_unit = ReadNumber(v, "translation_unit");
    else if (key == "rotation_unit")
      c.rotation_unit = ReadNumber(v, "rotation_unit");
    else
      throw InputError("policy config: unknown key " + nlohmann::json(key).dump());
  }
  c.Validate();
  return c;
}

// ---- the network -----------------------------------------------------------------------------------------

template <typename T>
PolicyNetwork<T>::PolicyNetwork(const PolicyConfig& config, unsigned long long seed) : config_(config) {
  config_.Validate();
  const PolicyConfig& c = config_;
  const int H = c.hidden;
  sa1_ = RegisterSetAbstraction(store_, "sa1", 0, c.sa1, c.r1 * c.pos_scale, c.k1);
  sa2_ = RegisterSetAbstraction(store_, "sa2", c.sa1.back(), c.sa2, c.r2 * c.pos_scale, c.k2);
  std::vector<int> g = {3 + c.sa2.back()};
  g.insert(g.end(), c.global.begin(), c.global.end());
  global_ = RegisterMlp(store_, "global", g);
  lstm_ = RegisterLstm(store_, "lstm", c.feature_size(), H);
  head_t_ = RegisterLinear(store_, "head_translation", H, 3);
  head_r_ = RegisterLinear(store_, "head_rotation", H, 6);
  head_g_ = RegisterLinear(store_, "head_gripper", H, 1);
  store_.Initialize(seed);
  if (static_cast<long long>(store_.size()) != c.ParameterCount())
    throw InternalError("policy: " + std::to_string(store_.size()) + " parameters registered, " +
                        std::to_string(c.ParameterCount()) + " counted");
}

template <typename T>
void PolicyNetwork<T>::EncodeStep(const MatrixN3<T>& cloud, PolicyStepCache<T>& c, MatrixRM<T>& features,
                                  Eigen::Index row, std::size_t step) const {
  ValidateCloud(cloud, step);
  const T* P = store_.data();
  const int N = static_cast<int>(cloud.rows());
  c.pos = cloud * static_cast<T>(config_.pos_scale);
  const int M1 = std::min(config_.m1, N);
  SetAbstractionForward<T>(P, sa1_, c.pos, nullptr, M1, c.sa1);
  const int M2 = std::min(config_.m2, M1);
  SetAbstractionForward(P, sa2_, c.sa1.centroid_pos, &c.sa1.out, M2, c.sa2);
  const int C2 = sa2_.mlp.out();
  c.global.input.resize(M2, 3 + C2);
  c.global.input.leftCols(3) = c.sa2.centroid_pos;
  c.global.input.rightCols(C2) = c.sa2.out;
  MlpForward(P, global_, c.global);
  // max over the M2 rows per channel (the first maximum wins)
  const MatrixRM<T>& O = c.global.output();  // (M2, F)
  const int F = config_.feature_size();
  c.argmax.setZero(F);
  T* x = &features(row, 0);
  for (int ch = 0; ch < F; ++ch) x[ch] = O(0, ch);
  for (int r = 1; r < M2; ++r) {
    const T* o = &O(r, 0);
    for (int ch = 0; ch < F; ++ch) {
      if (o[ch] > x[ch]) {
        x[ch] = o[ch];
        c.argmax[ch] = r;
      }
    }
  }
}

template <typename T>
void PolicyNetwork<T>::SetInitialState(const PolicyState<T>* state, LstmCache<T>& lstm,
                                       const char* what) const {
  const int H = config_.hidden;
  if (state == nullptr || (state->h.size() == 0 && state->c.size() == 0)) {
    lstm.h0.resize(0);
    lstm.c0.resize(0);
    return;
  }
  if (state->h.size() != H || state->c.size() != H)
    throw InputError(std::string("policy ") + what + ": the state has h of " +
                     std::to_string(state->h.size()) + " and c of " + std::to_string(state->c.size()) +
                     " values, expected " + std::to_string(H) + " each (or both empty)");
  if (!state->h.allFinite() || !state->c.allFinite())
    throw InputError(std::string("policy ") + what + ": the state is not finite");
  lstm.h0 = state->h;
  lstm.c0 = state->c;
}

template <typename T>
void PolicyNetwork<T>::Heads(PolicyWorkspace<T>& ws, std::vector<PolicyOutput<T>>& out) const {
  const T* P = store_.data();
  LinearForward(P, head_t_, ws.lstm.h, ws.out_t);
  LinearForward(P, head_r_, ws.lstm.h, ws.out_r);
  LinearForward(P, head_g_, ws.lstm.h, ws.out_g);
  const T ut = static_cast<T>(config_.translation_unit), ur = static_cast<T>(config_.rotation_unit);
  const Eigen::Index steps = ws.lstm.h.rows();
  out.resize(static_cast<std::size_t>(steps));
  for (Eigen::Index t = 0; t < steps; ++t) {
    PolicyOutput<T>& o = out[static_cast<std::size_t>(t)];
    for (int k = 0; k < 3; ++k) o.translation[k] = ut * ws.out_t(t, k);
    for (int k = 0; k < 6; ++k) o.rot6d[k] = ur * ws.out_r(t, k);
    o.rot6d[0] += T(1);  // a zero head is the identity: a1 = e1, a2 = e2
    o.rot6d[4] += T(1);
    o.rotation = Rotation6dToMatrix(o.rot6d);
    o.gripper_logit = ws.out_g(t, 0);
  }
}

template <typename T>
std::vector<PolicyOutput<T>> PolicyNetwork<T>::Forward(std::span<const MatrixN3<T>> clouds,
                                                       PolicyWorkspace<T>& ws, PolicyState<T>* state) const {
  std::vector<PolicyOutput<T>> out;
  const std::size_t steps = clouds.size();
  if (steps == 0) return out;
  SetInitialState(state, ws.lstm, "forward");
  if (ws.steps.size() < steps) ws.steps.resize(steps);
  ws.lstm.input.resize(static_cast<Eigen::Index>(steps), config_.feature_size());
  for (std::size_t t = 0; t < steps; ++t)
    EncodeStep(clouds[t], ws.steps[t], ws.lstm.input, static_cast<Eigen::Index>(t), t);
  LstmForward(store_.data(), lstm_, ws.lstm);
  Heads(ws, out);
  if (state != nullptr) {
    state->h = ws.lstm.h.row(ws.lstm.h.rows() - 1).transpose();
    state->c = ws.lstm.c.row(ws.lstm.c.rows() - 1).transpose();
  }
  return out;
}

template <typename T>
PolicyOutput<T> PolicyNetwork<T>::Act(const MatrixN3<T>& cloud, PolicyState<T>& state,
                                      PolicyWorkspace<T>& ws) const {
  std::vector<PolicyOutput<T>> out = Forward(std::span<const MatrixN3<T>>(&cloud, 1), ws, &state);
  return out.front();
}

template <typename T>
PolicySequenceLoss<T> PolicyNetwork<T>::ForwardBackward(
    std::span<const MatrixN3<T>> clouds, std::span<const PolicyTarget<T>> targets,
    const PolicyLossOptions& options, T loss_scale, Eigen::Ref<PolicyVector<T>> grad_accum,
    PolicyWorkspace<T>& ws, std::vector<PolicyOutput<T>>* outputs, const PolicyState<T>* initial,
    PolicyState<T>* final_state) const {
  const std::size_t steps = clouds.size();
  const bool backward = grad_accum.size() > 0;
  if (backward && grad_accum.size() != static_cast<Eigen::Index>(store_.size()))
    throw InternalError("policy forward/backward: grad_accum has " + std::to_string(grad_accum.size()) +
                        " entries, the model " + std::to_string(store_.size()));
  if (targets.size() != steps)
    throw InputError("policy forward/backward: " + std::to_string(targets.size()) + " targets for " +
                     std::to_string(steps) + " clouds");
  if (!std::isfinite(loss_scale)) throw InputError("policy forward/backward: loss_scale is not finite");
  options.Validate();
  for (std::size_t t = 0; t < steps; ++t) ValidateTarget(targets[t], "policy target " + std::to_string(t));
  PolicySequenceLoss<T> loss;
  std::vector<PolicyOutput<T>> local;
  std::vector<PolicyOutput<T>>& out = outputs != nullptr ? *outputs : local;
  out.clear();
  if (steps == 0) return loss;
  PolicyState<T> start;
  if (initial != nullptr) start = *initial;
  out = Forward(clouds, ws, &start);
  if (final_state != nullptr) *final_state = start;  // Forward advanced it past the last step

  const auto S = static_cast<Eigen::Index>(steps);
  ws.gripper_points = options.gripper_points.cast<T>();
  ws.d_out_t.resize(S, 3);
  ws.d_out_r.resize(S, 6);
  ws.d_out_g.resize(S, 1);
  const T ut = static_cast<T>(config_.translation_unit), ur = static_cast<T>(config_.rotation_unit);
  for (Eigen::Index t = 0; t < S; ++t) {
    const PolicyOutput<T>& o = out[static_cast<std::size_t>(t)];
    Vector3<T> dt;
    Vector6<T> dx;
    T dz = 0;
    const PolicyStepLoss<T> l =
        PolicyLoss(o.translation, o.rot6d, o.gripper_logit, targets[static_cast<std::size_t>(t)], options,
                   ws.gripper_points, loss_scale, &dt, &dx, &dz);
    loss.pose += l.pose;
    loss.bce += l.bce;
    loss.total += l.total;
    // d head = unit * d output (the identity offset has derivative 1); element-wise: GCC 12 misreads the
    // packet copy
    for (int k = 0; k < 3; ++k) ws.d_out_t(t, k) = ut * dt[k];
    for (int k = 0; k < 6; ++k) ws.d_out_r(t, k) = ur * dx[k];
    ws.d_out_g(t, 0) = dz;
  }
  loss.steps = static_cast<int>(steps);
  if (!backward) return loss;

  const T* P = store_.data();
  T* Gr = grad_accum.data();
  // heads: d h_t from all three
  LinearBackward(P, head_t_, ws.lstm.h, ws.d_out_t, Gr, &ws.d_h);
  LinearBackward(P, head_r_, ws.lstm.h, ws.d_out_r, Gr, &ws.d_h_part);
  ws.d_h += ws.d_h_part;
  LinearBackward(P, head_g_, ws.lstm.h, ws.d_out_g, Gr, &ws.d_h_part);
  ws.d_h += ws.d_h_part;
  // back through time: d x_t (T, F)
  LstmBackward<T>(P, lstm_, ws.lstm, ws.d_h, Gr, &ws.d_x, nullptr, nullptr);
  const int F = config_.feature_size(), C1 = sa1_.mlp.out(), C2 = sa2_.mlp.out();
  for (std::size_t t = 0; t < steps; ++t) {
    PolicyStepCache<T>& c = ws.steps[t];
    // max pool: d out(argmax_ch, ch) = d x_ch
    c.d_global_out.setZero(c.global.output().rows(), F);
    for (int ch = 0; ch < F; ++ch)
      c.d_global_out(c.argmax[ch], ch) = ws.d_x(static_cast<Eigen::Index>(t), ch);
    MlpBackward(P, global_, c.global, c.d_global_out, Gr, &c.d_global_in);  // (M2, 3 + C2)
    c.d_f2 = c.d_global_in.rightCols(C2);                                   // positions get no gradient
    c.d_f1.setZero(c.sa1.out.rows(), C1);
    SetAbstractionBackward(P, sa2_, c.sa2, c.d_f2, Gr, &c.d_f1);
    SetAbstractionBackward<T>(P, sa1_, c.sa1, c.d_f1, Gr, nullptr);
  }
  return loss;
}

template class PolicyNetwork<float>;
template class PolicyNetwork<double>;

// ---- checkpoint ------------------------------------------------------------------------------------------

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

const nlohmann::json& FieldOf(const nlohmann::json& h, const char* key) {
  static const nlohmann::json kNull;
  const auto it = h.find(key);
  return it == h.end() ? kNull : *it;
}

bool LittleEndian() {
  const std::uint32_t one = 1;
  unsigned char b = 0;
  std::memcpy(&b, &one, 1);
  return b == 1;
}
}  // namespace

void SavePolicy(const std::string& path, const PolicyNetwork<float>& model, const nlohmann::json& extra) {
  if (!LittleEndian())
    throw InternalError(path + ": policy checkpoints are written on little-endian machines");
  const Eigen::Map<const PolicyVector<float>> values = model.parameters();
  if (!values.allFinite()) throw InputError(path + ": refusing to save non-finite parameters");
  const nlohmann::json header = {{"format", kPolicyFormat},
                                 {"config", model.config().ToJson()},
                                 {"parameters", ParameterTable(model.store())},
                                 {"num_values", values.size()},
                                 {"dtype", "float32-le"},
                                 {"extra", extra}};
  WriteAtomicWith(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(path + ": cannot write policy checkpoint (" + tmp.string() + ")");
    out << header.dump() << "\n";
    out.write(reinterpret_cast<const char*>(values.data()),
              static_cast<std::streamsize>(values.size() * static_cast<Eigen::Index>(sizeof(float))));
    out.close();
    if (!out) throw IoError(path + ": policy checkpoint write failed");
  });
}

std::unique_ptr<PolicyNetwork<float>> LoadPolicy(const std::string& path, nlohmann::json* header_out) {
  if (!LittleEndian()) throw InternalError(path + ": policy checkpoints are read on little-endian machines");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open policy checkpoint");
  std::error_code ec;
  const std::uintmax_t file_bytes = std::filesystem::file_size(path, ec);
  if (ec) throw IoError(path + ": cannot read policy checkpoint size: " + ec.message());
  // the header line, at most kMaxHeaderBytes
  std::string line;
  bool newline = false;
  for (int ch; (ch = in.get()) != std::char_traits<char>::eof();) {
    if (ch == '\n') {
      newline = true;
      break;
    }
    line.push_back(static_cast<char>(ch));
    if (line.size() > kMaxHeaderBytes) throw InputError(path + ": not a policy checkpoint (no header line)");
  }
  if (line.empty() && !newline) throw InputError(path + ": empty policy checkpoint");
  if (!newline) throw InputError(path + ": not a policy checkpoint (no newline after the header)");
  nlohmann::json h;
  try {
    h = nlohmann::json::parse(line);
  } catch (const nlohmann::json::exception&) {
    throw InputError(path + ": not a policy checkpoint (the header line is not JSON)");
  }
  if (!h.is_object()) throw InputError(path + ": not a policy checkpoint (the header is not an object)");
  const nlohmann::json& format = FieldOf(h, "format");
  if (format == kAffordanceFormat)
    throw InputError(path + ": is an affordance or cvae checkpoint (" + std::string(kAffordanceFormat) +
                     "), not a policy (" + kPolicyFormat + ")");
  if (format != kPolicyFormat)
    throw InputError(path + ": not a policy checkpoint (format " + format.dump() + ", expected \"" +
                     kPolicyFormat + "\")");
  if (FieldOf(h, "dtype") != "float32-le")
    throw InputError(path + ": dtype " + FieldOf(h, "dtype").dump() +
                     " is not supported (expected \"float32-le\")");
  PolicyConfig config;
  try {
    config = PolicyConfig::FromJson(FieldOf(h, "config"));
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
  // sizes before anything is allocated: num_values against the config, the table and the file's length
  const long long expected = config.ParameterCount();
  const long long num_values = CheckedInteger<long long>(
      FieldOf(h, "num_values"), 0, std::numeric_limits<long long>::max() / 8, path + ": num_values");
  if (num_values != expected)
    throw InputError(path + ": num_values " + std::to_string(num_values) + " disagrees with the config's " +
                     std::to_string(expected) + " parameters");
  const std::uintmax_t payload = file_bytes - std::min<std::uintmax_t>(file_bytes, line.size() + 1);
  const std::uintmax_t expected_bytes = static_cast<std::uintmax_t>(num_values) * sizeof(float);
  if (payload < expected_bytes)
    throw InputError(path + ": truncated policy checkpoint (" + std::to_string(payload) + " of " +
                     std::to_string(expected_bytes) + " parameter bytes)");
  if (payload > expected_bytes)
    throw InputError(path + ": " + std::to_string(payload - expected_bytes) +
                     " trailing bytes after the parameters");
  auto model = std::make_unique<PolicyNetwork<float>>(config, 0);
  const nlohmann::json table = ParameterTable(model->store());
  const nlohmann::json& got = FieldOf(h, "parameters");
  if (!got.is_array() || got.size() != table.size())
    throw InputError(path + ": the header lists " + (got.is_array() ? std::to_string(got.size()) : "no") +
                     " parameter tensors, the architecture has " + std::to_string(table.size()));
  for (std::size_t i = 0; i < table.size(); ++i)
    if (got[i] != table[i])
      throw InputError(path + ": parameter " + std::to_string(i) + " is " + got[i].dump() +
                       " in the header but " + table[i].dump() + " in the architecture");
  Eigen::Map<PolicyVector<float>> values = model->parameters();
  in.read(reinterpret_cast<char*>(values.data()), static_cast<std::streamsize>(expected_bytes));
  if (in.gcount() != static_cast<std::streamsize>(expected_bytes))
    throw InputError(path + ": truncated policy checkpoint (" + std::to_string(in.gcount()) + " of " +
                     std::to_string(expected_bytes) + " parameter bytes)");
  if (in.peek() != std::char_traits<char>::eof())
    throw InputError(path + ": trailing bytes after the parameters");
  if (!values.allFinite()) throw InputError(path + ": non-finite parameter values");
  if (header_out != nullptr) *header_out = h;
  return model;
}

}  // namespace wts::learning
