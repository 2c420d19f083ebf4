#include "kernels/engine/engine.hpp"

#include "core/error.hpp"

namespace tumbler {
namespace detail {
#define TUMBLER_DECLARE(b)                                                                        \
  std::unique_ptr<Engine> make_engine_##b##_double(const Scene& s);                               \
  std::unique_ptr<Engine> make_engine_##b##_float(const Scene& s);                                \
  std::unique_ptr<BatchEngine> make_batch_engine_##b##_double(const std::vector<Scene>& members); \
  std::unique_ptr<BatchEngine> make_batch_engine_##b##_float(const std::vector<Scene>& members);
#ifdef KOKKOS_ENABLE_SERIAL
TUMBLER_DECLARE(serial)
#endif
#ifdef KOKKOS_ENABLE_OPENMP
TUMBLER_DECLARE(openmp)
#endif
#ifdef KOKKOS_ENABLE_CUDA
TUMBLER_DECLARE(cuda)
#endif
#undef TUMBLER_DECLARE
}  // namespace detail

std::vector<std::string> available_backends() {
  std::vector<std::string> b;
#ifdef KOKKOS_ENABLE_CUDA
  b.push_back("cuda");
#endif
#ifdef KOKKOS_ENABLE_OPENMP
  b.push_back("openmp");
#endif
#ifdef KOKKOS_ENABLE_SERIAL
  b.push_back("serial");
#endif
  return b;
}

std::unique_ptr<Engine> make_engine(const Scene& scene, const std::string& backend_in) {
  const auto avail = available_backends();
  const std::string backend = backend_in.empty() ? avail.front() : backend_in;
  const bool dbl = scene.simulation.precision == Precision::Double;
#define TUMBLER_PICK(b) \
  if (backend == #b) return dbl ? detail::make_engine_##b##_double(scene) : detail::make_engine_##b##_float(scene);
#ifdef KOKKOS_ENABLE_SERIAL
  TUMBLER_PICK(serial)
#endif
#ifdef KOKKOS_ENABLE_OPENMP
  TUMBLER_PICK(openmp)
#endif
#ifdef KOKKOS_ENABLE_CUDA
  TUMBLER_PICK(cuda)
#endif
#undef TUMBLER_PICK
  std::string list;
  for (const auto& a : avail) list += (list.empty() ? "" : ", ") + a;
  throw Error("--backend", "backend '" + backend + "' is not compiled into this build", list);
}

std::unique_ptr<BatchEngine> make_batch_engine(const std::vector<Scene>& members, const std::string& backend_in) {
  if (members.empty()) throw Error("batch", "a batch needs at least one member");
  const auto avail = available_backends();
  const std::string backend = backend_in.empty() ? avail.front() : backend_in;
  const bool dbl = members[0].simulation.precision == Precision::Double;
#define TUMBLER_PICK(b) \
  if (backend == #b) return dbl ? detail::make_batch_engine_##b##_double(members) : detail::make_batch_engine_##b##_float(members);
#ifdef KOKKOS_ENABLE_SERIAL
  TUMBLER_PICK(serial)
#endif
#ifdef KOKKOS_ENABLE_OPENMP
  TUMBLER_PICK(openmp)
#endif
#ifdef KOKKOS_ENABLE_CUDA
  TUMBLER_PICK(cuda)
#endif
#undef TUMBLER_PICK
  std::string list;
  for (const auto& a : avail) list += (list.empty() ? "" : ", ") + a;
  throw Error("--backend", "backend '" + backend + "' is not compiled into this build", list);
}

}  // namespace tumbler
