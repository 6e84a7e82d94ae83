// The behaviour-cloning policy (learning/policy_model.h) and its pieces: the LSTM cell back through time, the
// 6D rotation map, the point-matching loss and the gripper BCE against finite differences (double); the
// whole network's loss against finite differences in every parameter on a tiny config (default and other
// head units); the default config's parameter count; Act == Forward step by step; the head units as output
// scales; determinism; float vs double; a tiny policy overfitting three
// short sequences with Adam; bad input; the .wtsp checkpoint round trip and its refusals.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"
#include "learning/adam.h"
#include "learning/gradient_check.h"
#include "learning/lstm.h"
#include "learning/model.h"
#include "learning/policy_loss.h"
#include "learning/policy_model.h"
#include "learning/rotation6d.h"
#include "tests/expect_input_error.h"
#include "tests/test_folder.h"

namespace wts::learning {
namespace {

namespace fs = std::filesystem;
using Mat = MatrixRM<double>;
using Eigen::VectorXd;

constexpr double kAbsFloor = 1e-4;
constexpr double kRelTol = 1e-5;

Mat Random(int r, int c, std::mt19937_64& rng, double lo = -1, double hi = 1) {
  std::uniform_real_distribution<double> u(lo, hi);
  Mat m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = u(rng);
  return m;
}

void ExpectGradient(const std::function<double()>& loss, Eigen::Ref<VectorXd> x, const VectorXd& analytic,
                    const std::string& what, double abs_floor = kAbsFloor) {
  ASSERT_EQ(x.size(), analytic.size()) << what;
  const GradientCheckResult r = CheckGradient(loss, x, analytic, abs_floor);
  EXPECT_LT(r.max_rel_error, kRelTol) << what << ": " << r.Report();
  EXPECT_EQ(r.checked, x.size()) << what;
}

void Randomise(Eigen::Ref<VectorXd> values, std::uint64_t seed, double a = 0.8) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-a, a);
  for (Eigen::Index i = 0; i < values.size(); ++i) values[i] = u(rng);
}

// ---- LSTM ------------------------------------------------------------------------------------------------

TEST(PolicyLstm, BpttOverThreeStepsMatchesFiniteDifferences) {
  std::mt19937_64 rng(11);
  ParameterStore<double> store;
  const LstmParams p = RegisterLstm(store, "lstm", 4, 5);
  EXPECT_EQ(store.names(),
            (std::vector<std::string>{"lstm.weight_ih", "lstm.weight_hh", "lstm.bias_ih", "lstm.bias_hh"}));
  EXPECT_EQ(store.size(), 4u * 5 * (4 + 5) + 2u * 4 * 5);
  Randomise(store.values(), 12);
  Mat x = Random(3, 4, rng);
  const Mat R = Random(3, 5, rng);
  VectorXd h0 = Random(5, 1, rng), c0 = Random(5, 1, rng);
  LstmCache<double> cache;
  auto loss = [&] {
    cache.input = x;
    cache.h0 = h0;
    cache.c0 = c0;
    LstmForward(store.data(), p, cache);
    return (cache.h.array() * R.array()).sum();
  };
  loss();
  VectorXd grads = VectorXd::Zero(static_cast<Eigen::Index>(store.size()));
  Mat dx;
  VectorXd dh0, dc0;
  LstmBackward(store.data(), p, cache, R, grads.data(), &dx, &dh0, &dc0);
  ExpectGradient(loss, store.values(), grads, "lstm parameters");
  ExpectGradient(loss, Eigen::Map<VectorXd>(x.data(), x.size()), Eigen::Map<VectorXd>(dx.data(), dx.size()),
                 "lstm inputs");
  ExpectGradient(loss, h0, dh0, "lstm h0");
  ExpectGradient(loss, c0, dc0, "lstm c0");
  // backward accumulates
  loss();
  VectorXd twice = grads;
  LstmBackward<double>(store.data(), p, cache, R, twice.data(), nullptr, nullptr, nullptr);
  EXPECT_LT((twice - 2 * grads).norm(), 1e-12 * grads.norm());
  // an empty initial state is zeros
  cache.input = x;
  cache.h0.resize(0);
  cache.c0.resize(0);
  LstmForward(store.data(), p, cache);
  const Mat h_empty = cache.h;
  cache.h0.setZero(5);
  cache.c0.setZero(5);
  LstmForward(store.data(), p, cache);
  EXPECT_EQ(h_empty, cache.h);
}

TEST(PolicyLstm, OneStepIsTorchsCellEquations) {
  ParameterStore<double> store;
  const LstmParams p = RegisterLstm(store, "cell", 2, 1);
  // rows i, f, g, o of W_ih (4, 2), W_hh (4, 1); both biases
  Randomise(store.values(), 3);
  const double* P = store.data();
  LstmCache<double> cache;
  cache.input = Mat(1, 2);
  cache.input << 0.3, -0.7;
  cache.h0 = VectorXd::Constant(1, 0.2);
  cache.c0 = VectorXd::Constant(1, -0.4);
  LstmForward(P, p, cache);
  const auto Wi = p.weight_ih.Of(P), Wh = p.weight_hh.Of(P);
  const auto bi = p.bias_ih.Vec(P), bh = p.bias_hh.Vec(P);
  auto z = [&](int r) { return Wi(r, 0) * 0.3 + Wi(r, 1) * -0.7 + bi[r] + Wh(r, 0) * 0.2 + bh[r]; };
  auto sig = [](double v) { return 1 / (1 + std::exp(-v)); };
  const double c1 = sig(z(1)) * -0.4 + sig(z(0)) * std::tanh(z(2));
  EXPECT_NEAR(cache.c(0, 0), c1, 1e-15);
  EXPECT_NEAR(cache.h(0, 0), sig(z(3)) * std::tanh(c1), 1e-15);
}

// ---- rotation 6D -----------------------------------------------------------------------------------------

TEST(Rotation6d, ColumnsAreGramSchmidtOfA1A2) {
  Vector6<double> x;
  x << 2, 0, 0, 1, 3, 0;
  EXPECT_LT((Rotation6dToMatrix(x) - Matrix3<double>::Identity()).norm(), 1e-15);
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const Vector6<double> y = Random(6, 1, rng);
    const Matrix3<double> R = Rotation6dToMatrix(y);
    EXPECT_LT((R.transpose() * R - Matrix3<double>::Identity()).norm(), 1e-14);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
    EXPECT_LT((R.col(0) - y.head<3>().normalized()).norm(), 1e-15);  // columns, not rows
    EXPECT_NEAR(R.col(2).dot(y.tail<3>()), 0.0, 1e-14);              // a2 lies in the b1-b2 plane
    EXPECT_GT(R.col(1).dot(y.tail<3>()), 0.0);
  }
}

TEST(Rotation6d, BackwardMatchesFiniteDifferences) {
  std::mt19937_64 rng(6);
  for (int trial = 0; trial < 5; ++trial) {
    VectorXd x = Random(6, 1, rng);
    const Mat W = Random(3, 3, rng);
    auto loss = [&] {
      const Matrix3<double> R = Rotation6dToMatrix(Vector6<double>(x));
      double s = 0;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) s += R(r, c) * W(r, c);
      return s;
    };
    Matrix3<double> dR;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) dR(r, c) = W(r, c);
    const VectorXd dx = Rotation6dBackward(Vector6<double>(x), dR);
    ExpectGradient(loss, x, dx, "rotation 6D, trial " + std::to_string(trial));
  }
}

TEST(Rotation6d, DegenerateAndNonFiniteInputsAreRefused) {
  Vector6<double> x;
  x << 0, 0, 0, 1, 0, 0;
  EXPECT_THROW(Rotation6dToMatrix(x), InputError);
  x << 1, 2, 3, 2, 4, 6;  // parallel
  EXPECT_THROW(Rotation6dToMatrix(x), InputError);
  x << 1, 0, 0, NAN, 1, 0;
  EXPECT_THROW(Rotation6dBackward<double>(x, Matrix3<double>::Identity()), InputError);
}

// ---- loss ------------------------------------------------------------------------------------------------

MatrixN3<double> GripperPoints() {
  MatrixN3<double> g(5, 3);  // tool point, finger bases and tips of an open parallel gripper (metres)
  g << 0, 0, 0, 0.04, 0, 0.05, -0.04, 0, 0.05, 0.04, 0, 0.1, -0.04, 0, 0.1;
  return g;
}

PolicyLossOptions Options(double alpha = 1.0, double beta = 1e-3) {
  PolicyLossOptions o;
  o.gripper_points = GripperPoints();
  o.alpha = alpha;
  o.beta = beta;
  return o;
}

Matrix3<double> AxisAngle(double angle, Vector3<double> axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

TEST(PolicyLoss, ClosedForms) {
  const PolicyLossOptions o = Options();
  const MatrixN3<double> X = o.gripper_points;
  Vector3<double> dt;
  Matrix3<double> dR;
  const Matrix3<double> R = AxisAngle(0.3, {1, 2, 3});
  // the same transform: zero loss and, sign(0) = 0, zero gradient
  EXPECT_EQ(PointMatchingLoss<double>({0.1, 0.2, 0.3}, R, {0.1, 0.2, 0.3}, R, X, 1.0, &dt, &dR), 0.0);
  EXPECT_EQ(dt.norm(), 0.0);
  EXPECT_EQ(dR.norm(), 0.0);
  // a pure translation offset d: |d|_1 at every point
  EXPECT_NEAR(PointMatchingLoss<double>({0.1, -0.2, 0.05}, R, {0, 0, 0}, R, X, 1.0, &dt, &dR), 0.35, 1e-15);
  EXPECT_EQ(dt, Vector3<double>(1, -1, 1));
  // BCE, positives weighted by 10: l(z, 1) = 10 softplus(-z), l(z, 0) = softplus(z)
  PolicyTarget<double> target;
  target.gripper = 1;
  Vector6<double> x;
  x << 1, 0, 0, 0, 1, 0;
  PolicyStepLoss<double> l =
      PolicyLoss<double>({0, 0, 0}, x, 0.4, target, o, X, 1.0, nullptr, nullptr, nullptr);
  EXPECT_NEAR(l.bce, 10 * std::log1p(std::exp(-0.4)), 1e-14);
  EXPECT_NEAR(l.pose, 0.0, 1e-15);
  EXPECT_NEAR(l.total, 1e-3 * l.bce, 1e-15);
  target.gripper = 0;
  l = PolicyLoss<double>({0, 0, 0}, x, 0.4, target, o, X, 1.0, nullptr, nullptr, nullptr);
  EXPECT_NEAR(l.bce, std::log1p(std::exp(0.4)), 1e-14);
  // stable at large logits
  l = PolicyLoss<double>({0, 0, 0}, x, 800.0, target, o, X, 1.0, nullptr, nullptr, nullptr);
  EXPECT_NEAR(l.bce, 800.0, 1e-9);
}

TEST(PolicyLoss, PoseAndGripperGradientsMatchFiniteDifferences) {
  std::mt19937_64 rng(21);
  const PolicyLossOptions o = Options(1.0, 0.7);
  for (int trial = 0; trial < 6; ++trial) {
    PolicyTarget<double> target;
    target.translation = Random(3, 1, rng, -0.05, 0.05);
    target.rotation = AxisAngle(0.4, Random(3, 1, rng));
    target.gripper = trial % 2;
    // v = [t (3), x (6), z]
    VectorXd v(10);
    v.head<3>() = Random(3, 1, rng, -0.1, 0.1);
    v.segment<6>(3) = Random(6, 1, rng);
    v[9] = 2 * (trial - 2.5);
    const double scale = 0.37;
    auto loss = [&] {
      return scale * PolicyLoss<double>(v.head<3>(), v.segment<6>(3), v[9], target, o, o.gripper_points, 1.0,
                                        nullptr, nullptr, nullptr)
                         .total;
    };
    Vector3<double> dt;
    Vector6<double> dx;
    double dz = 0;
    const PolicyStepLoss<double> l = PolicyLoss<double>(v.head<3>(), v.segment<6>(3), v[9], target, o,
                                                        o.gripper_points, scale, &dt, &dx, &dz);
    EXPECT_NEAR(l.total, l.pose + 0.7 * l.bce, 1e-15);
    VectorXd analytic(10);
    analytic << dt, dx, dz;
    ExpectGradient(loss, v, analytic, "policy loss, trial " + std::to_string(trial), 1e-6);
  }
}

TEST(PolicyLoss, RelativeTargetIsTheInverseOfTheFirstPoseTimesTheSecond) {
  Eigen::Matrix4d A = Eigen::Matrix4d::Identity(), B = Eigen::Matrix4d::Identity();
  A.topLeftCorner<3, 3>() = AxisAngle(0.7, {0, 1, 1});
  A.topRightCorner<3, 1>() << 0.5, -0.2, 0.3;
  B.topLeftCorner<3, 3>() = AxisAngle(-0.4, {1, 0, 2});
  B.topRightCorner<3, 1>() << 0.45, -0.1, 0.35;
  const PolicyTarget<double> t = RelativeTarget(A, B, 1.0);
  Eigen::Matrix4d rel = Eigen::Matrix4d::Identity();
  rel.topLeftCorner<3, 3>() = t.rotation;
  rel.topRightCorner<3, 1>() = t.translation;
  EXPECT_LT((A * rel - B).norm(), 1e-14);
  EXPECT_EQ(t.gripper, 1.0);
  Eigen::Matrix4d bad = A;
  bad(0, 0) += 0.1;
  wts_test::ExpectInputErrorNaming([&] { RelativeTarget(bad, B, 0); }, "relative target", "pose_t");
  wts_test::ExpectInputErrorNaming([&] { RelativeTarget(A, B, 1.5); }, "relative target", "gripper");
}

TEST(PolicyLoss, BadOptionsAndTargetsAreRefused) {
  PolicyLossOptions o = Options();
  o.gripper_points.resize(0, 3);
  wts_test::ExpectInputErrorNaming([&] { o.Validate(); }, "policy loss", "gripper_points");
  o = Options();
  o.gripper_points(2, 1) = NAN;
  wts_test::ExpectInputErrorNaming([&] { o.Validate(); }, "policy loss", "row 2");
  o = Options(-1.0);
  wts_test::ExpectInputErrorNaming([&] { o.Validate(); }, "policy loss", "alpha");
  o = Options();
  o.pos_weight = 0;
  wts_test::ExpectInputErrorNaming([&] { o.Validate(); }, "policy loss", "pos_weight");
  PolicyTarget<double> t;
  t.rotation(0, 1) = 0.5;
  wts_test::ExpectInputErrorNaming([&] { ValidateTarget(t, "target 3"); }, "target 3", "rotation");
  t = PolicyTarget<double>();
  t.translation[1] = INFINITY;
  wts_test::ExpectInputErrorNaming([&] { ValidateTarget(t, "target 3"); }, "target 3", "translation");
  t = PolicyTarget<double>();
  t.gripper = -0.1;
  wts_test::ExpectInputErrorNaming([&] { ValidateTarget(t, "target 3"); }, "target 3", "gripper");
}

// ---- the network -----------------------------------------------------------------------------------------

PolicyConfig Tiny() {
  PolicyConfig c;
  c.pos_scale = 10;
  c.m1 = 12;
  c.r1 = 0.03;
  c.k1 = 4;
  c.sa1 = {6, 8};
  c.m2 = 5;
  c.r2 = 0.08;
  c.k2 = 3;
  c.sa2 = {8, 9};
  c.global = {10, 12};
  c.hidden = 7;
  return c;
}

// An object seen from the gripper: n points in a box ahead of it (z 10-20 cm), moved by `shift` (metres).
template <typename T>
MatrixN3<T> ObjectCloud(int n, std::uint64_t seed, const Vector3<double>& shift = Vector3<double>::Zero()) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.05, 0.05), w(0.1, 0.2);
  MatrixN3<T> m(n, 3);
  for (int i = 0; i < n; ++i)
    m.row(i) << static_cast<T>(u(rng) + shift[0]), static_cast<T>(u(rng) + shift[1]),
        static_cast<T>(w(rng) + shift[2]);
  return m;
}

template <typename T>
std::vector<PolicyTarget<T>> Targets(int steps, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<PolicyTarget<T>> out(static_cast<std::size_t>(steps));
  for (int s = 0; s < steps; ++s) {
    const Mat axis = Random(3, 1, rng);
    std::uniform_real_distribution<double> a(-0.3, 0.3), d(-0.03, 0.03);
    PolicyTarget<T>& t = out[static_cast<std::size_t>(s)];
    t.rotation = AxisAngle(a(rng), axis).cast<T>();
    t.translation = Vector3<T>(static_cast<T>(d(rng)), static_cast<T>(d(rng)), static_cast<T>(d(rng)));
    t.gripper = static_cast<T>((s + seed) % 2);
  }
  return out;
}

TEST(PolicyNetwork, DefaultConfigIsThePapersSizeWithNamesInOrder) {
  const PolicyConfig c;
  EXPECT_EQ(c.ParameterCount(), 1921098);  // "around 2M trainable parameters" (paper, Appendix A)
  const PolicyNetwork<float> net(c, 0);
  EXPECT_EQ(static_cast<long long>(net.parameters().size()), 1921098);
  EXPECT_EQ(c.feature_size(), 512);
  const std::vector<std::string> names = net.parameter_names();
  const std::vector<std::string> expected = {
      "sa1.mlp.0.weight",     "sa1.mlp.0.bias",     "sa1.mlp.1.weight",        "sa1.mlp.1.bias",
      "sa1.mlp.2.weight",     "sa1.mlp.2.bias",     "sa2.mlp.0.weight",        "sa2.mlp.0.bias",
      "sa2.mlp.1.weight",     "sa2.mlp.1.bias",     "sa2.mlp.2.weight",        "sa2.mlp.2.bias",
      "global.0.weight",      "global.0.bias",      "global.1.weight",         "global.1.bias",
      "global.2.weight",      "global.2.bias",      "lstm.weight_ih",          "lstm.weight_hh",
      "lstm.bias_ih",         "lstm.bias_hh",       "head_translation.weight", "head_translation.bias",
      "head_rotation.weight", "head_rotation.bias", "head_gripper.weight",     "head_gripper.bias"};
  EXPECT_EQ(names, expected);
  EXPECT_EQ(Tiny().ParameterCount(),
            static_cast<long long>(PolicyNetwork<double>(Tiny(), 0).parameters().size()));
}

// Tiny() with head units other than the defaults (and other than 1).
PolicyConfig TinyWithUnits(double translation_unit = 0.37, double rotation_unit = 2.5) {
  PolicyConfig c = Tiny();
  c.translation_unit = translation_unit;
  c.rotation_unit = rotation_unit;
  return c;
}

// The whole loss in every parameter, (a) from zeros with the gripper term weighted up so that its
// gradients are checked too, (b) with the paper's weights from a given initial state, (c) as (a) with head
// units other than the defaults (Tiny() has the defaults, 0.01 and 0.1).
TEST(PolicyNetwork, LossMatchesFiniteDifferencesInEveryParameter) {
  const std::vector<MatrixN3<double>> clouds = {ObjectCloud<double>(30, 3), ObjectCloud<double>(25, 4),
                                                ObjectCloud<double>(35, 5)};
  const std::vector<PolicyTarget<double>> targets = Targets<double>(3, 6);
  std::mt19937_64 rng(7);
  PolicyState<double> state;
  state.h = Random(7, 1, rng);
  state.c = Random(7, 1, rng);
  for (int variant = 0; variant < 3; ++variant) {
    PolicyNetwork<double> net(variant == 2 ? TinyWithUnits() : Tiny(), 1);
    Randomise(net.parameters(), 2, 0.5);
    auto ws = net.MakeWorkspace();
    const PolicyLossOptions o = variant == 1 ? Options() : Options(1.0, 0.7);
    const PolicyState<double>* initial = variant == 1 ? &state : nullptr;
    const double scale = 0.6;
    Eigen::VectorXd none(0);
    auto loss = [&] {
      return scale * net.ForwardBackward(clouds, targets, o, 1.0, none, *ws, nullptr, initial).total;
    };
    VectorXd grads = VectorXd::Zero(net.parameters().size());
    const PolicySequenceLoss<double> l =
        net.ForwardBackward(clouds, targets, o, scale, grads, *ws, nullptr, initial);
    EXPECT_EQ(l.steps, 3);
    EXPECT_NEAR(l.total, o.alpha * l.pose + o.beta * l.bce, 1e-14);
    // every tensor receives some gradient
    for (const ParameterSpec& s : net.store().specs())
      EXPECT_GT(s.ref.Vec(grads.data()).cwiseAbs().maxCoeff(), 0.0) << s.name;
    ExpectGradient(loss, net.parameters(), grads, "policy parameters, variant " + std::to_string(variant));
  }
}

TEST(PolicyNetwork, ActEqualsForwardStepByStepAndIsDeterministic) {
  PolicyNetwork<double> a(Tiny(), 9), b(Tiny(), 9), other(Tiny(), 10);
  EXPECT_EQ(a.parameters(), b.parameters());
  EXPECT_NE(a.parameters(), other.parameters());
  const std::vector<MatrixN3<double>> clouds = {ObjectCloud<double>(30, 1), ObjectCloud<double>(40, 2),
                                                ObjectCloud<double>(8, 3), ObjectCloud<double>(1, 4)};
  auto ws = a.MakeWorkspace();
  PolicyState<double> end;
  const std::vector<PolicyOutput<double>> seq = a.Forward(clouds, *ws, &end);
  ASSERT_EQ(seq.size(), 4u);
  PolicyState<double> state;
  auto ws2 = b.MakeWorkspace();
  for (std::size_t t = 0; t < clouds.size(); ++t) {
    const PolicyOutput<double> o = b.Act(clouds[t], state, *ws2);
    EXPECT_LT((o.translation - seq[t].translation).norm(), 1e-13) << t;
    EXPECT_LT((o.rot6d - seq[t].rot6d).norm(), 1e-13) << t;
    EXPECT_LT((o.rotation - seq[t].rotation).norm(), 1e-13) << t;
    EXPECT_NEAR(o.gripper_logit, seq[t].gripper_logit, 1e-13) << t;
    EXPECT_LT((o.rotation.transpose() * o.rotation - Matrix3<double>::Identity()).norm(), 1e-13);
  }
  EXPECT_LT((state.h - end.h).norm(), 1e-13);
  EXPECT_LT((state.c - end.c).norm(), 1e-13);
  // the same call again, on a reused workspace: the same bits
  const std::vector<PolicyOutput<double>> again = a.Forward(clouds, *ws);
  for (std::size_t t = 0; t < clouds.size(); ++t) {
    EXPECT_EQ(again[t].translation, seq[t].translation);
    EXPECT_EQ(again[t].gripper_logit, seq[t].gripper_logit);
  }
  // gradients: the same bits on a second workspace
  const std::vector<PolicyTarget<double>> targets = Targets<double>(4, 3);
  VectorXd g1 = VectorXd::Zero(a.parameters().size()), g2 = g1;
  PolicyState<double> after;
  a.ForwardBackward(clouds, targets, Options(), 1.0, g1, *ws, nullptr, nullptr, &after);
  EXPECT_EQ(after.h, end.h);  // the state after the last step, as Forward's
  EXPECT_EQ(after.c, end.c);
  auto ws3 = a.MakeWorkspace();
  a.ForwardBackward(clouds, targets, Options(), 1.0, g2, *ws3);
  EXPECT_EQ(g1, g2);
  // a zero head is the identity action
  PolicyNetwork<double> zero(Tiny(), 0);
  zero.parameters().setZero();
  state.Reset();
  const PolicyOutput<double> id = zero.Act(clouds[0], state, *ws);
  EXPECT_EQ(id.rotation, Matrix3<double>::Identity());
  EXPECT_EQ(id.translation, Vector3<double>::Zero());
}

// The head units are output scales: with the same parameters, translation_unit u_t and rotation_unit u_r
// give t = (u_t / 0.01) t_default and x - offset = (u_r / 0.1) (x_default - offset), the LSTM state
// unchanged; Act == Forward step by step holds at any units.
TEST(PolicyNetwork, HeadUnitsScaleTheOutputs) {
  const PolicyConfig defaults = Tiny();
  EXPECT_EQ(defaults.translation_unit, 0.01);
  EXPECT_EQ(defaults.rotation_unit, 0.1);
  PolicyNetwork<double> a(defaults, 12), b(TinyWithUnits(), 12);
  ASSERT_EQ(a.parameters(), b.parameters());
  const std::vector<MatrixN3<double>> clouds = {ObjectCloud<double>(30, 1), ObjectCloud<double>(20, 2),
                                                ObjectCloud<double>(25, 3)};
  auto ws = a.MakeWorkspace();
  PolicyState<double> end_a, end_b;
  const std::vector<PolicyOutput<double>> oa = a.Forward(clouds, *ws, &end_a);
  const std::vector<PolicyOutput<double>> ob = b.Forward(clouds, *ws, &end_b);
  EXPECT_EQ(end_a.h, end_b.h);
  Vector6<double> offset;
  offset << 1, 0, 0, 0, 1, 0;
  PolicyState<double> state;
  for (std::size_t t = 0; t < clouds.size(); ++t) {
    EXPECT_GT(oa[t].translation.norm(), 0.0);
    EXPECT_LT((ob[t].translation - 37.0 * oa[t].translation).norm(), 1e-13 * ob[t].translation.norm()) << t;
    EXPECT_LT(((ob[t].rot6d - offset) - 25.0 * (oa[t].rot6d - offset)).norm(), 1e-13 * ob[t].rot6d.norm())
        << t;
    EXPECT_EQ(ob[t].gripper_logit, oa[t].gripper_logit) << t;
    const PolicyOutput<double> act = b.Act(clouds[t], state, *ws);
    EXPECT_LT((act.translation - ob[t].translation).norm(), 1e-13) << t;
    EXPECT_LT((act.rot6d - ob[t].rot6d).norm(), 1e-13) << t;
    EXPECT_LT((act.rotation - ob[t].rotation).norm(), 1e-13) << t;
    EXPECT_NEAR(act.gripper_logit, ob[t].gripper_logit, 1e-13) << t;
  }
  // b is the network with units 1 whose translation head is scaled by 0.37 and rotation head by 2.5: the
  // same loss, and b's gradient in a head parameter is the unit times that network's (the rest the same)
  auto unit_of = [](const std::string& name) {
    if (name.starts_with("head_translation.")) return 0.37;
    if (name.starts_with("head_rotation.")) return 2.5;
    return 1.0;
  };
  PolicyNetwork<double> ones(TinyWithUnits(1.0, 1.0), 12);
  for (const ParameterSpec& s : ones.store().specs()) s.ref.Vec(ones.parameters().data()) *= unit_of(s.name);
  const std::vector<PolicyTarget<double>> targets = Targets<double>(3, 4);
  VectorXd g1 = VectorXd::Zero(ones.parameters().size()), g2 = g1;
  const auto l1 = ones.ForwardBackward(clouds, targets, Options(1.0, 0.7), 1.0, g1, *ws);
  const auto l2 = b.ForwardBackward(clouds, targets, Options(1.0, 0.7), 1.0, g2, *ws);
  EXPECT_NEAR(l1.total, l2.total, 1e-13 * std::abs(l2.total));
  for (const ParameterSpec& s : ones.store().specs()) {
    const VectorXd gu = s.ref.Vec(g1.data()), gb = s.ref.Vec(g2.data());
    EXPECT_GT(gb.norm(), 0.0) << s.name;
    EXPECT_LT((gb - unit_of(s.name) * gu).norm(), 1e-10 * gb.norm()) << s.name;
  }
}

TEST(PolicyNetwork, FloatAgreesWithDouble) {
  PolicyNetwork<float> f(Tiny(), 4);
  PolicyNetwork<double> d(Tiny(), 4);
  EXPECT_LT((f.parameters().cast<double>() - d.parameters()).cwiseAbs().maxCoeff(), 1e-7);
  d.parameters() = f.parameters().cast<double>();
  std::vector<MatrixN3<float>> cf;
  std::vector<MatrixN3<double>> cd;
  for (int t = 0; t < 3; ++t) {
    cf.push_back(ObjectCloud<float>(30, static_cast<std::uint64_t>(t)));
    cd.push_back(cf.back().cast<double>());
  }
  auto wf = f.MakeWorkspace();
  auto wd = d.MakeWorkspace();
  VectorX<float> gf = VectorX<float>::Zero(f.parameters().size());
  VectorXd gd = VectorXd::Zero(d.parameters().size());
  const auto lf = f.ForwardBackward(cf, Targets<float>(3, 1), Options(1.0, 0.5), 1.0f, gf, *wf);
  const auto ld = d.ForwardBackward(cd, Targets<double>(3, 1), Options(1.0, 0.5), 1.0, gd, *wd);
  EXPECT_NEAR(lf.total, ld.total, 1e-5 * std::abs(ld.total));
  EXPECT_LT((gf.cast<double>() - gd).norm(), 1e-4 * gd.norm());
}

// Three sequences of four steps, each its own object path, actions and the gripper closing when the object is
// near: a tiny policy must fit them. 1200 full-batch Adam steps at lr 1e-3 (beta 0.1 so that the gripper term
// is fitted in this little time): the loss falls by more than 20 times, the mean L1 point error below 1 cm
// and every gripper label comes out right.
TEST(PolicyNetwork, OverfitsThreeShortSequencesWithAdam) {
  PolicyConfig c;
  c.m1 = 32;
  c.k1 = 8;
  c.sa1 = {16, 16, 32};
  c.m2 = 8;
  c.k2 = 8;
  c.sa2 = {32, 32, 64};
  c.global = {64, 64};
  c.hidden = 32;
  PolicyNetwork<float> net(c, 3);
  const PolicyLossOptions o = Options(1.0, 0.1);
  std::vector<std::vector<MatrixN3<float>>> clouds(3);
  std::vector<std::vector<PolicyTarget<float>>> targets(3);
  for (int s = 0; s < 3; ++s) {
    for (int t = 0; t < 4; ++t)
      clouds[s].push_back(ObjectCloud<float>(64, static_cast<std::uint64_t>(100 * s),
                                             Vector3<double>(0.02 * t * (s - 1), 0.01 * t, -0.02 * t)));
    targets[s] = Targets<float>(4, static_cast<std::uint64_t>(s + 1));
    for (int t = 0; t < 4; ++t)
      targets[s][t].gripper = t >= 2 + (s == 2 ? 1 : 0) ? 1.0f : 0.0f;  // close when near
  }
  Adam<float> adam(static_cast<std::size_t>(net.parameters().size()), AdamOptions{.lr = 1e-3});
  auto ws = net.MakeWorkspace();
  VectorX<float> grad(net.parameters().size());
  auto epoch = [&](bool step) {
    grad.setZero();
    double total = 0;
    for (int s = 0; s < 3; ++s)
      total += net.ForwardBackward(clouds[s], targets[s], o, 1.0f / 12, grad, *ws).total;
    if (step) {
      Eigen::Map<VectorX<float>> p = net.parameters();
      adam.Step(p, grad);
    }
    return total / 12;
  };
  const double first = epoch(false);
  for (int i = 0; i < 1200; ++i) epoch(true);  // lr 1e-3 throughout: the head units keep its noise small
  const double last = epoch(false);
  EXPECT_LT(last, first / 20) << "first " << first << ", last " << last;  // measured: 0.366 -> 0.0035
  double pose = 0;
  VectorX<float> none;
  for (int s = 0; s < 3; ++s) pose += net.ForwardBackward(clouds[s], targets[s], o, 1.0f, none, *ws).pose;
  EXPECT_LT(pose / 12, 0.01) << "mean point error (L1, metres)";  // measured 0.0030, from 0.045
  for (int s = 0; s < 3; ++s) {
    const std::vector<PolicyOutput<float>> out = net.Forward(clouds[s], *ws);
    for (int t = 0; t < 4; ++t)
      EXPECT_EQ(out[t].gripper_logit > 0, targets[s][t].gripper > 0.5f) << "sequence " << s << " step " << t;
  }
}

TEST(PolicyNetwork, BadInputIsRefusedNamingIt) {
  PolicyNetwork<double> net(Tiny(), 0);
  auto ws = net.MakeWorkspace();
  std::vector<MatrixN3<double>> clouds = {ObjectCloud<double>(10, 1), ObjectCloud<double>(10, 2)};
  clouds[1](4, 2) = NAN;
  wts_test::ExpectInputErrorNaming([&] { net.Forward(clouds, *ws); }, "step 1", "row 4");
  clouds[1] = MatrixN3<double>(0, 3);
  wts_test::ExpectInputErrorNaming([&] { net.Forward(clouds, *ws); }, "step 1", "empty");
  clouds[1] = ObjectCloud<double>(10, 2);
  clouds[1](0, 0) = 1e3;
  wts_test::ExpectInputErrorNaming([&] { net.Forward(clouds, *ws); }, "step 1", "100 m");
  clouds[1] = ObjectCloud<double>(10, 2);
  VectorXd g = VectorXd::Zero(net.parameters().size());
  std::vector<PolicyTarget<double>> targets = Targets<double>(3, 1);
  wts_test::ExpectInputErrorNaming([&] { net.ForwardBackward(clouds, targets, Options(), 1.0, g, *ws); },
                                   "policy forward/backward", "3 targets for 2 clouds");
  targets.pop_back();
  targets[1].gripper = 2;
  wts_test::ExpectInputErrorNaming([&] { net.ForwardBackward(clouds, targets, Options(), 1.0, g, *ws); },
                                   "policy target 1", "gripper");
  targets[1].gripper = 1;
  wts_test::ExpectInputErrorNaming([&] { net.ForwardBackward(clouds, targets, Options(), NAN, g, *ws); },
                                   "policy forward/backward", "loss_scale");
  PolicyLossOptions bad = Options();
  bad.beta = -1;
  wts_test::ExpectInputErrorNaming([&] { net.ForwardBackward(clouds, targets, bad, 1.0, g, *ws); },
                                   "policy loss", "beta");
  VectorXd short_grad = VectorXd::Zero(3);
  EXPECT_THROW(net.ForwardBackward(clouds, targets, Options(), 1.0, short_grad, *ws), InternalError);
  PolicyState<double> state;
  state.h = VectorXd::Zero(5);
  state.c = VectorXd::Zero(7);
  wts_test::ExpectInputErrorNaming([&] { net.Act(clouds[0], state, *ws); }, "policy forward", "h of 5");
  // config fields
  wts_test::ExpectInputErrorNaming([] { PolicyConfig::FromJson({{"hiden", 3}}); }, "policy config", "hiden");
  wts_test::ExpectInputErrorNaming(
      [] {
        PolicyConfig::FromJson({{"hidden", 0}});
      },
      "policy config", "hidden");
  wts_test::ExpectInputErrorNaming([] { PolicyConfig::FromJson({{"r1", -0.1}}); }, "policy config", "r1");
  wts_test::ExpectInputErrorNaming(
      [] {
        PolicyConfig::FromJson({{"sa2", {8, 99999}}});
      },
      "policy config", "sa2[1]");
  wts_test::ExpectInputErrorNaming(
      [] {
        PolicyConfig::FromJson({{"global", nlohmann::json::array()}});
      },
      "policy config", "global");
  PolicyConfig c = Tiny();
  c.k2 = 0;
  wts_test::ExpectInputErrorNaming([&] { PolicyNetwork<float> n(c, 0); }, "policy config", "k2");
  EXPECT_EQ(PolicyConfig::FromJson(Tiny().ToJson()).ToJson(), Tiny().ToJson());
  // the head units: finite, in (0, 10]; missing keys keep the defaults
  for (const double bad_unit : {0.0, -0.01, 10.5, double(NAN), double(INFINITY)}) {
    c = Tiny();
    c.translation_unit = bad_unit;
    wts_test::ExpectInputErrorNaming([&] { PolicyNetwork<float> n(c, 0); }, "policy config",
                                     "translation_unit");
    c = Tiny();
    c.rotation_unit = bad_unit;
    wts_test::ExpectInputErrorNaming([&] { c.Validate(); }, "policy config", "rotation_unit");
  }
  wts_test::ExpectInputErrorNaming(
      [] {
        PolicyConfig::FromJson({{"translation_unit", 0}});
      },
      "policy config", "translation_unit");
  wts_test::ExpectInputErrorNaming(
      [] {
        PolicyConfig::FromJson({{"rotation_unit", "0.1"}});
      },
      "policy config", "rotation_unit");
  EXPECT_NO_THROW(TinyWithUnits(10.0, 10.0).Validate());
  const PolicyConfig units = PolicyConfig::FromJson(TinyWithUnits().ToJson());
  EXPECT_EQ(units.translation_unit, 0.37);
  EXPECT_EQ(units.rotation_unit, 2.5);
  nlohmann::json without = TinyWithUnits().ToJson();
  without.erase("translation_unit");
  without.erase("rotation_unit");
  const PolicyConfig kept = PolicyConfig::FromJson(without);
  EXPECT_EQ(kept.translation_unit, 0.01);
  EXPECT_EQ(kept.rotation_unit, 0.1);
}

// ---- checkpoint ------------------------------------------------------------------------------------------

class PolicyCheckpoint : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = wts_test::FreshTestFolder("wts_policy"); }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string Read(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  static void Write(const std::string& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << bytes;
  }
  fs::path dir_;
};

TEST_F(PolicyCheckpoint, RoundTripAndRefusals) {
  PolicyNetwork<float> net(TinyWithUnits(), 5);  // units other than the defaults survive the round trip
  const std::string path = Path("p.wtsp");
  SavePolicy(path, net, {{"epochs", 3}});
  nlohmann::json header;
  const std::unique_ptr<PolicyNetwork<float>> back = LoadPolicy(path, &header);
  EXPECT_EQ(back->parameters(), net.parameters());
  EXPECT_EQ(back->config().ToJson(), net.config().ToJson());
  EXPECT_EQ(back->config().translation_unit, 0.37);
  EXPECT_EQ(back->config().rotation_unit, 2.5);
  EXPECT_EQ(header.at("config").at("translation_unit"), 0.37);
  EXPECT_EQ(header.at("format"), "wts-policy-1");
  EXPECT_EQ(header.at("extra").at("epochs"), 3);
  EXPECT_EQ(header.at("num_values"), net.parameters().size());
  auto ws = net.MakeWorkspace();
  PolicyState<float> s1, s2;
  const MatrixN3<float> cloud = ObjectCloud<float>(20, 1);
  const PolicyOutput<float> o1 = net.Act(cloud, s1, *ws), o2 = back->Act(cloud, s2, *ws);
  EXPECT_EQ(o1.translation, o2.translation);
  EXPECT_EQ(o1.rot6d, o2.rot6d);

  const std::string bytes = Read(path);
  const std::size_t newline = bytes.find('\n');
  const std::string bad = Path("bad.wtsp");
  // truncated parameters, trailing bytes, a truncated header, nothing
  Write(bad, bytes.substr(0, bytes.size() - 4));
  wts_test::ExpectInputErrorNaming([&] { LoadPolicy(bad); }, bad, "truncated");
  Write(bad, bytes + "x");
  wts_test::ExpectInputErrorNaming([&] { LoadPolicy(bad); }, bad, "trailing");
  Write(bad, bytes.substr(0, newline / 2));
  wts_test::ExpectInputErrorNaming([&] { LoadPolicy(bad); }, bad, "not a policy checkpoint");
  Write(bad, "");
  wts_test::ExpectInputErrorNaming([&] { LoadPolicy(bad); }, bad, "empty");
  EXPECT_THROW(LoadPolicy(Path("missing.wtsp")), IoError);
  // a header that disagrees with its own config, by name, by size, by format
  nlohmann::json h = nlohmann::json::parse(bytes.substr(0, newline));
  const std::string payload = bytes.substr(newline + 1);
  auto with = [&](const nlohmann::json& hh) { Write(bad, hh.dump() + "\n" + payload); };
  nlohmann::json renamed = h;
  renamed["parameters"][3]["name"] = "sa1.mlp.9.bias";
  with(renamed);
  wts_test::ExpectInputErrorNaming([&] { LoadPolicy(bad); }, bad, "parameter 3");
  nlohmann::json bigger = h;
  bigger["config"]["hidden"] = 8;
  with(bigger);
  wts_test::ExpectInputErrorNaming([&] { LoadPolicy(bad); }, bad, "num_values");
  bigger["num_values"] = PolicyConfig::FromJson(bigger["config"]).ParameterCount();
  with(bigger);
  wts_test::ExpectInputErrorNaming([&] { LoadPolicy(bad); }, bad, "truncated");
  nlohmann::json huge = h;
  huge["config"]["global"] = {4096, 4096, 4096, 4096, 4096, 4096, 4096, 4096};
  huge["num_values"] = PolicyConfig::FromJson(huge["config"]).ParameterCount();
  with(huge);  // refused from the file's length, before the model is allocated
  wts_test::ExpectInputErrorNaming([&] { LoadPolicy(bad); }, bad, "truncated");
  nlohmann::json badcfg = h;
  badcfg["config"]["k1"] = -3;
  with(badcfg);
  wts_test::ExpectInputErrorNaming([&] { LoadPolicy(bad); }, bad, "k1");
  badcfg = h;
  badcfg["config"]["rotation_unit"] = 0;
  with(badcfg);
  wts_test::ExpectInputErrorNaming([&] { LoadPolicy(bad); }, bad, "rotation_unit");
  nlohmann::json affordance = h;
  affordance["format"] = "wts-checkpoint-1";
  with(affordance);
  wts_test::ExpectInputErrorNaming([&] { LoadPolicy(bad); }, bad, "not a policy");
  // a non-finite parameter
  std::string nan_bytes = bytes;
  const float nan = NAN;
  std::memcpy(&nan_bytes[newline + 1 + 8], &nan, sizeof(float));
  Write(bad, nan_bytes);
  wts_test::ExpectInputErrorNaming([&] { LoadPolicy(bad); }, bad, "non-finite");
  // and an affordance checkpoint is not taken for a policy
  ModelConfig mc;
  mc.architecture = "pointnet-joint";
  mc.overrides = {{"a", 4}, {"b", 4}, {"C", 4}, {"G", 4}};
  const std::string wtsm = Path("m.wtsm");
  SaveCheckpoint(wtsm, *MakeModel<float>(mc, 0), nlohmann::json::object());
  wts_test::ExpectInputErrorNaming([&] { LoadPolicy(wtsm); }, wtsm, "affordance");
  EXPECT_THROW(LoadCheckpoint(path), InputError);
}

}  // namespace
}  // namespace wts::learning
