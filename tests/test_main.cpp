#include <gtest/gtest.h>

#include "core/kokkos_compat.hpp"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  tumbler::initialize_kokkos(-1);
  const int rc = RUN_ALL_TESTS();
  Kokkos::finalize();
  return rc;
}
