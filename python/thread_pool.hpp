// SPDX-License-Identifier: MIT
#pragma once

/// The worker threads of the batched calls (docs/PYTHON.md, "Threads"): started once and kept,
/// because starting two threads costs ~50 µs, about what a 4096-row step of the vector env takes.
/// After a job a worker spins for 0.2 ms before it sleeps, so back-to-back calls (an RL loop)
/// find it awake. Part t of a job always runs on worker t (part 0 on the caller), one job at a
/// time. A forked child gets a new pool (the parent's threads do not exist there).

#include <pthread.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace ipend::python {

class ThreadPool {
 public:
  /// The process's pool.
  static ThreadPool& instance() {
    static const bool registered = [] {
      pthread_atfork(nullptr, nullptr, [] { current() = new ThreadPool; });
      return true;
    }();
    (void)registered;
    return *current();
  }

  /// body(t) for t = 0 … parts − 1, part 0 on the calling thread and part t on worker t; returns
  /// when every part has returned. body must not throw (catch inside it).
  void run(int parts, const std::function<void(int)>& body) {
    if (parts <= 1) {
      if (parts == 1) body(0);
      return;
    }
    std::lock_guard<std::mutex> one_job(run_mutex_);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      while (static_cast<int>(workers_.size()) < parts - 1) {
        // The new worker waits for the generation after the current one: this job.
        const int index = static_cast<int>(workers_.size()) + 1;
        const std::uint64_t seen = generation_.load(std::memory_order_relaxed);
        workers_.emplace_back([this, index, seen] { work(index, seen); });
        workers_.back().detach();  // the pool lives as long as the process
      }
      body_ = &body;
      parts_ = parts;
      done_.store(0, std::memory_order_relaxed);
      generation_.fetch_add(1, std::memory_order_release);
    }
    wake_.notify_all();
    body(0);
    for (std::uint64_t spins = 0; done_.load(std::memory_order_acquire) < parts - 1; ++spins)
      if (spins > 4096) std::this_thread::yield();
  }

 private:
  ThreadPool() = default;

  static ThreadPool*& current() {
    static ThreadPool* pool = new ThreadPool;  // never destroyed: workers may still wait on it
    return pool;
  }

  void work(int index, std::uint64_t seen) {
    for (;;) {
      // Spin for 0.2 ms, then sleep until the next job.
      const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(200);
      for (int i = 0; generation_.load(std::memory_order_acquire) == seen; ++i)
        if (i % 64 == 63 && std::chrono::steady_clock::now() > until) {
          std::unique_lock<std::mutex> lock(mutex_);
          wake_.wait(lock, [&] { return generation_.load(std::memory_order_acquire) != seen; });
          break;
        }
      const std::function<void(int)>* body;
      bool mine;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        seen = generation_.load(std::memory_order_acquire);
        body = body_;
        mine = index < parts_;
      }
      if (!mine) continue;
      (*body)(index);
      done_.fetch_add(1, std::memory_order_release);
    }
  }

  std::mutex run_mutex_;  ///< one job at a time (Python threads may call concurrently)
  std::mutex mutex_;      ///< guards the job below and the sleep
  std::condition_variable wake_;
  std::vector<std::thread> workers_;
  const std::function<void(int)>* body_ = nullptr;
  int parts_ = 0;
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<int> done_{0};
};

}  // namespace ipend::python
