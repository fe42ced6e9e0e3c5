// CPU-time clocks: the calling thread's and the whole process's (robust on a busy machine).
#pragma once

namespace skylane {

// CPU time the calling thread has used, in milliseconds (CLOCK_THREAD_CPUTIME_ID).
double ThreadCpuMs();

// CPU time (user + system) the whole process has used, in seconds (CLOCK_PROCESS_CPUTIME_ID).
double ProcessCpuSeconds();

}  // namespace skylane
