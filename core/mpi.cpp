#include "core/mpi.h"

#include <cstdlib>
#include <cstring>
#include <limits>

#include "core/error.h"

#ifdef WTS_HAVE_MPI
#include <mpi.h>
#endif

// Every call goes to the MPI profiling names (PMPI_*), which only the MPI library defines: Ipopt's
// sequential MUMPS (libdmumps_seq) exports stubs named MPI_Init, MPI_Comm_rank and MPI_Finalize, and in one
// build's link order the dynamic linker bound our MPI_Comm_rank to its stub (every process was rank 0).

namespace wts::mpi {
namespace {
bool initialised = false;
int rank = 0;
int size = 1;

// An MPI launcher's environment: Open MPI's mpirun, PMI (MPICH, Slurm's srun --mpi=pmi2) or PMIx (srun
// --mpi=pmix, Open MPI 4+).
bool LaunchedByMpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(name) != nullptr) return true;
  return false;
}

#ifdef WTS_HAVE_MPI
void Check(int code, const char* what) {
  if (code != MPI_SUCCESS) {
    char text[MPI_MAX_ERROR_STRING];
    int length = 0;
    PMPI_Error_string(code, text, &length);
    throw IoError(std::string(what) + " failed: " + std::string(text, static_cast<size_t>(length)));
  }
}
#endif
}  // namespace

bool Built() {
#ifdef WTS_HAVE_MPI
  return true;
#else
  return false;
#endif
}

void Init(int* argc, char*** argv) {
#ifdef WTS_HAVE_MPI
  if (initialised || !LaunchedByMpi()) return;
  int provided = 0;
  Check(PMPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  initialised = true;
  Check(PMPI_Comm_rank(MPI_COMM_WORLD, &rank), "MPI_Comm_rank");
  Check(PMPI_Comm_size(MPI_COMM_WORLD, &size), "MPI_Comm_size");
#else
  (void)argc;
  (void)argv;
  const char* world = std::getenv("OMPI_COMM_WORLD_SIZE");
  if (world != nullptr && std::atoi(world) > 1)
    throw InputError(
        "started by an MPI launcher, but this wts was built without MPI (install libopenmpi-dev "
        "and build again)");
#endif
}

void Finalize() {
#ifdef WTS_HAVE_MPI
  if (initialised) PMPI_Finalize();
#endif
  initialised = false;
  rank = 0;
  size = 1;
}

int Rank() {
  return rank;
}
int Size() {
  return size;
}

void Barrier() {
#ifdef WTS_HAVE_MPI
  if (initialised) Check(PMPI_Barrier(MPI_COMM_WORLD), "MPI_Barrier");
#endif
}

void Abort(int code) {
#ifdef WTS_HAVE_MPI
  if (initialised && size > 1) PMPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::exit(code);
}

std::vector<char> AllGatherBytes(const void* bytes, size_t count, std::vector<size_t>* offsets) {
  offsets->assign(static_cast<size_t>(size) + 1, 0);
#ifdef WTS_HAVE_MPI
  if (initialised && size > 1) {
    if (count > static_cast<size_t>(std::numeric_limits<int>::max()))
      throw IoError("MPI_Allgatherv: " + std::to_string(count) +
                    " bytes from one rank, more than an int counts");
    const int mine = static_cast<int>(count);
    std::vector<int> counts(static_cast<size_t>(size)), displacements(static_cast<size_t>(size));
    Check(PMPI_Allgather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD), "MPI_Allgather");
    size_t total = 0;
    for (int r = 0; r < size; ++r) {
      (*offsets)[static_cast<size_t>(r)] = total;
      displacements[static_cast<size_t>(r)] = static_cast<int>(total);
      total += static_cast<size_t>(counts[static_cast<size_t>(r)]);
      if (total > static_cast<size_t>(std::numeric_limits<int>::max()))
        throw IoError("MPI_Allgatherv: " + std::to_string(total) + " bytes in all, more than an int counts");
    }
    (*offsets)[static_cast<size_t>(size)] = total;
    std::vector<char> out(total);
    Check(PMPI_Allgatherv(bytes, mine, MPI_BYTE, out.data(), counts.data(), displacements.data(), MPI_BYTE,
                          MPI_COMM_WORLD),
          "MPI_Allgatherv");
    return out;
  }
#endif
  (*offsets)[1] = count;
  std::vector<char> out(count);
  if (count > 0) std::memcpy(out.data(), bytes, count);
  return out;
}

std::string RankLabel() {
  return size > 1 ? "rank " + std::to_string(rank) + "/" + std::to_string(size) : std::string();
}

}  // namespace wts::mpi
