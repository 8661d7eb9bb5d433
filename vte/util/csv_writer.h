// An append-only CSV log (one header, then one flushed row per call), so a
// killed run leaves every completed row readable and a resumed run appends.
#ifndef VTE_UTIL_CSV_WRITER_H_
#define VTE_UTIL_CSV_WRITER_H_

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace vte {

class CsvWriter {
 public:
  // Opens `path` for appending; writes the header if the file is new or empty,
  // and checks it matches `columns` otherwise.
  static absl::StatusOr<std::unique_ptr<CsvWriter>> Open(
      const std::string& path, const std::vector<std::string>& columns);
  ~CsvWriter();

  // Numbers are printed with enough digits to round-trip.
  absl::Status Append(const std::vector<double>& row);

  // Drops rows whose first column is greater than `max_first` (used on resume
  // so the log matches the checkpoint being continued from).
  static absl::Status TruncateAfter(const std::string& path, double max_first);

  // Reads a CSV written by this class: header and numeric rows.
  struct Table {
    std::vector<std::string> columns;
    std::vector<std::vector<double>> rows;
    int Column(const std::string& name) const;  // -1 if absent
  };
  static absl::StatusOr<Table> Read(const std::string& path);

  // Takes ownership of `f`; use Open.
  CsvWriter(std::FILE* f, size_t ncols) : file_(f), ncols_(ncols) {}
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

 private:
  std::FILE* file_;
  size_t ncols_;
};

}  // namespace vte

#endif  // VTE_UTIL_CSV_WRITER_H_
