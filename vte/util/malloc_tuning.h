// glibc malloc returns freed blocks above 128 KiB to the kernel (mmap'd
// blocks, heap trimming), so a training loop that allocates the same
// tensors every update page-faults them back in each time: measured 2.5x
// slower IQ-Learn and SAC updates on this machine. Keeping freed memory in
// the process for reuse removes that cost.
#ifndef VTE_UTIL_MALLOC_TUNING_H_
#define VTE_UTIL_MALLOC_TUNING_H_

namespace vte {

// Serves blocks up to 32 MiB from the heap and trims it only above 512 MiB
// free at its top. Call once, before the training loop; a no-op outside
// glibc.
void KeepFreedMemoryForReuse();

}  // namespace vte

#endif  // VTE_UTIL_MALLOC_TUNING_H_
