#include "methods/generative.h"

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/json_writer.h"
#include "core/rng.h"
#include "core/stopwatch.h"
#include "methods/learning_data.h"
#include "methods/ours.h"
#include "perception/point_cloud.h"
#include "robot/collision.h"
#include "robot/kinematics.h"
#include "robot/viewing.h"

namespace wts {
namespace {

// The sub-stream of MethodInput::key for the latent samples.
constexpr uint64_t kPurposeGenerativeLatents = 0x6E7Au;

constexpr int kMaxSamples = 10000;

}  // namespace

bool GenerativeOptions::IsValid(std::string* why) const {
  if (samples >= 1 && samples <= kMaxSamples) return true;
  if (why) *why = "samples must be in 1.." + std::to_string(kMaxSamples) + ", got " + std::to_string(samples);
  return false;
}

std::string GenerativeDetail::ToJson(int samples) const {
  JsonObjectWriter json;
  json.Integer("samples", samples).Integer("drawn", drawn).Integer("chosen", chosen);
  json.Integer("out_of_limits", out_of_limits).Integer("in_collision", in_collision);
  json.Integer("not_in_view", not_in_view).Number("encode_ms", encode_ms, kJsonRoundTrip);
  return json.Finish();
}

GenerativeDetail SelectGenerativeDetailed(const MethodInput& in, const learning::CvaeModel<float>& model,
                                          const GenerativeOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("generative options: " + why);
  if (model.config().dof != in.model.nq())
    throw InputError("generative: the model is made for " + std::to_string(model.config().dof) +
                     " joints, robot " + in.model.name() + " has " + std::to_string(in.model.nq()));
  GenerativeDetail d;
  StartChoice& choice = d.choice;
  const std::vector<Eigen::Vector3f> target_W = in.observation.cloud.Points(Role::Target);
  if (target_W.empty()) {
    choice.reason = "target_not_visible";
    return d;
  }

  // 1. The condition, from the clouds as Ours (and the training data) have them: down-sampled, base frame.
  const auto te = std::chrono::steady_clock::now();
  const learning::SceneClouds<float> clouds = ModelClouds(in);
  if (clouds.target.rows() == 0) {
    choice.reason = "target_not_visible";
    return d;
  }
  const std::unique_ptr<learning::CvaeWorkspace<float>> ws = model.MakeWorkspace();
  const learning::VectorX<float> condition = model.Encode(clouds, *ws);  // (2C)
  d.encode_ms = MsSince(te);

  // 2. Samples in draw order; the first feasible one is the start.
  Rng rng({in.key, kPurposeGenerativeLatents});
  RobotCollider collider(in.model, in.perceived, StartCollisionOptions(in.options));
  ViewingOptions viewing = in.options.viewing;
  viewing.occluders = in.observation.cuboids;  // the camera must see the target past the known obstacles
  RobotData data(in.model);
  const Eigen::VectorXd& lo = in.model.lower();
  const Eigen::VectorXd& hi = in.model.upper();
  learning::VectorX<float> z(model.latent());
  for (int i = 0; i < options.samples; ++i) {
    for (int k = 0; k < z.size(); ++k) z[k] = static_cast<float>(rng.Normal());
    const Eigen::VectorXd q = model.Sample(condition, z, *ws).cast<double>();
    ++d.drawn;
    if (!q.allFinite() || (q.array() < lo.array()).any() || (q.array() > hi.array()).any()) {
      ++d.out_of_limits;
      continue;
    }
    if (collider.InCollision(&data, q)) {  // runs ForwardKinematics at q
      ++d.in_collision;
      continue;
    }
    if (!EvaluateView(in.model, data, target_W, viewing).ok) {
      ++d.not_in_view;
      continue;
    }
    d.chosen = i;
    choice.ok = true;
    choice.q = q;
    return d;
  }
  choice.reason = "generative:no_feasible_sample";
  return d;
}

StartChoice SelectGenerative(const MethodInput& in, const learning::CvaeModel<float>& model,
                             const GenerativeOptions& options) {
  GenerativeDetail d = SelectGenerativeDetailed(in, model, options);
  d.choice.detail_json = d.ToJson(options.samples);
  return d.choice;
}

StartSelector GenerativeSelector(std::shared_ptr<const learning::CvaeModel<float>> model,
                                 const GenerativeOptions& options) {
  if (!model) throw InputError("generative: no cvae model given");
  std::string why;
  if (!options.IsValid(&why)) throw InputError("generative options: " + why);
  return [model = std::move(model), options](const MethodInput& in) {
    return SelectGenerative(in, *model, options);
  };
}

GenerativeModel LoadGenerativeModel(const std::string& path, const std::string& skill,
                                    const RobotSource& robot_args) {
  CheckFileNameText(path, "--model");
  if (!std::filesystem::is_regular_file(path)) throw InputError("--model " + path + ": no such file");
  nlohmann::json header;
  GenerativeModel m{LoadRobot(robot_args), nullptr};
  try {
    m.model = learning::LoadCvae(path, &header);
  } catch (const InputError& e) {
    throw InputError(std::string("--model: ") + e.what());
  }
  const nlohmann::json extra = header.contains("extra") ? header["extra"] : nlohmann::json::object();
  auto field = [&](const char* key) {
    return extra.is_object() && extra.contains(key) && extra[key].is_string() ? extra[key].get<std::string>()
                                                                              : std::string();
  };
  const std::string trained_skill = field("skill"), robot_name = field("robot");
  if (!trained_skill.empty() && trained_skill != skill)
    throw InputError("--model " + path + ": trained for skill " + trained_skill + ", this run's --skill is " +
                     skill);
  if (!robot_name.empty() && robot_name != m.robot.name())
    throw InputError("--model " + path + ": trained for robot " + robot_name + ", this run's robot is " +
                     m.robot.name());
  if (m.model->config().dof != m.robot.nq())
    throw InputError("--model " + path + ": made for " + std::to_string(m.model->config().dof) +
                     " joints, robot " + m.robot.name() + " has " + std::to_string(m.robot.nq()));
  return m;
}

}  // namespace wts
