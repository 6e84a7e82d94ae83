// The four models behind learning/model.h on tiny overrides (double for gradients): Score's d logit / d K
// and d logit / d q against finite differences of the whole model, ForwardBackward's parameter gradient
// against finite differences of the loss, Score == ForwardBackward's logits, determinism, config errors,
// input errors and checkpoints.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <thread>

#include <unistd.h>

#include "core/error.h"
#include "learning/gradient_check.h"
#include "learning/model.h"

namespace wts::learning {
namespace {

using Eigen::VectorXd;

nlohmann::json TinyOverrides() {
  return {{"a", 4},    {"b", 5},  {"C", 6},  {"G", 5},     {"max1", 10},
          {"max2", 4}, {"K1", 4}, {"K2", 3}, {"r1", 0.12}, {"r2", 0.3}};
}

// "graph+messages" is the graph model with position messages (docs/network.md "Position messages").
ModelConfig Tiny(const std::string& arch) {
  ModelConfig c;
  const bool messages = arch == "graph+messages";
  c.architecture = messages ? "graph" : arch;
  c.preset = "small";
  c.dof = 3;
  c.num_keypoints = 4;
  if (arch == "graph-eef") c.robot_nodes = {1, 3};
  c.overrides = TinyOverrides();
  if (messages) c.overrides["position_messages"] = true;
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
RobotInput<T> Robot(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  RobotInput<T> r;
  r.keypoints = Cloud<T>(4, rng, -0.1, 0.4);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  r.q.resize(3);
  for (int i = 0; i < 3; ++i) r.q[i] = static_cast<T>(u(rng));
  return r;
}

// Gives every parameter (biases included) a random value so that all gradients matter.
void Randomise(AffordanceModel<double>& m, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.7, 0.7);
  auto p = m.parameters();
  for (Eigen::Index i = 0; i < p.size(); ++i) p[i] = u(rng);
}

const std::vector<std::string> kArchitectures = {"graph", "graph+messages", "graph-eef", "pointnet-joint",
                                                 "pointnet-cartesian"};

class EveryArchitecture : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryArchitecture, ScoreGradientMatchesFiniteDifferences) {
  const std::string arch = GetParam();
  for (const double pos_scale : {1.0, 10.0}) {  // metres, decimetres (NetworkSizes::pos_scale)
    ModelConfig config = Tiny(arch);
    config.overrides["pos_scale"] = pos_scale;
    auto model = MakeModel<double>(config, 1);
    Randomise(*model, 2);
    auto ws = model->MakeWorkspace();
    for (int n_obstacle : {25, 0}) {
      const SceneClouds<double> scene = Scene<double>(40, n_obstacle, 3);
      auto enc = model->Encode(scene, *ws);
      RobotInput<double> robot = Robot<double>(4);
      RobotGradient<double> grad;
      const double logit = model->Score(*enc, robot, &grad, *ws);
      EXPECT_TRUE(std::isfinite(logit));
      EXPECT_EQ(model->Score(*enc, robot, nullptr, *ws), logit);
      auto f = [&] { return model->Score(*enc, robot, nullptr, *ws); };
      const std::string tag = arch + " with " + std::to_string(n_obstacle) + " obstacle points, pos_scale " +
                              std::to_string(pos_scale);
      Eigen::Map<VectorXd> k(robot.keypoints.data(), robot.keypoints.size());
      const VectorXd dk =
          Eigen::Map<const VectorXd>(grad.dlogit_dkeypoints.data(), grad.dlogit_dkeypoints.size());
      const GradientCheckResult rk = CheckGradient(f, k, dk, 1e-4);
      EXPECT_LT(rk.max_rel_error, 1e-5) << tag << " d logit / d keypoints: " << rk.Report();
      const GradientCheckResult rq = CheckGradient(f, robot.q, grad.dlogit_dq, 1e-4);
      EXPECT_LT(rq.max_rel_error, 1e-5) << tag << " d logit / d q: " << rq.Report();
      // each model reads what it should
      if (arch == "pointnet-joint") {
        EXPECT_EQ(dk.norm(), 0.0);
        EXPECT_GT(grad.dlogit_dq.norm(), 0.0);
      } else {
        EXPECT_EQ(grad.dlogit_dq.norm(), 0.0);
        EXPECT_GT(dk.norm(), 0.0);
      }
      if (arch == "graph+messages") {  // 18 relations (gat1, gat2), each with its message weight
        int n = 0;
        for (const std::string& name : model->parameter_names())
          n += name.find(".lin_msg.weight") != std::string::npos;
        EXPECT_EQ(n, 18);
      }
      if (arch == "graph-eef") {  // only key points 1 and 3 are robot nodes
        EXPECT_EQ(grad.dlogit_dkeypoints.row(0).norm(), 0.0);
        EXPECT_EQ(grad.dlogit_dkeypoints.row(2).norm(), 0.0);
        EXPECT_GT(grad.dlogit_dkeypoints.row(3).norm(), 0.0);
      }
    }
  }
}

// pos_scale s is a change of unit: the model with s on inputs x equals the model with 1 (same parameters) on
// inputs s x with radii s r; its d logit / d K is s times the other's.
TEST_P(EveryArchitecture, PosScaleIsAChangeOfUnit) {
  const std::string arch = GetParam();
  const double s = 10.0;
  ModelConfig scaled = Tiny(arch), plain = Tiny(arch);
  scaled.overrides["pos_scale"] = s;
  plain.overrides["r1"] = s * TinyOverrides()["r1"].get<double>();
  plain.overrides["r2"] = s * TinyOverrides()["r2"].get<double>();
  auto ms = MakeModel<double>(scaled, 1), mp = MakeModel<double>(plain, 1);
  Randomise(*ms, 2);
  mp->parameters() = ms->parameters();
  auto ws = ms->MakeWorkspace(), wp = mp->MakeWorkspace();
  const SceneClouds<double> scene = Scene<double>(40, 25, 3);
  SceneClouds<double> scene_s;
  scene_s.target = scene.target * s;
  scene_s.obstacle = scene.obstacle * s;
  const RobotInput<double> robot = Robot<double>(4);
  RobotInput<double> robot_s = robot;
  robot_s.keypoints *= s;
  RobotGradient<double> gs, gp;
  const double ls = ms->Score(*ms->Encode(scene, *ws), robot, &gs, *ws);
  const double lp = mp->Score(*mp->Encode(scene_s, *wp), robot_s, &gp, *wp);
  EXPECT_NEAR(ls, lp, 1e-9 * std::max(1.0, std::abs(lp))) << arch;
  EXPECT_LT((gs.dlogit_dkeypoints - s * gp.dlogit_dkeypoints).norm(),
            1e-9 * std::max(1.0, gs.dlogit_dkeypoints.norm()))
      << arch;
  EXPECT_LT((gs.dlogit_dq - gp.dlogit_dq).norm(), 1e-9 * std::max(1.0, gs.dlogit_dq.norm())) << arch;
}

TEST_P(EveryArchitecture, ForwardBackwardMatchesFiniteDifferencesAndScore) {
  const std::string arch = GetParam();
  auto model = MakeModel<double>(Tiny(arch), 5);
  Randomise(*model, 6);
  auto ws = model->MakeWorkspace();
  const SceneClouds<double> scene = Scene<double>(36, 28, 7);
  std::vector<RobotInput<double>> robots = {Robot<double>(8), Robot<double>(9), Robot<double>(10)};
  const std::vector<double> labels = {1.0, 0.0, 1.0};
  const double pos_weight = 2.0, loss_scale = 0.5;
  VectorXd grad = VectorXd::Zero(model->parameters().size());
  std::vector<double> logits;
  const double bce =
      model->ForwardBackward(scene, robots, labels, pos_weight, loss_scale, grad, &logits, *ws);
  ASSERT_EQ(logits.size(), 3u);
  // Score gives the same logits, and the returned loss is the unscaled BCE sum of them
  auto enc = model->Encode(scene, *ws);
  double expected_bce = 0;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const double z = model->Score(*enc, robots[i], nullptr, *ws);
    EXPECT_NEAR(z, logits[i], 1e-12 * std::max(1.0, std::abs(z))) << arch << " sample " << i;
    const double sig = 1 / (1 + std::exp(-z));
    expected_bce += -(pos_weight * labels[i] * std::log(sig) + (1 - labels[i]) * std::log(1 - sig));
  }
  EXPECT_NEAR(bce, expected_bce, 1e-10);
  VectorXd scratch = VectorXd::Zero(grad.size());
  auto loss = [&] {
    return loss_scale * model->ForwardBackward(scene, robots, labels, pos_weight, 0.0, scratch, nullptr, *ws);
  };
  auto params = model->parameters();
  const GradientCheckResult r = CheckGradient(loss, params, grad, 1e-4);
  EXPECT_LT(r.max_rel_error, 1e-5) << arch << " d loss / d parameters: " << r.Report();
  EXPECT_EQ(r.checked, grad.size());
  EXPECT_EQ(scratch.norm(), 0.0);  // loss_scale 0 adds nothing
  // accumulation: a second call adds the same gradient again
  VectorXd twice = grad;
  model->ForwardBackward(scene, robots, labels, pos_weight, loss_scale, twice, nullptr, *ws);
  EXPECT_LT((twice - 2 * grad).norm(), 1e-12 * grad.norm());
}

TEST_P(EveryArchitecture, FloatAgreesWithDoubleAndIsDeterministic) {
  const std::string arch = GetParam();
  auto md = MakeModel<double>(Tiny(arch), 11);
  auto mf = MakeModel<float>(Tiny(arch), 11);
  auto mf2 = MakeModel<float>(Tiny(arch), 11);
  auto mf3 = MakeModel<float>(Tiny(arch), 12);
  ASSERT_EQ(md->parameter_names(), mf->parameter_names());
  EXPECT_EQ(mf->parameters(), mf2->parameters());
  EXPECT_NE(mf->parameters(), mf3->parameters());
  EXPECT_LT((md->parameters().cast<float>() - mf->parameters()).cwiseAbs().maxCoeff(), 1e-7f);
  auto wsd = md->MakeWorkspace();
  auto wsf = mf->MakeWorkspace();
  const auto sd = Scene<double>(50, 30, 13);
  const auto sf = Scene<float>(50, 30, 13);
  auto ed = md->Encode(sd, *wsd);
  auto ef = mf->Encode(sf, *wsf);
  const double zd = md->Score(*ed, Robot<double>(14), nullptr, *wsd);
  const float zf = mf->Score(*ef, Robot<float>(14), nullptr, *wsf);
  EXPECT_NEAR(zf, zd, 1e-4 * std::max(1.0, std::abs(zd)));
  // the same result from other threads, each with its own workspace, on a shared const model
  std::vector<float> out(2);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) {
    threads.emplace_back([&, t] {
      auto ws = mf->MakeWorkspace();
      auto e = mf->Encode(sf, *ws);
      out[static_cast<std::size_t>(t)] = mf->Score(*e, Robot<float>(14), nullptr, *ws);
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(out[0], zf);
  EXPECT_EQ(out[1], zf);
}

INSTANTIATE_TEST_SUITE_P(Models, EveryArchitecture, ::testing::ValuesIn(kArchitectures),
                         [](const auto& info) {
                           std::string s = info.param;
                           for (char& c : s) c = c == '-' || c == '+' ? '_' : c;
                           return s;
                         });

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {  // InputError, or InternalError for a workspace of another model
    return e.what();
  }
  return "(no error)";
}

TEST(Model, ParameterNamesFollowTheContract) {
  auto m = MakeModel<float>(Tiny("graph"), 0);
  const auto names = m->parameter_names();
  EXPECT_EQ(names.front(), "sa_target.1.mlp.0.weight");
  EXPECT_NE(std::find(names.begin(), names.end(), "gat1.robot__target.lin_edge.weight"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "pool.obstacle.theta.bias"), names.end());
  EXPECT_EQ(names.back(), "head.bias");
  // paper preset: gat1 robot sources see an 8-d one-hot, widths 256
  ModelConfig paper;
  paper.preset = "paper";
  auto big = MakeModel<float>(paper, 0);
  // SA per cloud: MLP(3, 64, 64, 128) + MLP(131, 128, 128, 256); a GATv2 s -> d has C (c_s + c_d + 7)
  // values (C = 256; c = 256, 256, 8 for target, obstacle, robot); pooling 3 x (257 + 65792); head 257.
  const long sa = 2 * ((3 * 64 + 64) + (64 * 64 + 64) + (64 * 128 + 128) + (131 * 128 + 128) +
                       (128 * 128 + 128) + (128 * 256 + 256));
  const long gat1 = 256L * (2 * 3 * (256 + 256 + 8) + 9 * 7), gat2 = 256L * 9 * (512 + 7);
  EXPECT_EQ(big->parameters().size(), sa + gat1 + gat2 + 3 * (257 + 65792) + 257);
}

TEST(Model, BadInputsAreClearErrors) {
  auto m = MakeModel<double>(Tiny("graph"), 0);
  auto ws = m->MakeWorkspace();
  SceneClouds<double> scene = Scene<double>(20, 10, 1);
  scene.target(3, 1) = std::nan("");
  EXPECT_NE(ErrorOf([&] { m->Encode(scene, *ws); }).find("target cloud point 3"), std::string::npos);
  scene.target.resize(0, 3);
  EXPECT_NE(ErrorOf([&] { m->Encode(scene, *ws); }).find("target cloud is empty"), std::string::npos);
  scene = Scene<double>(20, 10, 1);
  auto enc = m->Encode(scene, *ws);
  RobotInput<double> robot = Robot<double>(2);
  robot.keypoints.conservativeResize(3, 3);
  EXPECT_NE(ErrorOf([&] { m->Score(*enc, robot, nullptr, *ws); }).find("expected 4 key points, got 3"),
            std::string::npos);
  auto pj = MakeModel<double>(Tiny("pointnet-joint"), 0);
  auto pws = pj->MakeWorkspace();
  auto penc = pj->Encode(scene, *pws);
  robot = Robot<double>(2);
  robot.q.resize(2);
  EXPECT_NE(ErrorOf([&] { pj->Score(*penc, robot, nullptr, *pws); }).find("expected 3 joint values, got 2"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { m->Score(*penc, Robot<double>(2), nullptr, *ws); }).find("another model"),
            std::string::npos);
  // training batches
  std::vector<RobotInput<double>> robots = {Robot<double>(3), Robot<double>(4)};
  VectorXd g = VectorXd::Zero(m->parameters().size());
  const std::vector<double> bad_label = {1.0, 2.0}, one_label = {1.0}, good = {1.0, 0.0};
  EXPECT_NE(ErrorOf([&] {
              m->ForwardBackward(scene, robots, bad_label, 1.0, 1.0, g, nullptr, *ws);
            }).find("label 1 is 2"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              m->ForwardBackward(scene, robots, one_label, 1.0, 1.0, g, nullptr, *ws);
            }).find("2 robot inputs but 1 labels"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              m->ForwardBackward(scene, robots, good, -1.0, 1.0, g, nullptr, *ws);
            }).find("pos_weight"),
            std::string::npos);
  VectorXd short_g = VectorXd::Zero(5);
  EXPECT_NE(ErrorOf([&] {
              m->ForwardBackward(scene, robots, good, 1.0, 1.0, short_g, nullptr, *ws);
            }).find("grad_accum has 5 entries"),
            std::string::npos);
}

TEST(ModelConfig, JsonAndYamlWithClearErrors) {
  const ModelConfig c = Tiny("graph-eef");
  const ModelConfig back = ModelConfig::FromJson(c.ToJson());
  EXPECT_EQ(back.ToJson(), c.ToJson());
  nlohmann::json j = c.ToJson();
  j["widht"] = 3;
  EXPECT_NE(ErrorOf([&] { ModelConfig::FromJson(j); }).find("unknown field \"widht\""), std::string::npos);
  j = c.ToJson();
  j["architecture"] = "transformer";
  EXPECT_NE(ErrorOf([&] { ModelConfig::FromJson(j); }).find("\"transformer\""), std::string::npos);
  j = c.ToJson();
  j["overrides"]["GG"] = 3;
  EXPECT_NE(ErrorOf([&] { ModelConfig::FromJson(j); }).find("unknown override \"GG\""), std::string::npos);
  j = c.ToJson();
  j["overrides"]["position_messages"] = 1;
  EXPECT_NE(ErrorOf([&] { ModelConfig::FromJson(j); }).find("position_messages must be true or false"),
            std::string::npos);
  j = Tiny("pointnet-joint").ToJson();
  j["overrides"]["position_messages"] = true;
  EXPECT_NE(ErrorOf([&] { ModelConfig::FromJson(j); }).find("needs a graph architecture"), std::string::npos);
  j = c.ToJson();
  j["preset"] = "huge";
  EXPECT_NE(ErrorOf([&] { ModelConfig::FromJson(j); }).find("\"huge\""), std::string::npos);
  j = c.ToJson();
  j["robot_nodes"] = nlohmann::json::array({1, 9});
  EXPECT_NE(ErrorOf([&] { ModelConfig::FromJson(j); }).find("robot_nodes entry 9"), std::string::npos);
  j = c.ToJson();
  j["robot_nodes"] = nlohmann::json::array();
  EXPECT_NE(ErrorOf([&] { ModelConfig::FromJson(j); }).find("graph-eef needs robot_nodes"),
            std::string::npos);

  const std::string path = (std::filesystem::temp_directory_path() / "wts_model_config_test.yaml").string();
  {
    std::ofstream f(path);
    f << "architecture: graph-eef\npreset: paper\ndof: 7\nnum_keypoints: 8\nrobot_nodes: [5, 6, 7]\n"
         "overrides:\n  G: 64\n  r2: 0.1\n";
  }
  const ModelConfig y = ModelConfig::FromYamlFile(path);
  EXPECT_EQ(y.architecture, "graph-eef");
  EXPECT_EQ(y.preset, "paper");
  EXPECT_EQ(y.robot_nodes, (std::vector<int>{5, 6, 7}));
  EXPECT_EQ(y.overrides["G"], 64);
  EXPECT_DOUBLE_EQ(y.overrides["r2"].get<double>(), 0.1);
  {
    std::ofstream f(path);
    f << "architecture: graph\nlayers: 3\n";
  }
  const std::string e = ErrorOf([&] { ModelConfig::FromYamlFile(path); });
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("\"layers\""), std::string::npos) << e;
  std::remove(path.c_str());
}

TEST(Checkpoint, RoundTripAndErrors) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string path = (dir / "wts_checkpoint_test.ckpt").string();
  auto m = MakeModel<float>(Tiny("graph"), 21);
  SaveCheckpoint(path, *m, {{"epoch", 3}});
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  nlohmann::json header;
  auto back = LoadCheckpoint(path, &header);
  EXPECT_EQ(header["extra"]["epoch"], 3);
  EXPECT_EQ(back->parameters(), m->parameters());
  EXPECT_EQ(back->config().ToJson(), m->config().ToJson());
  auto ws = m->MakeWorkspace();
  const auto scene = Scene<float>(30, 20, 22);
  const float z1 = m->Score(*m->Encode(scene, *ws), Robot<float>(23), nullptr, *ws);
  const float z2 = back->Score(*back->Encode(scene, *ws), Robot<float>(23), nullptr, *ws);
  EXPECT_EQ(z1, z2);

  // truncated
  const std::string trunc = (dir / "wts_checkpoint_truncated.ckpt").string();
  std::filesystem::copy_file(path, trunc, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::resize_file(trunc, std::filesystem::file_size(trunc) - 10);
  std::string e = ErrorOf([&] { LoadCheckpoint(trunc); });
  EXPECT_NE(e.find(trunc), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;

  // another architecture's header with this model's values
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::getline(in, line);
  std::string rest((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  nlohmann::json h = nlohmann::json::parse(line);
  h["config"]["architecture"] = "pointnet-joint";
  const std::string other = (dir / "wts_checkpoint_other.ckpt").string();
  {
    std::ofstream out(other, std::ios::binary);
    out << h.dump() << "\n" << rest;
  }
  e = ErrorOf([&] { LoadCheckpoint(other); });
  EXPECT_NE(e.find(other), std::string::npos) << e;
  EXPECT_NE(e.find("architecture"), std::string::npos) << e;

  // not a checkpoint
  {
    std::ofstream out(other, std::ios::binary);
    out << "{\"format\": \"something-else\"}\n";
  }
  e = ErrorOf([&] { LoadCheckpoint(other); });
  EXPECT_NE(e.find("not a wts checkpoint"), std::string::npos) << e;
  {
    std::ofstream out(other, std::ios::binary);
    out << "\x01\x02garbage";
  }
  EXPECT_NE(ErrorOf([&] { LoadCheckpoint(other); }).find(other), std::string::npos);
  EXPECT_NE(ErrorOf([&] { LoadCheckpoint((dir / "does_not_exist.ckpt").string()); }).find("cannot open"),
            std::string::npos);
  std::remove(path.c_str());
  std::remove(trunc.c_str());
  std::remove(other.c_str());
}

// A checkpoint whose header line is edited: the same parameter bytes after it.
std::string EditedCheckpoint(const std::string& from, const std::string& to,
                             const std::function<void(nlohmann::json&)>& edit) {
  std::ifstream in(from, std::ios::binary);
  std::string line;
  std::getline(in, line);
  const std::string rest((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  nlohmann::json h = nlohmann::json::parse(line);
  edit(h);
  std::ofstream out(to, std::ios::binary);
  out << h.dump() << "\n" << rest;
  return to;
}

// Hostile headers: declared sizes are checked against bounds and the file's length before anything is
// allocated, integers before narrowing, and the dtype; each error names the file and the field.
TEST(Checkpoint, HostileHeadersAreOneInputErrorNamingFileAndField) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("wts_checkpoint_hostile_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string good = (dir / "good.wtsm").string(), bad = (dir / "bad.wtsm").string();
  SaveCheckpoint(good, *MakeModel<float>(Tiny("graph"), 3), {});
  auto expect = [&](const std::function<void(nlohmann::json&)>& edit, const std::string& field) {
    EditedCheckpoint(good, bad, edit);
    try {
      LoadCheckpoint(bad);
      ADD_FAILURE() << "expected InputError for " << field;
    } catch (const wts::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  expect([](nlohmann::json& h) { h["config"]["overrides"]["G"] = 1 << 30; }, "G must be <= 1024");
  expect([](nlohmann::json& h) { h["config"]["num_keypoints"] = 1 << 28; }, "num_keypoints");
  expect([](nlohmann::json& h) { h["config"]["dof"] = (1ll << 32) + 7; }, "dof: 4294967303");
  expect([](nlohmann::json& h) { h["config"]["overrides"]["C"] = (1ll << 32) + 6; }, "overrides.C");
  expect(
      [](nlohmann::json& h) {
        h["parameters"][0]["shape"] = {2000000000, 2000000000};
      },
      "more than the file holds");
  expect([](nlohmann::json& h) { h["parameters"][0]["shape"] = {-1, 3}; }, "parameters[0].shape");
  expect([](nlohmann::json& h) { h["num_values"] = 1ll << 40; }, "num_values");
  expect([](nlohmann::json& h) { h["num_values"] = "many"; }, "num_values: expected an integer");
  expect([](nlohmann::json& h) { h["dtype"] = "float64-le"; }, "dtype \"float64-le\"");
  expect([](nlohmann::json& h) { h.erase("dtype"); }, "dtype null");
  // Trailing bytes, and a header line with invalid UTF-8.
  std::filesystem::copy_file(good, bad, std::filesystem::copy_options::overwrite_existing);
  { std::ofstream(bad, std::ios::binary | std::ios::app) << "xyz"; }
  EXPECT_NE(ErrorOf([&] { LoadCheckpoint(bad); }).find("trailing bytes"), std::string::npos);
  { std::ofstream(bad, std::ios::binary) << "{\"format\": \"wts-checkpoint-1\", \"x\": \"\xff\"}\n"; }
  EXPECT_NE(ErrorOf([&] { LoadCheckpoint(bad); }).find(bad), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace wts::learning
