// Viewing configurations: the wrist camera looks at the target, within limits, collision-free.
#include <gtest/gtest.h>

#include "core/error.h"
#include "perception/observation.h"
#include "robot/collision.h"
#include "robot/viewing.h"

namespace wts {
namespace {

std::vector<Eigen::Vector3f> TargetCloud(const Scene& scene) {
  const Raycaster caster(scene);
  ObserveOptions options;
  options.build_occupancy = false;
  const Observation obs = Observe(caster, {HeadCamera(320, 192)}, options, 1);
  return obs.cloud.Points(Role::Target);
}

void ExpectViews(const std::string& robot, int env, uint64_t seed) {
  SCOPED_TRACE(robot + " env " + std::to_string(env) + " seed " + std::to_string(seed));
  RobotModel model = RobotModel::Shipped(robot);
  model.X_WB = RobotBasePose();
  const Scene scene = GenerateScene(EnvSpec{.type = env}, seed);
  const std::vector<Eigen::Vector3f> target = TargetCloud(scene);
  ASSERT_FALSE(target.empty());
  const CollisionWorld world = CollisionWorld::FromScene(scene);
  RobotCollider collider(model, world);
  Rng rng({seed, 5});
  const ViewingOptions options;
  const auto configs = SampleViewingConfigurations(model, collider, target, 4, rng, options);
  EXPECT_GE(configs.size(), 2u);
  RobotData data(model);
  RobotCollider independent(model, world);  // a second collider: no shared state with the sampler's
  for (const Eigen::VectorXd& q : configs) {
    EXPECT_TRUE(model.WithinLimits(q, 1e-9));
    ForwardKinematics(model, &data, q);
    const ViewQuality v = EvaluateView(model, data, target, options);
    EXPECT_TRUE(v.ok) << "distance " << v.distance << " angle " << v.axis_angle_deg << " in " << v.in_image;
    EXPECT_FALSE(independent.InCollision(data));
  }
  Rng again({seed, 5});
  const auto repeat = SampleViewingConfigurations(model, collider, target, 4, again, options);
  ASSERT_EQ(repeat.size(), configs.size());
  for (size_t i = 0; i < configs.size(); ++i) EXPECT_EQ(repeat[i], configs[i]);
}

TEST(Viewing, SawyerSeesTheTargetInClutter) {
  for (int env : {1, 4, 6}) ExpectViews("sawyer", env, 3);
}

TEST(Viewing, PandaToo) {
  ExpectViews("panda", 2, 4);
}

TEST(Viewing, EmptyTargetCloudIsAClearError) {
  RobotModel model = RobotModel::Shipped("sawyer");
  model.X_WB = RobotBasePose();
  const CollisionWorld world = CollisionWorld::FromScene(GenerateScene(EnvSpec{.type = 1}, 0));
  RobotCollider collider(model, world);
  Rng rng(1);
  EXPECT_THROW(SampleViewingConfigurations(model, collider, {}, 3, rng), InputError);
  ViewingOptions bad;
  bad.min_distance = 0.6;
  bad.max_distance = 0.3;
  EXPECT_THROW(SampleViewingConfigurations(model, collider, {Eigen::Vector3f(0, 0, 0)}, 3, rng, bad),
               InputError);
}

}  // namespace
}  // namespace wts
