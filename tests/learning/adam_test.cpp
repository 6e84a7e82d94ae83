// Adam against a hand-computed two-step example, decoupled weight decay, clipping, state save/restore.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "learning/adam.h"

namespace wts::learning {
namespace {

TEST(Adam, TwoStepsByHand) {
  AdamOptions o;
  o.lr = 0.1;
  Adam<double> adam(2, o);
  Eigen::VectorXd p(2), g(2);
  p << 1.0, -2.0;
  g << 0.5, -1.0;
  adam.Step(p, g);
  // step 1: m = 0.1 g = (0.05, -0.1), v = 0.001 g^2 = (0.00025, 0.001); m^ = g, v^ = g^2
  // p -= 0.1 * g / (|g| + 1e-8)
  EXPECT_NEAR(adam.m()[0], 0.05, 1e-15);
  EXPECT_NEAR(adam.v()[1], 0.001, 1e-15);
  EXPECT_NEAR(p[0], 1.0 - 0.1 * 0.5 / (0.5 + 1e-8), 1e-15);
  EXPECT_NEAR(p[1], -2.0 + 0.1 * 1.0 / (1.0 + 1e-8), 1e-15);
  g << 0.1, 0.2;
  adam.Step(p, g);
  EXPECT_EQ(adam.step_count(), 2);
  // step 2: m = 0.9 m + 0.1 g = (0.055, -0.07); v = 0.999 v + 0.001 g^2 = (0.00025975, 0.001039)
  // bias corrections 1 - 0.9^2 = 0.19, 1 - 0.999^2 = 0.001999
  const double m0 = 0.055, m1 = -0.07, v0 = 0.00025975, v1 = 0.001039;
  EXPECT_NEAR(adam.m()[0], m0, 1e-15);
  EXPECT_NEAR(adam.m()[1], m1, 1e-15);
  EXPECT_NEAR(adam.v()[0], v0, 1e-15);
  EXPECT_NEAR(adam.v()[1], v1, 1e-15);
  const double p0 = 1.0 - 0.1 * 0.5 / (0.5 + 1e-8) - 0.1 * (m0 / 0.19) / (std::sqrt(v0 / 0.001999) + 1e-8);
  const double p1 = -2.0 + 0.1 * 1.0 / (1.0 + 1e-8) - 0.1 * (m1 / 0.19) / (std::sqrt(v1 / 0.001999) + 1e-8);
  EXPECT_NEAR(p[0], p0, 1e-12);
  EXPECT_NEAR(p[1], p1, 1e-12);
  // the same numbers written out: 0.9 - 0.0803033 and -1.9 + 0.0511021
  EXPECT_NEAR(p[0], 0.9 - 0.08030334, 1e-6);
  EXPECT_NEAR(p[1], -1.9 + 0.05110206, 1e-6);
}

TEST(Adam, WeightDecayIsDecoupled) {
  AdamOptions o;
  o.lr = 0.1;
  o.weight_decay = 0.5;
  Adam<double> adam(1, o);
  Eigen::VectorXd p(1), g(1);
  p << 2.0;
  g << 0.0;
  adam.Step(p, g);
  // zero gradient: only p <- p (1 - lr wd); the decay never enters m (AdamW, not L2)
  EXPECT_DOUBLE_EQ(p[0], 2.0 * (1 - 0.05));
  EXPECT_EQ(adam.m()[0], 0.0);
}

TEST(Adam, ClipsTheGlobalNorm) {
  AdamOptions o;
  o.clip_grad_norm = 1.0;
  Adam<double> adam(2, o);
  Eigen::VectorXd p = Eigen::VectorXd::Zero(2), g(2);
  g << 3.0, 4.0;
  EXPECT_DOUBLE_EQ(adam.Step(p, g), 5.0);
  const double c = 1.0 / (5.0 + 1e-6);
  EXPECT_NEAR(adam.m()[0], 0.1 * 3.0 * c, 1e-15);
  EXPECT_NEAR(adam.m()[1], 0.1 * 4.0 * c, 1e-15);
}

TEST(Adam, BadInputIsAnError) {
  AdamOptions o;
  o.lr = -1;
  EXPECT_THROW(Adam<float>(3, o), std::runtime_error);
  Adam<double> adam(2, AdamOptions{});
  Eigen::VectorXd p = Eigen::VectorXd::Zero(2), g(2);
  g << 1.0, std::nan("");
  EXPECT_THROW(adam.Step(p, g), std::runtime_error);
  Eigen::VectorXd short_g = Eigen::VectorXd::Zero(1);
  EXPECT_THROW(adam.Step(p, short_g), wts::InternalError);
}

TEST(Adam, StateRoundTripResumesExactly) {
  const std::string path = (std::filesystem::temp_directory_path() / "wts_adam_state_test.bin").string();
  AdamOptions o;
  o.lr = 0.01;
  Adam<float> a(3, o), b(3, o);
  Eigen::VectorXf pa(3), g(3);
  pa << 1, 2, 3;
  g << 0.1f, -0.2f, 0.3f;
  a.Step(pa, g);
  a.Step(pa, g);
  a.SaveState(path);
  b.LoadState(path);
  EXPECT_EQ(b.step_count(), 2);
  Eigen::VectorXf pb = pa;
  g << -0.4f, 0.5f, 0.05f;
  a.Step(pa, g);
  b.Step(pb, g);
  EXPECT_EQ(pa, pb);
  Adam<float> wrong(4, o);
  try {
    wrong.LoadState(path);
    FAIL() << "size mismatch accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  // truncated
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 4);
  EXPECT_THROW(b.LoadState(path), std::runtime_error);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace wts::learning
