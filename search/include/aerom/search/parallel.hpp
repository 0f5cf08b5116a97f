// aerom/search/parallel.hpp: the deterministic parallel machinery the search uses, public so that
// the layers above (refine's multi-start) use the same pool and the same random streams.
//
// ThreadPool: a fixed set of worker threads running parallelFor batches. Index i goes to exactly
// one thread and callers store results by index, so the outcome does not depend on the thread
// count. An exception thrown by fn is carried to the caller: every index still runs (the pool
// drains), then the exception of the lowest failing index is rethrown, for any thread count.
// Random streams: a splitmix64-seeded 64-bit Mersenne Twister per (seed, stream), and uniforms and
// normals computed by aerom itself, so the same numbers come out with every standard library.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

namespace aerom {

class ThreadPool {
 public:
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;
  int size() const { return static_cast<int>(workers_.size()) + 1; }
  /// fn(index, thread) for index in [0, n); thread in [0, size()).
  void parallelFor(int n, const std::function<void(int index, int thread)>& fn);

 private:
  void work(int thread);
  void run(int thread);  // takes indices until none are left, recording the first error
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  const std::function<void(int, int)>* job_ = nullptr;
  int n_ = 0;
  std::atomic<int> next_{0};
  int busy_ = 0;
  long generation_ = 0;
  bool stop_ = false;
  int error_index_ = -1;
  std::exception_ptr error_;
};

/// A splitmix64-seeded 64-bit Mersenne Twister for stream `stream` of `seed`.
std::mt19937_64 makeStream(std::uint64_t seed, std::uint64_t stream);
inline double uniform01(std::mt19937_64& g) { return std::generate_canonical<double, 64>(g); }
/// Box-Muller on uniform01.
double standardNormal(std::mt19937_64& g);

}  // namespace aerom
