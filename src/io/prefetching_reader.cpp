#include "io/prefetching_reader.h"

#include "common/error.h"
#include "common/thread_priority.h"

namespace geoflow {
namespace {

constexpr int kBackgroundNiceSteps = 5;

}  // namespace

PrefetchingReader::PrefetchingReader(std::unique_ptr<DatasetReader> inner, std::size_t capacity)
    : inner_(std::move(inner)), capacity_(capacity) {
  if (!inner_) throw Error("prefetching reader: no reader");
  if (capacity_ < 1) throw Error("prefetching reader: the capacity must be at least 1 frame");
}

PrefetchingReader::~PrefetchingReader() { stop_thread(); }

void PrefetchingReader::read_ahead() {
  // Nothing waits for frames decoded ahead while the queue holds some: tracking and mapping
  // come first on a busy machine.
  lower_this_thread_priority(kBackgroundNiceSteps);
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      changed_.wait(lock, [this] { return stopping_ || ready_.size() < capacity_; });
      if (stopping_) return;
    }
    MultiFrame frame;
    bool more = false;
    std::exception_ptr error;
    try {
      more = inner_->next(&frame);
    } catch (...) {
      error = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (more) {
      ready_.push_back(std::move(frame));
    } else {
      finished_ = true;
      error_ = error;
    }
    changed_.notify_all();
    if (!more) return;
  }
}

bool PrefetchingReader::next(MultiFrame* frame) {
  if (frame == nullptr) throw Error("prefetching reader: null frame");
  if (!thread_.joinable() && !finished_) thread_ = std::thread([this] { read_ahead(); });
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [this] { return !ready_.empty() || finished_; });
  if (!ready_.empty()) {
    *frame = std::move(ready_.front());
    ready_.pop_front();
    changed_.notify_all();
    return true;
  }
  if (error_) {
    std::exception_ptr error = error_;
    error_ = nullptr;  // thrown once, as the inner reader would
    std::rethrow_exception(error);
  }
  return false;
}

void PrefetchingReader::stop_thread() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  if (thread_.joinable()) thread_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  stopping_ = false;
}

void PrefetchingReader::rewind() {
  stop_thread();
  ready_.clear();
  finished_ = false;
  error_ = nullptr;
  inner_->rewind();
}

}  // namespace geoflow
