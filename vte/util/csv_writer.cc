#include "vte/util/csv_writer.h"

#include <cerrno>
#include <cstring>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "vte/util/file_util.h"

namespace vte {

int CsvWriter::Table::Column(const std::string& name) const {
  for (size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return static_cast<int>(i);
  }
  return -1;
}

absl::StatusOr<std::unique_ptr<CsvWriter>> CsvWriter::Open(
    const std::string& path, const std::vector<std::string>& columns) {
  const std::string header = absl::StrJoin(columns, ",");
  bool fresh = true;
  if (auto existing = ReadFile(path); existing.ok() && !existing->empty()) {
    fresh = false;
    const std::string first = existing->substr(0, existing->find('\n'));
    if (first != header) {
      return absl::FailedPreconditionError(absl::StrCat(
          path, ": header '", first, "' does not match '", header, "'"));
    }
  }
  std::FILE* f = std::fopen(path.c_str(), "a");
  if (f == nullptr) {
    return absl::UnavailableError(
        absl::StrCat("cannot open ", path, ": ", std::strerror(errno)));
  }
  if (fresh) {
    std::fprintf(f, "%s\n", header.c_str());
    std::fflush(f);
  }
  return std::make_unique<CsvWriter>(f, columns.size());
}

CsvWriter::~CsvWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

absl::Status CsvWriter::Append(const std::vector<double>& row) {
  if (row.size() != ncols_) {
    return absl::InvalidArgumentError(
        absl::StrCat("CSV row has ", row.size(), " values, expected ", ncols_));
  }
  std::string line;
  for (size_t i = 0; i < row.size(); ++i) {
    if (i > 0) line += ',';
    absl::StrAppend(&line, absl::StrFormat("%.10g", row[i]));
  }
  line += '\n';
  if (std::fputs(line.c_str(), file_) < 0 || std::fflush(file_) != 0) {
    return absl::UnavailableError("cannot append to CSV log");
  }
  return absl::OkStatus();
}

absl::StatusOr<CsvWriter::Table> CsvWriter::Read(const std::string& path) {
  auto text = ReadFile(path);
  if (!text.ok()) return text.status();
  Table t;
  std::vector<std::string> lines =
      absl::StrSplit(*text, '\n', absl::SkipEmpty());
  if (lines.empty())
    return absl::InvalidArgumentError(absl::StrCat(path, " is empty"));
  t.columns = absl::StrSplit(lines[0], ',');
  for (size_t i = 1; i < lines.size(); ++i) {
    std::vector<std::string> cells = absl::StrSplit(lines[i], ',');
    if (cells.size() != t.columns.size()) continue;  // a torn last line
    std::vector<double> row(cells.size());
    bool ok = true;
    for (size_t j = 0; j < cells.size(); ++j)
      ok &= absl::SimpleAtod(cells[j], &row[j]);
    if (ok) t.rows.push_back(std::move(row));
  }
  return t;
}

absl::Status CsvWriter::TruncateAfter(const std::string& path,
                                      double max_first) {
  if (!FileExists(path)) return absl::OkStatus();
  auto table = Read(path);
  if (!table.ok()) return table.status();
  std::string out = absl::StrCat(absl::StrJoin(table->columns, ","), "\n");
  for (const auto& row : table->rows) {
    if (row[0] > max_first) continue;
    std::vector<std::string> cells;
    for (double v : row) cells.push_back(absl::StrFormat("%.10g", v));
    absl::StrAppend(&out, absl::StrJoin(cells, ","), "\n");
  }
  return WriteFileAtomically(path, out);
}

}  // namespace vte
