// Policy network speed: the behaviour-cloning policy (learning/policy_model.h, PolicyConfig's defaults: the
// paper's size, head units 0.01 m and 0.1, float32) on the same network, sequence and measurements as its
// PyTorch peer bench/torch_policy_bench.py; bench/policy_vs_torch.sh runs both and prints the ratios. A
// measurement, not a test.
//   ./build/default/bench/bench_policy                  # T = 10 steps of 1024 points, 20 timed calls each
//   ./build/default/bench/bench_policy --reps=50 --steps=10 --points=1024
// Prints one JSON line (times in ms per call, median and p90 of the wall time, median of the process CPU
// time, over --reps calls after --warmup calls):
//   train    one training step on one sequence of T steps: ForwardBackward (sampling, set abstractions, the
//            global layer, the LSTM, the heads, Loss_BC with the paper's weights, BPTT) and one Adam step
//            (lr 1e-4, the paper's);
//   forward  the sequence forward alone (no loss, no gradient);
//   act      one deployment step, observation -> action: Act on one cloud with the LSTM state carried,
//            cycling through the sequence's clouds (the budget at 30 Hz is 33 ms).
// The sequence (closed form, identical to torch_policy_bench.py's synthetic_sequence): step t = 0..T-1 sees
// the target object as a Fibonacci sphere of --points points, radius 0.04 m, centre (0.01 sin(0.3 t),
// 0.005 t, 0.2 - 0.01 t) in the end-effector frame (the gripper approaching it); the expert's action is a
// 1 cm step along z and a turn of 0.02 t rad about z, the gripper label 1 from t = T - 2 on; X_g = the five
// gripper points of tests/learning/policy_test.cpp.
// All single-threaded (the policy's passes are; torch is run with one thread).
#include <time.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "learning/adam.h"
#include "learning/kernels/sgemm.h"
#include "learning/policy_model.h"

namespace wts::learning {
namespace {

struct Options {
  int reps = 20;
  int warmup = 3;
  int steps = 10;
  int points = 1024;
};

MatrixN3<float> StepCloud(int t, int n) {
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  const double cx = 0.01 * std::sin(0.3 * t), cy = 0.005 * t, cz = 0.2 - 0.01 * t, radius = 0.04;
  MatrixN3<float> out(n, 3);
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n;
    const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = i * golden;
    out.row(i) << static_cast<float>(cx + radius * rho * std::cos(phi)),
        static_cast<float>(cy + radius * rho * std::sin(phi)), static_cast<float>(cz + radius * z);
  }
  return out;
}

PolicyTarget<float> StepTarget(int t, int steps) {
  PolicyTarget<float> target;
  target.translation = Vector3<float>(0.0f, 0.0f, 0.01f);
  target.rotation = Eigen::AngleAxisd(0.02 * t, Eigen::Vector3d::UnitZ()).toRotationMatrix().cast<float>();
  target.gripper = t >= steps - 2 ? 1.0f : 0.0f;
  return target;
}

double CpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// numpy.percentile's default (linear interpolation between closest ranks), so both sides agree.
double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double h = p * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(h));
  const size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

struct Timings {
  std::vector<double> wall_ms, cpu_ms;
  template <typename F>
  void Run(int warmup, int reps, F&& f) {
    for (int i = 0; i < warmup + reps; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = CpuSeconds();
      f(i);
      const double cpu = (CpuSeconds() - c0) * 1e3;
      const double wall =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (i >= warmup) {
        wall_ms.push_back(wall);
        cpu_ms.push_back(cpu);
      }
    }
  }
  nlohmann::json ToJson() const {
    auto r4 = [](double x) { return std::round(x * 1e4) / 1e4; };
    return {{"median", r4(Percentile(wall_ms, 0.5))},
            {"p90", r4(Percentile(wall_ms, 0.9))},
            {"reps", wall_ms.size()},
            {"cpu_median", r4(Percentile(cpu_ms, 0.5))}};
  }
};

int Run(const Options& opt) {
  const PolicyConfig config;  // the paper's size
  PolicyNetwork<float> net(config, 0);
  std::vector<MatrixN3<float>> clouds;
  std::vector<PolicyTarget<float>> targets;
  for (int t = 0; t < opt.steps; ++t) {
    clouds.push_back(StepCloud(t, opt.points));
    targets.push_back(StepTarget(t, opt.steps));
  }
  PolicyLossOptions loss_options;
  loss_options.gripper_points.resize(5, 3);
  loss_options.gripper_points << 0, 0, 0, 0.04, 0, 0.05, -0.04, 0, 0.05, 0.04, 0, 0.1, -0.04, 0, 0.1;
  auto ws = net.MakeWorkspace();

  // act: one observation -> one action, the state carried (reset at the start of the sequence)
  PolicyState<float> state;
  double act_checksum = 0;
  Timings act_t;
  act_t.Run(opt.warmup, std::max(opt.reps, 5 * opt.steps), [&](int i) {
    const int t = i % opt.steps;
    if (t == 0) state.Reset();
    const PolicyOutput<float> a = net.Act(clouds[static_cast<size_t>(t)], state, *ws);
    if (i < opt.steps) act_checksum += a.translation.sum() + a.gripper_logit;
  });

  Timings forward_t;
  forward_t.Run(opt.warmup, std::max(5, opt.reps / 2), [&](int) { net.Forward(clouds, *ws); });

  const Eigen::Index P = net.parameters().size();
  PolicyVector<float> grad = PolicyVector<float>::Zero(P);
  Adam<float> adam(static_cast<size_t>(P), AdamOptions{});  // lr 1e-4
  double loss = 0, first_loss = 0;
  Timings train_t;
  train_t.Run(opt.warmup, opt.reps, [&](int i) {
    grad.setZero();
    const PolicySequenceLoss<float> l =
        net.ForwardBackward(clouds, targets, loss_options, 1.0f / static_cast<float>(opt.steps), grad, *ws);
    loss = l.total / opt.steps;
    if (i == 0) first_loss = loss;
    if (!std::isfinite(loss))
      throw std::runtime_error("training loss is not finite at step " + std::to_string(i));
    Eigen::Map<PolicyVector<float>> params = net.parameters();
    adam.Step(params, grad);
  });

  const nlohmann::json out = {
      {"bench", "wts_policy"},
      {"threads", 1},
      {"dtype", "float32"},
      {"products_target", std::string(wts_sgemm_target())},
      {"parameters", P},
      {"config", config.ToJson()},
      {"sequence", {{"steps", opt.steps}, {"points", opt.points}}},
      {"train_ms", train_t.ToJson()},
      {"forward_ms", forward_t.ToJson()},
      {"act_ms", act_t.ToJson()},
      {"first_loss", first_loss},
      {"final_loss", loss},
      {"act_checksum", act_checksum},
  };
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

int ParsePositive(const char* text, const char* flag) {
  char* end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || v < 1 || v > 100000)
    throw std::runtime_error(std::string(flag) + ": expected a positive integer, got '" + text + "'");
  return static_cast<int>(v);
}

}  // namespace
}  // namespace wts::learning

int main(int argc, char** argv) {
  using wts::learning::ParsePositive;
  wts::learning::Options opt;
  try {
    for (int i = 1; i < argc; ++i) {
      const char* a = argv[i];
      if (std::strncmp(a, "--reps=", 7) == 0)
        opt.reps = ParsePositive(a + 7, "--reps");
      else if (std::strncmp(a, "--warmup=", 9) == 0)
        opt.warmup = ParsePositive(a + 9, "--warmup");
      else if (std::strncmp(a, "--steps=", 8) == 0)
        opt.steps = ParsePositive(a + 8, "--steps");
      else if (std::strncmp(a, "--points=", 9) == 0)
        opt.points = ParsePositive(a + 9, "--points");
      else
        throw std::runtime_error(std::string("unknown argument '") + a +
                                 "' (expected --reps=N --warmup=N --steps=N --points=N)");
    }
    return wts::learning::Run(opt);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_policy: %s\n", e.what());
    return 1;
  }
}
