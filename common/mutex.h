#pragma once
// A mutex that clang's thread-safety analysis (-Wthread-safety) understands: members say
// which mutex guards them (UNTHROTTLE_GUARDED_BY(mutex_)), functions which one they need
// (UNTHROTTLE_REQUIRES(mutex_)), and the compiler checks every access. std::mutex carries no
// such attributes in libstdc++. Header-only and free of other project headers, so every layer
// may use it (the wire's domain registry included). Other compilers see plain std::mutex.
// CondVar waits on a Mutex as std::condition_variable waits on a std::mutex.

#include <chrono>
#include <condition_variable>
#include <mutex>

#if defined(__clang__)
#define UNTHROTTLE_THREAD_ATTRIBUTE(x) __attribute__((x))
#else
#define UNTHROTTLE_THREAD_ATTRIBUTE(x)
#endif

#define UNTHROTTLE_CAPABILITY(x) UNTHROTTLE_THREAD_ATTRIBUTE(capability(x))
#define UNTHROTTLE_SCOPED_CAPABILITY UNTHROTTLE_THREAD_ATTRIBUTE(scoped_lockable)
#define UNTHROTTLE_GUARDED_BY(x) UNTHROTTLE_THREAD_ATTRIBUTE(guarded_by(x))
#define UNTHROTTLE_PT_GUARDED_BY(x) UNTHROTTLE_THREAD_ATTRIBUTE(pt_guarded_by(x))
#define UNTHROTTLE_REQUIRES(...) UNTHROTTLE_THREAD_ATTRIBUTE(requires_capability(__VA_ARGS__))
#define UNTHROTTLE_EXCLUDES(...) UNTHROTTLE_THREAD_ATTRIBUTE(locks_excluded(__VA_ARGS__))
#define UNTHROTTLE_ACQUIRE(...) UNTHROTTLE_THREAD_ATTRIBUTE(acquire_capability(__VA_ARGS__))
#define UNTHROTTLE_RELEASE(...) UNTHROTTLE_THREAD_ATTRIBUTE(release_capability(__VA_ARGS__))

namespace unthrottle {

class UNTHROTTLE_CAPABILITY("mutex") Mutex {
 public:
  void Lock() UNTHROTTLE_ACQUIRE() { mutex_.lock(); }
  void Unlock() UNTHROTTLE_RELEASE() { mutex_.unlock(); }

 private:
  friend class CondVar;
  std::mutex mutex_;
};

// Holds `mutex` for its scope.
class UNTHROTTLE_SCOPED_CAPABILITY MutexLock {
 public:
  explicit MutexLock(Mutex& mutex) UNTHROTTLE_ACQUIRE(mutex) : mutex_(mutex) { mutex_.Lock(); }
  ~MutexLock() UNTHROTTLE_RELEASE() { mutex_.Unlock(); }
  MutexLock(const MutexLock&) = delete;
  MutexLock& operator=(const MutexLock&) = delete;

 private:
  Mutex& mutex_;
};

// Waiting for a condition on data that `mutex` guards. A wait releases `mutex` while it
// sleeps and holds it again when it returns, so for the analysis the caller holds it
// throughout (the wait requires it). Wake-ups may be spurious: wait in a loop that checks
// the condition. Signal and SignalAll need not hold the mutex; signalling after releasing it
// spares the woken thread from blocking on it at once.
class CondVar {
 public:
  void Wait(Mutex& mutex) UNTHROTTLE_REQUIRES(mutex) {
    std::unique_lock<std::mutex> lock(mutex.mutex_, std::adopt_lock);
    condition_.wait(lock);
    lock.release();  // the caller still holds it
  }
  // As Wait, but returns at `deadline` at the latest: false if it returned because the
  // deadline passed (the condition may still have become true meanwhile).
  bool WaitUntil(Mutex& mutex, std::chrono::steady_clock::time_point deadline)
      UNTHROTTLE_REQUIRES(mutex) {
    std::unique_lock<std::mutex> lock(mutex.mutex_, std::adopt_lock);
    const std::cv_status status = condition_.wait_until(lock, deadline);
    lock.release();
    return status == std::cv_status::no_timeout;
  }
  // Wakes one waiter, or every waiter.
  void Signal() { condition_.notify_one(); }
  void SignalAll() { condition_.notify_all(); }

 private:
  std::condition_variable condition_;
};

}  // namespace unthrottle
