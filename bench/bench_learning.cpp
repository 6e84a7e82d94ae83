// Affordance model speed: the `graph` model (docs/network.md, paper preset, float32) on the same scenes and
// the same two measurements as its PyTorch peer bench/torch_graph_bench.py; bench/learning_vs_torch.sh runs
// both and prints the ratios. A measurement, not a test.
//   ./build/default/bench/bench_learning                       # 1 thread, 50 timed calls each
//   ./build/default/bench/bench_learning --threads=2 --reps=100 --scene=clouds.json
// Prints one JSON line (times in ms per call, median and p90 of the wall time, median of the process CPU
// time, over --reps calls after --warmup calls):
//   deploy  Encode once per scene outside the timed loop; per call one Score with d logit / d K, batch 1
//           (Score is single-threaded: --threads does not change it);
//   train   one training step for 32 samples, 4 scenes x 8 configurations: ForwardBackward per scene
//           (Encode, i.e. FPS, ball query and set abstraction, included; the scene's encoding shared by its 8
//           samples), loss = mean BCE (pos_weight 2.5), the scenes on --threads std::threads into per-scene
//           gradient slots summed in scene order (as learning/trainer.cpp does), then one Adam step;
//   encode  one Encode of scene 0, for reference.
// Scenes (closed form, identical to torch_graph_bench.py's synthetic_scene / synthetic_keypoints), scene
// s = 0..3: target 600 points on a Fibonacci sphere (radius 0.04 m, centre (0.55 + 0.05 s, -0.1 + 0.05 s,
// 0.05)); obstacle 6000 points: 4000 on the table z = 0, x in [0.2, 1], y in [-0.4, 0.4] (R2 sequence) and
// two Fibonacci spheres of 1000 points (radius 0.06, centres (0.45, 0.2 - 0.03 s, 0.06) and
// (0.75, -0.25 + 0.03 s, 0.06)); key points of configuration c: K_k = (0.08 k + 0.01 c,
// 0.1 sin(0.5 k + 0.7 c + 0.3 s), 0.35 + 0.05 cos(0.9 k + 0.4 c) - 0.03 k), k = 0..7; label
// ((8 s + c) mod 3 == 0). Deployment: scene 0, configurations c = 0..15 in turn.
// --scene=FILE: {"target": [[x, y, z], ...], "obstacle": [...]} or {"scenes": [those]}, cycled to 4 scenes.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "learning/adam.h"
#include "learning/kernels/sgemm.h"
#include "learning/model.h"

namespace wts::learning {
namespace {

constexpr int kKeypoints = 8;
constexpr int kScenes = 4;
constexpr int kConfigurationsPerScene = 8;
constexpr int kDeployConfigurations = 16;
constexpr float kPosWeight = 2.5f;

struct Options {
  int threads = 1;
  int reps = 50;
  int warmup = 5;
  std::string preset = "paper";
  std::string scene;               // empty = synthetic
  bool position_messages = false;  // docs/network.md "Position messages" (PyTorch has no peer for it)
};

// ---- scenes (the formulas of torch_graph_bench.py, in double, then stored as float) ----

void FibonacciSphere(int n, double cx, double cy, double cz, double radius, MatrixX3<float>& out, int row0) {
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n;
    const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = i * golden;
    out.row(row0 + i) << static_cast<float>(cx + radius * rho * std::cos(phi)),
        static_cast<float>(cy + radius * rho * std::sin(phi)), static_cast<float>(cz + radius * z);
  }
}

void R2Table(int n, double x0, double x1, double y0, double y1, double z, MatrixX3<float>& out, int row0) {
  const double g =
      1.32471795724474602596;  // plastic number: u_i = frac(0.5 + i / g), v_i = frac(0.5 + i / g^2)
  for (int i = 0; i < n; ++i) {
    const double u = std::fmod(0.5 + i / g, 1.0), v = std::fmod(0.5 + i / (g * g), 1.0);
    out.row(row0 + i) << static_cast<float>(x0 + (x1 - x0) * u), static_cast<float>(y0 + (y1 - y0) * v),
        static_cast<float>(z);
  }
}

SceneClouds<float> SyntheticScene(int s) {
  SceneClouds<float> sc;
  sc.target.resize(600, 3);
  FibonacciSphere(600, 0.55 + 0.05 * s, -0.1 + 0.05 * s, 0.05, 0.04, sc.target, 0);
  sc.obstacle.resize(6000, 3);
  R2Table(4000, 0.2, 1.0, -0.4, 0.4, 0.0, sc.obstacle, 0);
  FibonacciSphere(1000, 0.45, 0.2 - 0.03 * s, 0.06, 0.06, sc.obstacle, 4000);
  FibonacciSphere(1000, 0.75, -0.25 + 0.03 * s, 0.06, 0.06, sc.obstacle, 5000);
  return sc;
}

RobotInput<float> SyntheticRobot(int s, int c, int dof) {
  RobotInput<float> r;
  r.q = VectorX<float>::Zero(dof);  // the graph model does not read q
  r.keypoints.resize(kKeypoints, 3);
  for (int k = 0; k < kKeypoints; ++k) {
    r.keypoints.row(k) << static_cast<float>(0.08 * k + 0.01 * c),
        static_cast<float>(0.1 * std::sin(0.5 * k + 0.7 * c + 0.3 * s)),
        static_cast<float>(0.35 + 0.05 * std::cos(0.9 * k + 0.4 * c) - 0.03 * k);
  }
  return r;
}

MatrixX3<float> CloudFromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array()) throw std::runtime_error(where + ": expected an array of [x, y, z] points");
  MatrixX3<float> m(static_cast<Eigen::Index>(j.size()), 3);
  for (size_t i = 0; i < j.size(); ++i) {
    if (!j[i].is_array() || j[i].size() != 3) {
      throw std::runtime_error(where + "[" + std::to_string(i) + "]: expected [x, y, z]");
    }
    for (int a = 0; a < 3; ++a)
      m(static_cast<Eigen::Index>(i), a) = j[i][static_cast<size_t>(a)].get<float>();
  }
  return m;
}

std::vector<SceneClouds<float>> LoadScenes(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot open the scene file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(f);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path + ": not JSON (" + e.what() + ")");
  }
  const nlohmann::json scenes = j.contains("scenes") ? j["scenes"] : nlohmann::json::array({j});
  std::vector<SceneClouds<float>> out;
  for (size_t i = 0; i < scenes.size(); ++i) {
    const std::string where = path + ": scene " + std::to_string(i);
    SceneClouds<float> sc;
    for (const char* key : {"target", "obstacle"}) {
      if (!scenes[i].contains(key)) throw std::runtime_error(where + " has no field '" + key + "'");
    }
    sc.target = CloudFromJson(scenes[i]["target"], where + " target");
    sc.obstacle = CloudFromJson(scenes[i]["obstacle"], where + " obstacle");
    if (sc.target.rows() == 0) throw std::runtime_error(where + " has an empty 'target' cloud");
    out.push_back(std::move(sc));
  }
  if (out.empty()) throw std::runtime_error(path + ": no scenes");
  return out;
}

// ---- timing ----

double CpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);  // all threads of the process, like Python's process_time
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

// ---- the benchmark ----

int Run(const Options& opt) {
  ModelConfig config;
  config.architecture = "graph";
  config.preset = opt.preset;
  config.num_keypoints = kKeypoints;
  if (opt.position_messages) config.overrides["position_messages"] = true;
  auto model = MakeModel<float>(config, 0);

  std::vector<SceneClouds<float>> raw;
  if (opt.scene.empty()) {
    for (int s = 0; s < kScenes; ++s) raw.push_back(SyntheticScene(s));
  } else {
    raw = LoadScenes(opt.scene);
  }
  std::vector<SceneClouds<float>> scenes;
  for (int s = 0; s < kScenes; ++s) scenes.push_back(raw[static_cast<size_t>(s) % raw.size()]);
  std::vector<std::vector<RobotInput<float>>> robots(kScenes);
  std::vector<std::vector<float>> labels(kScenes);
  for (int s = 0; s < kScenes; ++s) {
    for (int c = 0; c < kConfigurationsPerScene; ++c) {
      robots[s].push_back(SyntheticRobot(s, c, config.dof));
      labels[s].push_back((kConfigurationsPerScene * s + c) % 3 == 0 ? 1.0f : 0.0f);
    }
  }
  std::vector<RobotInput<float>> deploy_robots;
  for (int c = 0; c < kDeployConfigurations; ++c) deploy_robots.push_back(SyntheticRobot(0, c, config.dof));

  // (a) deployment
  auto ws = model->MakeWorkspace();
  Timings encode_t;
  std::unique_ptr<SceneEncoding<float>> enc;
  encode_t.Run(opt.warmup, std::max(5, opt.reps / 5), [&](int) { enc = model->Encode(scenes[0], *ws); });
  RobotGradient<float> grad;
  grad.dlogit_dq = VectorX<float>::Zero(config.dof);
  grad.dlogit_dkeypoints = MatrixX3<float>::Zero(kKeypoints, 3);
  double checksum = 0;
  Timings deploy_t;
  deploy_t.Run(opt.warmup, opt.reps, [&](int i) {
    const float logit =
        model->Score(*enc, deploy_robots[static_cast<size_t>(i) % deploy_robots.size()], &grad, *ws);
    if (i < kDeployConfigurations) checksum += logit + grad.dlogit_dkeypoints.cwiseAbs().sum();
  });

  // (b) training
  const Eigen::Index P = model->parameters().size();
  const int threads = std::max(1, std::min(opt.threads, kScenes));
  std::vector<std::unique_ptr<Workspace<float>>> thread_ws;
  for (int t = 0; t < threads; ++t) thread_ws.push_back(model->MakeWorkspace());
  std::vector<VectorX<float>> slots(kScenes, VectorX<float>::Zero(P));  // per-scene gradients
  std::vector<double> slot_loss(kScenes);
  VectorX<float> grad_sum = VectorX<float>::Zero(P);
  Adam<float> adam(static_cast<size_t>(P), AdamOptions{});
  const float loss_scale = 1.0f / static_cast<float>(kScenes * kConfigurationsPerScene);  // batch mean
  double loss = 0;
  auto scene_job = [&](int s, int t) {
    slots[static_cast<size_t>(s)].setZero();
    slot_loss[static_cast<size_t>(s)] = model->ForwardBackward(
        scenes[static_cast<size_t>(s)], robots[static_cast<size_t>(s)], labels[static_cast<size_t>(s)],
        kPosWeight, loss_scale, slots[static_cast<size_t>(s)], nullptr, *thread_ws[static_cast<size_t>(t)]);
  };
  Timings train_t;
  train_t.Run(opt.warmup, opt.reps, [&](int step) {
    if (threads == 1) {
      for (int s = 0; s < kScenes; ++s) scene_job(s, 0);
    } else {
      std::vector<std::thread> workers;
      for (int t = 0; t < threads; ++t) {
        workers.emplace_back([&, t] {
          for (int s = t; s < kScenes; s += threads) scene_job(s, t);
        });
      }
      for (std::thread& w : workers) w.join();
    }
    grad_sum.setZero();
    loss = 0;
    for (int s = 0; s < kScenes; ++s) {  // scene order: the same sum for any thread count
      grad_sum += slots[static_cast<size_t>(s)];
      loss += slot_loss[static_cast<size_t>(s)];
    }
    loss *= loss_scale;
    if (!std::isfinite(loss))
      throw std::runtime_error("training loss is not finite at step " + std::to_string(step));
    Eigen::Map<VectorX<float>> params = model->parameters();
    adam.Step(params, grad_sum);
  });

  const nlohmann::json out = {
      {"bench", "wts_graph"},
      {"threads", threads},
      {"preset", opt.preset},
      {"position_messages", opt.position_messages},
      {"dtype", "float32"},
      {"products_target",
       std::string(wts_sgemm_target())},  // the -march of the float products ("" = default)
      {"parameters", P},
      {"scene",
       {{"target_points", scenes[0].target.rows()},
        {"obstacle_points", scenes[0].obstacle.rows()},
        {"keypoints", kKeypoints},
        {"source", opt.scene.empty() ? std::string("synthetic") : opt.scene}}},
      {"deploy_ms", deploy_t.ToJson()},
      {"train_ms", train_t.ToJson()},
      {"encode_ms", encode_t.ToJson()},
      {"train_batch", {{"scenes", kScenes}, {"configurations_per_scene", kConfigurationsPerScene}}},
      {"final_loss", loss},
      {"deploy_checksum", checksum},
  };
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

int ParsePositive(const char* text, const char* flag) {
  char* end = nullptr;
  const long v = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || v < 1 || v > 100000) {
    throw std::runtime_error(std::string(flag) + ": expected a positive integer, got '" + text + "'");
  }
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
      if (std::strncmp(a, "--threads=", 10) == 0)
        opt.threads = ParsePositive(a + 10, "--threads");
      else if (std::strncmp(a, "--reps=", 7) == 0)
        opt.reps = ParsePositive(a + 7, "--reps");
      else if (std::strncmp(a, "--warmup=", 9) == 0)
        opt.warmup = ParsePositive(a + 9, "--warmup");
      else if (std::strncmp(a, "--preset=", 9) == 0)
        opt.preset = a + 9;
      else if (std::strncmp(a, "--scene=", 8) == 0)
        opt.scene = a + 8;
      else if (std::strcmp(a, "--position-messages") == 0)
        opt.position_messages = true;
      else
        throw std::runtime_error(std::string("unknown argument '") + a +
                                 "' (expected --threads=N --reps=N --warmup=N --preset=NAME --scene=FILE "
                                 "--position-messages)");
    }
    return wts::learning::Run(opt);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_learning: %s\n", e.what());
    return 1;
  }
}
