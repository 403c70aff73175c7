// make_test_set DIR [TRIALS SENTINELS [WIDTH HEIGHT]]: writes a synthetic stimulus set (for the browser tests).
#include <cstdlib>
#include <iostream>

#include "synthetic_set.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: make_test_set DIR [TRIALS SENTINELS [WIDTH HEIGHT]]\n";
    return 2;
  }
  percal::study_server::testing::SyntheticSetOptions o;
  o.width = 64, o.height = 48;
  if (argc >= 4) o.trials = std::atoi(argv[2]), o.sentinels = std::atoi(argv[3]);
  if (argc >= 6) o.width = std::atoi(argv[4]), o.height = std::atoi(argv[5]);  // image size, px
  std::filesystem::remove_all(argv[1]);
  percal::study_server::testing::WriteSyntheticSet(argv[1], o);
  return 0;
}
