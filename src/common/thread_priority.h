// Scheduling priority of background threads: work that nothing waits for (decoding frames
// ahead) yields the cores to tracking and local mapping when they are busy.
#pragma once

namespace geoflow {

// Makes the calling thread `steps` nice levels lower in priority (Linux: setpriority on the
// thread id; elsewhere, or when the system refuses, nothing changes). Returns whether it did.
bool lower_this_thread_priority(int steps);

}  // namespace geoflow
