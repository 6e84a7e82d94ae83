#pragma once
// The processes of one run: MPI_COMM_WORLD when the program was started by an MPI launcher (mpirun, srun)
// and wts was built with MPI (WTS_MPI, on when CMake finds it); otherwise the one process, rank 0 of 1, with
// no MPI call made (the program runs as a plain process without mpirun). Calls are made from the main
// thread only (MPI_THREAD_FUNNELED).
//
// What uses it: `wts collect` and `wts eval` split their work into blocks, one shard file each
// (experiments/distributed.h); `wts train` computes each batch's scene gradients on the ranks and gathers
// them (learning/trainer.cpp). Determinism is kept by the layout, not by the transport: every unit of work
// depends only on the flags and its index, and every sum is taken in a fixed order on every rank.
#include <cstddef>
#include <cstring>
#include <string>
#include <vector>

namespace wts::mpi {

// Whether this build has MPI at all.
bool Built();
// Initialises MPI when an MPI launcher started the process (its environment says so); else does nothing.
// Throws IoError when MPI_Init fails.
void Init(int* argc, char*** argv);
// MPI_Finalize after Init did initialise; else nothing.
void Finalize();
int Rank();  // 0 for a plain process
int Size();  // 1 for a plain process
inline bool Distributed() {
  return Size() > 1;
}
void Barrier();
// Stops every rank (MPI_Abort) with `code`: what a rank that failed calls, so that the others do not wait for
// it forever. For a plain process: std::exit(code).
[[noreturn]] void Abort(int code);

// Every rank's `bytes` concatenated in rank order, on every rank; *offsets (size()+1 entries) gives where
// each rank's part starts.
std::vector<char> AllGatherBytes(const void* bytes, size_t size, std::vector<size_t>* offsets);

// The same for trivially copyable elements.
template <class T>
std::vector<T> AllGather(const std::vector<T>& mine, std::vector<size_t>* offsets) {
  std::vector<size_t> byte_offsets;
  const std::vector<char> all = AllGatherBytes(mine.data(), mine.size() * sizeof(T), &byte_offsets);
  std::vector<T> out(all.size() / sizeof(T));
  if (!all.empty()) std::memcpy(out.data(), all.data(), all.size());
  offsets->resize(byte_offsets.size());
  for (size_t r = 0; r < byte_offsets.size(); ++r) (*offsets)[r] = byte_offsets[r] / sizeof(T);
  return out;
}

// "rank r/N" for messages when distributed, "" otherwise.
std::string RankLabel();

}  // namespace wts::mpi
