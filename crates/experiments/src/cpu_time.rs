//! CPU time, beside the wall time every run already reports.
//!
//! A training runs on one thread, so its thread's CPU time is the work it
//! did, whatever else shared the cores. Its wall time is that work plus every
//! wait for a core. Their ratio, the share of a core the training had, is
//! what tells a slow host from an oversubscribed schedule. The process's CPU
//! time (every thread, user and system) against the run's wall time says
//! whether a run is bound by the cores it was given.
//!
//! Both are read from the POSIX clocks (`CLOCK_THREAD_CPUTIME_ID`,
//! `CLOCK_PROCESS_CPUTIME_ID`); off Unix they are `None`, and every figure
//! built on them says "not measured".

/// Seconds of CPU time the calling thread has used so far (`None` where
/// the platform has no thread CPU clock).
pub fn thread_cpu_seconds() -> Option<f64> {
    read(Clock::Thread)
}

/// Seconds of CPU time the whole process (every thread) has used so far
/// (`None` where the platform has no process CPU clock).
pub fn process_cpu_seconds() -> Option<f64> {
    read(Clock::Process)
}

#[derive(Clone, Copy)]
enum Clock {
    Thread,
    Process,
}

#[cfg(unix)]
fn read(clock: Clock) -> Option<f64> {
    use rustix::time::{ClockId, clock_gettime};
    let time = clock_gettime(match clock {
        Clock::Thread => ClockId::ThreadCPUTime,
        Clock::Process => ClockId::ProcessCPUTime,
    });
    Some(time.tv_sec as f64 + time.tv_nsec as f64 * 1e-9)
}

#[cfg(not(unix))]
fn read(_: Clock) -> Option<f64> {
    None
}

#[cfg(all(test, unix))]
mod tests {
    use std::time::{Duration, Instant};

    use super::*;

    /// The thread clock counts work, not waiting: a sleep of 200 ms moves it
    /// by far less than the wall clock (tolerance 100 ms: a sleeping thread
    /// uses microseconds), and spinning moves it, never faster than the wall
    /// clock (tolerance 10 ms). A wall clock passed off as a CPU clock fails
    /// the first check; a clock that never moves, the second (after 10 s).
    #[test]
    fn the_thread_clock_counts_work_and_not_sleep() {
        let before = thread_cpu_seconds().expect("Unix has a thread CPU clock");
        std::thread::sleep(Duration::from_millis(200));
        let slept = thread_cpu_seconds().unwrap() - before;
        assert!(
            (0.0..0.1).contains(&slept),
            "sleeping used {slept} s of CPU"
        );

        let (start, before) = (Instant::now(), thread_cpu_seconds().unwrap());
        let spun = spin_for(0.1, Duration::from_secs(10)) - before;
        let wall = start.elapsed().as_secs_f64();
        assert!(spun >= 0.1, "10 s of spinning used only {spun} s of CPU");
        assert!(
            spun <= wall + 0.01,
            "{wall} s of spinning used {spun} s of CPU"
        );
    }

    /// Spins until this thread has used `cpu` seconds more, or `limit` has
    /// passed; returns the thread clock at the end.
    fn spin_for(cpu: f64, limit: Duration) -> f64 {
        let (start, from) = (Instant::now(), thread_cpu_seconds().unwrap());
        let mut x = 1u64;
        loop {
            for _ in 0..10_000 {
                x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
            }
            let now = thread_cpu_seconds().unwrap();
            if now - from >= cpu || start.elapsed() > limit {
                return now;
            }
        }
    }

    /// The process clock includes other threads' work.
    #[test]
    fn the_process_clock_includes_other_threads() {
        let before = process_cpu_seconds().expect("Unix has a process CPU clock");
        let worker = std::thread::spawn(|| spin_for(0.1, Duration::from_secs(10)));
        worker.join().unwrap();
        let used = process_cpu_seconds().unwrap() - before;
        assert!(used >= 0.1, "a thread's 0.1 s of CPU missing: {used} s");
    }
}
