//! Process-wide allocator settings. glibc hands large freed blocks back to the kernel (blocks
//! over its mmap threshold, and the free top of a thread's arena), so on a worker thread, where
//! the server runs its sessions, a frame's buffers were page-faulted in again on every frame: the
//! shadow filter at 640×480 took 6.0 ms on a pool thread against 3.7 ms with freed memory kept.

/// Blocks up to this size come from the heap, not a fresh mapping (glibc's maximum on 64-bit).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const MMAP_THRESHOLD_BYTES: i32 = 32 << 20;

/// Free memory at the top of an arena is returned to the kernel only beyond this much.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const TRIM_THRESHOLD_BYTES: i32 = 64 << 20;

/// Keeps freed heap memory in the process for reuse (glibc on Linux; elsewhere it does nothing
/// and returns false). Returns whether the settings took; call once at start-up.
pub fn keep_freed_memory() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: mallopt only sets allocator parameters, under the allocator's own locks.
        unsafe {
            libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES) == 1
                && libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES) == 1
        }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    fn glibc_takes_the_settings() {
        assert!(keep_freed_memory());
    }
}
