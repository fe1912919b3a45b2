// CPU time of the calling thread, for per-stage statistics: with many streaming threads on few
// cores, wall time would mostly measure waiting.
//
// Thread-safety: reentrant.
#pragma once

#include <time.h>

namespace ti::core {

// Milliseconds of CPU time this thread has used (CLOCK_THREAD_CPUTIME_ID); only differences mean
// anything.
inline double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) * 1e-6;
}

// CPU time of the whole process (all threads), for work that runs in other threads too (a
// GStreamer pipeline's).
inline double process_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e3 + double(ts.tv_nsec) * 1e-6;
}

}  // namespace ti::core
