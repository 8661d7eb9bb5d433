// vte-server-test: the real vte-server program (ServerMain: flags, config,
// signals, drain) with the tiny test bundles of test_bundle.h as its models.
#include <torch/torch.h>

#include "tests/serving/test_bundle.h"
#include "vte/serving/server.h"

int main(int argc, char** argv) {
  return vte::serving::ServerMain(
      argc, argv, {&vte::testing::LoadTestBundle, [](int threads) {
                     torch::set_num_threads(threads);
                   }});
}
