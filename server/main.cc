// vte-server: the VTE model server. Everything lives in vte/serving; this
// file plugs in how bundles load (vte::LoadBundle) and how the libtorch
// thread pools are sized, the two pieces that need libtorch. Freed memory is
// kept for reuse (malloc_tuning.h) as in the trainer: a batched Embed
// allocates tensors of tens of MiB, which glibc's defaults page-fault back in
// on every call (bench/embed_bench: 36 % of the FLOP limit against 81 %).
#include "vte/bundle/torch_bundle.h"
#include "vte/nn/compute_threads.h"
#include "vte/serving/servable.h"
#include "vte/serving/server.h"
#include "vte/util/malloc_tuning.h"

int main(int argc, char** argv) {
  vte::KeepFreedMemoryForReuse();
  return vte::serving::ServerMain(argc, argv,
                                  {&vte::LoadBundle, &vte::SetComputeThreads});
}
