# search: torch-free neighbour search over embeddings (exact, or HNSW from
# Debian's header-only hnswlib), shared by the server and the exporter.
vte_add_library(vte_search
  SOURCES exact_search.cc hnsw_search.cc search_index.cc
  DEPS vte_util vte_proto absl::status absl::statusor absl::span Threads::Threads)
