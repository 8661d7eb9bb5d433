// vte-server: the VTE model server. Everything lives in vte/serving; this
// file plugs in how bundles load (vte::Bundle::Load) and how the libtorch
// thread pools are sized, the two pieces that need libtorch.
#include "vte/models/bundle.h"
#include "vte/serving/server.h"
#include "vte/util/compute_threads.h"

int main(int argc, char** argv) {
  return vte::serving::ServerMain(
      argc, argv, {&vte::Bundle::Load, &vte::SetComputeThreads});
}
