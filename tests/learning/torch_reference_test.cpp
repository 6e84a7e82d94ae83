// Every tensor of the PyTorch reference (tests/learning/data/torch_reference.json, written by
// make_torch_reference.py; format in docs/network.md) against our layers in double: parameters are loaded
// by name into a ParameterStore, the same inputs and loss are run forward and backward, and every output
// and gradient is compared by name (relative 1e-6 with a small absolute floor), centroid indices included.
// The policy network has its own fixture in the same format (data/torch_policy_reference.json, written by
// make_torch_policy_reference.py).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include <nlohmann/json.hpp>

#include "learning/attention_pooling.h"
#include "learning/cvae.h"
#include "learning/gatv2.h"
#include "learning/policy_model.h"
#include "learning/set_abstraction.h"

namespace wts::learning {
namespace {

using Mat = MatrixRM<double>;
using Pts = MatrixN3<double>;

constexpr double kRelTol = 1e-6;
constexpr double kAbsFloor = 1e-10;

// A fixture beside this file (WTS_TEST_DATA_DIR is tests/data, which does not exist).
nlohmann::json ReadFixture(const std::string& file, const std::string& script) {
  const std::string path = (std::filesystem::path(__FILE__).parent_path() / "data" / file).string();
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": missing (run tests/learning/" + script + ")");
  return nlohmann::json::parse(in);
}
const nlohmann::json& Fixture() {
  static const nlohmann::json j = ReadFixture("torch_reference.json", "make_torch_reference.py");
  return j;
}
const nlohmann::json& PolicyFixture() {
  static const nlohmann::json j =
      ReadFixture("torch_policy_reference.json", "make_torch_policy_reference.py");
  return j;
}

class Block {
 public:
  explicit Block(const std::string& name, const nlohmann::json& fixture = Fixture())
      : name_(name), b_(fixture.at("blocks").at(name)) {}
  const nlohmann::json& config() const { return b_.at("config"); }
  bool Has(const std::string& key) const { return b_.at("tensors").contains(key); }
  // A tensor as a (rows, cols) matrix; a vector [n] comes back as (n, 1).
  Mat Get(const std::string& key) {
    if (!Has(key)) throw std::runtime_error("fixture block " + name_ + " has no tensor " + key);
    used_.insert(key);
    const auto& t = b_.at("tensors").at(key);
    const auto& shape = t.at("shape");
    const int rows = shape.at(0).get<int>();
    const int cols = shape.size() > 1 ? shape.at(1).get<int>() : 1;
    const auto& data = t.at("data");
    EXPECT_EQ(static_cast<int>(data.size()), rows * cols) << key;
    Mat m(rows, cols);
    for (int i = 0; i < rows * cols; ++i) m.data()[i] = data.at(static_cast<std::size_t>(i)).get<double>();
    return m;
  }
  std::vector<int> Shape(const std::string& key) const {
    return b_.at("tensors").at(key).at("shape").get<std::vector<int>>();
  }
  Pts GetPts(const std::string& key) {
    const Mat m = Get(key);
    EXPECT_EQ(m.cols(), 3) << key;
    return m;
  }
  // Loads every registered parameter from param:<name> (shapes must agree) and checks that the block has
  // no parameter we did not register.
  void LoadParameters(ParameterStore<double>& store) { LoadParameters(store, store.data()); }
  // The same into `values`, a buffer in `store`'s layout (a model's parameters).
  void LoadParameters(const ParameterStore<double>& store, double* values) {
    int fixture_params = 0;
    for (const auto& [k, v] : b_.at("tensors").items()) fixture_params += k.rfind("param:", 0) == 0 ? 1 : 0;
    EXPECT_EQ(fixture_params, static_cast<int>(store.specs().size())) << name_ << ": parameter count";
    for (const ParameterSpec& s : store.specs()) {
      const std::string key = "param:" + s.name;
      ASSERT_TRUE(Has(key)) << name_ << ": no " << key;
      const std::vector<int> expected =
          s.vector ? std::vector<int>{s.rows} : std::vector<int>{s.rows, s.cols};
      ASSERT_EQ(Shape(key), expected) << key;
      s.ref.Of(values) = Get(key);
    }
  }
  // Compares ours with the fixture's tensor `key` (relative tolerance rel_tol).
  void Expect(const std::string& key, const Mat& ours, double rel_tol = kRelTol) {
    const Mat ref = Get(key);
    ASSERT_EQ(ours.rows(), ref.rows()) << name_ << " " << key;
    ASSERT_EQ(ours.cols(), ref.cols()) << name_ << " " << key;
    double worst = 0;
    Eigen::Index at = 0;
    for (Eigen::Index i = 0; i < ref.size(); ++i) {
      const double err =
          std::abs(ours.data()[i] - ref.data()[i]) / (rel_tol * std::abs(ref.data()[i]) + kAbsFloor);
      if (err > worst) {
        worst = err;
        at = i;
      }
    }
    EXPECT_LE(worst, 1.0) << name_ << " " << key << ": entry " << at << " is " << ours.data()[at]
                          << ", torch " << ref.data()[at];
    ++compared_;
  }
  void ExpectParameterGradients(const ParameterStore<double>& store, const Eigen::VectorXd& grads,
                                double rel_tol = kRelTol) {
    for (const ParameterSpec& s : store.specs()) {
      Mat g = s.ref.Of(grads.data());
      Expect("grad:" + s.name, g, rel_tol);
    }
  }
  // Every output and gradient tensor of the block has been compared.
  void ExpectAllCompared() const {
    for (const auto& [k, v] : b_.at("tensors").items()) {
      EXPECT_TRUE(used_.count(k)) << name_ << ": tensor " << k << " was not used";
    }
  }
  int compared() const { return compared_; }

 private:
  std::string name_;
  const nlohmann::json& b_;
  std::set<std::string> used_;
  int compared_ = 0;
};

TEST(TorchReference, Format) {
  EXPECT_EQ(Fixture().at("format"), "wts-torch-reference-1");
  EXPECT_TRUE(Fixture().at("blocks").contains("set_abstraction"));
  EXPECT_TRUE(Fixture().at("blocks").contains("hetero_gatv2"));
  EXPECT_TRUE(Fixture().at("blocks").contains("attention_pooling"));
  EXPECT_TRUE(Fixture().at("blocks").contains("cvae"));
}

TEST(TorchReference, SetAbstraction) {
  Block b("set_abstraction");
  const auto& cfg = b.config();
  const std::vector<int> mlp = cfg.at("mlp").get<std::vector<int>>();
  ParameterStore<double> store;
  const SetAbstractionParams sa = RegisterSetAbstraction(
      store, cfg.at("prefix").get<std::string>(), mlp[0] - 3, std::vector<int>(mlp.begin() + 1, mlp.end()),
      cfg.at("r").get<double>(), cfg.at("K").get<int>());
  b.LoadParameters(store);
  const Pts pos = b.GetPts("input:pos");
  const Mat feat = b.Get("input:feat");
  SetAbstractionCache<double> cache;
  SetAbstractionForward(store.data(), sa, pos, &feat, cfg.at("M").get<int>(), cache);
  b.Expect("output:centroid_index", cache.centroid_index.cast<double>());
  b.Expect("output:centroid_pos", cache.centroid_pos);
  b.Expect("output:out", cache.out);
  const Mat up = b.Get("upstream:out");
  Eigen::VectorXd grads = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(store.size()));
  Mat dfeat = Mat::Zero(feat.rows(), feat.cols());
  SetAbstractionBackward(store.data(), sa, cache, up, grads.data(), &dfeat);
  b.ExpectParameterGradients(store, grads);
  b.Expect("grad_input:feat", dfeat);
  b.ExpectAllCompared();
}

TEST(TorchReference, HeteroGatV2) {
  Block b("hetero_gatv2");
  const auto& cfg = b.config();
  std::array<int, 3> in1{}, in2{};
  for (int t = 0; t < 3; ++t) {
    in1[t] = cfg.at("gat1").at("in").at(kNodeTypeNames[t]).get<int>();
    in2[t] = cfg.at("gat2").at("in").at(kNodeTypeNames[t]).get<int>();
  }
  const int C1 = cfg.at("gat1").at("out").get<int>(), C2 = cfg.at("gat2").at("out").get<int>();
  ParameterStore<double> store;
  const HeteroGatParams gat1 = RegisterHeteroGat(store, "gat1", in1, C1);
  const HeteroGatParams gat2 = RegisterHeteroGat(store, "gat2", in2, C2);
  b.LoadParameters(store);
  std::array<Mat, 3> x;
  std::array<Pts, 3> pos;
  HeteroGraphInput<double> g1;
  for (int t = 0; t < 3; ++t) {
    x[t] = b.Get(std::string("input:x_") + kNodeTypeNames[t]);
    pos[t] = b.GetPts(std::string("input:pos_") + kNodeTypeNames[t]);
    g1.x[t] = &x[t];
    g1.pos[t] = &pos[t];
  }
  HeteroGatCache<double> c1, c2;
  HeteroGatForward(store.data(), gat1, g1, c1);
  std::array<Mat, 3> h;  // ReLU(gat1)
  HeteroGraphInput<double> g2;
  for (int t = 0; t < 3; ++t) {
    h[t] = c1.out[t].cwiseMax(0.0);
    g2.x[t] = &h[t];
    g2.pos[t] = &pos[t];
  }
  HeteroGatForward(store.data(), gat2, g2, c2);
  std::array<Mat, 3> up;
  for (int t = 0; t < 3; ++t) {
    b.Expect(std::string("output:out_") + kNodeTypeNames[t], c2.out[t]);
    up[t] = b.Get(std::string("upstream:out_") + kNodeTypeNames[t]);
  }
  Eigen::VectorXd grads = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(store.size()));
  std::array<Mat, 3> dh, dx;
  std::array<Pts, 3> dpos;
  for (int t = 0; t < 3; ++t) {
    dh[t].setZero(h[t].rows(), h[t].cols());
    dx[t].setZero(x[t].rows(), x[t].cols());
    dpos[t].setZero(pos[t].rows(), 3);
  }
  HeteroGatBackward(store.data(), gat2, g2, c2, up, grads.data(), {&dh[0], &dh[1], &dh[2]},
                    {&dpos[0], &dpos[1], &dpos[2]});
  for (int t = 0; t < 3; ++t) dh[t] = (c1.out[t].array() > 0).select(dh[t].array(), 0.0);  // ReLU'
  HeteroGatBackward(store.data(), gat1, g1, c1, dh, grads.data(), {&dx[0], &dx[1], &dx[2]},
                    {&dpos[0], &dpos[1], &dpos[2]});
  b.ExpectParameterGradients(store, grads);
  for (int t = 0; t < 3; ++t) {
    const std::string n = kNodeTypeNames[t];
    if (b.Has("grad_input:x_" + n)) b.Expect("grad_input:x_" + n, dx[t]);
    b.Expect("grad_input:pos_" + n, dpos[t]);
  }
  b.ExpectAllCompared();
}

TEST(TorchReference, AttentionPoolingAndHead) {
  Block b("attention_pooling");
  const auto& cfg = b.config();
  const int C = cfg.at("C").get<int>();
  ParameterStore<double> store;
  const AttentionPoolingParams pool = RegisterAttentionPooling(store, "pool", C, C);
  const LinearParams head = RegisterLinear(store, "head", C, 1);
  b.LoadParameters(store);
  std::array<Mat, 3> x;
  for (int t = 0; t < 3; ++t) x[t] = b.Get(std::string("input:x_") + kNodeTypeNames[t]);
  const std::array<const Mat*, 3> xp = {&x[0], &x[1], &x[2]};
  AttentionPoolingCache<double> cache;
  AttentionPoolingForward(store.data(), pool, xp, cache);
  const double* P = store.data();
  const double logit = head.weight.Of(P).row(0).dot(cache.r) + head.bias.Vec(P)[0];
  double dlogit = 0;
  const double loss =
      BceWithLogits(logit, cfg.at("label").get<double>(), cfg.at("pos_weight").get<double>(), &dlogit);
  b.Expect("output:pooled", cache.r);
  b.Expect("output:logit", Mat::Constant(1, 1, logit));
  b.Expect("output:loss", Mat::Constant(1, 1, loss));
  Eigen::VectorXd grads = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(store.size()));
  head.weight.Of(grads.data()).row(0) += dlogit * cache.r.transpose();  // d logit / d w_h = r
  head.bias.Vec(grads.data())[0] += dlogit;
  const Eigen::VectorXd dr = dlogit * head.weight.Of(P).row(0).transpose();
  std::array<Mat, 3> dx;
  AttentionPoolingBackward(store.data(), pool, xp, cache, dr, grads.data(), {&dx[0], &dx[1], &dx[2]});
  b.ExpectParameterGradients(store, grads);
  for (int t = 0; t < 3; ++t) b.Expect(std::string("grad_input:x_") + kNodeTypeNames[t], dx[t]);
  b.ExpectAllCompared();
}

// The Generative baseline's CVAE (learning/cvae.h) end to end: the cloud encoder of both clouds, the
// condition with the mean points, enc, the reparameterisation at the fixture's eps, dec and the loss, and
// every parameter gradient, to 1e-9 relative (both sides compute in double from the same decimal inputs).
TEST(TorchReference, Cvae) {
  Block b("cvae");
  const auto& cfg = b.config();
  ModelConfig config;
  config.architecture = "cvae";
  config.dof = cfg.at("dof").get<int>();
  config.overrides = nlohmann::json::object();
  for (const char* k : {"Z", "beta", "ratio1", "max1", "r1", "K1", "ratio2", "max2", "r2", "K2", "a", "b",
                        "C", "G", "pos_scale", "q_lower", "q_upper"})
    config.overrides[k] = cfg.at(k);
  CvaeModel<double> model(config, 0);
  b.LoadParameters(model.store(), model.parameters().data());
  SceneClouds<double> clouds{b.GetPts("input:target"), b.GetPts("input:obstacle")};
  const Mat q = b.Get("input:q");
  const Mat eps = b.Get("input:eps");
  std::vector<VectorX<double>> qs;
  for (Eigen::Index s = 0; s < q.rows(); ++s) qs.push_back(q.row(s).transpose());
  Eigen::VectorXd grads = Eigen::VectorXd::Zero(model.parameters().size());
  auto ws = model.MakeWorkspace();
  const CvaeLoss<double> loss = model.ForwardBackward(clouds, qs, eps, 1.0, grads, *ws);
  constexpr double kTight = 1e-9;
  b.Expect("output:condition", ws->condition, kTight);
  b.Expect("output:mu", ws->mu, kTight);
  b.Expect("output:logvar", ws->logvar, kTight);
  b.Expect("output:z", ws->z, kTight);
  Mat q_hat(q.rows(), q.cols());
  for (Eigen::Index s = 0; s < q.rows(); ++s)
    q_hat.row(s) = model.Denormalise(ws->dec.output().row(s).transpose()).transpose();
  b.Expect("output:q_hat", q_hat, kTight);
  b.Expect("output:recon", Mat::Constant(1, 1, loss.recon), kTight);
  b.Expect("output:kl", Mat::Constant(1, 1, loss.kl), kTight);
  b.Expect("output:loss", Mat::Constant(1, 1, loss.total), kTight);
  b.ExpectParameterGradients(model.store(), grads, kTight);
  b.ExpectAllCompared();
}

// The behaviour-cloning policy (learning/policy_model.h) end to end over the fixture's 3-step sequence: the
// per-step features, LSTM states, head outputs (in the fixture's head units) and R, the loss terms and every
// parameter gradient, to 1e-9 relative.
TEST(TorchReference, Policy) {
  EXPECT_EQ(PolicyFixture().at("format"), "wts-torch-reference-1");
  Block b("policy", PolicyFixture());
  const auto& cfg = b.config();
  nlohmann::json arch = nlohmann::json::object();
  for (const char* k : {"pos_scale", "m1", "r1", "k1", "sa1", "m2", "r2", "k2", "sa2", "global", "hidden",
                        "translation_unit", "rotation_unit"})
    arch[k] = cfg.at(k);  // every field, the head units included (the fixture's are not the defaults)
  PolicyNetwork<double> net(PolicyConfig::FromJson(arch), 0);
  b.LoadParameters(net.store(), net.parameters().data());
  const int steps = cfg.at("steps").get<int>();
  std::vector<MatrixN3<double>> clouds;
  std::vector<PolicyTarget<double>> targets(static_cast<std::size_t>(steps));
  const Mat labels = b.Get("input:target_gripper");
  for (int t = 0; t < steps; ++t) {
    const std::string i = std::to_string(t);
    clouds.push_back(b.GetPts("input:cloud_" + i));
    PolicyTarget<double>& target = targets[static_cast<std::size_t>(t)];
    target.translation = b.Get("input:target_translation_" + i);
    target.rotation = b.Get("input:target_rotation_" + i);
    target.gripper = labels(t, 0);
  }
  PolicyLossOptions options;
  options.gripper_points = b.GetPts("input:gripper_points");
  options.alpha = cfg.at("alpha").get<double>();
  options.beta = cfg.at("beta").get<double>();
  options.pos_weight = cfg.at("pos_weight").get<double>();
  auto ws = net.MakeWorkspace();
  Eigen::VectorXd grads = Eigen::VectorXd::Zero(net.parameters().size());
  std::vector<PolicyOutput<double>> out;
  const PolicySequenceLoss<double> loss =
      net.ForwardBackward(clouds, targets, options, 1.0, grads, *ws, &out);
  constexpr double kTight = 1e-9;
  Mat translation(steps, 3), rot6d(steps, 6), rotation(steps, 9), logit(steps, 1);
  for (int t = 0; t < steps; ++t) {
    const PolicyOutput<double>& o = out[static_cast<std::size_t>(t)];
    translation.row(t) = o.translation.transpose();
    rot6d.row(t) = o.rot6d.transpose();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) rotation(t, 3 * r + c) = o.rotation(r, c);
    logit(t, 0) = o.gripper_logit;
  }
  b.Expect("output:features", ws->lstm.input, kTight);
  b.Expect("output:h", ws->lstm.h, kTight);
  b.Expect("output:c", ws->lstm.c, kTight);
  b.Expect("output:translation", translation, kTight);
  b.Expect("output:rot6d", rot6d, kTight);
  b.Expect("output:rotation", rotation, kTight);
  b.Expect("output:logit", logit, kTight);
  b.Expect("output:pose_sum", Mat::Constant(1, 1, loss.pose), kTight);
  b.Expect("output:bce_sum", Mat::Constant(1, 1, loss.bce), kTight);
  b.Expect("output:loss", Mat::Constant(1, 1, loss.total), kTight);
  b.ExpectParameterGradients(net.store(), grads, kTight);
  b.ExpectAllCompared();
}

}  // namespace
}  // namespace wts::learning
