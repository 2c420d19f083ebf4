// libFuzzer target: the checkpoint reader (io/checkpoint). The input bytes are written to a
// scratch file and read as a checkpoint.h5. Outcomes allowed: a RunState whose particle views
// hold n particles, or a tumbler::Error naming the file. Every HDF5 object must be closed
// afterwards.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "core/kokkos_compat.hpp"
#include "fuzz_common.hpp"
#include "hdf5_edit.hpp"
#include "io/checkpoint.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // read_checkpoint fills Kokkos host views.
  tumbler::initialize_kokkos(1);
  std::atexit([] { Kokkos::finalize(); });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const tumbler::fuzz::ScratchFile file("checkpoint.h5");
  static const auto bases = tumbler::fuzz::load_bases(tumbler::fuzz::seeds_dir("checkpoint"));
  tumbler::fuzz::write_input_file(file.path(), bases, data, size);
  tumbler::fuzz::expect_no_open_hdf5_objects("editing the input file");
  try {
    const tumbler::RunState s = tumbler::io::read_checkpoint(file.path());
    const auto& p = s.particles;
    if (p.x.extent(0) < p.n || p.q.extent(0) < p.n || p.id.extent(0) < p.n || p.species.extent(0) < p.n)
      tumbler::fuzz::fail("checkpoint particle views are shorter than n");
    if (s.history.partner_id.size() != s.history.owner_id.size())
      tumbler::fuzz::fail("checkpoint history owner/partner lengths differ");
  } catch (const tumbler::Error& e) {
    tumbler::fuzz::expect_good_error(e, file.path());
  }
  tumbler::fuzz::expect_no_open_hdf5_objects("read_checkpoint");
  return 0;
}
