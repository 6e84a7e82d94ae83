// IK for the oracles' tool poses under configuration checks (see tool_ik.h).
#include "sim/tool_ik.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

namespace wts::oracle {
namespace {

std::string ContactReason(const Contact& c) {
  return std::string(c.self ? "self_collision:" : "arm_collision:") + c.link + ":" + c.object;
}

// The posture seeds for a tool target at p_W: each of options.posture_seeds with its first joint turned by
// the azimuth of p_W about the base's z axis (those with the wrong size are skipped).
std::vector<Eigen::VectorXd> PostureSeeds(const RobotModel& model, const Vec3& p_W,
                                          const ArmOracleOptions& options) {
  std::vector<Eigen::VectorXd> out;
  const Vec3 p_B = model.X_WB.inverse() * p_W;
  const double azimuth = std::atan2(p_B.y(), p_B.x());
  for (const std::vector<double>& s : options.posture_seeds) {
    if (static_cast<int>(s.size()) != model.nq()) continue;
    Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(s.data(), model.nq());
    q[0] += azimuth;
    if (q[0] > model.upper()[0]) q[0] -= 2.0 * std::numbers::pi;
    if (q[0] < model.lower()[0]) q[0] += 2.0 * std::numbers::pi;
    out.push_back(q.cwiseMax(model.lower()).cwiseMin(model.upper()));
  }
  return out;
}

}  // namespace

std::string CollisionReason(RobotData* data, const Eigen::VectorXd& q,
                            std::initializer_list<RobotCollider*> colliders) {
  for (RobotCollider* c : colliders) {
    Contact contact;
    if (c->InCollision(data, q, &contact)) return ContactReason(contact);
  }
  return "";
}

bool SolveToolIk(const RobotModel& model, RobotData* data, const Isometry3& X_WT, const Eigen::VectorXd& seed,
                 const ArmOracleOptions& options, const ConfigCheck& check, const std::string& stage,
                 Rng& rng, Eigen::VectorXd* q, std::string* reason) {
  *reason = "ik_failed:" + stage;
  const auto attempt_from = [&](const Eigen::VectorXd& start) {
    const IkResult r =
        SolveIk(model, data, model.tool_link(), Isometry3::Identity(), X_WT, start, rng, options.ik);
    if (r.status != IkStatus::Converged || !model.WithinLimits(r.q)) return false;
    if (std::string why = check(r.q); !why.empty()) {
      *reason = std::move(why);
      return false;
    }
    *q = r.q;
    reason->clear();
    return true;
  };
  if (options.ik_attempts < 1) return false;
  if (attempt_from(seed)) return true;
  for (const Eigen::VectorXd& s : PostureSeeds(model, X_WT.translation(), options))
    if (attempt_from(s)) return true;
  Eigen::VectorXd start = seed;
  const Eigen::VectorXd home = model.Home();
  for (int attempt = 0; attempt + 1 < options.ik_attempts; ++attempt) {
    // Next seed: alternately home perturbed (growing with the attempt) and uniform within the limits.
    const double spread = options.seed_spread * (attempt / 2 + 1);
    for (int j = 0; j < model.nq(); ++j) {
      start[j] = attempt % 2 == 0
                     ? std::clamp(home[j] + spread * rng.Normal(), model.lower()[j], model.upper()[j])
                     : rng.Uniform(model.lower()[j], model.upper()[j]);
    }
    if (attempt_from(start)) return true;
  }
  return false;
}

std::vector<std::string> LinkNames(const RobotModel& model, const std::vector<int>& links) {
  std::vector<std::string> names;
  for (int l : links) names.push_back(model.links()[l].name);
  return names;
}

}  // namespace wts::oracle
