// vte-server: the VTE model server. Everything lives in vte/serving; this
// file plugs in how bundles load (vte::LoadBundle) and how the libtorch
// thread pools are sized, the two pieces that need libtorch.
#include "vte/bundle/torch_bundle.h"
#include "vte/nn/compute_threads.h"
#include "vte/serving/servable.h"
#include "vte/serving/server.h"

int main(int argc, char** argv) {
  return vte::serving::ServerMain(argc, argv,
                                  {&vte::LoadBundle, &vte::SetComputeThreads});
}
