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

// The backends compiled in, fastest first, with their engine makers per precision.
struct BackendMakers {
  const char* name;
  std::unique_ptr<Engine> (*scene_double)(const Scene&);
  std::unique_ptr<Engine> (*scene_float)(const Scene&);
  std::unique_ptr<BatchEngine> (*batch_double)(const std::vector<Scene>&);
  std::unique_ptr<BatchEngine> (*batch_float)(const std::vector<Scene>&);
};

const std::vector<BackendMakers>& backend_makers() {
#define TUMBLER_MAKERS(b) \
  BackendMakers{#b, make_engine_##b##_double, make_engine_##b##_float, make_batch_engine_##b##_double, make_batch_engine_##b##_float},
  static const std::vector<BackendMakers> makers{
#ifdef KOKKOS_ENABLE_CUDA
      TUMBLER_MAKERS(cuda)
#endif
#ifdef KOKKOS_ENABLE_OPENMP
      TUMBLER_MAKERS(openmp)
#endif
#ifdef KOKKOS_ENABLE_SERIAL
      TUMBLER_MAKERS(serial)
#endif
  };
#undef TUMBLER_MAKERS
  return makers;
}

// The named backend ("" = the fastest); throws with the list of those compiled in.
const BackendMakers& makers_for(const std::string& backend) {
  const auto& all = backend_makers();
  if (backend.empty()) return all.front();
  for (const auto& m : all)
    if (backend == m.name) return m;
  std::string list;
  for (const auto& m : all) list += (list.empty() ? "" : ", ") + std::string(m.name);
  throw Error("--backend", "backend '" + backend + "' is not compiled into this build", list);
}
}  // namespace detail

std::vector<std::string> available_backends() {
  std::vector<std::string> b;
  for (const auto& m : detail::backend_makers()) b.push_back(m.name);
  return b;
}

std::unique_ptr<Engine> make_engine(const Scene& scene, const std::string& backend, std::shared_ptr<const Comm> comm) {
  const auto& m = detail::makers_for(backend);
  auto e = scene.simulation.precision == Precision::Double ? m.scene_double(scene) : m.scene_float(scene);
  if (comm) e->set_comm(std::move(comm));
  return e;
}

std::unique_ptr<BatchEngine> make_batch_engine(const std::vector<Scene>& members, const std::string& backend) {
  if (members.empty()) throw Error("batch", "a batch needs at least one member");
  const auto& m = detail::makers_for(backend);
  return members[0].simulation.precision == Precision::Double ? m.batch_double(members) : m.batch_float(members);
}

}  // namespace tumbler
