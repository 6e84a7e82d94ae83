// The Generative baseline (methods/generative.h) on a real env-2 observation, with a tiny CVAE trained for a
// few hundred steps on viewing configurations of that scene: a returned start is within the joint limits,
// free in the perceived world and viewing the target; the same input gives the same start on any thread;
// samples outside the limits are rejected, not clamped ("generative:no_feasible_sample"); misuse and the
// wrong checkpoint are one-line InputErrors.
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/parallel_for.h"
#include "core/rng.h"
#include "geometry/scene.h"
#include "learning/cvae.h"
#include "learning/cvae_trainer.h"
#include "learning/model.h"
#include "methods/generative.h"
#include "methods/ours.h"
#include "perception/point_cloud.h"
#include "robot/collision.h"
#include "robot/kinematics.h"
#include "robot/viewing.h"
#include "sim/episode.h"
#include "tests/tiny_model.h"

namespace wts {
namespace {
namespace fs = std::filesystem;

learning::ModelConfig TinyCvaeConfig(const RobotModel& robot, double shift = 0.0) {
  learning::ModelConfig c;
  c.architecture = "cvae";
  c.dof = robot.nq();
  c.overrides = {{"a", 4},  {"b", 5},  {"C", 6},     {"G", 32},   {"max1", 10}, {"max2", 4},
                 {"K1", 4}, {"K2", 3}, {"r1", 0.12}, {"r2", 0.3}, {"Z", 3},     {"pos_scale", 10.0}};
  std::vector<double> lo(robot.lower().data(), robot.lower().data() + robot.nq());
  std::vector<double> hi(robot.upper().data(), robot.upper().data() + robot.nq());
  for (int j = 0; j < robot.nq(); ++j) {  // shift > 0: the model's "limits" lie beyond the robot's
    lo[static_cast<size_t>(j)] += shift;
    hi[static_cast<size_t>(j)] += shift;
  }
  c.overrides["q_lower"] = lo;
  c.overrides["q_upper"] = hi;
  return c;
}

class GenerativeTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    robot_ = new RobotModel(RobotModel::Shipped("sawyer"));
    robot_->X_WB = RobotBasePose();
    options_ = new EpisodeOptions(DefaultEpisodeOptions(2, Task::Grasp));
    const Scene scene = GenerateScene(options_->env, EvalSceneSeed(1, 2, Task::Grasp, 0, 0));
    const TrueWorld world(scene);
    init_ = new InitialObservation(ObserveScene(*robot_, world, *options_, true, StreamKey({1, 2, 0})));
    perceived_ = new CollisionWorld(CollisionWorld::FromObservation(init_->observation.cuboids,
                                                                    init_->observation.occupancy.get(),
                                                                    CollisionWorld::Occupancy::LeafBoxes));
    if (!init_->ok) return;
    // The training set: one viewing configuration of this very observation and configurations a few
    // hundredths of a radian from it that are free in the perceived world and view the target too, as the
    // positives of one scene, with the clouds as the method encodes them. (Viewing starts drawn all over the
    // scene are too spread out for a few hundred steps of a tiny model: its samples then fall between them,
    // where the wrist camera does not see the target.)
    const std::vector<Eigen::Vector3f> target = init_->observation.cloud.Points(Role::Target);
    const std::vector<Eigen::VectorXd> first = SampleViewingStarts(Input(99), target, 1, 0x7E57u);
    if (first.empty()) return;
    std::vector<Eigen::VectorXd> views = first;
    RobotCollider collider(*robot_, *perceived_, StartCollisionOptions(*options_));
    ViewingOptions viewing = options_->viewing;
    viewing.occluders = init_->observation.cuboids;
    RobotData data(*robot_);
    Rng rng(5);
    for (int tries = 0; tries < 200 && views.size() < 24; ++tries) {
      Eigen::VectorXd q = first.front();
      for (int j = 0; j < q.size(); ++j) q[j] += rng.Uniform(-0.03, 0.03);
      if ((q.array() < robot_->lower().array()).any() || (q.array() > robot_->upper().array()).any())
        continue;
      if (collider.InCollision(&data, q) || !EvaluateView(*robot_, data, target, viewing).ok) continue;
      views.push_back(q);
    }
    learning::TrainScene s;
    s.name = "observed env 2";
    SegmentedCloud stored;
    VoxelDownsample(init_->observation.cloud, CollectOptions{}.dataset_voxel, &stored);
    s.clouds.target = ToBaseFrame(PointsOf(stored, {Role::Target}), robot_->X_WB);
    s.clouds.obstacle = ToBaseFrame(PointsOf(stored, {Role::Obstacle, Role::Structure}), robot_->X_WB);
    for (const Eigen::VectorXd& q : views) {
      learning::RobotInput<float> r;
      r.q = q.cast<float>();
      s.robots.push_back(r);
      s.labels.push_back(1.0f);
    }
    views_ = static_cast<int>(views.size());
    model_ = new learning::CvaeModel<float>(TinyCvaeConfig(*robot_), 3);
    learning::TrainOptions o;
    o.epochs = 400;  // one step an epoch
    o.batch_size = 64;
    o.validation_fraction = 0;
    o.adam.lr = 3e-3;
    o.progress = false;
    learning::TrainCvae(*model_, {s}, o);
  }
  static void TearDownTestSuite() {
    delete model_;
    delete perceived_;
    delete init_;
    delete options_;
    delete robot_;
  }
  static MethodInput Input(uint64_t key) {
    static const Eigen::VectorXd home = robot_->Home();
    return MethodInput{*robot_, init_->observation, *perceived_, home, *options_, key};
  }
  // A real start: inside the limits, free in the perceived world (StartCollisionOptions) and viewing the
  // target past the perceived obstacles.
  static void ExpectUsableStart(const GenerativeDetail& d) {
    ASSERT_TRUE(d.choice.ok) << d.choice.reason;
    const Eigen::VectorXd& q = d.choice.q;
    ASSERT_EQ(q.size(), robot_->nq());
    for (int j = 0; j < q.size(); ++j) {
      EXPECT_GE(q[j], robot_->lower()[j]) << "joint " << j;
      EXPECT_LE(q[j], robot_->upper()[j]) << "joint " << j;
    }
    RobotCollider collider(*robot_, *perceived_, StartCollisionOptions(*options_));
    RobotData data(*robot_);
    EXPECT_FALSE(collider.InCollision(&data, q));
    ViewingOptions viewing = options_->viewing;
    viewing.occluders = init_->observation.cuboids;
    EXPECT_TRUE(EvaluateView(*robot_, data, init_->observation.cloud.Points(Role::Target), viewing).ok);
    EXPECT_EQ(d.chosen, d.drawn - 1);
    EXPECT_EQ(d.out_of_limits + d.in_collision + d.not_in_view, d.drawn - 1);
  }

  static RobotModel* robot_;
  static EpisodeOptions* options_;
  static InitialObservation* init_;
  static CollisionWorld* perceived_;
  static learning::CvaeModel<float>* model_;
  static int views_;
};
RobotModel* GenerativeTest::robot_ = nullptr;
EpisodeOptions* GenerativeTest::options_ = nullptr;
InitialObservation* GenerativeTest::init_ = nullptr;
CollisionWorld* GenerativeTest::perceived_ = nullptr;
learning::CvaeModel<float>* GenerativeTest::model_ = nullptr;
int GenerativeTest::views_ = 0;

TEST_F(GenerativeTest, ReturnedStartsAreWithinLimitsFreeAndViewTheTarget) {
  ASSERT_TRUE(init_->ok) << init_->reason;
  ASSERT_GE(views_, 8) << "the viewing sampler found too few starts to train on";
  GenerativeOptions o;
  int found = 0;
  for (uint64_t key = 1; key <= 8; ++key) {
    const GenerativeDetail d = SelectGenerativeDetailed(Input(key), *model_, o);
    EXPECT_LE(d.drawn, o.samples);
    if (!d.choice.ok) {
      EXPECT_EQ(d.choice.reason, "generative:no_feasible_sample");
      EXPECT_EQ(d.drawn, o.samples);
      EXPECT_EQ(d.out_of_limits + d.in_collision + d.not_in_view, o.samples);
      continue;
    }
    ++found;
    ExpectUsableStart(d);
    // the episode row's detail
    const nlohmann::json j = nlohmann::json::parse(d.ToJson(o.samples));
    EXPECT_EQ(j["samples"], 16);
    EXPECT_EQ(j["chosen"], d.chosen);
    EXPECT_EQ(j["drawn"], d.drawn);
  }
  // trained on this scene's viewing configurations, the samples are mostly usable starts
  EXPECT_GE(found, 6) << "of 8 selections";
}

TEST_F(GenerativeTest, DeterministicForAKeyOnAnyThreadCount) {
  ASSERT_TRUE(init_->ok) << init_->reason;
  const GenerativeOptions o;
  auto run = [&](int threads) {
    std::vector<StartChoice> out(12);
    const std::shared_ptr<const learning::CvaeModel<float>> shared(model_, [](auto*) {});
    const StartSelector select = GenerativeSelector(shared, o);
    ParallelFor(12, threads, [&](int k, int) { out[static_cast<size_t>(k)] = select(Input(100 + k)); });
    return out;
  };
  const std::vector<StartChoice> one = run(1), four = run(4);
  int ok = 0;
  for (size_t k = 0; k < one.size(); ++k) {
    EXPECT_EQ(one[k].ok, four[k].ok) << k;
    EXPECT_EQ(one[k].reason, four[k].reason) << k;
    EXPECT_EQ(one[k].q, four[k].q) << k;  // bit for bit
    ok += one[k].ok ? 1 : 0;
  }
  ASSERT_GE(ok, 2);
  // another key draws other latents, hence (almost surely) another start
  int differ = 0;
  for (size_t k = 1; k < one.size(); ++k) differ += one[k].ok && one[0].ok && one[k].q != one[0].q ? 1 : 0;
  EXPECT_GT(differ, 0);
}

TEST_F(GenerativeTest, SamplesOutsideTheLimitsAreRejectedNotClamped) {
  ASSERT_TRUE(init_->ok) << init_->reason;
  // A model whose normalisation range lies 10 rad beyond the robot's limits decodes outside them.
  const learning::CvaeModel<float> off(TinyCvaeConfig(*robot_, 10.0), 4);
  GenerativeOptions o;
  o.samples = 5;
  const GenerativeDetail d = SelectGenerativeDetailed(Input(3), off, o);
  EXPECT_FALSE(d.choice.ok);
  EXPECT_EQ(d.choice.reason, "generative:no_feasible_sample");
  EXPECT_EQ(d.drawn, 5);
  EXPECT_EQ(d.out_of_limits, 5);
  EXPECT_EQ(d.chosen, -1);
  const nlohmann::json j = nlohmann::json::parse(SelectGenerative(Input(3), off, o).detail_json);
  EXPECT_EQ(j["out_of_limits"], 5);
  EXPECT_EQ(j["chosen"], -1);
}

TEST_F(GenerativeTest, NoTargetPointsIsTargetNotVisible) {
  ASSERT_TRUE(init_->ok) << init_->reason;
  Observation blind;
  const SegmentedCloud& c = init_->observation.cloud;
  for (size_t i = 0; i < c.Size(); ++i) {
    if (c.labels[i] == Role::Target) continue;
    blind.cloud.points.push_back(c.points[i]);
    blind.cloud.labels.push_back(c.labels[i]);
    blind.cloud.segments.push_back(c.segments[i]);
  }
  blind.cuboids = init_->observation.cuboids;
  const Eigen::VectorXd home = robot_->Home();
  const MethodInput in{*robot_, blind, *perceived_, home, *options_, 1};
  const GenerativeDetail d = SelectGenerativeDetailed(in, *model_, GenerativeOptions{});
  EXPECT_FALSE(d.choice.ok);
  EXPECT_EQ(d.choice.reason, "target_not_visible");
  EXPECT_EQ(d.drawn, 0);
}

TEST_F(GenerativeTest, MisuseIsAnInputError) {
  ASSERT_TRUE(init_->ok) << init_->reason;
  GenerativeOptions bad;
  bad.samples = 0;
  EXPECT_THROW(SelectGenerativeDetailed(Input(1), *model_, bad), InputError);
  EXPECT_THROW(GenerativeSelector(nullptr, GenerativeOptions{}), InputError);
  learning::ModelConfig six = TinyCvaeConfig(*robot_);
  six.dof = 6;
  auto lo = six.overrides["q_lower"];
  auto hi = six.overrides["q_upper"];
  lo.erase(6);
  hi.erase(6);
  six.overrides["q_lower"] = lo;
  six.overrides["q_upper"] = hi;
  const learning::CvaeModel<float> m6(six, 1);
  EXPECT_THROW(SelectGenerativeDetailed(Input(1), m6, GenerativeOptions{}), InputError);

  // checkpoints: the skill and robot recorded by wts train must be the run's; an affordance model is refused
  const fs::path dir = fs::temp_directory_path() / ("wts_generative_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string cvae = (dir / "g.wtsm").string(), graph = (dir / "a.wtsm").string();
  learning::SaveCvae(cvae, *model_, {{"skill", "grasp"}, {"robot", "sawyer"}});
  learning::SaveCheckpoint(graph, *learning::MakeModel<float>(test_support::TinyGraphConfig(*robot_), 1),
                           {{"skill", "grasp"}, {"robot", "sawyer"}});
  EXPECT_NO_THROW(LoadGenerativeModel(cvae, "grasp", RobotSource{}));
  auto message = [&](const std::string& path, const std::string& skill) {
    try {
      LoadGenerativeModel(path, skill, RobotSource{});
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(cvae, "place").find("trained for skill grasp"), std::string::npos);
  EXPECT_NE(message(graph, "grasp").find("is a graph model, not a cvae"), std::string::npos);
  EXPECT_NE(message((dir / "none.wtsm").string(), "grasp").find("no such file"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace wts
