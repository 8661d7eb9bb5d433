// vte-trainer index: adds the similar-trajectory search index of a dataset
// to a bundle (docs/search_ood_streaming.md).
#include "absl/strings/str_format.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/bundle/export/search_index_export.h"
#include "vte/nn/compute_threads.h"
#include "vte/util/cli.h"

namespace vte::trainer {

int Index(const Args& args) {
  std::string bundle_dir, dataset;
  SearchIndexOptions o;
  int64_t exact_below = o.exact_below;
  FlagSet flags;
  flags.String("bundle", &bundle_dir,
               "the bundle version folder to index; the index is published "
               "as the model's next version (this one is left as it is)");
  flags.String("dataset", &dataset, "the dataset to index (.h5)");
  flags.Int("exact_below", &exact_below,
            "search exactly below this many entries, HNSW at and above (0 = "
            "always exact)");
  flags.Int("hnsw_m", &o.hnsw.m, "HNSW graph degree");
  flags.Int("hnsw_ef_construction", &o.hnsw.ef_construction,
            "HNSW beam width while building");
  flags.Int("hnsw_ef_search", &o.hnsw.ef_search, "HNSW beam width of a query");
  flags.Int("batch", &o.batch_size, "trajectories per Embed call");
  flags.Require("bundle", "dataset");
  if (int rc = ParseCommandFlags("vte-trainer index",
                                 "--bundle models/<env>/<v> --dataset FILE",
                                 args, flags);
      rc >= 0) {
    return rc;
  }
  o.exact_below = exact_below;
  SetComputeThreads(1);
  auto added = AddSearchIndex(bundle_dir, dataset, o);
  if (!added.ok()) return Fail("index", added.status(), kExitFailed);
  const vte::v1::SearchIndexInfo& info = added->info;
  const bool exact =
      info.exact_below() <= 0 || info.entries() < info.exact_below();
  absl::PrintF(
      "indexed %d episodes of %s (%s search): published %s with "
      "search_index.bin\n",
      info.entries(), dataset, exact ? "exact" : "hnsw", added->published.dir);
  return 0;
}

}  // namespace vte::trainer
