// Distributed tuning over MPI (`mpirun -np N trms tune --mpi ...`): rank 0
// runs the optimiser; every rank (rank 0 included) evaluates the candidates
// i with i mod N == rank (each with its own threads) and an MPI_Allreduce
// assembles the generation's costs by index. The costs, and so the result,
// are identical to a threaded run with the same seed.
//
// Built when CMake finds MPI (TRMS_HAVE_MPI); otherwise MpiCompiled() is
// false and the other functions throw InputError.
#pragma once

#include <functional>
#include <vector>

#include <Eigen/Core>

#include "trms/tuning.h"

namespace trms {

bool MpiCompiled();

struct MpiSession {
  int rank = 0;
  int size = 1;
};

// MPI_Init (once per process) and the caller's rank and size.
MpiSession MpiBegin();
// MPI_Finalize.
void MpiEnd();

using CandidateFunction = std::function<double(const Eigen::VectorXd& candidate)>;

// Rank 0's evaluator: spreads each generation over all ranks.
GenerationEvaluator MpiGenerationEvaluator(const CandidateFunction& cost, int threads);

// Every other rank: evaluate its share of each generation until rank 0 calls
// MpiStopWorkers().
void MpiServeWorker(const CandidateFunction& cost, int threads);

// Rank 0: release the workers (they return from MpiServeWorker).
void MpiStopWorkers();

// Broadcasts a status code from rank 0 (e.g. the exit code) to every rank.
int MpiBroadcastInt(int value);

}  // namespace trms
