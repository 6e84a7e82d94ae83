// Sawyer, single thread: wts forward kinematics + the 8 key points + their Jacobians (one ForwardKinematics
// and one ComputeKeypointJacobians call) against Orocos KDL doing FK and Jacobians of the same 8 points in
// the same run (one ChainFkSolverPos_recursive and one ChainJntToJacSolver per key point chain, the chain
// ending at the key point through a fixed segment, solvers and arrays preallocated). Random q from a fixed
// list. Goal: wts >= 3x faster (the ratio KDL time / wts time is printed at the end).
//
//   bench_kinematics [--benchmark_repetitions=5]
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <console_bridge/console.h>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include "core/rng.h"
#include "robot/kinematics.h"

namespace wts {
namespace {

constexpr int kNumConfigurations = 256;

struct Fixture {
  RobotModel model = RobotModel::Shipped("sawyer");
  std::vector<Eigen::VectorXd> qs;
  Fixture() {
    Rng rng({2022, 6});
    for (int i = 0; i < kNumConfigurations; ++i) {
      Eigen::VectorXd q(model.nq());
      for (int j = 0; j < model.nq(); ++j) q[j] = rng.Uniform(model.lower()[j], model.upper()[j]);
      qs.push_back(q);
    }
  }
};
const Fixture& TheFixture() {
  static const Fixture fixture;
  return fixture;
}

void BM_WtsKeypointsAndJacobians(benchmark::State& state) {
  const Fixture& f = TheFixture();
  RobotData data(f.model);
  size_t i = 0;
  for (auto _ : state) {
    ForwardKinematics(f.model, &data, f.qs[i++ % f.qs.size()]);
    ComputeKeypointJacobians(f.model, &data);
    benchmark::DoNotOptimize(data.keypoint_jacobians.data());
    benchmark::DoNotOptimize(data.keypoints_W.data());
  }
  state.counters["keypoints"] = static_cast<double>(f.model.keypoints().size());
}
BENCHMARK(BM_WtsKeypointsAndJacobians);

// One KDL chain per key point: root -> key point link, plus a fixed segment to the centre of mass.
struct KdlKeypoint {
  KDL::Chain chain;
  std::vector<int> q_index;  // chain joint i -> index in q
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk;
  std::unique_ptr<KDL::ChainJntToJacSolver> jac;
  KDL::JntArray q;
  KDL::Frame frame;
  KDL::Jacobian J;
};

void BM_KdlKeypointsAndJacobians(benchmark::State& state) {
  const Fixture& f = TheFixture();
  console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_ERROR);  // KDL's root-inertia warning
  KDL::Tree tree;
  if (!kdl_parser::treeFromString(RobotModel::ShippedUrdf("sawyer"), tree)) {
    state.SkipWithError("kdl_parser failed");
    return;
  }
  std::vector<KdlKeypoint> points(f.model.keypoints().size());
  for (size_t k = 0; k < points.size(); ++k) {
    const KeyPoint& kp = f.model.keypoints()[k];
    KdlKeypoint& p = points[k];
    tree.getChain(f.model.links()[f.model.root_link()].name, kp.name, p.chain);
    p.chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::None),
                                    KDL::Frame(KDL::Vector(kp.p_L.x(), kp.p_L.y(), kp.p_L.z()))));
    for (int j : f.model.support_joints(kp.link)) p.q_index.push_back(f.model.joints()[j].q_index);
    p.fk = std::make_unique<KDL::ChainFkSolverPos_recursive>(p.chain);
    p.jac = std::make_unique<KDL::ChainJntToJacSolver>(p.chain);
    p.q.resize(p.chain.getNrOfJoints());
    p.J.resize(p.chain.getNrOfJoints());
  }
  size_t i = 0;
  for (auto _ : state) {
    const Eigen::VectorXd& q = f.qs[i++ % f.qs.size()];
    for (KdlKeypoint& p : points) {
      for (size_t c = 0; c < p.q_index.size(); ++c) p.q(c) = q[p.q_index[c]];
      p.fk->JntToCart(p.q, p.frame);
      p.jac->JntToJac(p.q, p.J);
      benchmark::DoNotOptimize(p.frame.p.data);
      benchmark::DoNotOptimize(p.J.data.data());
    }
  }
  state.counters["keypoints"] = static_cast<double>(points.size());
}
BENCHMARK(BM_KdlKeypointsAndJacobians);

// Console output plus the KDL / wts time ratio (CPU time; the median when repetitions are used).
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.run_type == Run::RT_Aggregate && run.aggregate_name != "median") continue;
      const std::string name = run.run_name.function_name;
      times_[name] = run.GetAdjustedCPUTime();
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    const auto ours = times_.find("BM_WtsKeypointsAndJacobians"),
               kdl = times_.find("BM_KdlKeypointsAndJacobians");
    if (ours != times_.end() && kdl != times_.end() && ours->second > 0) {
      std::printf("KDL / wts CPU time ratio: %.2f (goal >= 3)\n", kdl->second / ours->second);
    }
  }

 private:
  std::map<std::string, double> times_;
};

}  // namespace
}  // namespace wts

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  wts::RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
