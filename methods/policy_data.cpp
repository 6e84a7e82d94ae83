// The policy's training sequences from demonstration files (see policy_data.h).
#include "methods/policy_data.h"

#include "core/error.h"

namespace wts {

learning::PolicySequence DemoSequence(const Demonstration& demo, int min_points, long* skipped,
                                      long* remembered) {
  learning::PolicySequence s;
  CloudMemory memory(min_points);
  const int T = static_cast<int>(demo.steps.size());
  for (int t = 0; t < T; ++t) {
    const DemoStep& step = demo.steps[static_cast<size_t>(t)];
    const std::vector<Eigen::Vector3f>& cloud = memory.Update(step.points_T, step.X_WT);
    if (cloud.empty()) {
      if (skipped) ++*skipped;
      continue;
    }
    if (remembered && static_cast<int>(step.points_T.size()) < min_points) ++*remembered;
    learning::MatrixN3<float> c(static_cast<Eigen::Index>(cloud.size()), 3);
    for (size_t i = 0; i < cloud.size(); ++i) c.row(static_cast<Eigen::Index>(i)) = cloud[i].transpose();
    s.clouds.push_back(std::move(c));
    const Isometry3 a = RelativeAction(demo, t);
    learning::PolicyTarget<float> target;
    target.translation = a.translation().cast<float>();
    target.rotation = a.linear().cast<float>();
    target.gripper = t + 1 == T ? 1.0f : 0.0f;
    s.targets.push_back(target);
  }
  return s;
}

PolicyData LoadPolicyData(const std::vector<std::string>& files, int min_points) {
  if (files.empty()) throw InputError("policy data: no demonstration files");
  PolicyData data;
  for (const std::string& file : files) {
    const DemoReader reader(file);
    const DemoHeader& h = reader.header();
    if (data.skill.empty()) data.skill = h.skill, data.robot = h.robot;
    if (h.skill != data.skill)
      throw InputError(file + ": skill " + h.skill + ", but " + files.front() + " is " + data.skill);
    if (h.robot != data.robot)
      throw InputError(file + ": robot " + h.robot + ", but " + files.front() + " is " + data.robot);
    for (int i = 0; i < reader.NumDemos(); ++i) {
      const Demonstration d = reader.Read(i);
      ++data.demonstrations;
      if (!d.ok()) {
        ++data.without_success;
        continue;
      }
      learning::PolicySequence s = DemoSequence(d, min_points, &data.skipped_steps, &data.remembered_steps);
      if (!s.clouds.empty()) data.sequences.push_back(std::move(s));
    }
  }
  if (data.sequences.empty())
    throw InputError(files.front() + ": no demonstration with a view of the target");
  return data;
}

}  // namespace wts
