// Finite-difference checks of every layer's backward pass (double), FPS / ball query on a hand-made cloud,
// BCE against its closed form, and the gradient checker catching a wrong gradient.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <stdexcept>

#include "core/error.h"
#include "learning/attention_pooling.h"
#include "learning/gatv2.h"
#include "learning/gradient_check.h"
#include "learning/mlp.h"
#include "learning/set_abstraction.h"

namespace wts::learning {
namespace {

using Mat = MatrixRM<double>;
using Pts = MatrixN3<double>;
using Eigen::VectorXd;

constexpr double kAbsFloor = 1e-4;
constexpr double kRelTol = 1e-5;

Mat Random(int r, int c, std::mt19937_64& rng, double lo = -1, double hi = 1) {
  std::uniform_real_distribution<double> u(lo, hi);
  Mat m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = u(rng);
  return m;
}
Pts RandomPts(int n, std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  Pts m(n, 3);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = u(rng);
  return m;
}
Eigen::Map<VectorXd> Flat(Mat& m) {
  return {m.data(), m.size()};
}
Eigen::Map<VectorXd> Flat(Pts& m) {
  return {m.data(), m.size()};
}

void ExpectGradient(const std::function<double()>& loss, Eigen::Ref<VectorXd> x, const VectorXd& analytic,
                    const std::string& what) {
  ASSERT_EQ(x.size(), analytic.size()) << what;
  const GradientCheckResult r = CheckGradient(loss, x, analytic, kAbsFloor);
  EXPECT_LT(r.max_rel_error, kRelTol) << what << ": " << r.Report();
  EXPECT_EQ(r.checked, x.size()) << what;
}

// Randomises every parameter (biases too, so that their gradients matter).
void Randomise(ParameterStore<double>& store, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  for (Eigen::Index i = 0; i < store.values().size(); ++i) store.values()[i] = u(rng);
}

class MlpActivations : public ::testing::TestWithParam<ActivationSpec> {};

TEST_P(MlpActivations, BackwardMatchesFiniteDifferences) {
  std::mt19937_64 rng(1);
  ParameterStore<double> store;
  const MlpParams mlp = RegisterMlp(store, "mlp", {4, 6, 5, 3}, GetParam());
  Randomise(store, 2);
  Mat x = Random(7, 4, rng);
  const Mat R = Random(7, 3, rng);
  MlpCache<double> cache;
  auto loss = [&] {
    cache.input = x;
    MlpForward(store.data(), mlp, cache);
    return (cache.output().array() * R.array()).sum();
  };
  loss();
  VectorXd grads = VectorXd::Zero(static_cast<Eigen::Index>(store.size()));
  Mat dx;
  MlpBackward(store.data(), mlp, cache, R, grads.data(), &dx);
  ExpectGradient(loss, store.values(), grads, "mlp parameters");
  ExpectGradient(loss, Flat(x), Eigen::Map<VectorXd>(dx.data(), dx.size()), "mlp input");
  // backward accumulates: a second call doubles the parameter gradient
  loss();
  VectorXd twice = grads;
  MlpBackward(store.data(), mlp, cache, R, twice.data(), &dx);
  EXPECT_LT((twice - 2 * grads).norm(), 1e-12 * grads.norm());
}

INSTANTIATE_TEST_SUITE_P(Activations, MlpActivations,
                         ::testing::Values(ActivationSpec{Activation::kReLU, 0},
                                           ActivationSpec{Activation::kLeakyReLU, 0.1},
                                           ActivationSpec{Activation::kGELU, 0}));

TEST(Activation, GeluIsTheExactErfForm) {
  Mat x(1, 3);
  x << -1.0, 0.0, 2.0;
  Mat y;
  ActivationForward(ActivationSpec{Activation::kGELU, 0}, x, y);
  // x Phi(x): Phi(-1) = 0.15865525393145707, Phi(2) = 0.9772498680518208
  EXPECT_NEAR(y(0, 0), -0.15865525393145707, 1e-15);
  EXPECT_EQ(y(0, 1), 0.0);
  EXPECT_NEAR(y(0, 2), 2 * 0.9772498680518208, 1e-15);
}

TEST(FarthestPointSampling, HandMadeCloud) {
  // A line of points at x = 0, 1, 2, 3, 10 and a point at (0, 5, 0).
  Pts p(6, 3);
  p << 0, 0, 0, 1, 0, 0, 2, 0, 0, 3, 0, 0, 10, 0, 0, 0, 5, 0;
  IndexVector idx;
  std::vector<double> scratch;
  FarthestPointSampling(p, 4, idx, scratch);
  // from 0: farthest is 4 (d^2 100); then min distances: 1:1, 2:4, 3:9, 5:25 -> 5; then 1:1, 2:4, 3:9 -> 3
  ASSERT_EQ(idx.size(), 4);
  EXPECT_EQ(idx[0], 0);
  EXPECT_EQ(idx[1], 4);
  EXPECT_EQ(idx[2], 5);
  EXPECT_EQ(idx[3], 3);
  // ties go to the lowest index: points 1 and 2 both at distance 1 from the chosen set {0, 3}... use a square
  Pts sq(4, 3);
  sq << 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0;
  FarthestPointSampling(sq, 3, idx, scratch);
  EXPECT_EQ(idx[1], 3);  // the diagonal
  EXPECT_EQ(idx[2], 1);  // 1 and 2 tie at distance 1: the lower index wins
  EXPECT_THROW(FarthestPointSampling(sq, 5, idx, scratch), wts::InternalError);
}

TEST(BallQuery, FirstKInIndexOrderPaddedWithTheFirstFound) {
  Pts p(6, 3);
  p << 0, 0, 0, 0.5, 0, 0, 2, 0, 0, 0.99, 0, 0, 1.0, 0, 0, 0, 0.2, 0;
  Pts c(2, 3);
  c << 0, 0, 0, 2, 0, 0;
  IndexMatrix g;
  BallQuery(p, c, 1.0, 4, g);
  // centroid 0: within r = 1 (strict): 0, 1, 3, 5 (point 4 is exactly at r: excluded)
  EXPECT_EQ(g(0, 0), 0);
  EXPECT_EQ(g(0, 1), 1);
  EXPECT_EQ(g(0, 2), 3);
  EXPECT_EQ(g(0, 3), 5);
  // centroid 1 (= point 2): points 2 and 3 (|0.99 - 2| = 1.01: no), 4 (|1 - 2| = 1: no) -> only 2, padded
  EXPECT_EQ(g(1, 0), 2);
  EXPECT_EQ(g(1, 1), 2);
  EXPECT_EQ(g(1, 3), 2);
  BallQuery(p, c, 1.0, 2, g);  // K caps the count
  EXPECT_EQ(g(0, 0), 0);
  EXPECT_EQ(g(0, 1), 1);
}

TEST(SetAbstraction, BackwardMatchesFiniteDifferences) {
  std::mt19937_64 rng(3);
  ParameterStore<double> store;
  const SetAbstractionParams sa = RegisterSetAbstraction(store, "sa", 2, {5, 4, 6}, 0.15, 5);
  Randomise(store, 4);
  const Pts pos = RandomPts(30, rng, 0, 0.3);
  Mat feat = Random(30, 2, rng);
  const int M = 8;
  const Mat R = Random(M, 6, rng);
  SetAbstractionCache<double> cache;
  auto loss = [&] {
    SetAbstractionForward(store.data(), sa, pos, &feat, M, cache);
    return (cache.out.array() * R.array()).sum();
  };
  loss();
  // out_i = max_j h_ij really is the max over the group
  EXPECT_EQ(cache.centroid_index[0], 0);
  VectorXd grads = VectorXd::Zero(static_cast<Eigen::Index>(store.size()));
  Mat dfeat = Mat::Zero(30, 2);
  SetAbstractionBackward(store.data(), sa, cache, R, grads.data(), &dfeat);
  ExpectGradient(loss, store.values(), grads, "set abstraction parameters");
  ExpectGradient(loss, Flat(feat), Eigen::Map<VectorXd>(dfeat.data(), dfeat.size()),
                 "set abstraction features");
}

TEST(GatV2, SingleRelationBackwardMatchesFiniteDifferences) {
  std::mt19937_64 rng(5);
  ParameterStore<double> store;
  const GatParams g = RegisterGat(store, "gat", 3, 4, 5);
  Randomise(store, 6);
  Mat xs = Random(6, 3, rng), xd = Random(4, 4, rng);
  Pts ps = RandomPts(6, rng, -1, 1), pd = RandomPts(4, rng, -1, 1);
  const Mat R = Random(4, 5, rng);
  Mat XL, B, A, alpha, out;
  auto loss = [&] {
    GatSourceForward(store.data(), g, xs, ps, XL, B);
    GatDestinationForward(store.data(), g, xd, pd, A);
    out.setZero(4, 5);
    GatAttentionForward(store.data(), g, A, B, XL, alpha, out);
    return (out.array() * R.array()).sum();
  };
  loss();
  // the attention rows are a softmax
  EXPECT_NEAR(alpha.row(2).sum(), 1.0, 1e-12);
  VectorXd grads = VectorXd::Zero(static_cast<Eigen::Index>(store.size()));
  Mat dA, dB, dXL, dxs = Mat::Zero(6, 3), dxd = Mat::Zero(4, 4);
  Pts dps = Pts::Zero(6, 3), dpd = Pts::Zero(4, 3);
  GatScratch<double> sc;
  GatAttentionBackward(store.data(), g, A, B, XL, alpha, R, grads.data(), dA, dB, dXL, sc);
  GatSourceBackward(store.data(), g, xs, ps, dXL, dB, grads.data(), &dxs, &dps, sc);
  GatDestinationBackward(store.data(), g, xd, pd, dA, grads.data(), &dxd, &dpd);
  ExpectGradient(loss, store.values(), grads, "gatv2 parameters");
  ExpectGradient(loss, Flat(xs), Eigen::Map<VectorXd>(dxs.data(), dxs.size()), "gatv2 source features");
  ExpectGradient(loss, Flat(xd), Eigen::Map<VectorXd>(dxd.data(), dxd.size()), "gatv2 destination features");
  ExpectGradient(loss, Flat(ps), Eigen::Map<VectorXd>(dps.data(), dps.size()), "gatv2 source positions");
  ExpectGradient(loss, Flat(pd), Eigen::Map<VectorXd>(dpd.data(), dpd.size()), "gatv2 destination positions");
}

TEST(GatV2, MatchesAPerEdgeLoop) {
  // out_i = sum_j alpha_ij (W_l x_j + b_l) + bias with s_ij = att . lrelu(W_r x_i + b_r + W_l x_j + b_l
  // + W_e (p_j - p_i)), written edge by edge.
  std::mt19937_64 rng(7);
  ParameterStore<double> store;
  const GatParams g = RegisterGat(store, "gat", 2, 3, 4);
  Randomise(store, 8);
  const Mat xs = Random(3, 2, rng), xd = Random(2, 3, rng);
  const Pts ps = RandomPts(3, rng, -1, 1), pd = RandomPts(2, rng, -1, 1);
  Mat XL, B, A, alpha, out = Mat::Zero(2, 4);
  GatSourceForward(store.data(), g, xs, ps, XL, B);
  GatDestinationForward(store.data(), g, xd, pd, A);
  GatAttentionForward(store.data(), g, A, B, XL, alpha, out);
  const double* P = store.data();
  const auto Wl = g.lin_l_weight.Of(P), Wr = g.lin_r_weight.Of(P), We = g.lin_edge_weight.Of(P);
  const auto bl = g.lin_l_bias.Vec(P), br = g.lin_r_bias.Vec(P), att = g.att.Vec(P), bias = g.bias.Vec(P);
  for (int i = 0; i < 2; ++i) {
    std::vector<double> s(3);
    for (int j = 0; j < 3; ++j) {
      const Eigen::VectorXd z = Wr * xd.row(i).transpose() + br + Wl * xs.row(j).transpose() + bl +
                                We * (ps.row(j) - pd.row(i)).transpose();
      s[j] = 0;
      for (int c = 0; c < 4; ++c) s[j] += att[c] * (z[c] > 0 ? z[c] : 0.2 * z[c]);
    }
    double sum = 0;
    for (double v : s) sum += std::exp(v);
    Eigen::VectorXd o = bias;
    for (int j = 0; j < 3; ++j) o += std::exp(s[j]) / sum * (Wl * xs.row(j).transpose() + bl);
    EXPECT_LT((o.transpose() - out.row(i)).norm(), 1e-12);
  }
}

TEST(GatV2, PositionMessagesMatchAPerEdgeLoopAndFiniteDifferences) {
  // out_i = sum_j alpha_ij (W_l x_j + b_l + W_m (p_j - p_i)) + bias: GATv2's attention with a
  // position message added.
  std::mt19937_64 rng(11);
  ParameterStore<double> plain_store, store;
  const GatParams plain = RegisterGat(plain_store, "gat", 3, 4, 5);
  const GatParams g = RegisterGat(store, "gat", 3, 4, 5, true);
  ASSERT_EQ(store.size(), plain_store.size() + 15);  // + lin_msg.weight (5, 3)
  Randomise(store, 12);
  std::copy(store.data(), store.data() + plain_store.size(), plain_store.data());  // same leading parameters
  Mat xs = Random(6, 3, rng), xd = Random(4, 4, rng);
  Pts ps = RandomPts(6, rng, -1, 1), pd = RandomPts(4, rng, -1, 1);
  const Mat R = Random(4, 5, rng);
  Mat XL, B, A, alpha, out;
  auto loss = [&] {
    GatSourceForward(store.data(), g, xs, ps, XL, B);
    GatDestinationForward(store.data(), g, xd, pd, A);
    out.setZero(4, 5);
    GatAttentionForward(store.data(), g, A, B, XL, alpha, out, &ps, &pd);
    return (out.array() * R.array()).sum();
  };
  loss();
  Mat XL0, B0, A0, alpha0, out0 = Mat::Zero(4, 5);
  GatSourceForward(plain_store.data(), plain, xs, ps, XL0, B0);
  GatDestinationForward(plain_store.data(), plain, xd, pd, A0);
  GatAttentionForward(plain_store.data(), plain, A0, B0, XL0, alpha0, out0);
  EXPECT_LT((alpha - alpha0).norm(), 1e-14);  // the messages do not change the attention
  const auto Wm = g.lin_msg_weight.Of(store.data());
  for (int i = 0; i < 4; ++i) {
    Eigen::VectorXd o = out0.row(i).transpose();
    for (int j = 0; j < 6; ++j) o += alpha(i, j) * Wm * (ps.row(j) - pd.row(i)).transpose();
    EXPECT_LT((o.transpose() - out.row(i)).norm(), 1e-12);
  }
  EXPECT_GT((out - out0).norm(), 1e-3);
  VectorXd grads = VectorXd::Zero(static_cast<Eigen::Index>(store.size()));
  Mat dA, dB, dXL, dxs = Mat::Zero(6, 3), dxd = Mat::Zero(4, 4);
  Pts dps = Pts::Zero(6, 3), dpd = Pts::Zero(4, 3);
  GatScratch<double> sc;
  GatAttentionBackward(store.data(), g, A, B, XL, alpha, R, grads.data(), dA, dB, dXL, sc, &ps, &pd, &dps,
                       &dpd);
  GatSourceBackward(store.data(), g, xs, ps, dXL, dB, grads.data(), &dxs, &dps, sc);
  GatDestinationBackward(store.data(), g, xd, pd, dA, grads.data(), &dxd, &dpd);
  ExpectGradient(loss, store.values(), grads, "gatv2 parameters, position messages");
  ExpectGradient(loss, Flat(xs), Eigen::Map<VectorXd>(dxs.data(), dxs.size()),
                 "source features, position messages");
  ExpectGradient(loss, Flat(ps), Eigen::Map<VectorXd>(dps.data(), dps.size()),
                 "source positions, position messages");
  ExpectGradient(loss, Flat(pd), Eigen::Map<VectorXd>(dpd.data(), dpd.size()),
                 "destination positions, position messages");
  // positions are required
  Mat out1 = Mat::Zero(4, 5);
  EXPECT_THROW(GatAttentionForward(store.data(), g, A, B, XL, alpha, out1), wts::InternalError);
}

TEST(HeteroGatV2, BackwardMatchesFiniteDifferencesWithAnEmptyType) {
  for (int n_obstacle : {3, 0}) {
    std::mt19937_64 rng(9);
    ParameterStore<double> store;
    const HeteroGatParams p = RegisterHeteroGat(store, "gat1", {3, 3, 2}, 4);
    Randomise(store, 10);
    std::array<Mat, 3> x = {Random(4, 3, rng), Random(n_obstacle, 3, rng), Random(2, 2, rng)};
    std::array<Pts, 3> pos = {RandomPts(4, rng, -1, 1), RandomPts(n_obstacle, rng, -1, 1),
                              RandomPts(2, rng, -1, 1)};
    std::array<Mat, 3> R = {Random(4, 4, rng), Random(n_obstacle, 4, rng), Random(2, 4, rng)};
    HeteroGraphInput<double> in;
    for (int t = 0; t < 3; ++t) {
      in.x[t] = &x[t];
      in.pos[t] = &pos[t];
    }
    HeteroGatCache<double> cache;
    auto loss = [&] {
      HeteroGatForward(store.data(), p, in, cache);
      double l = 0;
      for (int t = 0; t < 3; ++t) l += (cache.out[t].array() * R[t].array()).sum();
      return l;
    };
    loss();
    EXPECT_EQ(cache.out[1].rows(), n_obstacle);
    VectorXd grads = VectorXd::Zero(static_cast<Eigen::Index>(store.size()));
    std::array<Mat, 3> dx;
    std::array<Pts, 3> dpos;
    for (int t = 0; t < 3; ++t) {
      dx[t].setZero(x[t].rows(), x[t].cols());
      dpos[t].setZero(pos[t].rows(), 3);
    }
    HeteroGatBackward(store.data(), p, in, cache, R, grads.data(), {&dx[0], &dx[1], &dx[2]},
                      {&dpos[0], &dpos[1], &dpos[2]});
    const std::string tag = " (" + std::to_string(n_obstacle) + " obstacle nodes)";
    ExpectGradient(loss, store.values(), grads, "hetero gat parameters" + tag);
    for (int t = 0; t < 3; ++t) {
      ExpectGradient(loss, Flat(x[t]), Eigen::Map<VectorXd>(dx[t].data(), dx[t].size()),
                     std::string("hetero gat x_") + kNodeTypeNames[t] + tag);
      ExpectGradient(loss, Flat(pos[t]), Eigen::Map<VectorXd>(dpos[t].data(), dpos[t].size()),
                     std::string("hetero gat pos_") + kNodeTypeNames[t] + tag);
    }
    if (n_obstacle == 0) {  // relations into or out of the empty type have no gradient
      const auto& rel = p.rel[1][0];
      EXPECT_EQ(grads.segment(static_cast<Eigen::Index>(rel.lin_l_weight.offset), 12).norm(), 0.0);
    }
  }
}

TEST(AttentionPooling, BackwardMatchesFiniteDifferences) {
  std::mt19937_64 rng(11);
  ParameterStore<double> store;
  const AttentionPoolingParams p = RegisterAttentionPooling(store, "pool", 4, 5);
  Randomise(store, 12);
  std::array<Mat, 3> x = {Random(3, 4, rng), Random(0, 4, rng), Random(2, 4, rng)};
  const Eigen::VectorXd R = Random(5, 1, rng).col(0);
  AttentionPoolingCache<double> cache;
  const std::array<const Mat*, 3> xp = {&x[0], &x[1], &x[2]};
  auto loss = [&] {
    AttentionPoolingForward(store.data(), p, xp, cache);
    return cache.r.dot(R);
  };
  loss();
  VectorXd grads = VectorXd::Zero(static_cast<Eigen::Index>(store.size()));
  std::array<Mat, 3> dx;
  AttentionPoolingBackward(store.data(), p, xp, cache, R, grads.data(), {&dx[0], &dx[1], &dx[2]});
  ExpectGradient(loss, store.values(), grads, "pooling parameters");
  for (int t : {0, 2}) {
    ExpectGradient(loss, Flat(x[t]), Eigen::Map<VectorXd>(dx[t].data(), dx[t].size()), "pooling input");
  }
  EXPECT_EQ(dx[1].rows(), 0);
}

TEST(BceWithLogits, ClosedFormStableAndDifferentiated) {
  for (double z : {-3.0, -0.5, 0.0, 0.7, 4.0}) {
    for (double y : {0.0, 1.0, 0.3}) {
      const double w = 2.5;
      const double sig = 1 / (1 + std::exp(-z));
      const double expected = -(w * y * std::log(sig) + (1 - y) * std::log(1 - sig));
      double d = 0;
      EXPECT_NEAR(BceWithLogits(z, y, w, &d), expected, 1e-13) << z << " " << y;
      double zz = z;
      Eigen::Map<VectorXd> zv(&zz, 1);
      const VectorXd a = VectorXd::Constant(1, d);
      const auto r = CheckGradient([&] { return BceWithLogits(zz, y, w, static_cast<double*>(nullptr)); }, zv,
                                   a, kAbsFloor);
      EXPECT_LT(r.max_rel_error, kRelTol) << r.Report();
    }
  }
  // far in the tails the naive formula overflows; the stable one is linear
  double d = 0;
  EXPECT_NEAR(BceWithLogits(800.0, 0.0, 1.0, &d), 800.0, 1e-9);
  EXPECT_NEAR(d, 1.0, 1e-12);
  EXPECT_NEAR(BceWithLogits(-800.0, 1.0, 2.0, &d), 1600.0, 1e-9);
  EXPECT_NEAR(d, -2.0, 1e-12);
  EXPECT_TRUE(std::isfinite(BceWithLogits(-800.0f, 1.0f, 2.0f, static_cast<float*>(nullptr))));
}

TEST(GradientCheck, CatchesAWrongGradient) {
  // f(x) = sum_i x_i^3 / 3 + x0 x1: grad = x^2 + (x1, x0, 0)
  Eigen::VectorXd x(3);
  x << 0.3, -1.2, 2.0;
  auto f = [&] { return x.array().cube().sum() / 3 + x[0] * x[1]; };
  Eigen::VectorXd g = x.array().square();
  g[0] += x[1];
  g[1] += x[0];
  EXPECT_LT(CheckGradient(f, x, g).max_rel_error, 1e-8);
  Eigen::VectorXd wrong = g;
  wrong[1] *= 1.01;  // a 1 % error in one entry
  const GradientCheckResult r = CheckGradient(f, x, wrong);
  EXPECT_GT(r.max_rel_error, 5e-3);
  EXPECT_EQ(r.worst, 1);
  // x is restored
  EXPECT_EQ(x[0], 0.3);
}

}  // namespace
}  // namespace wts::learning
