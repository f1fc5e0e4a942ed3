// Threads started once and reused for every batch: the search evaluates
// thousands of small batches (ten to fifty designs), and starting threads for
// each cost more than some of the batches themselves.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace popup {

class WorkerPool {
 public:
  // `threads` in all, the calling thread included.
  explicit WorkerPool(unsigned threads) {
    for (unsigned t = 1; t < threads; ++t) workers_.emplace_back([this] { serve(); });
  }
  ~WorkerPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : workers_) t.join();
  }
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  unsigned threads() const { return static_cast<unsigned>(workers_.size()) + 1; }

  // Runs work(i) for every i in [0, n), each once, on all the threads, and
  // returns when all are done. `work` must not throw.
  void run(size_t n, const std::function<void(size_t)>& work) {
    if (n == 0) return;
    if (workers_.empty() || n == 1) {
      for (size_t i = 0; i < n; ++i) work(i);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      work_ = &work;
      size_ = n;
      next_ = 0;
      busy_ = static_cast<unsigned>(workers_.size());
      ++round_;
    }
    wake_.notify_all();
    take_turns(work, n);
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return busy_ == 0; });
    work_ = nullptr;
  }

 private:
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(size_t)>* work_ = nullptr;
  size_t size_ = 0;
  std::atomic<size_t> next_{0};
  unsigned busy_ = 0;
  unsigned long long round_ = 0;
  bool stopping_ = false;

  void take_turns(const std::function<void(size_t)>& work, size_t n) {
    for (size_t i = next_++; i < n; i = next_++) work(i);
  }

  void serve() {
    unsigned long long seen = 0;
    for (;;) {
      const std::function<void(size_t)>* work;
      size_t n;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stopping_ || round_ != seen; });
        if (stopping_) return;
        seen = round_;
        work = work_;
        n = size_;
      }
      take_turns(*work, n);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (--busy_ == 0) done_.notify_one();
      }
    }
  }
};

}  // namespace popup
