// A generated report section is replaced in place, prose around it is
// kept, and a missing section (or file) gets appended.
#include "vte/report/report_section.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

#include "vte/util/file_util.h"

namespace vte {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

std::string TempReport(const std::string& name) {
  const std::string path = ::testing::TempDir() + "/" + name + "_" +
                           std::to_string(::getpid()) + ".md";
  std::remove(path.c_str());
  return path;
}

TEST(ReportSectionTest, ReplacesOnlyTheMarkedSection) {
  const std::string path = TempReport("replace");
  ASSERT_TRUE(WriteFileAtomically(path,
                                  "# Title\nbefore\n<!-- t: begin -->\nold "
                                  "table\n<!-- t: end -->\nafter\n")
                  .ok());
  ASSERT_TRUE(ReplaceReportSection(path, "t", "new table\n").ok());
  auto text = ReadFile(path);
  ASSERT_TRUE(text.ok());
  EXPECT_EQ(*text,
            "# Title\nbefore\n<!-- t: begin -->\nnew table\n<!-- t: end "
            "-->\nafter\n");
}

TEST(ReportSectionTest, AppendsAMissingSectionAndCreatesTheFile) {
  const std::string path = TempReport("append");
  ASSERT_TRUE(ReplaceReportSection(path, "a", "first\n").ok());
  ASSERT_TRUE(WriteFileAtomically(path, *ReadFile(path) + "prose\n").ok());
  ASSERT_TRUE(ReplaceReportSection(path, "b", "second\n").ok());
  ASSERT_TRUE(ReplaceReportSection(path, "a", "third\n").ok());
  auto text = ReadFile(path);
  ASSERT_TRUE(text.ok());
  EXPECT_THAT(*text, HasSubstr("<!-- a: begin -->\nthird\n<!-- a: end -->"));
  EXPECT_THAT(*text, HasSubstr("prose\n"));
  EXPECT_THAT(*text, HasSubstr("<!-- b: begin -->\nsecond\n<!-- b: end -->"));
  EXPECT_THAT(*text, Not(HasSubstr("first")));
}

}  // namespace
}  // namespace vte
