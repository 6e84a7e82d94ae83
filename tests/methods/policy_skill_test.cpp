// Behaviour-cloned skills end to end on small settings: demonstrations become training sequences whose
// labels are the expert's motion; a small policy overfitted on two demonstrations then repeats them in the
// simulator from their starts (a test that fails when the chain from recording to acting is broken: frames,
// time scaling, the cloud rule or the gripper action); training does not depend on the thread count.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "core/error.h"
#include "learning/policy_trainer.h"
#include "methods/policy_data.h"
#include "methods/policy_skill.h"
#include "robot/robot_source.h"
#include "sim/demos.h"
#include "sim/execution.h"

namespace wts {
namespace {

learning::PolicyConfig Small() {
  learning::PolicyConfig c;
  c.m1 = 64, c.k1 = 16, c.sa1 = {16, 16, 32};
  c.m2 = 16, c.k2 = 8, c.sa2 = {32, 32, 64};
  c.global = {64, 64}, c.hidden = 32;
  return c;
}

learning::PolicyTrainOptions Options(const RobotModel& model) {
  learning::PolicyTrainOptions o;
  const std::vector<Vec3> points = GripperPointsT(model);
  o.loss.gripper_points.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i)
    o.loss.gripper_points.row(static_cast<Eigen::Index>(i)) = points[i].transpose();
  o.progress = false;
  o.validation_fraction = 0;
  return o;
}

TEST(PolicyData, SequencesAreTheExpertsMotion) {
  const RobotModel model = LoadRobot(RobotSource{});
  const Demonstration d = CollectDemonstration(model, DefaultDemoOptions(1, Task::Grasp), 2, 0);
  ASSERT_TRUE(d.ok()) << d.outcome;
  long skipped = 0, remembered = 0;
  const learning::PolicySequence s = DemoSequence(d, 15, &skipped, &remembered);
  ASSERT_EQ(s.clouds.size() + static_cast<size_t>(skipped), d.steps.size());
  const size_t first = static_cast<size_t>(skipped);
  for (size_t k = 0; k < s.targets.size(); ++k) {
    const Isometry3 a = RelativeAction(d, static_cast<int>(first + k));
    EXPECT_LT((s.targets[k].translation.cast<double>() - a.translation()).norm(), 1e-6);
    EXPECT_LT((s.targets[k].rotation.cast<double>() - a.linear()).norm(), 1e-6);
    EXPECT_EQ(s.targets[k].gripper, k + 1 == s.targets.size() ? 1.0f : 0.0f);
    EXPECT_GE(s.clouds[k].rows(), 1);
  }
}

TEST(PolicySkill, AnOverfittedPolicyRepeatsItsDemonstrations) {
  const RobotModel model = LoadRobot(RobotSource{});
  const DemoOptions demo_options = DefaultDemoOptions(1, Task::Grasp);
  std::vector<Demonstration> demos;
  std::vector<learning::PolicySequence> data;
  for (int i = 0; static_cast<int>(demos.size()) < 2 && i < 6; ++i) {
    Demonstration d = CollectDemonstration(model, demo_options, 2, i);
    if (!d.ok()) continue;
    data.push_back(DemoSequence(d, 15));
    demos.push_back(std::move(d));
  }
  ASSERT_EQ(demos.size(), 2u);
  learning::PolicyTrainOptions o = Options(model);
  o.epochs = 250;  // 500 Adam steps: at 100-150 epochs the runs still end in the target or the table
  o.batch_size = 1;
  o.adam.lr = 3e-3;
  o.loss.beta = 0.1;  // the gripper's few labels are learnt in this short run (docs/network.md)
  auto policy = std::make_shared<learning::PolicyNetwork<float>>(Small(), 7);
  const learning::PolicyTrainSummary summary = learning::TrainPolicy(*policy, data, o);
  ASSERT_FALSE(summary.epochs.empty());
  EXPECT_LT(summary.best()->train_pose, 0.3 * summary.epochs.front().train_pose);
  int repeated = 0;
  for (const Demonstration& d : demos) {
    const std::unique_ptr<Skill> skill = MakePolicySkill(policy, Task::Grasp);
    const StageResult run = RunFromDemonstrationStart(model, demo_options, d, *skill);
    repeated += run.ok;
    // About as long as the expert took (it closes where the expert closed, not early, not after wandering).
    EXPECT_NEAR(run.steps, static_cast<int>(d.steps.size()), 0.25 * static_cast<double>(d.steps.size()))
        << run.reason;
  }
  EXPECT_GE(repeated, 1) << "of 2 demonstrations";
}

TEST(PolicySkill, TrainingDoesNotDependOnThreads) {
  const RobotModel model = LoadRobot(RobotSource{});
  const Demonstration d = CollectDemonstration(model, DefaultDemoOptions(1, Task::Place), 3, 0);
  ASSERT_TRUE(d.ok()) << d.outcome;
  learning::PolicySequence s = DemoSequence(d, 15);
  std::vector<learning::PolicySequence> data = {s, s, s};
  data[1].clouds.resize(5), data[1].targets.resize(5);  // sequences of different lengths
  learning::PolicyTrainOptions o = Options(model);
  o.epochs = 2;
  o.batch_size = 3;
  o.window = 4;
  learning::PolicyNetwork<float> a(Small(), 1), b(Small(), 1);
  o.threads = 1;
  learning::TrainPolicy(a, data, o);
  o.threads = 2;
  learning::TrainPolicy(b, data, o);
  EXPECT_EQ(a.parameters(), b.parameters());
  EXPECT_NE(a.parameters(), learning::PolicyNetwork<float>(Small(), 1).parameters()) << "it trained";
}

TEST(PolicySkill, BadDataAndOptionsAreRefused) {
  const RobotModel model = LoadRobot(RobotSource{});
  learning::PolicyNetwork<float> p(Small(), 1);
  learning::PolicyTrainOptions o = Options(model);
  EXPECT_THROW(learning::TrainPolicy(p, {}, o), InputError);
  learning::PolicySequence s;
  s.clouds.push_back(learning::MatrixN3<float>::Zero(3, 3));
  EXPECT_THROW(learning::TrainPolicy(p, {s}, o), InputError);  // a cloud without its target
  o.window = -1;
  s.targets.emplace_back();
  EXPECT_THROW(learning::TrainPolicy(p, {s}, o), InputError);
  EXPECT_THROW(MakePolicySkill(nullptr, Task::Grasp), InputError);
  PolicySkillOptions bad;
  bad.max_speed = 0;
  EXPECT_THROW(
      MakePolicySkill(std::make_shared<learning::PolicyNetwork<float>>(Small(), 1), Task::Grasp, bad),
      InputError);
}

}  // namespace
}  // namespace wts
