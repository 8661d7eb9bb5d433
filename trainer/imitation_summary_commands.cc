// vte-trainer imitation-summary: the imitation tables of docs/results.md
// from the recorded imitation-eval runs (vte/report/imitation_summary.h).
#include <iostream>

#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/report/imitation_summary.h"
#include "vte/report/paper_numbers.h"
#include "vte/report/report_section.h"
#include "vte/util/cli.h"

namespace vte::trainer {

int ImitationSummary(const Args& args) {
  std::string dir = "docs/imitation_runs", report = "docs/results.md",
              paper_numbers = kPaperNumbersPath;
  FlagSet flags;
  flags.String("paper_numbers", &paper_numbers,
               "the paper's figures (vte.v1.PaperNumbers)");
  flags.String("dir", &dir,
               "folder of <env>.<method>/imitation.csv records "
               "(imitation-eval --out)");
  flags.String("report", &report,
               "markdown file whose \"imitation summary\" section is "
               "replaced; empty: print only");
  if (int rc = ParseCommandFlags("vte-trainer imitation-summary",
                                 "[--dir docs/imitation_runs] [--report FILE]",
                                 args, flags);
      rc >= 0) {
    return rc;
  }
  auto records = ReadImitationRecords(dir);
  if (!records.ok()) {
    return Fail("imitation-summary", records.status(), kExitBadInput);
  }
  auto paper = ReadPaperNumbers(paper_numbers);
  if (!paper.ok()) {
    return Fail("imitation-summary", paper.status(), kExitBadInput);
  }
  const std::string md = ImitationSummaryMarkdown(*records, *paper);
  std::cout << md;
  if (!report.empty()) {
    if (auto s = ReplaceReportSection(report, "imitation summary", md);
        !s.ok()) {
      return Fail("imitation-summary", s, kExitFailed);
    }
  }
  return 0;
}

}  // namespace vte::trainer
