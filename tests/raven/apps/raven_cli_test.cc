// The CLI contract (CONTRACT.md "Build and binary"): git-style subcommands,
// --help everywhere, exit 0 / 2 (usage) / 1 (failure, one line on stderr).
#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "../testing/run_command.h"

namespace raven {
namespace {

using ::testing::HasSubstr;
using testing::CountLines;
using testing::RunRaven;

TEST(RavenCli, HelpListsTheSubcommands) {
  const auto r = RunRaven("--help");
  EXPECT_EQ(r.exit_status, 0);
  EXPECT_THAT(r.out, HasSubstr("simulate"));
  EXPECT_THAT(r.out, HasSubstr("eval"));
  EXPECT_THAT(r.out, HasSubstr("right camera"));
}

TEST(RavenCli, EverySubcommandHasHelp) {
  for (const char* sub : {"run", "simulate", "eval"}) {
    const auto r = RunRaven(std::string(sub) + " --help");
    EXPECT_EQ(r.exit_status, 0) << sub;
    EXPECT_THAT(r.out, HasSubstr("--out")) << sub;
  }
}

TEST(RavenCli, NoSubcommandIsAUsageError) {
  const auto r = RunRaven("");
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
}

TEST(RavenCli, UnknownSubcommandOrFlagIsAUsageError) {
  auto r = RunRaven("frobnicate");
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  r = RunRaven("simulate --no-such-flag");
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
}

TEST(RavenCli, RunNeedsAnInput) {
  const auto r = RunRaven("run --out /dev/null");
  EXPECT_EQ(r.exit_status, 2);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_EQ(RunRaven("run --sequence /no/such/folder").exit_status, 2);
  EXPECT_EQ(RunRaven("run --left a").exit_status, 2);  // --right and --rig needed too
}

TEST(RavenCli, RunOnABadRigNamesTheFileAndField) {
  testing::TempDir dir;
  std::filesystem::create_directories(dir.path() / "seq/left");
  std::filesystem::create_directories(dir.path() / "seq/right");
  {
    std::ofstream rig(dir / "seq/rig.yml");
    rig << "%YAML:1.0\nimage_width: 160\nimage_height: 120\nbaseline_m: -0.5\n"
           "hfov_deg: 57.\nvfov_deg: 41.\n";
  }
  const auto r = RunRaven("run --sequence " + (dir / "seq"));
  EXPECT_EQ(r.exit_status, 1);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("rig.yml"));
  EXPECT_THAT(r.err, HasSubstr("baseline_m"));
}

TEST(RavenCli, RunWritesOneLinePerFrame) {
  testing::TempDir dir;
  ASSERT_EQ(RunRaven("simulate --scenario raven --frames 3 --quiet --out " + (dir / "seq")).exit_status, 0);
  const auto r = RunRaven("run --quiet --sequence " + (dir / "seq") + " --out " + (dir / "det.jsonl"));
  EXPECT_EQ(r.exit_status, 0) << r.err;
  EXPECT_EQ(CountLines(testing::ReadWhole(dir.path() / "det.jsonl")), 3);
}

TEST(RavenCli, VersionFlag) {
  const auto r = RunRaven("--version");
  EXPECT_EQ(r.exit_status, 0);
  EXPECT_THAT(r.out, HasSubstr("raven"));
}

}  // namespace
}  // namespace raven
