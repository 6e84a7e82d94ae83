#include "learning/network_config.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <tuple>

#include "core/bounds.h"
#include "core/error.h"
#include "learning/cvae.h"

namespace wts::learning {

nlohmann::json NetworkSizes::ToJson() const {
  return {{"ratio1", ratio1},
          {"max1", max1},
          {"r1", r1},
          {"K1", K1},
          {"ratio2", ratio2},
          {"max2", max2},
          {"r2", r2},
          {"K2", K2},
          {"a", a},
          {"b", b},
          {"C", C},
          {"G", G},
          {"pos_scale", pos_scale},
          {"position_messages", position_messages}};
}

namespace {
// Sane bounds on the sizes a config may declare (a YAML file or a checkpoint header), so that a corrupt or
// hostile one is refused before the model allocates its parameters: at these bounds the largest
// architecture has ~52 million parameters, 200 MB as float (the paper preset, widths 256: 2.4 million).
constexpr int kMaxWidth = 1024;       // a, b, C, G
constexpr int kMaxNeighbours = 1024;  // K1, K2
constexpr int kMaxCentroids = 65536;  // max1, max2
constexpr int kMaxDof = 256;          // joints of q
constexpr int kMaxKeypoints = 1024;   // robot key points

NetworkSizes Preset(const std::string& name) {
  NetworkSizes s;  // defaults = small
  if (name == "small") return s;
  if (name == "paper") {
    s.max1 = 512;
    s.K1 = 32;
    s.max2 = 64;
    s.K2 = 32;
    s.a = 64;
    s.b = 128;
    s.C = 256;
    s.G = 256;
    return s;
  }
  throw InputError("model config: unknown preset \"" + name + "\" (expected small or paper)");
}

void ReadOverride(const nlohmann::json& v, const std::string& key, double* out) {
  if (!v.is_number()) throw InputError("model config: overrides." + key + " must be a number");
  *out = v.get<double>();
}
void ReadOverride(const nlohmann::json& v, const std::string& key, int* out) {
  if (!v.is_number_integer()) throw InputError("model config: overrides." + key + " must be an integer");
  // Range-checked before narrowing (4294967297 is not 1); the sizes' own bounds follow in ResolveSizes.
  *out = CheckedInteger<int>(v, std::numeric_limits<int>::min(), std::numeric_limits<int>::max(),
                             "model config: overrides." + key);
}
}  // namespace

NetworkSizes ResolveSizes(const ModelConfig& c) {
  NetworkSizes s = Preset(c.preset);
  if (!c.overrides.is_object()) throw InputError("model config: overrides must be an object");
  for (auto it = c.overrides.begin(); it != c.overrides.end(); ++it) {
    const std::string& k = it.key();
    const nlohmann::json& v = it.value();
    if (c.architecture == "cvae" && IsCvaeOverride(k)) continue;  // ResolveCvaeSettings' (learning/cvae.h)
    if (k == "ratio1")
      ReadOverride(v, k, &s.ratio1);
    else if (k == "max1")
      ReadOverride(v, k, &s.max1);
    else if (k == "r1")
      ReadOverride(v, k, &s.r1);
    else if (k == "K1")
      ReadOverride(v, k, &s.K1);
    else if (k == "ratio2")
      ReadOverride(v, k, &s.ratio2);
    else if (k == "max2")
      ReadOverride(v, k, &s.max2);
    else if (k == "r2")
      ReadOverride(v, k, &s.r2);
    else if (k == "K2")
      ReadOverride(v, k, &s.K2);
    else if (k == "a")
      ReadOverride(v, k, &s.a);
    else if (k == "b")
      ReadOverride(v, k, &s.b);
    else if (k == "C")
      ReadOverride(v, k, &s.C);
    else if (k == "G")
      ReadOverride(v, k, &s.G);
    else if (k == "pos_scale")
      ReadOverride(v, k, &s.pos_scale);
    else if (k == "position_messages") {
      if (!v.is_boolean())
        throw InputError("model config: overrides.position_messages must be true or false");
      s.position_messages = v.get<bool>();
    } else {
      throw InputError("model config: unknown override \"" + k +
                       "\" (expected ratio1 max1 r1 K1 ratio2 max2 r2 K2 a b C G pos_scale "
                       "position_messages" +
                       std::string(c.architecture == "cvae" ? " Z beta q_lower q_upper)" : ")"));
    }
  }
  auto positive_ratio = [](double r, const char* n) {
    if (!(r > 0 && r <= 1)) throw InputError(std::string("model config: ") + n + " must be in (0, 1]");
  };
  positive_ratio(s.ratio1, "ratio1");
  positive_ratio(s.ratio2, "ratio2");
  if (!(s.r1 > 0) || !(s.r2 > 0) || !std::isfinite(s.r1) || !std::isfinite(s.r2))
    throw InputError("model config: radii r1 and r2 must be > 0 and finite");
  if (!(s.pos_scale > 0 && s.pos_scale <= 1e4))
    throw InputError("model config: pos_scale must be in (0, 1e4] (units per metre)");
  for (auto [v, n, max] : {std::tuple{s.max1, "max1", kMaxCentroids},
                           {s.K1, "K1", kMaxNeighbours},
                           {s.max2, "max2", kMaxCentroids},
                           {s.K2, "K2", kMaxNeighbours},
                           {s.a, "a", kMaxWidth},
                           {s.b, "b", kMaxWidth},
                           {s.C, "C", kMaxWidth},
                           {s.G, "G", kMaxWidth}}) {
    if (v < 1)
      throw InputError(std::string("model config: ") + n + " must be >= 1, got " + std::to_string(v));
    if (v > max)
      throw InputError(std::string("model config: ") + n + " must be <= " + std::to_string(max) + ", got " +
                       std::to_string(v));
  }
  return s;
}

void ValidateConfig(const ModelConfig& c) {
  // cvae: the Generative baseline's model (learning/cvae.h), not an affordance model.
  static const std::set<std::string> kArchs = {"graph", "graph-eef", "pointnet-joint", "pointnet-cartesian",
                                               "cvae"};
  if (!kArchs.count(c.architecture)) {
    throw InputError("model config: unknown architecture \"" + c.architecture +
                     "\" (expected graph, graph-eef, pointnet-joint, pointnet-cartesian or cvae)");
  }
  const NetworkSizes sizes = ResolveSizes(c);
  if (sizes.position_messages && !HasGatLayers(c.architecture)) {
    throw InputError("model config: overrides.position_messages needs a graph architecture, not " +
                     c.architecture);
  }
  if (c.dof < 1 || c.dof > kMaxDof)
    throw InputError("model config: dof must be in [1, " + std::to_string(kMaxDof) + "], got " +
                     std::to_string(c.dof));
  if (c.num_keypoints < 1 || c.num_keypoints > kMaxKeypoints) {
    throw InputError("model config: num_keypoints must be in [1, " + std::to_string(kMaxKeypoints) +
                     "], got " + std::to_string(c.num_keypoints));
  }
  std::set<int> seen;
  for (int k : c.robot_nodes) {
    if (k < 0 || k >= c.num_keypoints) {
      throw InputError("model config: robot_nodes entry " + std::to_string(k) + " outside [0, " +
                       std::to_string(c.num_keypoints) + ")");
    }
    if (!seen.insert(k).second)
      throw InputError("model config: robot_nodes entry " + std::to_string(k) + " repeated");
  }
  if (c.architecture == "graph-eef" && c.robot_nodes.empty()) {
    throw InputError("model config: graph-eef needs robot_nodes (the gripper's key point indices)");
  }
  if (c.architecture == "cvae") ResolveCvaeSettings(c);  // Z, beta, the joint limits
}

bool HasGatLayers(const std::string& architecture) {
  return architecture == "graph" || architecture == "graph-eef";
}

std::vector<int> RobotNodes(const ModelConfig& c) {
  if (!c.robot_nodes.empty()) return c.robot_nodes;
  std::vector<int> all(static_cast<std::size_t>(c.num_keypoints));
  for (int i = 0; i < c.num_keypoints; ++i) all[static_cast<std::size_t>(i)] = i;
  return all;
}

int CentroidCount(double ratio, int n, int max_count) {
  const long m = std::lround(ratio * n);
  return static_cast<int>(std::clamp<long>(m, 1, std::min<long>(max_count, std::max(n, 1))));
}

template <typename T>
CloudEncoderParams RegisterCloudEncoder(ParameterStore<T>& store, const NetworkSizes& s) {
  CloudEncoderParams p;
  const char* names[kNumClouds] = {"sa_target", "sa_obstacle"};
  for (int c = 0; c < kNumClouds; ++c) {
    const std::string n = names[c];
    p.sa1[c] = RegisterSetAbstraction(store, n + ".1", 0, {s.a, s.a, s.b}, s.r1 * s.pos_scale, s.K1);
    p.sa2[c] = RegisterSetAbstraction(store, n + ".2", s.b, {s.b, s.b, s.C}, s.r2 * s.pos_scale, s.K2);
  }
  return p;
}

template <typename T>
void ValidateClouds(const SceneClouds<T>& clouds) {
  if (clouds.target.rows() == 0) throw InputError("scene clouds: the target cloud is empty");
  const char* names[kNumClouds] = {"target", "obstacle"};
  const MatrixX3<T>* cl[kNumClouds] = {&clouds.target, &clouds.obstacle};
  for (int c = 0; c < kNumClouds; ++c) {
    if (!cl[c]->allFinite()) {
      for (Eigen::Index i = 0; i < cl[c]->rows(); ++i) {
        if (!cl[c]->row(i).allFinite()) {
          throw InputError(std::string("scene clouds: ") + names[c] + " cloud point " + std::to_string(i) +
                           " is not finite");
        }
      }
    }
  }
}

template <typename T>
void ValidateTrainingBatch(std::size_t num_robots, std::span<const T> labels, T pos_weight, T loss_scale,
                           Eigen::Index grad_size, std::size_t num_parameters) {
  if (labels.size() != num_robots) {
    throw InputError("forward/backward: " + std::to_string(num_robots) + " robot inputs but " +
                     std::to_string(labels.size()) + " labels");
  }
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (!(labels[i] >= 0 && labels[i] <= 1)) {
      throw InputError("forward/backward: label " + std::to_string(i) + " is " + std::to_string(labels[i]) +
                       ", expected a value in [0, 1]");
    }
  }
  if (!(pos_weight > 0) || !std::isfinite(pos_weight)) {
    throw InputError("forward/backward: pos_weight must be > 0, got " + std::to_string(pos_weight));
  }
  if (!std::isfinite(loss_scale)) throw InputError("forward/backward: loss_scale is not finite");
  if (grad_size != static_cast<Eigen::Index>(num_parameters)) {
    throw InternalError("forward/backward: grad_accum has " + std::to_string(grad_size) +
                        " entries, the model " + std::to_string(num_parameters));
  }
}

template <typename T>
void CloudEncoderForward(const T* P, const CloudEncoderParams& p, const NetworkSizes& s,
                         const SceneClouds<T>& clouds, CloudEncoderCache<T>& c,
                         std::array<MatrixN3<T>, kNumClouds>& pos,
                         std::array<MatrixRM<T>, kNumClouds>& feat) {
  ValidateClouds(clouds);
  const MatrixX3<T>* cl[kNumClouds] = {&clouds.target, &clouds.obstacle};
  if (s.pos_scale != 1.0) {
    for (int k = 0; k < kNumClouds; ++k) {
      c.scaled[k] = *cl[k] * static_cast<T>(s.pos_scale);
      cl[k] = &c.scaled[k];
    }
  }
  for (int k = 0; k < kNumClouds; ++k) {
    const int n = static_cast<int>(cl[k]->rows());
    if (n == 0) {
      pos[k].resize(0, 3);
      feat[k].resize(0, s.C);
      continue;
    }
    const int m1 = CentroidCount(s.ratio1, n, s.max1);
    const int m2 = CentroidCount(s.ratio2, m1, s.max2);
    SetAbstractionForward(P, p.sa1[k], *cl[k], static_cast<const MatrixRM<T>*>(nullptr), m1, c.sa1[k]);
    SetAbstractionForward(P, p.sa2[k], c.sa1[k].centroid_pos, &c.sa1[k].out, m2, c.sa2[k]);
    pos[k] = c.sa2[k].centroid_pos;
    feat[k] = c.sa2[k].out;
  }
}

template <typename T>
void CloudEncoderBackward(const T* P, const CloudEncoderParams& p, CloudEncoderCache<T>& c,
                          const std::array<MatrixRM<T>, kNumClouds>& d_feat, T* G) {
  for (int k = 0; k < kNumClouds; ++k) {
    if (d_feat[k].rows() == 0) continue;
    c.d_sa1[k].setZero(c.sa1[k].out.rows(), c.sa1[k].out.cols());
    SetAbstractionBackward(P, p.sa2[k], c.sa2[k], d_feat[k], G, &c.d_sa1[k]);
    SetAbstractionBackward(P, p.sa1[k], c.sa1[k], c.d_sa1[k], G, static_cast<MatrixRM<T>*>(nullptr));
  }
}

#define WTS_INSTANTIATE(T)                                                                                  \
  template CloudEncoderParams RegisterCloudEncoder<T>(ParameterStore<T>&, const NetworkSizes&);             \
  template void ValidateClouds<T>(const SceneClouds<T>&);                                                   \
  template void ValidateTrainingBatch<T>(std::size_t, std::span<const T>, T, T, Eigen::Index, std::size_t); \
  template void CloudEncoderForward<T>(                                                                     \
      const T*, const CloudEncoderParams&, const NetworkSizes&, const SceneClouds<T>&,                      \
      CloudEncoderCache<T>&, std::array<MatrixN3<T>, kNumClouds>&, std::array<MatrixRM<T>, kNumClouds>&);   \
  template void CloudEncoderBackward<T>(const T*, const CloudEncoderParams&, CloudEncoderCache<T>&,         \
                                        const std::array<MatrixRM<T>, kNumClouds>&, T*);
WTS_INSTANTIATE(float)
WTS_INSTANTIATE(double)
#undef WTS_INSTANTIATE

}  // namespace wts::learning
