#include "trms/tune_mpi.h"

#include "trms/cmaes.h"
#include "trms/errors.h"

#ifdef TRMS_HAVE_MPI
#include <mpi.h>
#endif

namespace trms {

#ifdef TRMS_HAVE_MPI

bool MpiCompiled() { return true; }

MpiSession MpiBegin() {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) MPI_Init(nullptr, nullptr);
  MpiSession s;
  MPI_Comm_rank(MPI_COMM_WORLD, &s.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &s.size);
  return s;
}

void MpiEnd() {
  int finalised = 0;
  MPI_Finalized(&finalised);
  if (!finalised) MPI_Finalize();
}

namespace {

// One generation on this rank: its share (i mod size == rank) of the
// candidates, evaluated with threads; every other entry 0, so a sum over
// ranks places each cost once, by index.
std::vector<double> EvaluateShare(const std::vector<Eigen::VectorXd>& xs,
                                  const CandidateFunction& cost, int threads, int rank, int size) {
  std::vector<Eigen::VectorXd> mine;
  std::vector<size_t> index;
  for (size_t i = 0; i < xs.size(); ++i) {
    if (static_cast<int>(i % static_cast<size_t>(size)) == rank) {
      mine.push_back(xs[i]);
      index.push_back(i);
    }
  }
  const std::vector<double> c = EvaluateParallel(
      mine, [&](const Eigen::VectorXd& x, size_t) { return cost(x); }, threads);
  std::vector<double> share(xs.size(), 0.0);
  for (size_t k = 0; k < index.size(); ++k) share[index[k]] = c[k];
  return share;
}

std::vector<double> Reduce(const std::vector<double>& share) {
  std::vector<double> all(share.size(), 0.0);
  MPI_Allreduce(share.data(), all.data(), static_cast<int>(share.size()), MPI_DOUBLE, MPI_SUM,
                MPI_COMM_WORLD);
  return all;
}

}  // namespace

GenerationEvaluator MpiGenerationEvaluator(const CandidateFunction& cost, int threads) {
  return [cost, threads](const std::vector<Eigen::VectorXd>& xs) {
    int rank = 0, size = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    // Header: number of candidates (0 = stop) and their dimension.
    int header[2] = {static_cast<int>(xs.size()), xs.empty() ? 0 : static_cast<int>(xs[0].size())};
    MPI_Bcast(header, 2, MPI_INT, 0, MPI_COMM_WORLD);
    std::vector<double> flat;
    for (const auto& x : xs) flat.insert(flat.end(), x.data(), x.data() + x.size());
    MPI_Bcast(flat.data(), static_cast<int>(flat.size()), MPI_DOUBLE, 0, MPI_COMM_WORLD);
    return Reduce(EvaluateShare(xs, cost, threads, rank, size));
  };
}

void MpiServeWorker(const CandidateFunction& cost, int threads) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  for (;;) {
    int header[2] = {0, 0};
    MPI_Bcast(header, 2, MPI_INT, 0, MPI_COMM_WORLD);
    if (header[0] == 0) return;
    std::vector<double> flat(static_cast<size_t>(header[0]) * header[1]);
    MPI_Bcast(flat.data(), static_cast<int>(flat.size()), MPI_DOUBLE, 0, MPI_COMM_WORLD);
    std::vector<Eigen::VectorXd> xs(header[0]);
    for (int i = 0; i < header[0]; ++i) {
      xs[i] = Eigen::Map<const Eigen::VectorXd>(flat.data() + static_cast<size_t>(i) * header[1],
                                               header[1]);
    }
    Reduce(EvaluateShare(xs, cost, threads, rank, size));
  }
}

void MpiStopWorkers() {
  int header[2] = {0, 0};
  MPI_Bcast(header, 2, MPI_INT, 0, MPI_COMM_WORLD);
}

int MpiBroadcastInt(int value) {
  MPI_Bcast(&value, 1, MPI_INT, 0, MPI_COMM_WORLD);
  return value;
}

#else  // !TRMS_HAVE_MPI

bool MpiCompiled() { return false; }
namespace {
[[noreturn]] void NoMpi() {
  throw InputError("`mpi`: this trms was built without MPI (install libopenmpi-dev and rebuild)");
}
}  // namespace
MpiSession MpiBegin() { NoMpi(); }
void MpiEnd() {}
GenerationEvaluator MpiGenerationEvaluator(const CandidateFunction&, int) { NoMpi(); }
void MpiServeWorker(const CandidateFunction&, int) { NoMpi(); }
void MpiStopWorkers() { NoMpi(); }
int MpiBroadcastInt(int) { NoMpi(); }

#endif

}  // namespace trms
