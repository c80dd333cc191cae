//! Work split over two threads whose results are used in order (the data reader's pieces, the
//! kinematics writer's blocks).

use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex, PoisonError};

/// Runs `make(i, buffer)` for every `i` in `0..count` on two threads, each with its own buffer,
/// the items taken in order as the threads come free, and `take(state, made, buffer)` for every
/// item in the order of `i`, one at a time: while one thread takes its item, the other makes the
/// next, and neither waits for a half of the work that happened to be slower. The first error of
/// `take` stops the work (no later item is taken) and is returned. A panic in either thread
/// stops the other one (it never waits for a turn that will not come) and is resumed.
pub(crate) fn in_order<S: Send, B: Send, R, E: Send>(
    count: usize,
    state: &mut S,
    buffers: [&mut B; 2],
    make: impl Fn(usize, &mut B) -> R + Sync,
    take: impl Fn(&mut S, R, &mut B) -> Result<(), E> + Sync,
) -> Result<(), E> {
    /// The item whose turn it is to be taken, the state, and why the work stopped.
    struct Turn<'s, S, E> {
        next: usize,
        state: &'s mut S,
        error: Option<E>,
        stopped: bool,
    }
    let turn = Mutex::new(Turn {
        next: 0,
        state,
        error: None,
        stopped: false,
    });
    let changed = Condvar::new();
    let lock = || turn.lock().unwrap_or_else(PoisonError::into_inner);
    let stop = || {
        lock().stopped = true;
        changed.notify_all();
    };
    let claimed = AtomicUsize::new(0);
    let work = |buffer: &mut B| {
        loop {
            let i = claimed.fetch_add(1, Ordering::Relaxed);
            if i >= count {
                return;
            }
            let made = catch_unwind(AssertUnwindSafe(|| make(i, buffer))).unwrap_or_else(|p| {
                stop();
                resume_unwind(p)
            });
            let mut t = lock();
            while t.next != i && !t.stopped {
                t = changed.wait(t).unwrap_or_else(PoisonError::into_inner);
            }
            if t.stopped {
                return;
            }
            let taken = catch_unwind(AssertUnwindSafe(|| take(t.state, made, buffer)));
            match taken {
                Ok(Ok(())) => t.next += 1,
                Ok(Err(e)) => {
                    t.error = Some(e);
                    t.stopped = true;
                }
                Err(p) => {
                    t.stopped = true;
                    drop(t);
                    changed.notify_all();
                    resume_unwind(p)
                }
            }
            drop(t);
            changed.notify_all();
        }
    };
    let [first, second] = buffers;
    std::thread::scope(|s| {
        // When no second thread can be started (a process limit), the first takes every item.
        let _ = std::thread::Builder::new().spawn_scoped(s, || work(second));
        work(first);
    });
    match turn
        .into_inner()
        .unwrap_or_else(PoisonError::into_inner)
        .error
    {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Items are taken in order whatever the threads' speeds; the first error stops the rest; a
    /// panic in either closure reaches the caller instead of leaving a thread waiting.
    #[test]
    fn items_are_taken_in_order_and_errors_stop() {
        for count in [0, 1, 2, 3, 17, 200] {
            let mut seen = Vec::new();
            let (mut a, mut b) = (0usize, 0usize);
            let r: Result<(), ()> = in_order(
                count,
                &mut seen,
                [&mut a, &mut b],
                |i, made: &mut usize| {
                    *made += 1;
                    // Uneven work, so the threads overtake each other.
                    std::thread::sleep(std::time::Duration::from_micros((i as u64 * 37) % 300));
                    i * i
                },
                |seen, v, _| {
                    seen.push(v);
                    Ok(())
                },
            );
            assert!(r.is_ok());
            assert_eq!(seen, (0..count).map(|i| i * i).collect::<Vec<_>>());
            assert_eq!(a + b, count);
        }
        let mut seen = Vec::new();
        let r = in_order(
            50,
            &mut seen,
            [&mut (), &mut ()],
            |i, ()| i,
            |seen, i, ()| {
                if i == 20 || i == 30 {
                    return Err(i);
                }
                seen.push(i);
                Ok(())
            },
        );
        assert_eq!(r, Err(20));
        assert_eq!(seen, (0..20).collect::<Vec<_>>());
        for panic_in_make in [true, false] {
            let caught = std::panic::catch_unwind(|| {
                let mut n = 0;
                in_order(
                    40,
                    &mut n,
                    [&mut (), &mut ()],
                    |i, ()| {
                        assert!(!(panic_in_make && i == 7), "make failed");
                        i
                    },
                    |n, i, ()| {
                        assert!(panic_in_make || i != 9, "take failed");
                        *n += 1;
                        Ok::<(), ()>(())
                    },
                )
            });
            assert!(caught.is_err());
        }
    }
}
