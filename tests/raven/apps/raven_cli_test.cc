// The CLI contract (CONTRACT.md "Build and binary"): git-style subcommands,
// --help everywhere, exit 0 / 2 (usage) / 1 (failure, one line on stderr).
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
  for (const char* sub : {"simulate", "eval"}) {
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

TEST(RavenCli, VersionFlag) {
  const auto r = RunRaven("--version");
  EXPECT_EQ(r.exit_status, 0);
  EXPECT_THAT(r.out, HasSubstr("raven"));
}

}  // namespace
}  // namespace raven
