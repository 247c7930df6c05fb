#pragma once
// A fixed pool of worker threads. ParallelFor splits an index range into
// chunks that the pool's threads and the calling thread take in turn, so it
// may be called from inside a pool task without deadlock and uses every
// core. Submit queues a fire-and-forget task.

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace tof {

class WorkerPool final {
 public:
  // threads == 0 -> std::thread::hardware_concurrency().
  explicit WorkerPool(unsigned threads = 0);
  ~WorkerPool();  // finishes queued tasks, then joins
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  unsigned size() const { return static_cast<unsigned>(threads_.size()); }
  void Submit(std::function<void()> task);
  // Calls body(begin, end) over [0, n) in chunks of at most `grain` indices;
  // returns when all chunks are done.
  void ParallelFor(std::size_t n,
                   std::size_t grain,
                   const std::function<void(std::size_t, std::size_t)>& body);

 private:
  void Run();
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<std::function<void()>> tasks_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace tof
