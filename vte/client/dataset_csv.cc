#include "vte/client/dataset_csv.h"

#include <cstdio>
#include <memory>
#include <utility>

#include "vte/client/dataset_trajectories.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"

namespace vte::client {

absl::StatusOr<DatasetCsvSummary> WriteDatasetCsv(
    const VteClient& client, const TrajectoryDataset& ds,
    const std::vector<int>& episodes, const DatasetCsvOptions& options,
    const std::string& path, const std::function<void(int64_t)>& on_progress) {
  auto meta = client.GetModelMetadata(options.model);
  if (!meta.ok()) return meta.status();
  v1::ModelSpec model;
  model.set_name(options.model);
  model.set_version(meta->model_spec().version());

  std::vector<std::string> columns = {"episode", "level", "return", "length"};
  for (std::string& c : EpisodeOutputColumns(options.output, *meta))
    columns.push_back(std::move(c));
  columns.push_back("model_version");
  const std::string tmp = TemporaryPathFor(path);
  auto csv = CsvWriter::Open(tmp, columns);
  if (!csv.ok()) return csv.status();

  const std::vector<std::vector<int>> calls =
      PlanCalls(ds, episodes, options.batch, meta->limits());
  DatasetCsvSummary summary;
  for (const std::vector<int>& call : calls) {
    auto outputs = FetchEpisodeOutputs(client, options.output, model, ds, call);
    if (!outputs.ok()) {
      std::remove(tmp.c_str());
      return outputs.status();
    }
    for (size_t i = 0; i < call.size(); ++i) {
      const EpisodeInfo& info = ds.episodes[call[i]];
      std::vector<double> row = {static_cast<double>(call[i]),
                                 static_cast<double>(info.level), info.ret,
                                 static_cast<double>(info.length)};
      row.insert(row.end(), outputs->rows[i].begin(), outputs->rows[i].end());
      row.push_back(static_cast<double>(outputs->model_version));
      if (auto s = (*csv)->Append(row); !s.ok()) return s;
    }
    summary.episodes += static_cast<int64_t>(call.size());
    if (on_progress) on_progress(summary.episodes);
  }
  csv->reset();
  if (auto s = CommitTemporaryFile(tmp, path); !s.ok()) return s;
  summary.calls = static_cast<int64_t>(calls.size());
  return summary;
}

}  // namespace vte::client
