// One persistent thread that runs one job at a time: the right view's detection beside the left one's,
// without the cost of starting a thread per frame (std::async did, and lost the gain on two cores).
#pragma once

#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace nir {

class BackgroundWorker {
 public:
  BackgroundWorker();
  ~BackgroundWorker();  // finishes the running job, then joins
  BackgroundWorker(const BackgroundWorker&) = delete;
  BackgroundWorker& operator=(const BackgroundWorker&) = delete;

  // Starts `job` on the worker. Precondition: the previous job was waited for.
  void Run(std::function<void()> job);
  // Blocks until the job has finished; rethrows what it threw.
  void Wait();

 private:
  void Loop();

  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::function<void()> job_;
  bool has_job_ = false, finished_ = true, stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace nir
