#include "experiments/run_summary.h"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <vector>

#include <nlohmann/json.hpp>

#include "experiments/shard.h"
#include "sim/dataset.h"

namespace wts::cli {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string Hex(uint64_t x) {
  char buf[19];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(x));
  return buf;
}

}  // namespace

EvalOutcome EvalOutcomeOf(const std::string& episode_line) {
  const nlohmann::json j = nlohmann::json::parse(episode_line, nullptr, /*allow_exceptions=*/false);
  EvalOutcome o;
  if (!j.is_object()) return o;
  if (j.contains("success") && j["success"].is_boolean()) o.success = j["success"].get<bool>();
  if (j.contains("reason") && j["reason"].is_string()) o.reason = j["reason"].get<std::string>();
  if (j.contains("total_ms") && j["total_ms"].is_number()) o.total_ms = j["total_ms"].get<double>();
  if (j.contains("ms") && j["ms"].is_object() && j["ms"].contains("total") && j["ms"]["total"].is_number())
    o.total_ms = j["ms"]["total"].get<double>();  // ToJson nests the stage timings: "ms": {"total": ...}
  return o;
}

std::string EvalSummaryLine(const std::string& settings_json, const std::map<int, EvalOutcome>& outcomes,
                            const EvalRunFacts& facts) {
  const Json s = Json::parse(settings_json);
  int successes = 0;
  std::map<std::string, int> failures;
  std::vector<double> ms;
  for (const auto& [e, o] : outcomes) {
    if (o.success) {
      ++successes;
    } else {
      ++failures[o.reason.empty() ? "unknown" : o.reason];
    }
    if (o.total_ms >= 0) ms.push_back(o.total_ms);
  }
  Json failures_json = Json::object();
  for (const auto& [reason, n] : failures) failures_json[reason] = n;
  Json line{{"method", s.at("method")},
            {"skill", s.at("skill")},
            {"env", s.at("env")},
            {"seed", s.at("seed")},
            {"episodes", s.at("episodes")}};
  if (s.contains("shard")) {
    line["shard"] = s["shard"];
    line["shard_episodes"] = outcomes.size();
  }
  line["successes"] = successes;
  line["success_rate"] =
      outcomes.empty() ? 0.0 : static_cast<double>(successes) / static_cast<double>(outcomes.size());
  line["failures"] = failures_json;
  line["episode_ms_median"] = Median(ms);
  line["validate_scenes"] = s.at("validate_scenes");
  line["resumed_episodes"] = facts.resumed_episodes;
  line["out"] = facts.out;
  line["threads"] = facts.threads;
  line["seconds"] = facts.seconds;
  for (const char* key : {"start_self_margin", "model", "solver", "starts", "candidates", "fallback",
                          "max_time", "start_radius", "samples", "skill_policy",
                          "object_set"})  // ours, generative (and a self margin, a BC skill, an object set)
    if (s.contains(key)) line[key] = s[key];
  return line.dump();
}

void CollectCounts::Add(const SceneRecord& record) {
  for (const Sample& s : record.samples) {
    ++samples;
    if (s.label == 1) {
      ++positives;
    } else {
      ++negatives;
      if (s.reason == "facing_away") ++extra_negatives;
      ++reasons[s.reason.empty() ? "unknown" : s.reason];
    }
  }
}

void CollectCounts::Add(const CollectCounts& c) {
  samples += c.samples;
  positives += c.positives;
  negatives += c.negatives;
  extra_negatives += c.extra_negatives;
  for (const auto& [reason, n] : c.reasons) reasons[reason] += n;
}

std::string CollectSummaryLine(const fs::path& out, const std::string& skill,
                               const std::string& settings_json, const CollectCounts& counts,
                               const CollectRunFacts& facts) {
  const Json s = Json::parse(settings_json);
  Json j{{"out", out.string()},      {"skill", skill},
         {"env", s.at("env")},       {"seed", s.at("seed")},
         {"scenes", s.at("scenes")}, {"configs_per_scene", s.at("configs_per_scene")}};
  if (s.contains("shard")) {
    j["shard"] = s["shard"];
    j["shard_scenes"] = ParseShard(s["shard"].get<std::string>()).Size(s.at("scenes").get<int>());
  }
  j["samples"] = counts.samples;
  j["positives"] = counts.positives;
  j["negatives"] = counts.negatives;
  j["extra_negatives"] = counts.extra_negatives;
  Json reasons = Json::object();
  for (const auto& [reason, n] : counts.reasons) reasons[reason] = n;
  j["reasons"] = reasons;
  j["resumed_scenes"] = facts.resumed_scenes;
  j["dropped_incomplete"] = facts.dropped_incomplete;
  j["fingerprint"] = Hex(DatasetFingerprint(out));
  if (s.contains("object_set")) j["object_set"] = s["object_set"];
  j["threads"] = facts.threads;
  j["seconds"] = facts.seconds;
  return j.dump();
}

}  // namespace wts::cli
