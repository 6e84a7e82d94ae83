// The readers of `wts eval` results (experiments/results_file.h): the checksummed .partial of a resume and
// one episode's line of a finished file.
#include "experiments/results_file.h"

#include <gtest/gtest.h>

#include <string>

#include "tests/expect_input_error.h"

namespace {
using wts::cli::EpisodeLineOf;
using wts::cli::ParsePartial;
using wts::cli::PartialExpectation;
using wts::cli::Sealed;

const std::string kSettings = R"({"eval_settings":{"method":"naive","skill":"grasp","env":2,"episodes":4}})";
const PartialExpectation kExpect{"naive", "grasp", 2, 4, {}};

std::string Line(const std::string& episode) {
  return R"({"method":"naive","env":2,"task":"grasp","episode":)" + episode + "}";
}

std::string Partial(const std::vector<std::string>& lines) {
  std::string text = kSettings + "\n";
  for (const std::string& l : lines) text += Sealed(kSettings, l) + "\n";
  return text;
}

TEST(ResultsFile, PartialGivesItsResultsWithoutChecksums) {
  const std::string text = Partial({Line("0"), Line("2")});
  size_t intact = 0;
  const auto results = ParsePartial(text, "r.partial", kSettings, kExpect, &intact);
  ASSERT_EQ(results.size(), 2u);
  EXPECT_EQ(results.at(2), Line("2"));
  EXPECT_EQ(intact, text.size());
}

TEST(ResultsFile, PartialDropsOnlyATornLastLine) {
  const std::string whole = Partial({Line("0"), Line("1")});
  const std::string torn = whole + Sealed(kSettings, Line("3")).substr(0, 20);
  size_t intact = 0;
  EXPECT_EQ(ParsePartial(torn, "r.partial", kSettings, kExpect, &intact).size(), 2u);
  EXPECT_EQ(intact, whole.size());
}

TEST(ResultsFile, PartialRefusesEditedForeignAndOutOfRangeLines) {
  size_t intact = 0;
  std::string edited = Partial({Line("0"), Line("1")});
  edited[edited.find("\"episode\":0") + 10] = '3';  // the line changes, its checksum does not
  wts_test::ExpectInputErrorNaming([&] { ParsePartial(edited, "r.partial", kSettings, kExpect, &intact); },
                                   "r.partial: line 2", "checksum");
  const std::string other = R"({"eval_settings":{"method":"naive","skill":"grasp","env":3,"episodes":4}})";
  wts_test::ExpectInputErrorNaming([&] { ParsePartial(Partial({}), "r.partial", other, kExpect, &intact); },
                                   "r.partial", "other flags");
  // 2^32 + 1 must not narrow to episode 1.
  wts_test::ExpectInputErrorNaming(
      [&] { ParsePartial(Partial({Line("4294967297")}), "r.partial", kSettings, kExpect, &intact); },
      "r.partial: line 2", "4294967297 outside 0..3");
  wts_test::ExpectInputErrorNaming(
      [&] {
        ParsePartial(Partial({Line("1"), Line("1")}), "r.partial", kSettings, kExpect, &intact);
      },
      "r.partial: line 3", "appears twice");
  const std::string no_settings = Sealed(kSettings, Line("0")) + "\n";
  wts_test::ExpectInputErrorNaming(
      [&] { ParsePartial(no_settings, "r.partial", kSettings, kExpect, &intact); }, "r.partial: line 1",
      "settings line");
  wts_test::ExpectInputErrorNaming([&] { ParsePartial("", "r.partial", kSettings, kExpect, &intact); },
                                   "r.partial", "no settings line");
}

TEST(ResultsFile, EpisodeLineFindsTheEpisodeAndNamesTheRangeOtherwise) {
  const std::string text = Line("0") + "\n" + Line("1") + "\n";
  EXPECT_EQ(EpisodeLineOf(text, "r.jsonl", 1)["episode"], 1);
  wts_test::ExpectInputErrorNaming([&] { EpisodeLineOf(text, "r.jsonl", 5); }, "r.jsonl", "episodes 0..1");
  // 2^32 + 1 is not episode 1.
  wts_test::ExpectInputErrorNaming([&] { EpisodeLineOf(Line("4294967297") + "\n", "r.jsonl", 1); }, "r.jsonl",
                                   "episodes 4294967297..4294967297");
  wts_test::ExpectInputErrorNaming([&] { EpisodeLineOf("{\"a\":\n", "r.jsonl", 0); }, "r.jsonl: line 1",
                                   "not a JSON object");
}

}  // namespace
