// The Generative baseline's CVAE (learning/cvae.h, learning/cvae_trainer.h): the loss terms and the whole
// ForwardBackward against finite differences (double, fixed eps), Sample == the forward's reconstruction,
// float vs double, config and input errors, the checkpoint round trip and the refusals between affordance and
// cvae checkpoints, and a few hundred training steps on two clusters of q under two conditions whose samples
// then land in the right cluster.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "learning/cvae.h"
#include "learning/cvae_trainer.h"
#include "learning/gradient_check.h"
#include "learning/model.h"

namespace wts::learning {
namespace {

namespace fs = std::filesystem;
using Eigen::VectorXd;

ModelConfig TinyCvae(double pos_scale = 1.0, double beta = 1.0) {
  ModelConfig c;
  c.architecture = "cvae";
  c.dof = 3;
  c.overrides = {{"a", 4},
                 {"b", 5},
                 {"C", 6},
                 {"G", 7},
                 {"max1", 10},
                 {"max2", 4},
                 {"K1", 4},
                 {"K2", 3},
                 {"r1", 0.12},
                 {"r2", 0.3},
                 {"Z", 2},
                 {"beta", beta},
                 {"pos_scale", pos_scale},
                 {"q_lower", {-1.5, -2.0, -3.0}},
                 {"q_upper", {1.5, 1.0, 3.0}}};
  return c;
}

template <typename T>
MatrixX3<T> Cloud(int n, std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  MatrixX3<T> m(n, 3);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<T>(u(rng));
  return m;
}

template <typename T>
SceneClouds<T> Scene(int n_target, int n_obstacle, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  SceneClouds<T> s;
  s.target = Cloud<T>(n_target, rng, 0.0, 0.25);
  s.obstacle = Cloud<T>(n_obstacle, rng, 0.1, 0.4);
  return s;
}

template <typename T>
std::vector<VectorX<T>> Qs(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.4, 0.9);
  std::vector<VectorX<T>> qs(static_cast<std::size_t>(n));
  for (auto& q : qs) {
    q.resize(3);
    for (int j = 0; j < 3; ++j) q[j] = static_cast<T>(u(rng));
  }
  return qs;
}

template <typename T>
MatrixRM<T> Eps(int rows, int cols, std::uint64_t seed) {
  MatrixRM<T> e(rows, cols);
  for (int i = 0; i < rows * cols; ++i)
    e.data()[i] = static_cast<T>(HashNormal(seed, static_cast<uint64_t>(i)));
  return e;
}

MatrixRM<double> Random(int rows, int cols, std::uint64_t seed, double scale = 1.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-scale, scale);
  MatrixRM<double> m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = u(rng);
  return m;
}

void Randomise(CvaeModel<double>& m, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  auto p = m.parameters();
  for (Eigen::Index i = 0; i < p.size(); ++i) p[i] = u(rng);
}

Eigen::Map<VectorXd> Flat(MatrixRM<double>& m) {
  return Eigen::Map<VectorXd>(m.data(), m.size());
}

TEST(CvaeLossTerms, KlMatchesClosedFormAndFiniteDifferences) {
  MatrixRM<double> mu = Random(3, 4, 1), lv = Random(3, 4, 2, 1.5);
  MatrixRM<double> dmu, dlv;
  const double scale = 0.7;
  const double kl = GaussianKl(mu, lv, scale, &dmu, &dlv);
  double expected = 0;  // KL of each 1-d Gaussian: log(1/sigma) + (sigma^2 + mu^2) / 2 - 1/2
  for (Eigen::Index i = 0; i < mu.size(); ++i) {
    const double sigma = std::exp(0.5 * lv.data()[i]);
    expected += -std::log(sigma) + 0.5 * (sigma * sigma + mu.data()[i] * mu.data()[i]) - 0.5;
  }
  EXPECT_NEAR(kl, expected, 1e-12);
  EXPECT_EQ(
      GaussianKl<double>(MatrixRM<double>::Zero(2, 3), MatrixRM<double>::Zero(2, 3), 1.0, nullptr, nullptr),
      0.0);  // N(0, I) against itself
  auto f = [&] { return scale * GaussianKl<double>(mu, lv, 1.0, nullptr, nullptr); };
  const GradientCheckResult rm = CheckGradient(f, Flat(mu), Flat(dmu));
  EXPECT_LT(rm.max_rel_error, 1e-7) << "d KL / d mu: " << rm.Report();
  const GradientCheckResult rl = CheckGradient(f, Flat(lv), Flat(dlv));
  EXPECT_LT(rl.max_rel_error, 1e-7) << "d KL / d logvar: " << rl.Report();
}

TEST(CvaeLossTerms, ReconstructionMatchesFiniteDifferences) {
  MatrixRM<double> pred = Random(4, 3, 3), target = Random(4, 3, 4);
  MatrixRM<double> dpred;
  const double scale = 1.3;
  const double l = SquaredError(pred, target, scale, &dpred);
  EXPECT_NEAR(l, (pred - target).squaredNorm(), 1e-14);
  auto f = [&] { return scale * SquaredError<double>(pred, target, 1.0, nullptr); };
  const GradientCheckResult r = CheckGradient(f, Flat(pred), Flat(dpred));
  EXPECT_LT(r.max_rel_error, 1e-7) << r.Report();
}

TEST(CvaeLossTerms, ReparameterisationMatchesFiniteDifferences) {
  MatrixRM<double> mu = Random(3, 4, 5), lv = Random(3, 4, 6), eps = Random(3, 4, 7, 2.0);
  const MatrixRM<double> R = Random(3, 4, 8);
  MatrixRM<double> z;
  ReparameteriseForward(mu, lv, eps, z);
  EXPECT_NEAR(z(1, 2), mu(1, 2) + std::exp(0.5 * lv(1, 2)) * eps(1, 2), 1e-14);
  MatrixRM<double> dmu = MatrixRM<double>::Zero(3, 4), dlv = MatrixRM<double>::Zero(3, 4);
  ReparameteriseBackward(lv, eps, R, dmu, dlv);
  auto f = [&] {
    MatrixRM<double> zz;
    ReparameteriseForward(mu, lv, eps, zz);
    return (zz.array() * R.array()).sum();
  };
  const GradientCheckResult rm = CheckGradient(f, Flat(mu), Flat(dmu));
  EXPECT_LT(rm.max_rel_error, 1e-7) << rm.Report();
  const GradientCheckResult rl = CheckGradient(f, Flat(lv), Flat(dlv));
  EXPECT_LT(rl.max_rel_error, 1e-7) << rl.Report();
}

// The whole loss (reconstruction + beta KL through decoder, reparameterisation, encoder, global max and both
// set abstraction stacks) against central differences in every parameter, at fixed eps.
TEST(CvaeModelTest, ForwardBackwardMatchesFiniteDifferencesInEveryParameter) {
  for (const double pos_scale : {1.0, 10.0}) {
    for (const double beta : {1.0, 0.3}) {
      for (const int n_obstacle : {25, 0}) {
        CvaeModel<double> model(TinyCvae(pos_scale, beta), 1);
        Randomise(model, 2);
        auto ws = model.MakeWorkspace();
        const SceneClouds<double> scene = Scene<double>(40, n_obstacle, 3);
        const std::vector<VectorX<double>> qs = Qs<double>(5, 4);
        const MatrixRM<double> eps = Eps<double>(5, model.latent(), 5);
        const double scale = 0.37;
        VectorXd grad = VectorXd::Zero(model.parameters().size());
        const CvaeLoss<double> loss = model.ForwardBackward(scene, qs, eps, scale, grad, *ws);
        EXPECT_NEAR(loss.total, loss.recon + beta * loss.kl, 1e-12);
        EXPECT_GT(loss.recon, 0.0);
        EXPECT_GT(loss.kl, 0.0);
        VectorXd none;
        auto f = [&] { return scale * model.ForwardBackward(scene, qs, eps, 1.0, none, *ws).total; };
        Eigen::Map<VectorXd> p = model.parameters();
        const GradientCheckResult r = CheckGradient(f, p, grad, 1e-4);
        const std::string tag = "pos_scale " + std::to_string(pos_scale) + ", beta " + std::to_string(beta) +
                                ", " + std::to_string(n_obstacle) + " obstacle points";
        EXPECT_LT(r.max_rel_error, 1e-5) << tag << ": " << r.Report();
        EXPECT_EQ(r.checked, p.size());
        // every parameter tensor gets a gradient (the obstacle encoder only with obstacle points)
        for (const ParameterSpec& s : model.store().specs()) {
          const bool obstacle = s.name.rfind("sa_obstacle", 0) == 0;
          if (s.name.find(".bias") != std::string::npos) continue;  // a bias may sit behind a dead ReLU
          if (obstacle && n_obstacle == 0) {
            EXPECT_EQ(s.ref.Of(grad.data()).norm(), 0.0) << s.name;
          } else {
            EXPECT_GT(s.ref.Of(grad.data()).norm(), 0.0) << tag << ": " << s.name;
          }
        }
      }
    }
  }
}

TEST(CvaeModelTest, ParameterNamesAndSizes) {
  CvaeModel<float> model(TinyCvae(), 1);
  const std::vector<std::string> names = model.parameter_names();
  EXPECT_EQ(names.front(), "sa_target.1.mlp.0.weight");
  int enc = -1, dec = -1;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == "enc.0.weight") enc = static_cast<int>(i);
    if (names[i] == "dec.0.weight") dec = static_cast<int>(i);
  }
  ASSERT_GE(enc, 0);
  ASSERT_GT(dec, enc);
  EXPECT_EQ(names.back(), "dec.2.bias");
  const auto& specs = model.store().specs();
  const int C2 = model.condition_size();
  EXPECT_EQ(C2, 2 * 6 + 6);
  EXPECT_EQ(specs[static_cast<std::size_t>(enc)].cols, 3 + C2);     // [q_n, c]
  EXPECT_EQ(specs[static_cast<std::size_t>(dec)].cols, 2 + C2);     // [z, c]
  EXPECT_EQ(specs[static_cast<std::size_t>(enc) + 4].rows, 2 * 2);  // enc.2.weight: 2Z outputs
  EXPECT_EQ(specs[static_cast<std::size_t>(dec)].rows, 7);          // H = G
  EXPECT_EQ(model.settings().Z, 2);
}

TEST(CvaeModelTest, SampleIsTheForwardsReconstructionAndFloatMatchesDouble) {
  CvaeModel<double> d(TinyCvae(10.0), 3);
  CvaeModel<float> f(TinyCvae(10.0), 3);
  ASSERT_EQ(d.parameters().size(), f.parameters().size());
  EXPECT_TRUE(d.parameters().cast<float>() == f.parameters()) << "same initial values for float and double";
  auto wd = d.MakeWorkspace();
  auto wf = f.MakeWorkspace();
  const SceneClouds<double> scene = Scene<double>(30, 20, 6);
  const std::vector<VectorX<double>> qs = Qs<double>(4, 7);
  const MatrixRM<double> eps = Eps<double>(4, 2, 8);
  VectorXd none;
  d.ForwardBackward(scene, qs, eps, 1.0, none, *wd);
  const VectorX<double> c = d.Encode(scene, *wd);
  ASSERT_EQ(c.size(), d.condition_size());
  // the mean points, in metres (pos_scale 10 is for the set abstractions only)
  EXPECT_NEAR(c[12], scene.target.col(0).mean(), 1e-12);
  EXPECT_NEAR(c[17], scene.obstacle.col(2).mean(), 1e-12);
  // Sample at the forward's z gives the forward's reconstruction (denormalised)
  CvaeWorkspace<double> again;
  d.ForwardBackward(scene, qs, eps, 1.0, none, again);
  for (int s = 0; s < 4; ++s) {
    const VectorX<double> zs = again.z.row(s).transpose();
    const VectorX<double> q = d.Sample(c, zs, *wd);
    const VectorX<double> expected = d.Denormalise(again.dec.output().row(s).transpose());
    EXPECT_LT((q - expected).norm(), 1e-12) << s;
  }
  // normalisation round trip, limits to -1 / +1
  const VectorX<double> lo = (VectorX<double>(3) << -1.5, -2.0, -3.0).finished();
  EXPECT_LT((d.Normalise(lo) + VectorX<double>::Ones(3)).norm(), 1e-15);
  EXPECT_LT((d.Denormalise(d.Normalise(qs[0])) - qs[0]).norm(), 1e-14);
  // float vs double
  SceneClouds<float> sf{scene.target.cast<float>(), scene.obstacle.cast<float>()};
  const VectorX<float> cf = f.Encode(sf, *wf);
  EXPECT_LT((cf.cast<double>() - c).norm(), 1e-4 * (1 + c.norm()));
  const VectorX<float> zf = VectorX<float>::Constant(2, 0.3f);
  const VectorX<double> qd = d.Sample(c, zf.cast<double>(), *wd);
  const VectorX<float> qf = f.Sample(cf, zf, *wf);
  EXPECT_LT((qf.cast<double>() - qd).norm(), 1e-4);
}

TEST(CvaeModelTest, BadConfigAndInputAreInputErrors) {
  auto throws = [](ModelConfig c, const std::string& needle) {
    try {
      CvaeModel<float> m(c, 1);
      ADD_FAILURE() << "expected InputError containing " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  };
  ModelConfig c = TinyCvae();
  c.overrides.erase("beta");
  c.overrides.erase("Z");
  EXPECT_EQ(ResolveCvaeSettings(c).beta, 0.1);  // the defaults (docs/network.md: why not 1)
  EXPECT_EQ(ResolveCvaeSettings(c).Z, 8);
  c = TinyCvae();
  c.overrides.erase("q_lower");
  throws(c, "q_lower");
  c = TinyCvae();
  c.overrides["q_upper"] = {1.0, 1.0};
  throws(c, "q_upper has 2 entries");
  c = TinyCvae();
  c.overrides["q_upper"] = {1.5, -2.0, 3.0};
  throws(c, "q_lower[1] must be below q_upper[1]");
  c = TinyCvae();
  c.overrides["Z"] = 0;
  throws(c, "overrides.Z");
  c = TinyCvae();
  c.overrides["beta"] = -1;
  throws(c, "overrides.beta");
  c = TinyCvae();
  c.overrides["position_messages"] = true;
  throws(c, "position_messages");
  c = TinyCvae();
  c.overrides["bogus"] = 1;
  throws(c, "bogus");
  // the CVAE keys are not affordance overrides, and a cvae config is not an affordance model
  ModelConfig g = TinyCvae();
  g.architecture = "pointnet-joint";
  EXPECT_THROW(ValidateConfig(g), InputError);
  EXPECT_THROW(MakeModel<float>(TinyCvae(), 1), InputError);
  EXPECT_NO_THROW(ModelConfig::FromJson(TinyCvae().ToJson()));

  CvaeModel<float> m(TinyCvae(), 1);
  auto ws = m.MakeWorkspace();
  const SceneClouds<float> scene = Scene<float>(20, 5, 1);
  VectorX<float> none;
  const std::vector<VectorX<float>> qs = Qs<float>(2, 1);
  EXPECT_THROW(m.ForwardBackward(scene, qs, Eps<float>(3, 2, 1), 1.0f, none, *ws), InputError);  // eps rows
  std::vector<VectorX<float>> short_q = qs;
  short_q[1].resize(2);
  EXPECT_THROW(m.ForwardBackward(scene, short_q, Eps<float>(2, 2, 1), 1.0f, none, *ws), InputError);
  SceneClouds<float> empty = scene;
  empty.target.resize(0, 3);
  EXPECT_THROW(m.Encode(empty, *ws), InputError);
  EXPECT_THROW(m.Sample(VectorX<float>::Zero(3), VectorX<float>::Zero(2), *ws), InputError);
  EXPECT_THROW(m.Sample(VectorX<float>::Zero(m.condition_size()), VectorX<float>::Zero(5), *ws), InputError);
}

class CvaeCheckpoint : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("wts_cvae_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

void ExpectOneLineInputError(const std::function<void()>& call, const std::string& needle) {
  try {
    call();
    ADD_FAILURE() << "expected InputError containing " << needle;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
}

TEST_F(CvaeCheckpoint, RoundTripAndRefusals) {
  const std::string path = (dir_ / "g.wtsm").string();
  CvaeModel<float> m(TinyCvae(10.0, 0.5), 9);
  SaveCvae(path, m, {{"skill", "grasp"}});
  nlohmann::json header;
  const auto back = LoadCvae(path, &header);
  EXPECT_TRUE(back->parameters() == m.parameters());
  EXPECT_EQ(back->config().ToJson(), m.config().ToJson());
  EXPECT_EQ(back->settings().beta, 0.5);
  EXPECT_EQ(header["extra"]["skill"], "grasp");
  EXPECT_EQ(header["config"]["architecture"], "cvae");

  // an affordance checkpoint is not a cvae, and a cvae is not an affordance model
  const std::string graph = (dir_ / "a.wtsm").string();
  ModelConfig gc;
  gc.architecture = "pointnet-joint";
  gc.dof = 3;
  gc.overrides = {{"a", 4}, {"b", 5}, {"C", 6}, {"G", 5}, {"max1", 10}, {"max2", 4}, {"K1", 4}, {"K2", 3}};
  SaveCheckpoint(graph, *MakeModel<float>(gc, 1), {});
  ExpectOneLineInputError([&] { LoadCvae(graph); }, "is a pointnet-joint model, not a cvae");
  ExpectOneLineInputError([&] { LoadCheckpoint(path); }, "is a cvae model");
  ExpectOneLineInputError([&] { LoadCheckpoint(path); }, "use --method generative");

  // truncated
  const std::string cut = (dir_ / "cut.wtsm").string();
  fs::copy_file(path, cut);
  fs::resize_file(cut, fs::file_size(cut) - 8);
  ExpectOneLineInputError([&] { LoadCvae(cut); }, "truncated");
  // a header whose limits do not suit its dof
  {
    std::ifstream in(path, std::ios::binary);
    std::string line;
    std::getline(in, line);
    const std::string rest((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    nlohmann::json h = nlohmann::json::parse(line);
    h["config"]["overrides"]["q_upper"] = {1.0};
    std::ofstream out((dir_ / "bad.wtsm").string(), std::ios::binary);
    out << h.dump() << "\n" << rest;
  }
  ExpectOneLineInputError([&] { LoadCvae((dir_ / "bad.wtsm").string()); }, "q_upper");
  EXPECT_THROW(LoadCvae((dir_ / "none.wtsm").string()), IoError);
}

// Two conditions (the same target shape at two places, as a mug moved across the table) with a cluster of
// q each: after a few hundred Adam steps the decoder's samples from the prior land near the condition's
// cluster, and far from the other one.
TEST(CvaeTraining, SamplesLandInTheConditionsCluster) {
  ModelConfig config = TinyCvae(10.0);
  config.overrides["G"] = 32;
  config.overrides["C"] = 8;
  const std::vector<double> centre_a = {-0.8, 0.5, 1.5}, centre_b = {0.7, -1.2, -1.5};
  std::vector<TrainScene> scenes;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (int k = 0; k < 8; ++k) {
    const bool a = k % 2 == 0;
    TrainScene s;
    s.name = "synthetic " + std::to_string(k);
    s.clouds = Scene<float>(30, 10, 100 + static_cast<uint64_t>(k));
    const float shift = a ? 0.3f : -0.3f;  // target 30 cm to the left or to the right
    s.clouds.target.col(1).array() += shift;
    for (int i = 0; i < 12; ++i) {
      RobotInput<float> r;
      r.q.resize(3);
      for (int j = 0; j < 3; ++j)
        r.q[j] = static_cast<float>((a ? centre_a : centre_b)[static_cast<std::size_t>(j)] + noise(rng));
      s.robots.push_back(r);
      s.labels.push_back(1.0f);
    }
    // a failed sample in the other cluster: not trained on
    RobotInput<float> neg;
    neg.q = Eigen::Map<const Eigen::VectorXd>((a ? centre_b : centre_a).data(), 3).cast<float>();
    s.robots.push_back(neg);
    s.labels.push_back(0.0f);
    scenes.push_back(std::move(s));
  }
  TrainScene no_positive = scenes[0];
  no_positive.name = "no positive";
  for (float& y : no_positive.labels) y = 0.0f;
  scenes.push_back(no_positive);

  TrainOptions options;
  options.epochs = 60;
  options.batch_size = 24;  // 2 scenes a step: 4 steps an epoch over the 7 training scenes
  options.seed = 3;
  options.validation_fraction = 0.125;
  options.adam.lr = 3e-3;
  options.threads = 2;
  options.progress = false;
  CvaeModel<float> model(config, 5);
  const CvaeTrainSummary summary = TrainCvae(model, scenes, options);
  EXPECT_EQ(summary.skipped_scenes, 1);
  EXPECT_EQ(summary.scenes, 8);
  EXPECT_EQ(summary.samples, 8 * 12);
  EXPECT_EQ(summary.train_scenes + summary.val_scenes, 8);
  ASSERT_EQ(summary.epochs.size(), 60u);
  ASSERT_NE(summary.best(), nullptr);
  EXPECT_LT(*summary.best()->val_loss, summary.epochs.front().val_loss.value());

  auto ws = model.MakeWorkspace();
  Rng draw(77);
  for (int k = 0; k < 2; ++k) {
    const std::vector<double>& mine = k == 0 ? centre_a : centre_b;
    const std::vector<double>& other = k == 0 ? centre_b : centre_a;
    const VectorX<float> c = model.Encode(scenes[static_cast<std::size_t>(k)].clouds, *ws);
    int near = 0;
    for (int i = 0; i < 20; ++i) {
      VectorX<float> z(2);
      for (int j = 0; j < 2; ++j) z[j] = static_cast<float>(draw.Normal());
      const VectorX<double> q = model.Sample(c, z, *ws).cast<double>();
      const double d_mine = (q - Eigen::Map<const VectorXd>(mine.data(), 3)).norm();
      const double d_other = (q - Eigen::Map<const VectorXd>(other.data(), 3)).norm();
      near += d_mine < 0.5 && d_mine < d_other ? 1 : 0;
    }
    EXPECT_GE(near, 16) << "condition " << k << ": " << near << " of 20 samples near its cluster";
  }
}

// Training is the same for any thread count, and refuses what it does not support.
TEST(CvaeTraining, ThreadsDoNotChangeTheParametersAndUnsupportedOptionsAreRefused) {
  std::vector<TrainScene> scenes;
  for (int k = 0; k < 5; ++k) {
    TrainScene s;
    s.name = "s" + std::to_string(k);
    s.clouds = Scene<float>(25, 8, 200 + static_cast<uint64_t>(k));
    for (const VectorX<float>& q : Qs<float>(6, 300 + static_cast<uint64_t>(k))) {
      RobotInput<float> r;
      r.q = q;
      s.robots.push_back(r);
      s.labels.push_back(k % 2 == 0 || s.labels.size() % 2 == 0 ? 1.0f : 0.0f);
    }
    scenes.push_back(std::move(s));
  }
  TrainOptions o;
  o.epochs = 3;
  o.batch_size = 7;
  o.seed = 1;
  o.adam.lr = 1e-3;
  o.progress = false;
  CvaeModel<float> one(TinyCvae(10.0), 2), two(TinyCvae(10.0), 2);
  o.threads = 1;
  TrainCvae(one, scenes, o);
  o.threads = 3;
  TrainCvae(two, scenes, o);
  EXPECT_TRUE(one.parameters() == two.parameters());
  CvaeModel<float> fresh(TinyCvae(10.0), 2);
  EXPECT_FALSE(fresh.parameters() == one.parameters());

  TrainOptions resume = o;
  resume.state = "x.state";
  EXPECT_THROW(TrainCvae(fresh, scenes, resume), InputError);
  TrainOptions yaw = o;
  yaw.yaw_augmentation = 0.1;
  EXPECT_THROW(TrainCvae(fresh, scenes, yaw), InputError);
  std::vector<TrainScene> negatives = scenes;
  for (TrainScene& s : negatives)
    for (float& y : s.labels) y = 0.0f;
  EXPECT_THROW(TrainCvae(fresh, negatives, o), InputError);
}

}  // namespace
}  // namespace wts::learning
