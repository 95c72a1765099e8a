//! Run a closure with the calling thread confined to one CPU, so that a "1 core" baseline is one
//! core: the threads it spawns (rayon's pool, the runner's MCAP writer threads) inherit the mask.
//! Linux only (`sched_setaffinity`); elsewhere, or if the call fails, the closure runs unpinned
//! and the caller is told.

/// Run `f` on CPU `cpu` only, restoring the previous mask afterwards. Returns `(f(), pinned)`.
pub fn on_one_cpu<T>(cpu: usize, f: impl FnOnce() -> T) -> (T, bool) {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: cpu_set_t is plain data; the libc calls only read/write the sets we pass, for
        // the calling thread (pid 0).
        unsafe {
            let size = std::mem::size_of::<libc::cpu_set_t>();
            let mut old: libc::cpu_set_t = std::mem::zeroed();
            if libc::sched_getaffinity(0, size, &mut old) == 0 && libc::CPU_ISSET(cpu, &old) {
                let mut one: libc::cpu_set_t = std::mem::zeroed();
                libc::CPU_SET(cpu, &mut one);
                if libc::sched_setaffinity(0, size, &one) == 0 {
                    let out = f();
                    libc::sched_setaffinity(0, size, &old);
                    return (out, true);
                }
            }
        }
    }
    (f(), false)
}

/// CPUs the calling thread may run on (1 if unknown).
pub fn allowed_cpus() -> usize {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: as above.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) == 0 {
                return libc::CPU_COUNT(&set) as usize;
            }
        }
    }
    1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pinning_confines_spawned_threads_and_is_undone() {
        let before = allowed_cpus();
        let (inside, pinned) = on_one_cpu(0, || {
            let spawned = std::thread::spawn(allowed_cpus).join().unwrap();
            (allowed_cpus(), spawned)
        });
        if pinned {
            assert_eq!(inside, (1, 1), "the thread and its children see one CPU");
        }
        assert_eq!(allowed_cpus(), before, "the mask is restored");
    }
}
