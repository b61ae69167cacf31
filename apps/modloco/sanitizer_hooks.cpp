// Hooks for the sanitizer build (MODLOCO_SANITIZE, docs/hardening.md); nothing in a normal build.
#include <cstdlib>

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MODLOCO_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define MODLOCO_ASAN 1
#endif

#ifdef MODLOCO_ASAN
// No leak check in a process started as an OpenMPI rank: OpenMPI unloads its plugins in MPI_Finalize, so what
// they keep until exit is reported as leaks with no module to name (nothing a suppression could match). Asked
// by LeakSanitizer at exit; the variable is OpenMPI's (mpirun sets it for its ranks and what they start), so
// every process not started by mpirun is still checked.
extern "C" int __lsan_is_turned_off() { return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr ? 1 : 0; }
#endif
