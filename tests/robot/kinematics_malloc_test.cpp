// Forward kinematics and Jacobians allocate nothing after RobotData is built.
// Runs in wts_malloc_tests (tests/CMakeLists.txt), where robot/kinematics.cpp and robot_model.cpp are
// compiled with EIGEN_RUNTIME_NO_MALLOC, assertions on and a throwing eigen_assert (eigen_malloc_guard.h),
// and where operator new is replaced to count std allocations (std::vector growth, strings). In
// wts_geometry_tests (no guard) this file is empty.
#ifdef WTS_MALLOC_TESTS

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "core/rng.h"
#include "robot/kinematics.h"

namespace {
std::atomic<long> g_new_calls{0};
std::atomic<bool> g_counting{false};

void* CountedAlloc(std::size_t size, std::size_t align) {
  if (g_counting.load(std::memory_order_relaxed)) g_new_calls.fetch_add(1, std::memory_order_relaxed);
  const std::size_t n = size ? size : 1;
  void* p = align > alignof(std::max_align_t) ? std::aligned_alloc(align, (n + align - 1) / align * align)
                                              : std::malloc(n);
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace

// The array, nothrow and sized-delete forms forward to these by default.
void* operator new(std::size_t size) {
  return CountedAlloc(size, 0);
}
void* operator new(std::size_t size, std::align_val_t align) {
  return CountedAlloc(size, static_cast<std::size_t>(align));
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}

namespace wts {
namespace {

// While alive: Eigen heap allocations throw wts_test::EigenAssertion and operator new calls are counted.
class NoAllocationScope {
 public:
  NoAllocationScope() {
    g_new_calls = 0;
    g_counting = true;
    Eigen::internal::set_is_malloc_allowed(false);
  }
  ~NoAllocationScope() {
    Eigen::internal::set_is_malloc_allowed(true);
    g_counting = false;
  }
  long new_calls() const { return g_new_calls.load(); }
};

TEST(MallocTest, GuardIsCompiledIn) {
#ifdef NDEBUG
  FAIL() << "NDEBUG is defined: eigen_assert (and the malloc guard) would be off";
#endif
#ifndef EIGEN_RUNTIME_NO_MALLOC
  FAIL() << "EIGEN_RUNTIME_NO_MALLOC is not defined";
#endif
}

// The guard catches a deliberate Eigen allocation, and the counter a deliberate std allocation.
TEST(MallocTest, GuardCatchesDeliberateAllocations) {
  bool eigen_threw = false;
  long std_news = 0;
  {
    NoAllocationScope scope;
    try {
      Eigen::MatrixXd m(40, 40);
      m.setZero();
    } catch (const wts_test::EigenAssertion&) {
      eigen_threw = true;
    }
    std::vector<int> v;
    v.push_back(1);
    asm volatile("" : : "g"(v.data()) : "memory");  // keeps the allocation observable (no new/delete elision)
    std_news = scope.new_calls();
  }
  EXPECT_TRUE(eigen_threw);
  EXPECT_GT(std_news, 0);
}

// The guard is live inside the library code linked here (robot/kinematics.cpp compiled with it, not the
// archive's copy): building RobotData allocates Eigen storage there, so it must throw under the guard.
TEST(MallocTest, GuardIsActiveInKinematicsCode) {
  const RobotModel model = RobotModel::Shipped("sawyer");
  bool threw = false;
  {
    NoAllocationScope scope;
    try {
      RobotData data(model);
    } catch (const wts_test::EigenAssertion&) {
      threw = true;
    }
  }
  EXPECT_TRUE(threw);
}

TEST(MallocTest, KinematicsAllocateNothing) {
  for (const char* name : {"sawyer", "panda"}) {
    const RobotModel model = RobotModel::Shipped(name);
    RobotData data(model);
    Rng rng({11, 1});
    std::vector<Eigen::VectorXd> qs;
    for (int i = 0; i < 50; ++i) {
      Eigen::VectorXd q(model.nq());
      for (int j = 0; j < model.nq(); ++j) q[j] = rng.Uniform(model.lower()[j], model.upper()[j]);
      qs.push_back(q);
    }
    const std::vector<int> links = {model.tool_link(), model.wrist_camera_link(),
                                    model.LinkIndex("head_camera_optical"), model.keypoints().back().link};
    double checksum = 0;
    bool threw = false;
    long news = -1;
    {
      NoAllocationScope scope;
      try {
        for (const Eigen::VectorXd& q : qs) {
          ForwardKinematics(model, &data, q);
          ComputeKeypointJacobians(model, &data);
          for (int link : links) {
            PointJacobian(model, data, link, Vec3(0.01, 0.02, 0.03), &data.J);
            checksum += data.J.sum() + LinkPose(data, link).translation().x();
          }
          checksum += ToolPose(model, data).translation().y() +
                      WristCameraPose(model, data).translation().z() + data.keypoint_jacobians.sum();
        }
      } catch (const wts_test::EigenAssertion&) {
        threw = true;
      }
      news = scope.new_calls();
    }
    EXPECT_FALSE(threw) << name << ": Eigen allocated inside FK / Jacobians";
    EXPECT_EQ(news, 0) << name << ": operator new was called inside FK / Jacobians";
    EXPECT_TRUE(std::isfinite(checksum));
  }
}

}  // namespace
}  // namespace wts

#endif  // WTS_MALLOC_TESTS
