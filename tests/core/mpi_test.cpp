// core/mpi.h in a plain process (started without an MPI launcher): Init makes no MPI call, the process is
// rank 0 of 1, and the gathers return this rank's own data with its offsets. The ranks of a real MPI run are
// tested end to end under mpirun (tests/experiments/mpi_cli_test.cpp).
#include "core/mpi.h"

#include <cstdlib>
#include <vector>

#include <gtest/gtest.h>

namespace {

TEST(Mpi, APlainProcessIsRankZeroOfOne) {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    ASSERT_EQ(std::getenv(name), nullptr);
  int argc = 1;
  char name[] = "test";
  char* args[] = {name, nullptr};
  char** argv = args;
  wts::mpi::Init(&argc, &argv);
  EXPECT_EQ(wts::mpi::Rank(), 0);
  EXPECT_EQ(wts::mpi::Size(), 1);
  EXPECT_FALSE(wts::mpi::Distributed());
  EXPECT_EQ(wts::mpi::RankLabel(), "");
  wts::mpi::Barrier();
  std::vector<size_t> offsets;
  const std::vector<double> mine{1.5, -2.0, 3.25};
  EXPECT_EQ(wts::mpi::AllGather(mine, &offsets), mine);
  EXPECT_EQ(offsets, (std::vector<size_t>{0, 3}));
  EXPECT_TRUE(wts::mpi::AllGather(std::vector<float>{}, &offsets).empty());
  EXPECT_EQ(offsets, (std::vector<size_t>{0, 0}));
  wts::mpi::Finalize();
}

}  // namespace
