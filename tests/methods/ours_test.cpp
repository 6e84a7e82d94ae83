// The paper's method (methods/ours.h) on a real env-2 observation with an untrained (freshly initialised,
// tiny) affordance model that went through a checkpoint file: the start is within the joint limits, free in
// the perceived world, and the wrist camera sees the target from it; the same input gives the same start, and
// misuse is an InputError.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/rng.h"
#include "geometry/scene.h"
#include "learning/model.h"
#include "methods/ours.h"
#include "robot/collision.h"
#include "robot/kinematics.h"
#include "robot/viewing.h"
#include "sim/episode.h"
#include "tests/tiny_model.h"

namespace wts {
namespace {
namespace fs = std::filesystem;

// One observed env-2 grasp scene, its perceived world and a checkpointed tiny model, shared by the tests.
class OursTest : public ::testing::Test {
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
    const fs::path dir = fs::temp_directory_path() / ("wts_ours_test_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const std::string path = (dir / "tiny.wtsm").string();
    const auto fresh = learning::MakeModel<float>(test_support::TinyGraphConfig(*robot_), 7);
    learning::SaveCheckpoint(path, *fresh, {{"skill", "grasp"}, {"robot", "sawyer"}});
    model_ = learning::LoadCheckpoint(path).release();
    fs::remove_all(dir);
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
  static OursOptions Options(StartSolverType solver) {
    OursOptions o;
    o.optimizer.solver = solver;
    o.starts = 3;
    // Iteration caps, not the time caps, bound the solves here: the outcome must not depend on the load.
    o.optimizer.ipopt.max_iterations = 40;
    o.optimizer.ipopt.max_time_s = 60;
    o.optimizer.ceres.max_iterations = 400;
    o.optimizer.ceres.max_time_s = 60;
    return o;
  }
  // The start is a real one: inside the limits, free in the perceived world (planner margin, self-collision
  // included) and viewing the target past the perceived obstacles.
  static void ExpectUsableStart(const OursDetail& d) {
    ASSERT_TRUE(d.choice.ok) << d.choice.reason << " / " << d.summary.BriefReport();
    const Eigen::VectorXd& q = d.choice.q;
    ASSERT_EQ(q.size(), robot_->nq());
    EXPECT_TRUE(q.allFinite());
    for (int j = 0; j < q.size(); ++j) {
      EXPECT_GE(q[j], robot_->lower()[j]) << "joint " << j;
      EXPECT_LE(q[j], robot_->upper()[j]) << "joint " << j;
    }
    CollisionOptions c;
    c.margin = options_->plan.margin;
    RobotCollider collider(*robot_, *perceived_, c);
    RobotData data(*robot_);
    Contact contact;
    EXPECT_FALSE(collider.InCollision(&data, q, &contact));
    ViewingOptions viewing = options_->viewing;
    viewing.occluders = init_->observation.cuboids;
    const ViewQuality view =
        EvaluateView(*robot_, data, init_->observation.cloud.Points(Role::Target), viewing);
    EXPECT_TRUE(view.ok) << "distance " << view.distance << " angle " << view.axis_angle_deg << " in image "
                         << view.in_image << " visible " << view.visible;
    // The chosen run is the feasible one reported, and its logit is the model's at q.
    ASSERT_GE(d.chosen_run, 0);
    ASSERT_LT(d.chosen_run, static_cast<int>(d.summary.runs.size()));
    EXPECT_TRUE(d.summary.runs[d.chosen_run].feasible);
    EXPECT_TRUE(std::isfinite(d.summary.runs[d.chosen_run].score));
    EXPECT_TRUE(std::isfinite(d.start_logit));
    EXPECT_EQ(d.summary.runs.size(), static_cast<size_t>(d.starts_drawn));
    EXPECT_LE(d.starts_drawn, 3);
    // The optimiser climbs: the chosen optimum scores at least its start's logit (measured here: Ipopt
    // 0.071 -> 0.289, Ceres 0.146 -> 0.174).
    EXPECT_GE(d.summary.runs[d.chosen_run].score, d.start_logit - 1e-6) << d.summary.BriefReport();
  }

  static RobotModel* robot_;
  static EpisodeOptions* options_;
  static InitialObservation* init_;
  static CollisionWorld* perceived_;
  static learning::AffordanceModel<float>* model_;
};
RobotModel* OursTest::robot_ = nullptr;
EpisodeOptions* OursTest::options_ = nullptr;
InitialObservation* OursTest::init_ = nullptr;
CollisionWorld* OursTest::perceived_ = nullptr;
learning::AffordanceModel<float>* OursTest::model_ = nullptr;

TEST_F(OursTest, SceneIsObserved) {
  ASSERT_TRUE(init_->ok) << init_->reason;
  EXPECT_GT(init_->observation.cloud.Count(Role::Target), 0u);
  EXPECT_GE(init_->observation.cuboids.size(), 2u);  // the table and the obstacles
}

TEST_F(OursTest, IpoptStartIsFreeAndViewsTheTarget) {
  ASSERT_TRUE(init_->ok) << init_->reason;
  const OursDetail d = SelectOursDetailed(Input(11), *model_, Options(StartSolverType::Ipopt));
  ExpectUsableStart(d);
  EXPECT_GT(d.starts_drawn, 0);
  // The row for the episode JSON names the chosen run's numbers.
  const nlohmann::json j = nlohmann::json::parse(d.ToJson(StartSolverType::Ipopt));
  EXPECT_EQ(j["solver"], "ipopt");
  EXPECT_EQ(j["status"], ToString(d.summary.status));
  EXPECT_EQ(j["chosen_run"], d.chosen_run);
  EXPECT_EQ(j["starts"], d.starts_drawn);
  EXPECT_EQ(j["logit"].get<double>(), d.summary.runs[d.chosen_run].score);
  EXPECT_EQ(j["iterations"], d.summary.runs[d.chosen_run].iterations);
  EXPECT_GE(j["iterations_total"].get<int>(), j["iterations"].get<int>());
  EXPECT_EQ(j["max_violation"].get<double>(), d.summary.runs[d.chosen_run].max_violation);
  EXPECT_GT(j["solve_ms"].get<double>(), 0.0);
}

TEST_F(OursTest, CeresStartIsFreeAndViewsTheTarget) {
  ASSERT_TRUE(init_->ok) << init_->reason;
  const OursDetail d = SelectOursDetailed(Input(11), *model_, Options(StartSolverType::Ceres));
  ExpectUsableStart(d);
}

TEST_F(OursTest, DeterministicForAKeyAndTheSelectorAgrees) {
  ASSERT_TRUE(init_->ok) << init_->reason;
  const OursOptions o = Options(StartSolverType::Ipopt);
  const OursDetail a = SelectOursDetailed(Input(23), *model_, o);
  const OursDetail b = SelectOursDetailed(Input(23), *model_, o);
  ASSERT_TRUE(a.choice.ok) << a.choice.reason;
  ASSERT_TRUE(b.choice.ok) << b.choice.reason;
  EXPECT_EQ(a.choice.q, b.choice.q);  // bit for bit
  EXPECT_EQ(a.chosen_run, b.chosen_run);
  // The selector for RunEpisode is the same function of its input (the model shared, not copied).
  const std::shared_ptr<const learning::AffordanceModel<float>> shared(model_, [](auto*) {});
  const StartSelector select = SelectOurs(shared, o);
  const StartChoice c = select(Input(23));
  ASSERT_TRUE(c.ok) << c.reason;
  EXPECT_EQ(c.q, a.choice.q);
  // Another key draws other starts, hence (almost surely) another optimum.
  const OursDetail other = SelectOursDetailed(Input(24), *model_, o);
  ASSERT_TRUE(other.choice.ok) << other.choice.reason;
  EXPECT_NE(other.choice.q, a.choice.q);
}

// The optimised starts are the best-scoring of the drawn candidates, best first, with their logits; and when
// no optimised start is usable the best drawn start itself is taken.
TEST_F(OursTest, StartsAreTheBestScoringCandidatesAndTheBestIsTheFallback) {
  ASSERT_TRUE(init_->ok) << init_->reason;
  OursOptions o = Options(StartSolverType::Ipopt);
  o.candidates = 8;
  const OursDetail d = SelectOursDetailed(Input(11), *model_, o);
  ASSERT_GE(d.candidates_drawn, d.starts_drawn);
  ASSERT_EQ(static_cast<int>(d.starts.size()), d.starts_drawn);
  ASSERT_EQ(d.start_logits.size(), d.starts.size());
  for (size_t i = 1; i < d.start_logits.size(); ++i) EXPECT_GE(d.start_logits[i - 1], d.start_logits[i]);
  // Ranking cannot pick a worse best start than the paper's first 3 draws (the same stream's prefix).
  OursOptions paper = Options(StartSolverType::Ipopt);
  paper.candidates = paper.starts;
  const OursDetail p = SelectOursDetailed(Input(11), *model_, paper);
  ASSERT_FALSE(p.start_logits.empty());
  EXPECT_GE(d.start_logits.front(), *std::max_element(p.start_logits.begin(), p.start_logits.end()));
  // The fallback flag means exactly: no optimised run chosen, the best drawn start taken.
  EXPECT_EQ(d.fallback, d.chosen_run < 0 && d.choice.ok);
  if (d.fallback) {
    EXPECT_EQ(d.choice.q, d.starts.front());
  }
  OursOptions bad = o;
  bad.candidates = 2;  // fewer than starts
  EXPECT_THROW(SelectOursDetailed(Input(11), *model_, bad), InputError);
}

// The trust region: each joint of the chosen optimum is within start_radius of the start it was optimised
// from.
TEST_F(OursTest, TheOptimumStaysWithinTheStartRadius) {
  ASSERT_TRUE(init_->ok) << init_->reason;
  for (const double radius : {0.05, 0.2}) {
    OursOptions o = Options(StartSolverType::Ipopt);
    o.start_radius = radius;
    const OursDetail d = SelectOursDetailed(Input(11), *model_, o);
    ASSERT_TRUE(d.choice.ok) << d.choice.reason;
    ASSERT_GE(d.chosen_run, 0) << "fell back: " << d.fallback_reason;
    const Eigen::VectorXd step = d.choice.q - d.starts[static_cast<size_t>(d.chosen_run)];
    EXPECT_LE(step.cwiseAbs().maxCoeff(), radius + 1e-6) << "radius " << radius;
  }
  OursOptions bad = Options(StartSolverType::Ipopt);
  bad.start_radius = -1;
  EXPECT_THROW(SelectOursDetailed(Input(11), *model_, bad), InputError);
}

// Ranking only (wts eval --solver none): the best-scoring drawn start itself, no solver run.
TEST_F(OursTest, RankingOnlyTakesTheBestDrawnStart) {
  ASSERT_TRUE(init_->ok) << init_->reason;
  OursOptions o = Options(StartSolverType::Ipopt);
  o.optimize = false;
  const OursDetail d = SelectOursDetailed(Input(11), *model_, o);
  ASSERT_TRUE(d.choice.ok) << d.choice.reason;
  ASSERT_FALSE(d.starts.empty());
  EXPECT_EQ(d.choice.q, d.starts.front());
  EXPECT_TRUE(d.summary.runs.empty());
  EXPECT_FALSE(d.fallback);
  EXPECT_EQ(d.start_logit, d.start_logits.front());
  // The same draws as with optimisation: the best of them is the first start there too.
  const OursDetail optimized = SelectOursDetailed(Input(11), *model_, Options(StartSolverType::Ipopt));
  ASSERT_FALSE(optimized.starts.empty());
  EXPECT_EQ(optimized.starts.front(), d.choice.q);
  const nlohmann::json j = nlohmann::json::parse(d.ToJson(StartSolverType::Ipopt));
  EXPECT_EQ(j["solver"], "none");
  EXPECT_EQ(j["status"], "not_optimized");
  EXPECT_EQ(j["logit"].get<double>(), d.start_logit);
}

// A solve that leaves a usable start returns: when no optimum passes the perceived-world check (here the
// check's margins, 6 cm to the world and 15 cm between distant links, are far above the problem's 1 cm rows,
// so optima end closer than them), the chosen run is walked back toward its start, which the sampler drew
// under the same check, and the first point that passes is taken; without the fallback (the paper's variant)
// too.
TEST_F(OursTest, AnUnusableOptimumIsWalkedBackTowardItsStart) {
  ASSERT_TRUE(init_->ok) << init_->reason;
  EpisodeOptions wide = *options_;
  wide.plan.margin = 0.06;
  wide.start_self_margin = 0.15;
  const MethodInput in{*robot_, init_->observation, *perceived_, robot_->Home(), wide, 11};
  OursOptions paper = Options(StartSolverType::Ipopt);
  paper.candidates = paper.starts = 3;
  paper.start_radius = 0.0;
  paper.fallback_to_start = false;
  int walked = 0;
  for (uint64_t key : {11, 12, 13, 14}) {
    MethodInput k = in;
    k.key = key;
    const OursDetail d = SelectOursDetailed(k, *model_, paper);
    if (d.starts.empty()) continue;
    ASSERT_TRUE(d.choice.ok) << "key " << key << ": " << d.choice.reason;
    ASSERT_GE(d.chosen_run, 0);
    EXPECT_FALSE(d.fallback);
    CollisionOptions c;
    c.margin = wide.plan.margin;
    RobotCollider collider(*robot_, *perceived_, c);
    RobotData data(*robot_);
    EXPECT_FALSE(collider.InCollision(&data, d.choice.q)) << "key " << key;
    ASSERT_TRUE(std::isfinite(d.return_fraction));
    if (d.return_fraction < 1.0) {
      ++walked;
      // On the segment from the run's start to its optimum, at the reported fraction.
      const Eigen::VectorXd& a = d.starts[static_cast<size_t>(d.chosen_run)];
      const Eigen::VectorXd& b = d.summary.runs[static_cast<size_t>(d.chosen_run)].q;
      EXPECT_LT((a + d.return_fraction * (b - a) - d.choice.q).norm(), 1e-12);
      EXPECT_FALSE(d.returned_reason.empty());
      const nlohmann::json j = nlohmann::json::parse(d.ToJson(StartSolverType::Ipopt));
      EXPECT_EQ(j["return_fraction"].get<double>(), d.return_fraction);
      EXPECT_EQ(j["logit"].get<double>(), d.returned_logit);
    }
  }
  EXPECT_GT(walked, 0) << "no optimum needed the walk back: the test does not reach it";
}

TEST_F(OursTest, MisuseIsAnInputError) {
  EXPECT_THROW(SelectOurs(nullptr, OursOptions{}), InputError);
  OursOptions none;
  none.starts = 0;
  const std::shared_ptr<const learning::AffordanceModel<float>> shared(model_, [](auto*) {});
  EXPECT_THROW(SelectOurs(shared, none), InputError);
  ASSERT_TRUE(init_->ok) << init_->reason;
  learning::ModelConfig six = test_support::TinyGraphConfig(*robot_);
  six.dof = 6;
  const auto wrong = learning::MakeModel<float>(six, 1);
  try {
    SelectOursDetailed(Input(11), *wrong, Options(StartSolverType::Ipopt));
    ADD_FAILURE() << "a model for 6 joints was used on a 7-joint robot";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("dof 6"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wts
