//! Run a closure with the calling thread confined to one CPU, so that a "1 core" baseline is one
//! core: the threads it spawns (rayon's pool, the runner's MCAP writer threads) inherit the mask.
//! Linux only (`sched_setaffinity`); elsewhere, or if the call fails, the closure runs unpinned
//! and the caller is told.

/// Run `f` on the first CPU the calling thread may use, restoring the previous mask afterwards
/// (also if `f` panics). Returns `(f(), pinned)`.
pub fn on_one_cpu<T>(f: impl FnOnce() -> T) -> (T, bool) {
    #[cfg(target_os = "linux")]
    {
        /// Puts the saved mask back when dropped.
        struct Restore(libc::cpu_set_t);
        impl Drop for Restore {
            fn drop(&mut self) {
                // SAFETY: a valid cpu_set_t for the calling thread (pid 0).
                unsafe {
                    libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &self.0);
                }
            }
        }
        // SAFETY: cpu_set_t is plain data; the libc calls only read/write the sets we pass, for
        // the calling thread (pid 0).
        unsafe {
            let size = std::mem::size_of::<libc::cpu_set_t>();
            let mut old: libc::cpu_set_t = std::mem::zeroed();
            if libc::sched_getaffinity(0, size, &mut old) == 0 {
                let max = 8 * size;
                if let Some(cpu) = (0..max).find(|&c| libc::CPU_ISSET(c, &old)) {
                    let mut one: libc::cpu_set_t = std::mem::zeroed();
                    libc::CPU_SET(cpu, &mut one);
                    if libc::sched_setaffinity(0, size, &one) == 0 {
                        let _restore = Restore(old);
                        return (f(), true);
                    }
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
    fn pinning_confines_spawned_threads_and_is_undone_even_after_a_panic() {
        let before = allowed_cpus();
        let (inside, pinned) = on_one_cpu(|| {
            let spawned = std::thread::spawn(allowed_cpus).join().unwrap();
            (allowed_cpus(), spawned)
        });
        if pinned {
            assert_eq!(inside, (1, 1), "the thread and its children see one CPU");
        }
        assert_eq!(allowed_cpus(), before, "the mask is restored");
        let r = std::panic::catch_unwind(|| on_one_cpu(|| panic!("inside")));
        assert!(r.is_err());
        assert_eq!(allowed_cpus(), before, "restored after a panic too");
    }
}
